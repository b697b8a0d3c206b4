//! The `grainfield average` config: TOML, `version = 1`, unknown keys rejected.
//!
//! ```toml
//! version = 1
//! [input]                       # see `grainfield_formats::input`
//! format = "lammps"
//! particles = "run/particles.*.dump"
//! timestep = 0.001
//! [kernel]
//! space = { type = "johnson-sb", L = 4.0, sigma = 1.0 }  # gaussian {w}, lucy {c}, heaviside {c}
//! time = { type = "johnson-sb", L = 4.0, sigma = 1.0 }   # none, gaussian {w}, uniform {half_width}
//! [probes]
//! type = "grid"                 # "grid" | "points" | "cylindrical"
//! min = [0.0, 0.0, 0.0]
//! max = [20.0, 20.0, 25.0]
//! n = [40, 40, 40]
//! times = [0.0]
//! [output]
//! dir = "out"
//! fields = ["rho", "phi", "u", "T"]
//! units = "reduced"             # "reduced" | "si" | "paper"
//! ```
//!
//! Lengths, times and densities in the config are in the input's units (see [`UnitsConfig`]).

use crate::walls::WallConfig;
use grainfield_cg::boundary::{BoundaryOptions, ImageVelocity, MirrorMode, Treatment};
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::probe::{linspace, CylindricalMode, ProbeSet};
use grainfield_cg::{AveragerOptions, Fluctuation};
use grainfield_core::units::UnitScales;
use grainfield_core::{SimBox, Vec3};
use grainfield_formats::field_output::{FieldFormat, FieldLayout};
use grainfield_formats::mercury::StatGrid;
use grainfield_formats::vtk::{CartesianGrid, CylindricalGrid, FieldGrid};
use grainfield_formats::InputConfig;
use grainfield_formats::IoError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The whole averaging config.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AverageConfig {
    /// Config format version; must be 1.
    pub version: u32,
    /// Where the frames come from.
    pub input: InputConfig,
    /// Space and time kernels.
    pub kernel: KernelConfig,
    /// Where fields are evaluated, and when.
    pub probes: ProbeConfig,
    /// What is written.
    pub output: OutputConfig,
    /// Averaging options.
    #[serde(default)]
    pub averaging: AveragingConfig,
    /// Unit system of the input and the scales for SI output.
    #[serde(default)]
    pub units: UnitsConfig,
    /// Boundary treatment, mirror images, periodic directions.
    #[serde(default)]
    pub boundary: BoundaryConfig,
    /// The vessel's walls (the same `[[walls]]` tables as the DEM config).
    #[serde(default)]
    pub walls: Vec<WallConfig>,
}

/// `[boundary]`: how walls enter the fields (docs/method.md §5, §6).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryConfig {
    /// "zhu-yu" (default: boundary rays), "weinhart" (branch to the contact point plus the
    /// interaction force density `t`) or "none" (Babic: no wall term).
    #[serde(default)]
    pub treatment: TreatmentConfig,
    /// "off" (default), "volume-preserving" or "naive": images for the densities.
    #[serde(default)]
    pub mirror: MirrorConfig,
    /// "reflected" (default) or "unchanged": the velocity images carry.
    #[serde(default)]
    pub image_velocity: ImageVelocityConfig,
    /// Periodic flags per axis; default: the dump's box flags (`pp`). Needs `box` unless the
    /// dump gives the bounds.
    pub periodic: Option<[bool; 3]>,
    /// Box bounds `[[xlo, ylo, zlo], [xhi, yhi, zhi]]` for `periodic` (default: the dump's).
    #[serde(rename = "box")]
    pub sim_box: Option<[[f64; 3]; 2]>,
    /// Derive missing wall torques as (c − r_i) × f (default false: fields needing them refuse).
    #[serde(default)]
    pub derive_wall_torque: bool,
    /// Gravity for the momentum residual, input units (default [0, 0, -1]; SI input: -9.81).
    pub gravity: Option<[f64; 3]>,
}

/// Wall-contact treatment.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TreatmentConfig {
    /// Boundary rays.
    #[default]
    ZhuYu,
    /// Branch to the contact point plus force density.
    Weinhart,
    /// No wall term.
    None,
}

/// Mirror images.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum MirrorConfig {
    /// No images.
    #[default]
    Off,
    /// Volume-preserving.
    VolumePreserving,
    /// Naive reflection.
    Naive,
}

/// Image velocity.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ImageVelocityConfig {
    /// Reflected.
    #[default]
    Reflected,
    /// Unchanged.
    Unchanged,
}

/// `[kernel]`: the space and time weighting functions.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelConfig {
    /// Spatial kernel.
    pub space: SpaceKernelConfig,
    /// Time kernel (default: none, a single frame per output time).
    #[serde(default = "TimeKernelConfig::none")]
    pub time: TimeKernelConfig,
}

/// A spatial kernel. Lengths in input units.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpaceKernelConfig {
    /// Johnson S_B: support `L` (typical 2–6 d), inverse width `sigma` ≥ 1/√2 (typical 1).
    JohnsonSb {
        /// Support radius L_p.
        #[serde(rename = "L")]
        l: f64,
        /// Inverse width σ_p.
        sigma: f64,
        /// Gauss–Legendre points of the contact line integral (default 16).
        quadrature_points: Option<usize>,
    },
    /// Gaussian of standard deviation `w`, cut off at 3w.
    Gaussian {
        /// Standard deviation per component.
        w: f64,
    },
    /// Lucy of support `c`.
    Lucy {
        /// Support radius.
        c: f64,
    },
    /// Uniform ball of radius `c`.
    Heaviside {
        /// Radius.
        c: f64,
    },
}

/// A time kernel. Times in input units.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TimeKernelConfig {
    /// Johnson S_B of half-width `L` and inverse width `sigma`.
    JohnsonSb {
        /// Half-width L_t.
        #[serde(rename = "L")]
        l: f64,
        /// Inverse width σ_t.
        sigma: f64,
    },
    /// Gaussian of standard deviation `w`, cut off at 3w.
    Gaussian {
        /// Standard deviation.
        w: f64,
    },
    /// Uniform window [t − half_width, t + half_width].
    Uniform {
        /// Half-width of the window.
        half_width: f64,
    },
    /// No time averaging: the frame at each output time.
    None,
}

impl TimeKernelConfig {
    fn none() -> Self {
        TimeKernelConfig::None
    }
}

/// `[probes]`: the probe set and the output times.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ProbeConfig {
    /// Cartesian grid: probes at the centres of `n` equal cells per axis over [min, max];
    /// `n = 1` on an axis averages over [min, max] there.
    Grid {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
        /// Cells per axis.
        n: [usize; 3],
        /// Output times.
        times: Vec<f64>,
    },
    /// Explicit points.
    Points {
        /// Probe positions.
        points: Vec<[f64; 3]>,
        /// Output times.
        times: Vec<f64>,
    },
    /// Cylindrical (r, z) probes.
    Cylindrical {
        /// A point on the axis (default origin).
        #[serde(default)]
        origin: [f64; 3],
        /// Axis direction (default z).
        #[serde(default = "z_axis")]
        axis: [f64; 3],
        /// Radii: `[first, last, count]`, inclusive.
        r: [f64; 3],
        /// Heights along the axis: `[first, last, count]`, inclusive.
        z: [f64; 3],
        /// "azimuthal" (default), "paper" (two points) or "sectors" (each θ its own probe).
        #[serde(default)]
        mode: CylindricalModeConfig,
        /// Points on each ring for "azimuthal" and "sectors" (default 32).
        #[serde(default = "default_n_theta")]
        n_theta: usize,
        /// Output times.
        times: Vec<f64>,
    },
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn default_n_theta() -> usize {
    32
}

/// Sampling of cylindrical rings.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum CylindricalModeConfig {
    /// n_θ points averaged.
    #[default]
    Azimuthal,
    /// The paper's two points.
    Paper,
    /// Each θ its own probe.
    Sectors,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Output folder (relative to the config file; `--out` overrides it).
    #[serde(default = "default_out")]
    pub dir: PathBuf,
    /// Field names (see `grainfield_cg::field`).
    pub fields: Vec<String>,
    /// "reduced" (default), "si" or "paper".
    #[serde(default)]
    pub units: OutputUnits,
    /// Also write S = −Tᵀ (compression positive) for every stress field, as `S_ab` columns.
    #[serde(default)]
    pub compression_positive: bool,
    /// Add the balance residual columns `res_mass`, `res_mom_*`, `res_ang_*` and print a summary.
    #[serde(default)]
    pub balance: bool,
    /// Field files to write into `dir`: any of `"csv"` (`fields.csv`, the default), `"vtk"`
    /// (`fields.NNNNNN.vti`/`.vts`/`.vtu` per output time and `fields.pvd`, for ParaView) and
    /// `"mercury-stat"` (`fields.stat` in MercuryCG's layout; grid probes only).
    #[serde(default = "default_field_formats")]
    pub formats: Vec<FieldFormat>,
}

fn default_field_formats() -> Vec<FieldFormat> {
    vec![FieldFormat::Csv]
}

fn default_out() -> PathBuf {
    PathBuf::from("out")
}

/// Unit system of the output.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutputUnits {
    /// d = m = g = 1.
    #[default]
    Reduced,
    /// SI (needs `[units]` scales).
    Si,
    /// The paper's ρ̄, ū, T̄, M̄ (numerically the reduced values, see `grainfield_core::units`).
    Paper,
}

/// `[averaging]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AveragingConfig {
    /// "at-probe" (default, Zhu–Yu) or "at-particle" (Artoni–Richard).
    #[serde(default)]
    pub fluctuation: FluctuationConfig,
    /// Material density ρ_p for φ (input units); inferred from the particles when absent.
    pub particle_density: Option<f64>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
}

/// Fluctuation reference.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FluctuationConfig {
    /// At the probe point.
    #[default]
    AtProbe,
    /// At the particle.
    AtParticle,
}

/// `[units]`: what the input is in, and the SI size of the reduced units.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitsConfig {
    /// "reduced" (default: the input already has d = m = g = 1) or "si".
    #[serde(default)]
    pub input: InputUnits,
    /// Particle diameter d in metres (for SI input or output).
    pub diameter: Option<f64>,
    /// Particle material density in kg/m³ (for SI input or output).
    pub particle_density: Option<f64>,
    /// Gravity in m/s² (default 9.81).
    pub gravity: Option<f64>,
}

/// Unit system of the input files.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InputUnits {
    /// d = m = g = 1.
    #[default]
    Reduced,
    /// SI.
    Si,
}

impl UnitsConfig {
    /// The SI scales, if the config gives them.
    pub fn scales(&self) -> Option<UnitScales> {
        Some(UnitScales::from_particle(
            self.diameter?,
            self.particle_density?,
            self.gravity.unwrap_or(9.81),
        ))
    }
}

/// A loaded config with the file it came from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    /// The parsed config.
    pub config: AverageConfig,
    /// The config file.
    pub path: PathBuf,
    /// Its folder (relative paths inside the config are relative to it).
    pub base_dir: PathBuf,
}

impl LoadedConfig {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, IoError> {
        let text = std::fs::read_to_string(path).map_err(|e| config_error(path, "", format!("cannot read: {e}")))?;
        Self::from_str(&text, path)
    }

    /// Parses config text as if read from `path`.
    pub fn from_str(text: &str, path: &Path) -> Result<Self, IoError> {
        let config: AverageConfig = toml::from_str(text).map_err(|e| {
            let key = e.message().split('`').nth(1).unwrap_or("").to_string();
            config_error(path, &key, e.to_string().trim_end().to_string())
        })?;
        if config.version != 1 {
            return Err(config_error(
                path,
                "version",
                format!(
                    "version {} is not supported (this grainfield reads version 1)",
                    config.version
                ),
            ));
        }
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let loaded = LoadedConfig {
            config,
            path: path.to_path_buf(),
            base_dir,
        };
        loaded.validate()?;
        Ok(loaded)
    }

    fn err(&self, key: &str, message: impl Into<String>) -> IoError {
        config_error(&self.path, key, message.into())
    }

    fn validate(&self) -> Result<(), IoError> {
        self.config.input.validate(&self.path)?;
        self.fields()?;
        self.boundary_options()?;
        if self.config.boundary.mirror != MirrorConfig::Off && self.config.walls.is_empty() {
            return Err(self.err("boundary.mirror", "mirror images need the vessel's [[walls]]"));
        }
        self.space_kernel()?;
        self.time_kernel()?;
        self.probe_set()?;
        let needs_scales = self.config.units.input == InputUnits::Si || self.config.output.units == OutputUnits::Si;
        if needs_scales && self.config.units.scales().is_none() {
            return Err(self.err(
                "units",
                "SI input or output needs [units] diameter and particle_density (and optionally gravity)",
            ));
        }
        let formats = &self.config.output.formats;
        if formats.is_empty() {
            return Err(self.err(
                "output.formats",
                "no output format: give at least one of \"csv\", \"vtk\", \"mercury-stat\"",
            ));
        }
        if let Some(f) = formats
            .iter()
            .enumerate()
            .find_map(|(k, f)| formats[..k].contains(f).then_some(f))
        {
            return Err(self.err("output.formats", format!("\"{}\" is listed twice", f.name())));
        }
        if formats.contains(&FieldFormat::MercuryStat) && !matches!(self.config.probes, ProbeConfig::Grid { .. }) {
            return Err(self.err(
                "output.formats",
                "\"mercury-stat\" needs probes of type = \"grid\" (MercuryCG's .stat holds a Cartesian grid)",
            ));
        }
        if self.times().is_empty() {
            return Err(self.err("probes.times", "at least one output time is needed"));
        }
        if self.times().iter().any(|t| !t.is_finite()) {
            return Err(self.err("probes.times", "output times must be finite"));
        }
        Ok(())
    }

    /// The requested fields (plus the residuals when `output.balance` is on).
    pub fn fields(&self) -> Result<Vec<Field>, IoError> {
        if self.config.output.fields.is_empty() {
            return Err(self.err("output.fields", "no fields requested"));
        }
        let mut fields: Vec<Field> = self
            .config
            .output
            .fields
            .iter()
            .map(|n| Field::parse(n).map_err(|e| self.err("output.fields", e.to_string())))
            .collect::<Result<_, _>>()?;
        if self.config.output.balance {
            for f in [Field::ResMass, Field::ResMom, Field::ResAng] {
                if !fields.contains(&f) {
                    fields.push(f);
                }
            }
        }
        Ok(fields)
    }

    /// The configured walls.
    pub fn walls(&self) -> Result<Vec<grainfield_core::wall::WallShape>, IoError> {
        self.config
            .walls
            .iter()
            .enumerate()
            .map(|(k, w)| w.shape().map_err(|e| self.err(&format!("walls[{k}]"), e)))
            .collect()
    }

    /// Boundary options of the averager.
    pub fn boundary_options(&self) -> Result<BoundaryOptions, IoError> {
        let b = &self.config.boundary;
        let periodic_box = match (b.periodic, b.sim_box) {
            (Some(periodic), Some([lo, hi])) => Some(SimBox {
                lo: Vec3::from_array(lo),
                hi: Vec3::from_array(hi),
                periodic,
            }),
            (Some(_), None) => None,
            (None, Some(_)) => return Err(self.err("boundary.box", "`box` is only used with `periodic`")),
            (None, None) => None,
        };
        Ok(BoundaryOptions {
            treatment: match b.treatment {
                TreatmentConfig::ZhuYu => Treatment::ZhuYu,
                TreatmentConfig::Weinhart => Treatment::Weinhart,
                TreatmentConfig::None => Treatment::None,
            },
            mirror: match b.mirror {
                MirrorConfig::Off => MirrorMode::Off,
                MirrorConfig::VolumePreserving => MirrorMode::VolumePreserving,
                MirrorConfig::Naive => MirrorMode::Naive,
            },
            image_velocity: match b.image_velocity {
                ImageVelocityConfig::Reflected => ImageVelocity::Reflected,
                ImageVelocityConfig::Unchanged => ImageVelocity::Unchanged,
            },
            walls: self.walls()?,
            periodic_box,
            periodic_flags: b.periodic,
            derive_wall_torque: b.derive_wall_torque,
        })
    }

    /// The spatial kernel.
    pub fn space_kernel(&self) -> Result<SpaceKernel, IoError> {
        let k = match &self.config.kernel.space {
            SpaceKernelConfig::JohnsonSb {
                l,
                sigma,
                quadrature_points,
            } => {
                let k = SpaceKernel::johnson_sb(*l, *sigma);
                match (k, quadrature_points) {
                    (Ok(k), Some(n)) => k.with_quadrature_points(*n),
                    (k, _) => k,
                }
            }
            SpaceKernelConfig::Gaussian { w } => SpaceKernel::gaussian(*w),
            SpaceKernelConfig::Lucy { c } => SpaceKernel::lucy(*c),
            SpaceKernelConfig::Heaviside { c } => SpaceKernel::heaviside(*c),
        };
        k.map_err(|e| self.err("kernel.space", e.to_string()))
    }

    /// The time kernel.
    pub fn time_kernel(&self) -> Result<TimeKernel, IoError> {
        let k = match &self.config.kernel.time {
            TimeKernelConfig::JohnsonSb { l, sigma } => TimeKernel::johnson_sb(*l, *sigma),
            TimeKernelConfig::Gaussian { w } => TimeKernel::gaussian(*w),
            TimeKernelConfig::Uniform { half_width } => TimeKernel::uniform(*half_width),
            TimeKernelConfig::None => Ok(TimeKernel::None),
        };
        k.map_err(|e| self.err("kernel.time", e.to_string()))
    }

    /// The probe set.
    pub fn probe_set(&self) -> Result<ProbeSet, IoError> {
        let p = match &self.config.probes {
            ProbeConfig::Grid { min, max, n, .. } => ProbeSet::grid(*min, *max, *n),
            ProbeConfig::Points { points, .. } => ProbeSet::points(points),
            ProbeConfig::Cylindrical {
                origin,
                axis,
                r,
                z,
                mode,
                n_theta,
                ..
            } => {
                let count = |v: &[f64; 3], key: &str| -> Result<usize, IoError> {
                    if v[2] >= 1.0 && v[2].fract() == 0.0 {
                        Ok(v[2] as usize)
                    } else {
                        Err(self.err(
                            key,
                            format!("expected [first, last, count] with a whole count >= 1, got {v:?}"),
                        ))
                    }
                };
                let radii = linspace(r[0], r[1], count(r, "probes.r")?);
                let heights = linspace(z[0], z[1], count(z, "probes.z")?);
                let mode = match mode {
                    CylindricalModeConfig::Azimuthal => CylindricalMode::Azimuthal,
                    CylindricalModeConfig::Paper => CylindricalMode::Paper,
                    CylindricalModeConfig::Sectors => CylindricalMode::Sectors,
                };
                ProbeSet::cylindrical(*origin, *axis, &radii, &heights, mode, *n_theta)
            }
        };
        p.map_err(|e| self.err("probes", e.to_string()))
    }

    /// The output times (input units).
    pub fn times(&self) -> &[f64] {
        match &self.config.probes {
            ProbeConfig::Grid { times, .. }
            | ProbeConfig::Points { times, .. }
            | ProbeConfig::Cylindrical { times, .. } => times,
        }
    }

    /// Averager options.
    pub fn averager_options(&self) -> Result<AveragerOptions, IoError> {
        Ok(AveragerOptions {
            fields: self.fields()?,
            fluctuation: match self.config.averaging.fluctuation {
                FluctuationConfig::AtProbe => Fluctuation::AtProbe,
                FluctuationConfig::AtParticle => Fluctuation::AtParticle,
            },
            particle_density: self.config.averaging.particle_density.or(self.config.input.density),
            parallel: self.config.averaging.threads != Some(1),
            boundary: self.boundary_options()?,
            gravity: match self.config.boundary.gravity {
                Some(g) => Vec3::from_array(g),
                None if self.config.units.input == InputUnits::Si => {
                    Vec3::new(0.0, 0.0, -self.config.units.gravity.unwrap_or(9.81))
                }
                None => Vec3::new(0.0, 0.0, -1.0),
            },
            traversal: Default::default(),
        })
    }

    /// The unit conversion of the output: the scales and whether to go to SI (`true`) or from
    /// SI to reduced units (`false`); `None` when the output is in the input's units.
    pub fn unit_conversion(&self) -> Option<(UnitScales, bool)> {
        let units = &self.config.units;
        let to_si = match (units.input, self.config.output.units) {
            (InputUnits::Reduced, OutputUnits::Si) => true,
            (InputUnits::Si, OutputUnits::Reduced | OutputUnits::Paper) => false,
            _ => return None,
        };
        units.scales().map(|s| (s, to_si))
    }

    /// Where the probes are, as the field writers need it; `kernel` is the space kernel (its
    /// width and description go into the `.stat` header).
    pub fn field_layout(&self, kernel: &SpaceKernel) -> FieldLayout {
        let grid = match &self.config.probes {
            ProbeConfig::Grid { min, max, n, .. } => FieldGrid::Cartesian(CartesianGrid {
                min: *min,
                max: *max,
                n: *n,
            }),
            ProbeConfig::Points { .. } => FieldGrid::Points,
            ProbeConfig::Cylindrical {
                origin,
                axis,
                r,
                z,
                mode,
                n_theta,
                ..
            } => FieldGrid::Cylindrical(CylindricalGrid {
                origin: *origin,
                axis: *axis,
                radii: linspace(r[0], r[1], r[2] as usize),
                heights: linspace(z[0], z[1], z[2] as usize),
                n_theta: (*mode == CylindricalModeConfig::Sectors).then_some(*n_theta),
            }),
        };
        let stat = match &self.config.probes {
            ProbeConfig::Grid { min, max, n, .. } => Some(StatGrid {
                min: *min,
                max: *max,
                n: *n,
                width: kernel.std_dev(),
                kernel: kernel.describe(),
            }),
            _ => None,
        };
        FieldLayout { grid, stat }
    }

    /// The output folder: `--out` if given, else `output.dir` relative to the config.
    pub fn output_dir(&self, cli_out: Option<&Path>) -> PathBuf {
        match cli_out {
            Some(p) => p.to_path_buf(),
            None => self.base_dir.join(&self.config.output.dir),
        }
    }
}

fn config_error(path: &Path, key: &str, message: String) -> IoError {
    IoError::Config {
        file: path.to_path_buf(),
        key: key.to_string(),
        message,
    }
}
