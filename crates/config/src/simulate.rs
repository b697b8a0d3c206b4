//! The `grainfield simulate` config: TOML, `version = 1`, unknown keys rejected. It produces
//! the DEM engine's own parameter types (`grainfield_dem`).
//!
//! Everything is in reduced units (d = m = g = 1, docs/method.md §1): lengths in particle
//! diameters, times in √(d/g), moduli in mg/d², densities in m/d³ (6/π gives m = 1 for d = 1).
//!
//! ```toml
//! version = 1
//! threads = 2                        # optional; default all cores (the CLI's --threads wins)
//!
//! [particles]
//! count = 24000                    # or from = "bed.gfb" (an earlier run's frame; no [insertion])
//! diameter = 1.0                     # or { min = 0.9, max = 1.1 } (uniform)
//! density = 1.9098593171027443       # 6/π (default)
//!
//! [contact]                          # docs/method.md §10; Table II values shown
//! youngs_modulus = 5e4
//! poisson_ratio = 0.3
//! friction = 0.6                     # μ_s particle–particle
//! wall_friction = 0.3                # μ_s particle–wall
//! rolling_friction = 0.001           # μ_r, a length (wall_rolling_friction defaults to it)
//! normal_damping = 0.1               # c_n, fraction of critical
//! tangential_damping = 0.3           # c_t
//! rolling_mode = "own"               # or "relative"
//! clamp_normal = true
//!
//! [[walls]]                          # the shared `[[walls]]` tables (`walls.rs`)
//! type = "plane"
//! point = [0.0, 0.0, 0.0]
//! normal = [0.0, 0.0, 1.0]
//! active_until = 80.0
//!
//! [insertion]
//! region = { type = "cylinder", center = [0.0, 0.0], radius = 14.5, z = [0.5, 70.0] }
//! seed = 2002
//!
//! [domain]                           # optional; default: no periodic axis
//! periodic = []                      # axes among "x", "y", "z", e.g. ["x", "y"]
//! lo = [-15.0, -15.0, 0.0]           # the box along the periodic axes (others unused)
//! hi = [15.0, 15.0, 70.0]
//!
//! [gravity]
//! acceleration = [0.0, 0.0, -1.0]
//!
//! [time]
//! dt = 0.001
//! end = 244.0
//! output_interval = 0.1
//! output_windows = [[236.0, 244.0]]  # frames only there; absent: every interval; []: none
//!
//! [sink]
//! z = -2.0
//!
//! [output]
//! dir = "out"
//! formats = ["lammps"]               # and/or "binary" (frames.gfb)
//! precision = "double"               # floats in frames.gfb: "double" (lossless) or "single"
//! ```

use std::path::{Path, PathBuf};

use grainfield_core::Vec3;
use grainfield_dem::contact::{ContactModel, ContactOptions, Interaction, Material, RollingMode};
use grainfield_dem::error::DemError;
use grainfield_dem::insert::{Insertion, InsertionRegion, RadiusDistribution};
use grainfield_dem::particles::ParticleSpec;
use grainfield_dem::periodic::PeriodicBox;
use grainfield_dem::pipeline::SimulationParams;
use grainfield_dem::wall::{Sink, Wall};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::walls::WallConfig;
use grainfield_formats::IoError;

/// The most time steps a run takes without `--force` (10⁹: 12 days for 10⁴ particles at
/// 10⁷ particle-steps/s, and 4000 times the paper's 244 000).
pub const MAX_STEPS: u64 = 1_000_000_000;

/// The whole `simulate` config.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateConfig {
    /// Config format version; must be 1.
    pub version: u32,
    /// Worker threads (default: all cores). The command line's `--threads` wins.
    #[serde(default)]
    pub threads: Option<usize>,
    /// The particles to insert.
    pub particles: ParticlesConfig,
    /// The contact model.
    pub contact: ContactConfig,
    /// The vessel.
    #[serde(default)]
    pub walls: Vec<WallConfig>,
    /// Where and how particles are inserted (needed with `particles.count`, refused with
    /// `particles.from`).
    #[serde(default)]
    pub insertion: Option<InsertionConfig>,
    /// The periodic box (default: no periodic axis).
    #[serde(default)]
    pub domain: Option<DomainConfig>,
    /// Gravity (default (0, 0, −1)).
    #[serde(default)]
    pub gravity: GravityConfig,
    /// Time step, end and output times.
    pub time: TimeConfig,
    /// Neighbour search.
    #[serde(default)]
    pub neighbor: NeighborConfig,
    /// The sink below which particles are removed (default: none).
    #[serde(default)]
    pub sink: Option<SinkConfig>,
    /// What is written where.
    #[serde(default)]
    pub output: OutputConfig,
}

/// `[particles]`: either `count` particles inserted by `[insertion]`, or the bed of an
/// earlier run read `from` a frame file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Number of particles to insert (typical 10²–10⁵); needs `[insertion]`, excludes `from`.
    #[serde(default)]
    pub count: Option<usize>,
    /// Start from the particles of this frame file instead of inserting (relative to the
    /// config file): a LAMMPS particle dump (a file, a glob or a folder) or a `.gfb` binary
    /// frame file, the format told by the name. Its positions, velocities, spins, radii and
    /// masses are used as they are (masses from `density` only when the file has none), ids
    /// are kept; excludes `count` and `[insertion]`.
    #[serde(default)]
    pub from: Option<PathBuf>,
    /// With `from`: the frame of this step (default: the last frame).
    #[serde(default)]
    pub step: Option<i64>,
    /// Diameter: a number (monodisperse, default 1) or `{ min, max }` (uniform).
    #[serde(default)]
    pub diameter: DiameterConfig,
    /// Particle density (default 6/π: mass 1 for diameter 1).
    #[serde(default = "default_density")]
    pub density: f64,
}

fn default_density() -> f64 {
    6.0 / std::f64::consts::PI
}

/// A diameter or a uniform range of diameters.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DiameterConfig {
    /// One diameter.
    Fixed(f64),
    /// Uniform in [min, max].
    Range {
        /// Smallest diameter.
        min: f64,
        /// Largest diameter.
        max: f64,
    },
}

impl Default for DiameterConfig {
    fn default() -> Self {
        DiameterConfig::Fixed(1.0)
    }
}

fn yes() -> bool {
    true
}

/// `[contact]`: docs/method.md §10 with per-kind coefficients (particle–particle and particle–wall).
/// Every prefactor has the docs/method.md default.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Young's modulus E of the particles (mg/d²; the paper 5e4; 1e4–1e7).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν of the particles (the paper 0.3).
    pub poisson_ratio: f64,
    /// Young's modulus of the walls (default: the particles').
    #[serde(default)]
    pub wall_youngs_modulus: Option<f64>,
    /// Poisson's ratio of the walls (default: the particles').
    #[serde(default)]
    pub wall_poisson_ratio: Option<f64>,
    /// μ_s particle–particle (the paper 0.6).
    pub friction: f64,
    /// μ_s particle–wall (the paper 0.3; default: `friction`).
    #[serde(default)]
    pub wall_friction: Option<f64>,
    /// μ_r particle–particle, a length in d (the paper 0.001; default 0).
    #[serde(default)]
    pub rolling_friction: f64,
    /// μ_r particle–wall (default: `rolling_friction`).
    #[serde(default)]
    pub wall_rolling_friction: Option<f64>,
    /// c_n, fraction of critical damping (the paper 0.1; 0–1).
    pub normal_damping: f64,
    /// c_n particle–wall (default: `normal_damping`).
    #[serde(default)]
    pub wall_normal_damping: Option<f64>,
    /// c_t, fraction of critical damping (the paper 0.3; 0–1).
    pub tangential_damping: f64,
    /// c_t particle–wall (default: `tangential_damping`).
    #[serde(default)]
    pub wall_tangential_damping: Option<f64>,
    /// `"own"` (default, the paper: −μ_r|F_n|ω̂_i) or `"relative"` (ω_i − ω_j).
    #[serde(default)]
    pub rolling_mode: RollingMode,
    /// Clamp the normal force at ≥ 0 (default true).
    #[serde(default = "yes")]
    pub clamp_normal: bool,
    /// Cap the tangential force at μ_s|F_cn| (default true).
    #[serde(default = "yes")]
    pub coulomb_cap: bool,
    /// Hertz prefactor (default 4/3).
    #[serde(default)]
    pub hertz_prefactor: Option<f64>,
    /// Normal damping prefactor under the root (default 8).
    #[serde(default)]
    pub normal_damping_prefactor: Option<f64>,
    /// Tangential damping prefactor under the root (default 6).
    #[serde(default)]
    pub tangential_damping_prefactor: Option<f64>,
    /// δ_t,max/(μ_s δ_n) (default (2 − ν)/(2(1 − ν))).
    #[serde(default)]
    pub slip_factor: Option<f64>,
    /// Rolling regularisation: contacts per particle for the no-reversal bound (default 16).
    #[serde(default)]
    pub rolling_max_contacts: Option<f64>,
    /// Lever arm of the tangential force: `"radius"` (default) or `"contact-point"`.
    #[serde(default)]
    pub lever_arm: LeverArmConfig,
}

impl ContactConfig {
    /// The same contact with every default written out (the particle values for the wall
    /// ones, docs/method.md §10 for the prefactors), so that equal physics reads equal.
    fn resolved(&self) -> ContactConfig {
        let d = ContactOptions::default();
        ContactConfig {
            wall_youngs_modulus: Some(self.wall_youngs_modulus.unwrap_or(self.youngs_modulus)),
            wall_poisson_ratio: Some(self.wall_poisson_ratio.unwrap_or(self.poisson_ratio)),
            wall_friction: Some(self.wall_friction.unwrap_or(self.friction)),
            wall_rolling_friction: Some(self.wall_rolling_friction.unwrap_or(self.rolling_friction)),
            wall_normal_damping: Some(self.wall_normal_damping.unwrap_or(self.normal_damping)),
            wall_tangential_damping: Some(self.wall_tangential_damping.unwrap_or(self.tangential_damping)),
            hertz_prefactor: Some(self.hertz_prefactor.unwrap_or(d.hertz_prefactor)),
            normal_damping_prefactor: Some(self.normal_damping_prefactor.unwrap_or(d.normal_damping_prefactor)),
            tangential_damping_prefactor: Some(
                self.tangential_damping_prefactor
                    .unwrap_or(d.tangential_damping_prefactor),
            ),
            rolling_max_contacts: Some(self.rolling_max_contacts.unwrap_or(d.rolling_max_contacts)),
            ..self.clone()
        }
    }
}

/// Lever arm of the tangential force.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeverArmConfig {
    /// R_i.
    #[default]
    Radius,
    /// R_i − δ_n/2.
    ContactPoint,
}

/// `[insertion]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InsertionConfig {
    /// The region for the centres.
    pub region: RegionConfig,
    /// Seed of the random stream (default 1).
    #[serde(default = "one")]
    pub seed: u64,
    /// Initial velocity (default 0).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Attempts per particle before giving up (default 10 000).
    #[serde(default)]
    pub max_attempts: Option<u64>,
}

fn one() -> u64 {
    1
}

/// An insertion region.
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RegionConfig {
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        lo: [f64; 3],
        /// Upper corner.
        hi: [f64; 3],
    },
    /// Vertical cylinder.
    Cylinder {
        /// Axis (x, y).
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// z range [from, to].
        z: [f64; 2],
    },
}

/// An axis name in `domain.periodic`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum AxisConfig {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl AxisConfig {
    fn index(self) -> usize {
        match self {
            AxisConfig::X => 0,
            AxisConfig::Y => 1,
            AxisConfig::Z => 2,
        }
    }
}

/// `[domain]`: the periodic box. Along each axis in `periodic` the particles' centres are
/// wrapped into [lo, hi) and pairs interact through the minimum image (walls are not
/// wrapped). Each periodic length hi − lo must be at least 2 (d_max + skin), twice the
/// neighbour cutoff.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainConfig {
    /// The periodic axes, each once: `"x"`, `"y"`, `"z"` (default none; z cannot be combined
    /// with a `[sink]`).
    #[serde(default)]
    pub periodic: Vec<AxisConfig>,
    /// Lower corner of the box, in d (the components of axes that are not periodic are not
    /// used).
    pub lo: [f64; 3],
    /// Upper corner of the box, in d.
    pub hi: [f64; 3],
}

/// `[gravity]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityConfig {
    /// Gravitational acceleration (reduced units: magnitude 1).
    pub acceleration: [f64; 3],
}

impl Default for GravityConfig {
    fn default() -> Self {
        GravityConfig {
            acceleration: [0.0, 0.0, -1.0],
        }
    }
}

/// `[time]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    /// Time step Δt (the paper 0.001; keep ≤ 0.2 T_R and ≤ t_c/20).
    pub dt: f64,
    /// End time.
    pub end: f64,
    /// Output interval Δs (frames and discharge rows; 0.1 for quantitative averaging).
    pub output_interval: f64,
    /// Windows [from, to] (inclusive, in simulated time) outside which no frames are
    /// written. Absent: frames at every output interval; `[]`: no frames at all (like
    /// `[output] formats = []`). The discharge curve is written at every output time
    /// regardless.
    #[serde(default)]
    pub output_windows: Option<Vec<[f64; 2]>>,
    /// Impact speed for the contact-time check (default 1).
    #[serde(default)]
    pub impact_speed: Option<f64>,
    /// Interval between checkpoints (default: none).
    #[serde(default)]
    pub checkpoint_interval: Option<f64>,
}

/// `[neighbor]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighborConfig {
    /// Verlet skin (default 0.2 d).
    pub skin: f64,
}

impl Default for NeighborConfig {
    fn default() -> Self {
        NeighborConfig { skin: 0.2 }
    }
}

/// `[sink]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkConfig {
    /// Particles whose centre falls below this z are removed and counted.
    pub z: f64,
}

/// Output formats.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutputFormat {
    /// LAMMPS-style text dumps (`lammps_writer`).
    Lammps,
    /// Every frame appended to one binary file `frames.gfb` ([`grainfield_formats::binary`]).
    Binary,
}

/// Float precision of the binary frames (`[output] precision`).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutputPrecision {
    /// f64 with their exact bits: lossless (the default).
    #[default]
    Double,
    /// The nearest f32: lossy, about half the size ([`grainfield_formats::binary::Precision::Single`]).
    Single,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputConfig {
    /// Output folder, relative to the config file (default `out`).
    pub dir: PathBuf,
    /// Frame formats (default `["lammps"]`; empty: only the discharge curve).
    pub formats: Vec<OutputFormat>,
    /// Write pair contacts (default true).
    pub contacts: bool,
    /// Write wall contacts (default true).
    pub walls: bool,
    /// Float precision of `frames.gfb` (default `"double"`, lossless; `"single"` is lossy).
    /// It takes effect where the writer is created with [`OutputConfig::binary_options`].
    pub precision: OutputPrecision,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            dir: PathBuf::from("out"),
            formats: vec![OutputFormat::Lammps],
            contacts: true,
            walls: true,
            precision: OutputPrecision::Double,
        }
    }
}

impl OutputConfig {
    /// The options of the binary frame writer for this output (the default version, deflate
    /// level and predictors; the precision of `precision`).
    pub fn binary_options(&self) -> grainfield_formats::binary::BinaryOptions {
        grainfield_formats::binary::BinaryOptions {
            precision: match self.precision {
                OutputPrecision::Double => grainfield_formats::binary::Precision::Double,
                OutputPrecision::Single => grainfield_formats::binary::Precision::Single,
            },
            ..Default::default()
        }
    }
}

/// A loaded and validated config with the file it came from.
#[derive(Clone, Debug)]
pub struct LoadedSimulateConfig {
    /// The parsed config.
    pub config: SimulateConfig,
    /// The config file.
    pub path: PathBuf,
    /// Its folder.
    pub base_dir: PathBuf,
}

fn config_error(path: &Path, key: &str, message: String) -> IoError {
    IoError::Config {
        file: path.to_path_buf(),
        key: key.to_string(),
        message,
    }
}

impl LoadedSimulateConfig {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, IoError> {
        let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, None, e))?;
        Self::from_str(&text, path)
    }

    /// Parses config text as if read from `path`.
    pub fn from_str(text: &str, path: &Path) -> Result<Self, IoError> {
        let config: SimulateConfig = crate::from_toml(text, path)?;
        let loaded = LoadedSimulateConfig {
            config,
            path: path.to_path_buf(),
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        loaded.validate()?;
        Ok(loaded)
    }

    fn err(&self, key: &str, message: impl Into<String>) -> IoError {
        config_error(&self.path, key, message.into())
    }

    /// An engine error about a parameter, under the key it was read from: the contact
    /// model's `materials[0].x` (particles) and `pair[..].x` are `contact.x`, `materials[1].x`
    /// (walls) and `wall[..].x` are `contact.wall_x`, `options.x` is `contact.x`; the
    /// integration's `dt`, `skin` and `gravity` are `time.dt`, `neighbor.skin` and
    /// `gravity.acceleration`.
    fn engine_error(&self, e: DemError) -> IoError {
        let DemError::Parameter { name, message } = e else {
            return self.err("", e.to_string());
        };
        let field = name.rsplit('.').next().unwrap_or(&name);
        let key = if name.starts_with("materials[1].") || name.starts_with("wall[") {
            format!("contact.wall_{field}")
        } else if name.starts_with("materials[") || name.starts_with("pair[") || name.starts_with("options.") {
            format!("contact.{field}")
        } else {
            match name.as_str() {
                "dt" => "time.dt".to_string(),
                "skin" => "neighbor.skin".to_string(),
                "gravity" => "gravity.acceleration".to_string(),
                _ => name.clone(),
            }
        };
        self.err(&key, message)
    }

    fn validate(&self) -> Result<(), IoError> {
        let c = &self.config;
        if c.version != 1 {
            return Err(self.err(
                "version",
                format!(
                    "version {} is not supported (this grainfield reads version 1)",
                    c.version
                ),
            ));
        }
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.err(key, format!("expected a positive number, found {v}")))
            }
        };
        positive("particles.density", c.particles.density)?;
        match c.particles.diameter {
            DiameterConfig::Fixed(d) => positive("particles.diameter", d)?,
            DiameterConfig::Range { min, max } => {
                positive("particles.diameter.min", min)?;
                positive("particles.diameter.max", max)?;
                if max < min {
                    return Err(self.err("particles.diameter", format!("max {max} is below min {min}")));
                }
            }
        }
        // The contact law's ranges are the engine's; its names map back to the keys.
        self.contact_model().validate().map_err(|e| self.engine_error(e))?;
        for (n, w) in c.walls.iter().enumerate() {
            w.shape().map_err(|m| self.err(&format!("walls[{n}]"), m))?;
            if let (Some(a), Some(b)) = (w.active_from, w.active_until) {
                if b <= a {
                    return Err(self.err(
                        &format!("walls[{n}].active_until"),
                        format!("{b} is not after active_from {a}"),
                    ));
                }
            }
        }
        match (&c.particles.from, c.particles.count, &c.insertion) {
            (Some(_), Some(_), _) => {
                return Err(self.err(
                    "particles.count",
                    "`count` and `from` exclude each other: insert `count` particles, or start from the file",
                ))
            }
            (Some(_), None, Some(_)) => {
                return Err(self.err(
                    "insertion",
                    "[insertion] cannot be combined with particles.from (the particles come from the file)",
                ))
            }
            (None, Some(_), None) => {
                return Err(self.err("insertion", "particles.count needs an [insertion] table"));
            }
            (None, None, _) => {
                return Err(self.err(
                    "particles.count",
                    "expected `count` (particles to insert, with [insertion]) or `from` (a frame file)",
                ))
            }
            _ => {}
        }
        if c.particles.step.is_some() && c.particles.from.is_none() {
            return Err(self.err("particles.step", "`step` chooses a frame of particles.from"));
        }
        match c.insertion.as_ref().map(|i| &i.region) {
            Some(RegionConfig::Box { lo, hi }) if (0..3).any(|a| hi[a] <= lo[a]) => {
                return Err(self.err(
                    "insertion.region",
                    format!("box hi {hi:?} must exceed lo {lo:?} on every axis"),
                ));
            }
            Some(RegionConfig::Cylinder { radius, z, .. }) => {
                positive("insertion.region.radius", *radius)?;
                if z[1] <= z[0] {
                    return Err(self.err(
                        "insertion.region.z",
                        format!("expected [from, to] with to > from, found {z:?}"),
                    ));
                }
            }
            _ => {}
        }
        self.params(false).validate().map_err(|e| self.engine_error(e))?;
        let t = &c.time;
        positive("time.end", t.end)?;
        positive("time.output_interval", t.output_interval)?;
        if t.output_interval < t.dt {
            return Err(self.err(
                "time.output_interval",
                format!("{} is shorter than the time step {}", t.output_interval, t.dt),
            ));
        }
        for (n, [a, b]) in t.output_windows.iter().flatten().enumerate() {
            if a.is_nan() || b.is_nan() || b < a {
                return Err(self.err(
                    &format!("time.output_windows[{n}]"),
                    format!("expected [from, to] with to >= from, found [{a}, {b}]"),
                ));
            }
        }
        if let Some(v) = t.impact_speed {
            positive("time.impact_speed", v)?;
        }
        if let Some(v) = t.checkpoint_interval {
            positive("time.checkpoint_interval", v)?;
        }
        if let Some(d) = &c.domain {
            let mut seen = [false; 3];
            for &axis in &d.periodic {
                let a = axis.index();
                let name = ["x", "y", "z"][a];
                if seen[a] {
                    return Err(self.err("domain.periodic", format!("axis \"{name}\" is listed twice")));
                }
                seen[a] = true;
                let (lo, hi) = (d.lo[a], d.hi[a]);
                if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                    return Err(self.err(
                        "domain.hi",
                        format!("periodic axis {name}: expected hi > lo, found lo = {lo}, hi = {hi}"),
                    ));
                }
                let d_max = match c.particles.diameter {
                    DiameterConfig::Fixed(d) => d,
                    DiameterConfig::Range { max, .. } => max,
                };
                let min = 2.0 * (d_max + c.neighbor.skin);
                if hi - lo < min {
                    return Err(self.err(
                        "domain.hi",
                        format!(
                            "periodic axis {name}: the length {} is below {min} = 2 (largest diameter + neighbor.skin), twice the neighbour cutoff",
                            hi - lo
                        ),
                    ));
                }
            }
            if seen[2] && c.sink.is_some() {
                return Err(self.err(
                    "domain.periodic",
                    "a periodic z axis cannot be combined with a [sink] (removal below a height)",
                ));
            }
        }
        if let Some(n) = c.threads {
            crate::check_threads(n).map_err(|m| self.err("threads", m))?;
        }
        if c.insertion.as_ref().and_then(|i| i.max_attempts) == Some(0) {
            return Err(self.err(
                "insertion.max_attempts",
                "expected at least 1 attempt per particle, found 0",
            ));
        }
        if let Some((key, message)) = crate::vessel_checks::check(c) {
            return Err(self.err(&key, message));
        }
        self.step_count()?;
        Ok(())
    }

    /// The contact model: material 0 for particles, material 1 for walls.
    pub fn contact_model(&self) -> ContactModel {
        let k = &self.config.contact;
        let particle = Material {
            youngs_modulus: k.youngs_modulus,
            poisson_ratio: k.poisson_ratio,
        };
        let wall = Material {
            youngs_modulus: k.wall_youngs_modulus.unwrap_or(k.youngs_modulus),
            poisson_ratio: k.wall_poisson_ratio.unwrap_or(k.poisson_ratio),
        };
        let pp = Interaction {
            friction: k.friction,
            rolling_friction: k.rolling_friction,
            normal_damping: k.normal_damping,
            tangential_damping: k.tangential_damping,
        };
        let pw = Interaction {
            friction: k.wall_friction.unwrap_or(k.friction),
            rolling_friction: k.wall_rolling_friction.unwrap_or(k.rolling_friction),
            normal_damping: k.wall_normal_damping.unwrap_or(k.normal_damping),
            tangential_damping: k.wall_tangential_damping.unwrap_or(k.tangential_damping),
        };
        let d = ContactOptions::default();
        let options = ContactOptions {
            clamp_normal: k.clamp_normal,
            rolling: k.rolling_mode,
            hertz_prefactor: k.hertz_prefactor.unwrap_or(d.hertz_prefactor),
            normal_damping_prefactor: k.normal_damping_prefactor.unwrap_or(d.normal_damping_prefactor),
            tangential_damping_prefactor: k.tangential_damping_prefactor.unwrap_or(d.tangential_damping_prefactor),
            slip_factor: k.slip_factor,
            coulomb_cap: k.coulomb_cap,
            rolling_max_contacts: k.rolling_max_contacts.unwrap_or(d.rolling_max_contacts),
            lever_to_contact_point: k.lever_arm == LeverArmConfig::ContactPoint,
            ..d
        };
        ContactModel::new(vec![particle, wall], pp, pw, options)
    }

    /// The walls (material 1), with their switching times.
    pub fn walls(&self) -> Result<Vec<Wall>, IoError> {
        self.config
            .walls
            .iter()
            .enumerate()
            .map(|(n, w)| {
                let shape = w.shape().map_err(|m| self.err(&format!("walls[{n}]"), m))?;
                let mut wall = Wall::new(shape).with_material(1).active(w.active_from, w.active_until);
                wall.name = w.name.clone();
                Ok(wall)
            })
            .collect()
    }

    /// The insertion (particles of material 0, ids from 1); `None` when the particles come
    /// `from` a file.
    pub fn insertion(&self) -> Option<Insertion> {
        let c = &self.config;
        let (insertion, count) = (c.insertion.as_ref()?, c.particles.count?);
        let region = match insertion.region {
            RegionConfig::Box { lo, hi } => InsertionRegion::Box {
                lo: Vec3::from_array(lo),
                hi: Vec3::from_array(hi),
            },
            RegionConfig::Cylinder { center, radius, z } => InsertionRegion::Cylinder {
                center,
                radius,
                z_min: z[0],
                z_max: z[1],
            },
        };
        let radius = match c.particles.diameter {
            DiameterConfig::Fixed(d) => RadiusDistribution::Monodisperse(0.5 * d),
            DiameterConfig::Range { min, max } => RadiusDistribution::Uniform {
                min: 0.5 * min,
                max: 0.5 * max,
            },
        };
        let mut ins = Insertion::new(region, count, radius, c.particles.density, insertion.seed);
        ins.velocity = Vec3::from_array(insertion.velocity);
        if let Some(m) = insertion.max_attempts {
            ins.max_attempts = m;
        }
        Some(ins)
    }

    /// The particles the run starts with: those of `[insertion]` (drawn here), or those of
    /// the `particles.from` frame (material 0).
    pub fn initial_particles(&self) -> Result<Vec<ParticleSpec>, IoError> {
        if let Some(insertion) = self.insertion() {
            return insertion
                .generate(&[])
                .map_err(|e| self.err("insertion", format!("inserting {} particles: {e}", insertion.count)));
        }
        let p = &self.config.particles;
        let Some(from) = &p.from else {
            return Err(self.err("particles", "expected `count` with [insertion], or `from`"));
        };
        let path = self.base_dir.join(from);
        let key = "particles.from";
        let opened = grainfield_formats::detect_format(&path).and_then(|format| {
            // A binary frame always holds the masses; a dump may not.
            let opts = grainfield_formats::ReadOptions {
                density: (format == grainfield_formats::FrameFormat::Lammps).then_some(p.density),
                ..Default::default()
            };
            grainfield_formats::open_path(&path, format, &opts)
        });
        let mut chosen = None;
        let mut steps = Vec::new();
        for frame in opened.map_err(|e| self.err(key, e.to_string()))? {
            let frame = frame.map_err(|e| self.err(key, e.to_string()))?;
            steps.push(frame.step);
            let wanted = !matches!(p.step, Some(s) if s != frame.step);
            if wanted {
                chosen = Some(frame);
                if p.step.is_some() {
                    break;
                }
            }
        }
        let frame = match (chosen, p.step) {
            (Some(f), _) => f,
            (None, None) => return Err(self.err(key, format!("{}: no frame in the file", path.display()))),
            (None, Some(s)) => {
                return Err(self.err(
                    "particles.step",
                    format!(
                        "{}: no frame has step {s} (steps {})",
                        path.display(),
                        match (steps.first(), steps.last()) {
                            (Some(a), Some(b)) => format!("{a} to {b}"),
                            _ => "none".into(),
                        }
                    ),
                ))
            }
        };
        let q = &frame.particles;
        Ok((0..q.len())
            .map(|i| ParticleSpec {
                id: q.id[i],
                position: q.position[i],
                velocity: q.velocity[i],
                spin: q.spin[i],
                radius: q.radius[i],
                mass: q.mass[i],
                material: 0,
            })
            .collect())
    }

    /// The integration parameters (with the periodic box of `[domain]`, when it has a
    /// periodic axis).
    pub fn params(&self, parallel: bool) -> SimulationParams {
        SimulationParams {
            dt: self.config.time.dt,
            gravity: Vec3::from_array(self.config.gravity.acceleration),
            skin: self.config.neighbor.skin,
            parallel,
            start_time: 0.0,
            periodic: self.periodic_box(),
        }
    }

    /// The periodic box of `[domain]`, if it has a periodic axis.
    pub fn periodic_box(&self) -> Option<PeriodicBox> {
        let d = self.config.domain.as_ref()?;
        let mut flags = [false; 3];
        for a in &d.periodic {
            flags[a.index()] = true;
        }
        let b = PeriodicBox::new(Vec3::from_array(d.lo), Vec3::from_array(d.hi), flags);
        b.any_periodic().then_some(b)
    }

    /// The sink, if any.
    pub fn sink(&self) -> Option<Sink> {
        self.config.sink.as_ref().map(|s| Sink { z: s.z })
    }

    /// A fingerprint of everything that determines the simulated trajectory: the particles
    /// and their insertion, the contact model (defaults filled in, so writing a default out
    /// changes nothing), the walls (shapes, switching times; not their names), gravity,
    /// `time.dt`, the neighbour skin, the sink and the periodic box (`[domain]` with a
    /// periodic axis: the flags, lo and hi).
    /// Not included, so that a restart may change them: `threads`, `time.end`, the output
    /// interval and windows, `time.impact_speed`, `time.checkpoint_interval` and `[output]`.
    /// `grainfield simulate` saves it in its checkpoints and refuses to restart from a
    /// checkpoint with another one.
    ///
    /// The physics is serialised as TOML (serde, fields in declaration order, floats in
    /// Rust's shortest round-trip form) after the line `grainfield simulate physics v2`;
    /// the fingerprint is the first 8 bytes of that text's SHA-256, read big-endian (the
    /// checkpoint keeps a 64-bit tag). Checkpoints of builds that hashed the `Debug` text
    /// with FNV-1a carry other fingerprints and are refused.
    pub fn physics_fingerprint(&self) -> Result<u64, IoError> {
        let text = self.physics_text()?;
        let digest = Sha256::digest(text.as_bytes());
        let mut first = [0u8; 8];
        first.copy_from_slice(&digest[..8]);
        Ok(u64::from_be_bytes(first))
    }

    /// The canonical text [`Self::physics_fingerprint`] hashes.
    fn physics_text(&self) -> Result<String, IoError> {
        let c = &self.config;
        let insertion = c.insertion.clone().map(|mut i| {
            i.max_attempts = self.insertion().map(|ins| ins.max_attempts);
            i
        });
        let physics = Physics {
            dt: c.time.dt,
            skin: c.neighbor.skin,
            gravity: c.gravity.acceleration,
            sink: c.sink.as_ref().map(|s| s.z),
            particles: &c.particles,
            insertion,
            contact: c.contact.resolved(),
            walls: c
                .walls
                .iter()
                .map(|w| WallPhysics {
                    active_from: w.active_from,
                    active_until: w.active_until,
                    shape: &w.shape,
                })
                .collect(),
            periodic: self.periodic_box().map(|b| PeriodicPhysics {
                axes: b.periodic,
                lo: b.lo.to_array(),
                hi: b.hi.to_array(),
            }),
        };
        let body = toml::to_string(&physics).map_err(|e| self.err("", format!("cannot serialise the physics: {e}")))?;
        Ok(format!("grainfield simulate physics v2\n{body}"))
    }

    /// The number of time steps to `time.end`, round(end / dt); refused when it is not a
    /// number a run could count to (about 9.2e18).
    pub fn step_count(&self) -> Result<u64, IoError> {
        let t = &self.config.time;
        let steps = (t.end / t.dt).round();
        // 2^63: beyond it the count is not a u64 a run could reach, --force or not.
        if !(steps.is_finite() && steps < (1u64 << 63) as f64) {
            return Err(self.err(
                "time.dt",
                format!(
                    "time.end / time.dt = {:?} / {:?} = {steps:e} steps cannot be run; choose a larger time.dt",
                    t.end, t.dt
                ),
            ));
        }
        Ok(steps as u64)
    }

    /// [`Self::step_count`], refused above [`MAX_STEPS`] unless `force` (the command line's
    /// `--force`): a time step of 1e-300 would otherwise start a run that never ends.
    pub fn checked_step_count(&self, force: bool) -> Result<u64, IoError> {
        let steps = self.step_count()?;
        if steps > MAX_STEPS && !force {
            let t = &self.config.time;
            return Err(self.err(
                "time.dt",
                format!(
                    "time.end / time.dt = {:?} / {:?} = {steps} steps, more than {MAX_STEPS}: a larger time.dt or an earlier time.end, or --force to run it anyway",
                    t.end, t.dt
                ),
            ));
        }
        Ok(steps)
    }

    /// True when frames are wanted at time `t`: inside a window of `time.output_windows`, or
    /// at every time when that key is absent (an empty list wants none).
    pub fn frames_wanted(&self, t: f64) -> bool {
        let Some(w) = &self.config.time.output_windows else {
            return true;
        };
        // Output times are sums of Δt: a window edge on an output time still holds it.
        let eps = 1e-9 * self.config.time.output_interval;
        w.iter().any(|[a, b]| t >= a - eps && t <= b + eps)
    }

    /// The output folder: `--out` when given, else `output.dir` relative to the config.
    pub fn output_dir(&self, cli_out: Option<&Path>) -> PathBuf {
        match cli_out {
            Some(p) => p.to_path_buf(),
            None => self.base_dir.join(&self.config.output.dir),
        }
    }
}

/// What [`LoadedSimulateConfig::physics_fingerprint`] serialises.
#[derive(Serialize)]
struct Physics<'a> {
    dt: f64,
    skin: f64,
    gravity: [f64; 3],
    sink: Option<f64>,
    particles: &'a ParticlesConfig,
    insertion: Option<InsertionConfig>,
    contact: ContactConfig,
    walls: Vec<WallPhysics<'a>>,
    periodic: Option<PeriodicPhysics>,
}

/// A wall as the physics sees it (no name).
#[derive(Serialize)]
struct WallPhysics<'a> {
    active_from: Option<f64>,
    active_until: Option<f64>,
    shape: &'a crate::walls::WallShapeConfig,
}

/// The periodic box of the physics.
#[derive(Serialize)]
struct PeriodicPhysics {
    axes: [bool; 3],
    lo: [f64; 3],
    hi: [f64; 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the documented example parses, builds every engine type, and bad values are
    /// refused with the key named.
    #[test]
    fn documented_example_parses_and_bad_values_are_named() {
        let text = doc_example();
        let c = LoadedSimulateConfig::from_str(&text, Path::new("sim.toml")).unwrap();
        assert_eq!(c.config.particles.count, Some(24000));
        assert_eq!(c.walls().unwrap().len(), 1);
        let m = c.contact_model();
        assert_eq!(m.pair_interaction(0, 0).friction, 0.6);
        assert_eq!(m.wall_interaction(0, 1).friction, 0.3);
        assert!(c.frames_wanted(240.0) && !c.frames_wanted(100.0));
        let bad = text.replace("dt = 0.001", "dt = -1.0");
        let e = LoadedSimulateConfig::from_str(&bad, Path::new("sim.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "sim.toml: time.dt: expected a positive number, found -1");
        // Bad inputs, each with the message it must give.
        let cases = [
            (
                "version = 1",
                "version = 2",
                "sim.toml: version: version 2 is not supported (this grainfield reads version 1)",
            ),
            (
                "poisson_ratio = 0.3",
                "poisson_ratio = 0.7",
                "sim.toml: contact.poisson_ratio: expected a value in (-1, 0.5), found 0.7",
            ),
            (
                "normal_damping = 0.1",
                "normal_damping = 1.5",
                "sim.toml: contact.normal_damping: expected a value in [0, 1], found 1.5",
            ),
            (
                "friction = 0.6",
                "friction = -0.6",
                "sim.toml: contact.friction: expected a number >= 0, found -0.6",
            ),
            (
                "wall_friction = 0.3",
                "wall_friction = 0.3\nwall_normal_damping = 2",
                "sim.toml: contact.wall_normal_damping: expected a value in [0, 1], found 2",
            ),
            (
                "clamp_normal = true",
                "clamp_normal = true\nhertz_prefactor = 0",
                "sim.toml: contact.hertz_prefactor: expected a positive number, found 0",
            ),
            (
                "acceleration = [0.0, 0.0, -1.0]",
                "acceleration = [0.0, 0.0, nan]",
                "sim.toml: gravity.acceleration: expected finite components",
            ),
            (
                "[sink]",
                "[neighbor]\nskin = 0.0\n[sink]",
                "sim.toml: neighbor.skin: expected a positive number, found 0",
            ),
            (
                "normal = [0.0, 0.0, 1.0]",
                "normal = [0.0, 0.0, 0.0]",
                "sim.toml: walls[0]: plane: normal must be non-zero",
            ),
            (
                "output_interval = 0.1",
                "output_interval = 0.0001",
                "sim.toml: time.output_interval: 0.0001 is shorter than the time step 0.001",
            ),
            (
                "z = [0.5, 70.0]",
                "z = [70.0, 0.5]",
                "sim.toml: insertion.region.z: expected [from, to] with to > from, found [70.0, 0.5]",
            ),
        ];
        for (from, to, expected) in cases {
            assert!(text.contains(from), "{from}");
            let e = LoadedSimulateConfig::from_str(&text.replacen(from, to, 1), Path::new("sim.toml"))
                .unwrap_err()
                .to_string();
            assert_eq!(e, expected);
        }
        let bad = text.replace("seed = 2002", "seed = 2002\ncolour = 3");
        let e = LoadedSimulateConfig::from_str(&bad, Path::new("sim.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `colour`"), "{e}");
    }

    /// Proves: without `time.output_windows` frames are wanted at every time, with `[]` at
    /// none, with windows only inside them (edges included).
    #[test]
    fn output_windows_absent_means_every_time_and_empty_means_none() {
        let text = doc_example();
        let line = "output_windows = [[236.0, 244.0]]";
        assert!(text.contains(line));
        let load = |t: &str| LoadedSimulateConfig::from_str(t, Path::new("sim.toml")).unwrap();
        let windows = load(&text);
        assert!(windows.frames_wanted(236.0) && windows.frames_wanted(244.0));
        assert!(!windows.frames_wanted(235.9) && !windows.frames_wanted(0.0));
        let absent = load(&text.replace(line, ""));
        assert!([0.0, 100.0, 240.0, 244.0].iter().all(|&t| absent.frames_wanted(t)));
        let empty = load(&text.replace(line, "output_windows = []"));
        assert!([0.0, 100.0, 240.0, 244.0].iter().all(|&t| !empty.frames_wanted(t)));
    }

    /// Proves: `[output] precision` chooses the binary writer's precision (double by default),
    /// and an unknown value is refused naming the file, the key and the value.
    #[test]
    fn output_precision_chooses_the_binary_precision() {
        use grainfield_formats::binary::Precision;
        let text = doc_example();
        let c = LoadedSimulateConfig::from_str(&text, Path::new("sim.toml")).unwrap();
        assert_eq!(c.config.output.precision, OutputPrecision::Double);
        assert_eq!(
            c.config.output.binary_options(),
            grainfield_formats::binary::BinaryOptions::default()
        );
        let single = text.replace("precision = \"double\"", "precision = \"single\"");
        let c = LoadedSimulateConfig::from_str(&single, Path::new("sim.toml")).unwrap();
        assert_eq!(c.config.output.binary_options().precision, Precision::Single);
        let none = text.replace("precision = \"double\"", "");
        let c = LoadedSimulateConfig::from_str(&none, Path::new("sim.toml")).unwrap();
        assert_eq!(c.config.output.precision, OutputPrecision::Double);
        let bad = text.replace("precision = \"double\"", "precision = \"half\"");
        let e = LoadedSimulateConfig::from_str(&bad, Path::new("sim.toml"))
            .unwrap_err()
            .to_string();
        for part in ["sim.toml", "precision", "unknown variant `half`", "double", "single"] {
            assert!(e.contains(part), "expected '{part}' in: {e}");
        }
    }

    /// Proves: `[domain]` gives the engine its periodic box, and bad domains are refused with
    /// the key named.
    #[test]
    fn domain_gives_the_periodic_box() {
        let text = doc_example();
        let c = LoadedSimulateConfig::from_str(&text, Path::new("sim.toml")).unwrap();
        assert_eq!(c.params(false).periodic, None);
        let xy = text.replace("periodic = []", "periodic = [\"y\", \"x\"]");
        let c = LoadedSimulateConfig::from_str(&xy, Path::new("sim.toml")).unwrap();
        assert_eq!(
            c.params(true).periodic,
            Some(PeriodicBox::new(
                Vec3::new(-15.0, -15.0, 0.0),
                Vec3::new(15.0, 15.0, 70.0),
                [true, true, false]
            ))
        );
        let small = xy.replace("hi = [15.0, 15.0, 70.0]", "hi = [-13.0, 15.0, 70.0]");
        let inverted = xy.replace("hi = [15.0, 15.0, 70.0]", "hi = [15.0, -16.0, 70.0]");
        let cases = [
            (
                text.replace("periodic = []", "periodic = [\"x\", \"x\"]"),
                "sim.toml: domain.periodic: axis \"x\" is listed twice".to_string(),
            ),
            (
                text.replace("periodic = []", "periodic = [\"z\"]"),
                "sim.toml: domain.periodic: a periodic z axis cannot be combined with a [sink] (removal below a height)".to_string(),
            ),
            (
                small,
                "sim.toml: domain.hi: periodic axis x: the length 2 is below 2.4 = 2 (largest diameter + neighbor.skin), twice the neighbour cutoff".to_string(),
            ),
            (
                inverted,
                "sim.toml: domain.hi: periodic axis y: expected hi > lo, found lo = -15, hi = -16".to_string(),
            ),
        ];
        for (t, expected) in cases {
            let e = LoadedSimulateConfig::from_str(&t, Path::new("sim.toml"))
                .unwrap_err()
                .to_string();
            assert_eq!(e, expected);
        }
        let e = LoadedSimulateConfig::from_str(
            &text.replace("periodic = []", "periodic = [\"w\"]"),
            Path::new("sim.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("unknown variant `w`"), "{e}");
        let e = LoadedSimulateConfig::from_str(
            &text.replace("periodic = []", "periodic = []\nwrap = true"),
            Path::new("sim.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("unknown field `wrap`"), "{e}");
    }

    /// The documented example config (the module head's TOML block).
    fn doc_example() -> String {
        crate::doc_toml(include_str!("simulate.rs"))
    }

    /// Proves: the physics fingerprint ignores what a restart may change (end time, outputs,
    /// checkpoints, threads, wall names) and defaults written out, and changes with the
    /// physics (friction, a wall's switching time, the insertion seed, Δt, the sink, the box).
    #[test]
    fn physics_fingerprint_follows_the_physics_only() {
        let text = doc_example();
        let fp = |t: &str| {
            LoadedSimulateConfig::from_str(t, Path::new("sim.toml"))
                .unwrap()
                .physics_fingerprint()
                .unwrap()
        };
        let base = fp(&text);
        // Pinned: the first 8 bytes of the SHA-256 of this example's physics text. A change
        // here makes every existing checkpoint refuse to restart.
        assert_eq!(base, 0x7e2a_ccce_dd16_e2fd);
        let c = LoadedSimulateConfig::from_str(&text, Path::new("sim.toml")).unwrap();
        let physics = c.physics_text().unwrap();
        assert!(
            physics.starts_with("grainfield simulate physics v2\ndt = 0.001\n"),
            "{physics}"
        );
        assert!(!physics.contains("threads") && !physics.contains("end ="), "{physics}");
        let start = text.find("[domain]").unwrap();
        let end = start + text[start..].find("\n\n").unwrap();
        assert_eq!(fp(&format!("{}{}", &text[..start], &text[end..])), base);
        for (a, b) in [
            ("end = 244.0", "end = 100.0"),
            (
                "output_interval = 0.1",
                "output_interval = 0.5\ncheckpoint_interval = 10.0",
            ),
            ("threads = 2", "threads = 1"),
            ("dir = \"out\"", "dir = \"elsewhere\""),
            ("active_until = 80.0", "active_until = 80.0\nname = \"plug\""),
            ("poisson_ratio = 0.3", "poisson_ratio = 0.3\nwall_poisson_ratio = 0.3"),
            (
                "clamp_normal = true",
                "clamp_normal = true\nnormal_damping_prefactor = 8",
            ),
            ("seed = 2002", "seed = 2002\nmax_attempts = 10000"),
        ] {
            assert!(text.contains(a), "{a}");
            assert_eq!(fp(&text.replace(a, b)), base, "{a} -> {b}");
        }
        for (a, b) in [
            ("friction = 0.6", "friction = 0.5"),
            ("active_until = 80.0", "active_until = 81.0"),
            ("seed = 2002", "seed = 2003"),
            ("dt = 0.001", "dt = 0.0005"),
            ("periodic = []", "periodic = [\"x\"]"),
            ("wall_friction = 0.3", "wall_friction = 0.3\nwall_youngs_modulus = 1e5"),
            ("z = -2.0", "z = -3.0"),
        ] {
            assert!(text.contains(a), "{a}");
            assert_ne!(fp(&text.replace(a, b)), base, "{a} -> {b}");
        }
        // The periodic box by its flags: the order the axes are listed in is not physics.
        assert_eq!(
            fp(&text.replace("periodic = []", "periodic = [\"x\", \"y\"]")),
            fp(&text.replace("periodic = []", "periodic = [\"y\", \"x\"]"))
        );
    }
}
