//! Probe sets: where the fields are evaluated (docs/method.md §8).
//!
//! A probe is one output row. It owns one or more *samples*: points p_s with weights w_s
//! (Σ w_s = 1) and a rotation Q_s whose rows are the output basis at that point. The probe's
//! fields are those of the averaged kernel Σ_s w_s W(r_i − p_s), with every vector and tensor
//! expressed in the local basis (v_loc = Q_s v, T_loc = Q_s T Q_sᵀ) before the samples are
//! added. So an azimuthally averaged cylindrical probe is a probe with an axisymmetric
//! kernel, and its components are (r, θ, z); every identity of the point probe (mass,
//! E = K + K' + U, the virial) holds for it too.
//!
//! - [`ProbeSet::grid`]: Cartesian grid, probes at the centres of n equal cells per direction;
//!   a direction with n = 1 is averaged over [min, max] (see [`footprint`]).
//! - [`ProbeSet::points`]: an explicit list of points.
//! - [`ProbeSet::cylindrical`]: (r, z) rings around an axis, either the paper's two points
//!   (x, 0, z) and (−x, 0, z) ([`CylindricalMode::Paper`]), n_θ points on the ring
//!   ([`CylindricalMode::Azimuthal`]), or each of the n_θ points as its own probe
//!   ([`CylindricalMode::Sectors`], output r, θ, z).

pub mod footprint;
pub mod memory;

use crate::error::CgError;
use footprint::Footprint;
use grainfield_core::math::{basis_from_axis, Tensor3};
use grainfield_core::Vec3;

/// Identity rotation.
pub const IDENTITY: Tensor3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The basis in which a probe set reports vector and tensor components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Components {
    /// x, y, z.
    Cartesian,
    /// r, theta, z about the probe set's axis.
    Cylindrical,
}

impl Components {
    /// Component suffixes in order.
    pub fn names(&self) -> [&'static str; 3] {
        match self {
            Components::Cartesian => ["x", "y", "z"],
            Components::Cylindrical => ["r", "theta", "z"],
        }
    }
}

/// How cylindrical probes sample the ring at (r, z).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum CylindricalMode {
    /// The paper's two points on a vertical plane through the axis, averaged.
    Paper,
    /// n_θ equally spaced points on the ring, averaged.
    Azimuthal,
    /// n_θ equally spaced points, each its own probe.
    Sectors,
}

/// One sample of a probe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Position.
    pub point: Vec3,
    /// Weight (the weights of a probe sum to 1).
    pub weight: f64,
    /// Rows: the output basis vectors at this sample.
    pub rotation: Tensor3,
}

/// A set of probes: coordinates for the output and the samples behind each probe.
#[derive(Clone, Debug)]
pub struct ProbeSet {
    coord_names: Vec<&'static str>,
    coords: Vec<Vec<f64>>,
    samples: Vec<Sample>,
    offsets: Vec<usize>,
    footprint: Footprint,
    components: Components,
}

impl ProbeSet {
    fn from_parts(
        coord_names: Vec<&'static str>,
        probes: Vec<(Vec<f64>, Vec<Sample>)>,
        footprint: Footprint,
        components: Components,
    ) -> Self {
        let mut coords = Vec::with_capacity(probes.len());
        let mut samples = Vec::new();
        let mut offsets = vec![0];
        for (c, s) in probes {
            coords.push(c);
            samples.extend(s);
            offsets.push(samples.len());
        }
        ProbeSet {
            coord_names,
            coords,
            samples,
            offsets,
            footprint,
            components,
        }
    }

    /// Cartesian grid over [min, max] with `n[a]` cells per axis `a`, probes at the cell centres.
    /// An axis with n = 1 is integrated out over [min, max] (its coordinate column gives the
    /// centre of the extent). min < max is required on such axes.
    pub fn grid(min: [f64; 3], max: [f64; 3], n: [usize; 3]) -> Result<Self, CgError> {
        let mut axes = Vec::new();
        for a in 0..3 {
            if n[a] == 0 {
                return Err(CgError::Probes(format!("n[{a}] must be at least 1")));
            }
            if !(min[a].is_finite() && max[a].is_finite()) || max[a] < min[a] {
                return Err(CgError::Probes(format!(
                    "axis {a}: need finite min <= max, got min = {}, max = {}",
                    min[a], max[a]
                )));
            }
            if n[a] == 1 && max[a] > min[a] {
                let mut e = Vec3::ZERO;
                e[a] = 1.0;
                axes.push((e, 0.5 * (max[a] - min[a])));
            } else if n[a] > 1 && max[a] == min[a] {
                return Err(CgError::Probes(format!("axis {a}: n = {} cells need min < max", n[a])));
            }
        }
        let count = memory::ProbeCounts::grid(n)?.probes;
        let centre = |a: usize, k: usize| min[a] + (max[a] - min[a]) * (k as f64 + 0.5) / n[a] as f64;
        let mut probes = Vec::with_capacity(count);
        // x fastest, then y, then z (VTK image order).
        for kz in 0..n[2] {
            for ky in 0..n[1] {
                for kx in 0..n[0] {
                    let p = Vec3::new(centre(0, kx), centre(1, ky), centre(2, kz));
                    probes.push((
                        p.to_array().to_vec(),
                        vec![Sample {
                            point: p,
                            weight: 1.0,
                            rotation: IDENTITY,
                        }],
                    ));
                }
            }
        }
        let footprint = if axes.is_empty() {
            Footprint::point()
        } else {
            Footprint::averaged(axes)
        };
        Ok(Self::from_parts(
            vec!["x", "y", "z"],
            probes,
            footprint,
            Components::Cartesian,
        ))
    }

    /// An explicit list of points.
    pub fn points(points: &[[f64; 3]]) -> Result<Self, CgError> {
        if points.is_empty() {
            return Err(CgError::Probes("the list of probe points is empty".into()));
        }
        if let Some(p) = points.iter().find(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(CgError::Probes(format!("probe point {p:?} is not finite")));
        }
        let probes = points
            .iter()
            .map(|p| {
                (
                    p.to_vec(),
                    vec![Sample {
                        point: Vec3::from_array(*p),
                        weight: 1.0,
                        rotation: IDENTITY,
                    }],
                )
            })
            .collect();
        Ok(Self::from_parts(
            vec!["x", "y", "z"],
            probes,
            Footprint::point(),
            Components::Cartesian,
        ))
    }

    /// Cylindrical probes at every (r, z) of the two lists, around `axis` through `origin`.
    /// θ = 0 lies along the first vector of [`basis_from_axis`] (x for a z axis).
    pub fn cylindrical(
        origin: [f64; 3],
        axis: [f64; 3],
        radii: &[f64],
        heights: &[f64],
        mode: CylindricalMode,
        n_theta: usize,
    ) -> Result<Self, CgError> {
        let (e1, e2, e3) = basis_from_axis(Vec3::from_array(axis))
            .ok_or_else(|| CgError::Probes("cylindrical axis must be non-zero".into()))?;
        if radii.iter().any(|r| !r.is_finite() || *r < 0.0) {
            return Err(CgError::Probes("cylindrical radii must be finite and >= 0".into()));
        }
        let thetas: Vec<f64> = match mode {
            CylindricalMode::Paper => vec![0.0, std::f64::consts::PI],
            _ => {
                if n_theta == 0 {
                    return Err(CgError::Probes("n_theta must be at least 1".into()));
                }
                (0..n_theta)
                    .map(|k| 2.0 * std::f64::consts::PI * k as f64 / n_theta as f64)
                    .collect()
            }
        };
        memory::ProbeCounts::cylindrical(radii.len(), heights.len(), mode, n_theta)?;
        let o = Vec3::from_array(origin);
        let sample = |r: f64, z: f64, th: f64, w: f64| {
            let er = e1 * th.cos() + e2 * th.sin();
            let et = e3.cross(er);
            Sample {
                point: o + er * r + e3 * z,
                weight: w,
                rotation: [er.to_array(), et.to_array(), e3.to_array()],
            }
        };
        let mut probes = Vec::new();
        for &z in heights {
            for &r in radii {
                match mode {
                    CylindricalMode::Sectors => {
                        for &th in &thetas {
                            probes.push((vec![r, th, z], vec![sample(r, z, th, 1.0)]));
                        }
                    }
                    _ => {
                        let w = 1.0 / thetas.len() as f64;
                        probes.push((vec![r, z], thetas.iter().map(|&th| sample(r, z, th, w)).collect()));
                    }
                }
            }
        }
        let names = if mode == CylindricalMode::Sectors {
            vec!["r", "theta", "z"]
        } else {
            vec!["r", "z"]
        };
        Ok(Self::from_parts(
            names,
            probes,
            Footprint::point(),
            Components::Cylindrical,
        ))
    }

    /// The probes of several sets in one set (rows in order), so that one pass over the
    /// frames serves them all. The sets must share the coordinate columns, the component basis
    /// and the footprint (e.g. cylindrical rings in paper and azimuthal mode).
    pub fn concat(sets: &[ProbeSet]) -> Result<Self, CgError> {
        let first = sets
            .first()
            .ok_or_else(|| CgError::Probes("no probe sets to join".into()))?;
        for s in sets {
            if s.coord_names != first.coord_names
                || s.components != first.components
                || !s.footprint.same_as(&first.footprint)
            {
                return Err(CgError::Probes(
                    "probe sets joined into one must share coordinates, components and footprint".into(),
                ));
            }
        }
        let probes = sets
            .iter()
            .flat_map(|s| (0..s.len()).map(move |p| (s.coords[p].clone(), s.samples(p).to_vec())))
            .collect();
        Ok(Self::from_parts(
            first.coord_names.clone(),
            probes,
            first.footprint.clone(),
            first.components,
        ))
    }

    /// The probes `range` of this set (rows in order), with the same coordinates, basis and
    /// footprint: a distributed run gives each rank a part.
    pub fn select(&self, range: std::ops::Range<usize>) -> Result<Self, CgError> {
        if range.start > range.end || range.end > self.len() {
            return Err(CgError::Probes(format!(
                "probes {}..{} asked of a set of {}",
                range.start,
                range.end,
                self.len()
            )));
        }
        let probes = range
            .map(|p| (self.coords[p].clone(), self.samples(p).to_vec()))
            .collect();
        Ok(Self::from_parts(
            self.coord_names.clone(),
            probes,
            self.footprint.clone(),
            self.components,
        ))
    }

    /// Number of probes (output rows per time).
    pub fn len(&self) -> usize {
        self.coords.len()
    }

    /// True when there are no probes.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// Names of the coordinate columns (`x,y,z`, `r,z` or `r,theta,z`).
    pub fn coord_names(&self) -> &[&'static str] {
        &self.coord_names
    }

    /// Coordinates of probe `p`, in the order of [`Self::coord_names`].
    pub fn coords(&self, p: usize) -> &[f64] {
        &self.coords[p]
    }

    /// The samples of probe `p`.
    pub fn samples(&self, p: usize) -> &[Sample] {
        &self.samples[self.offsets[p]..self.offsets[p + 1]]
    }

    /// The footprint shared by every probe of the set.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// The basis of vector and tensor output.
    pub fn components(&self) -> Components {
        self.components
    }

    /// Total number of samples over all probes.
    pub fn sample_count(&self) -> usize {
        self.samples.len()
    }
}

/// `n` equally spaced values from `lo` to `hi` inclusive (`[lo]` when n = 1).
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect(),
    }
}
