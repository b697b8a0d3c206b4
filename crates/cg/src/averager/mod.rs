//! The averager: kernels, probes, a boundary treatment and a field list configure it; frames
//! stream through it; a [`FieldTable`] comes out (METHOD.md §3, §5–§7, §9).
//!
//! For each output time t the frames in the window get their renormalised weights w_k
//! ([`crate::time`]). Every probe sample then gets two passes over those frames:
//! 1. densities ρ, ρu, ρι, ρι·ω, ρE, ρU, ρη (with mirror images when asked), giving u and ω;
//! 2. fluctuations v′ = v_i − u, ω′ = ω_i − ω (at the probe, or with
//!    [`Fluctuation::AtParticle`] against u and ω evaluated at each particle's position), the
//!    pair-contact sums T_c, M_c, M′, q_E, Γ and the wall sums T_b, M_b (or Weinhart's T_w, t);
//!    and, when asked, the balance residuals from exact kernel derivatives.
//!
//! Two traversals compute the same sums ([`Traversal`]); what one particle, contact or wall
//! contact adds to one sample is written once, in `terms.rs`:
//! - probe-major (this file): each sample searches the frame's cell lists for the items in its
//!   reach. It serves every footprint (grid directions integrated out) and computes the
//!   balance residuals there. Probes are independent, so the parallel path (rayon over probes) runs
//!   exactly the arithmetic of the serial path: the two agree bit for bit.
//! - item-major (`scatter.rs`, the default for point probes): each item visits the samples in
//!   its reach, with its geometry set up once; parallel over fixed slabs of samples, again bit
//!   for bit equal to the serial path. It agrees with probe-major to round-off (tested).

use crate::boundary::{
    imaged_entries, periodic_shifts, plain_entries, BoundaryOptions, MirrorMode, ParticleEntries, Treatment,
};
use crate::error::CgError;
use crate::field::sums::{field_row, BalanceSums, DensitySums, FluxSums};
use crate::field::{Field, FieldTable};
use crate::kernel::{SpaceKernel, TimeKernel};
use crate::neighbor::CellList;
use crate::probe::footprint::Footprint;
use crate::probe::{ProbeSet, IDENTITY};
use crate::time::{window_weights, FrameWindow, WindowError};
use grainfield_core::math::{rotate_vector_back, Tensor3};
use grainfield_core::{Frame, Vec3};
use rayon::prelude::*;

mod candidates;
mod scatter;
mod terms;

/// Against which mean velocity fluctuations are taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fluctuation {
    /// v′ = v_i − u(r, t), the field at the probe point (Zhu & Yu; default).
    #[default]
    AtProbe,
    /// v′ = v_i − u(r_i, t), the field at the particle (Artoni & Richard 2015).
    AtParticle,
}

/// In which order the averager visits probes and items (particles, contacts, wall contacts).
/// Both give the same fields up to the order of the sums (round-off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Traversal {
    /// Item-major for point probes, probe-major for probes that average over a direction.
    #[default]
    Auto,
    /// Each probe sample searches the items within its reach (the reference path; any probes).
    ProbeMajor,
    /// Each item visits the samples within its reach (point probes only; faster, since the
    /// per-item geometry is set up once and the samples are visited row by row). Requested for
    /// probes that average over a direction, it falls back to probe-major.
    ItemMajor,
}

/// Options of an [`Averager`] beyond its kernels and probes.
#[derive(Clone, Debug)]
pub struct AveragerOptions {
    /// Fields to compute, in output order.
    pub fields: Vec<Field>,
    /// Fluctuation reference.
    pub fluctuation: Fluctuation,
    /// Particle material density ρ_p for φ = ρ/ρ_p; inferred from the first frame when `None`
    /// (then all particles must share one density).
    pub particle_density: Option<f64>,
    /// Run probes in parallel with rayon.
    pub parallel: bool,
    /// Walls, images and periodic directions.
    pub boundary: BoundaryOptions,
    /// Gravity g for the momentum residual (input units; default (0, 0, −1)).
    pub gravity: Vec3,
    /// Probe-major or item-major evaluation.
    pub traversal: Traversal,
}

impl Default for AveragerOptions {
    fn default() -> Self {
        AveragerOptions {
            fields: vec![Field::Rho, Field::U, Field::T],
            fluctuation: Fluctuation::AtProbe,
            particle_density: None,
            parallel: true,
            boundary: BoundaryOptions::default(),
            gravity: Vec3::new(0.0, 0.0, -1.0),
            traversal: Traversal::Auto,
        }
    }
}

/// What the requested fields need computed.
#[derive(Clone, Copy, Debug, Default)]
struct Needs {
    /// Pass 2 at all.
    fluxes: bool,
    /// Which kinetic (particle) sums of pass 2.
    kinetic: terms::KineticNeeds,
    /// Pair contact sums with ψ (T_c, M_c, q_E).
    contact_stress: bool,
    /// Pair torques (M_c, M′, q_E, Γ).
    torques: bool,
    /// Pair point weights h_i + h_j (M′, Γ).
    contact_sources: bool,
    /// Contact powers (q_E, Γ).
    powers: bool,
    /// Wall terms (T_b, M_b, t, tq, wall part of q_E).
    walls: bool,
    /// Wall torques.
    wall_torques: bool,
    /// Balance residuals.
    balance: bool,
}

impl Needs {
    fn of(fields: &[Field], treatment: Treatment) -> Self {
        let mut n = Needs::default();
        for f in fields {
            match f {
                Field::Kf => {
                    n.fluxes = true;
                    n.kinetic.fluctuation_energy = true;
                }
                Field::TKin => {
                    n.fluxes = true;
                    n.kinetic.stress = true;
                }
                Field::MKin => {
                    n.fluxes = true;
                    n.kinetic.couple = true;
                }
                Field::T | Field::TC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    if *f == Field::T {
                        n.walls = true;
                        n.kinetic.stress = true;
                    }
                }
                Field::M | Field::MC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    n.torques = true;
                    if *f == Field::M {
                        n.walls = true;
                        n.wall_torques = true;
                        n.kinetic.couple = true;
                    }
                }
                Field::TB | Field::ForceDensity => {
                    n.fluxes = true;
                    n.walls = true;
                }
                Field::MB | Field::TorqueDensity => {
                    n.fluxes = true;
                    n.walls = true;
                    n.wall_torques = true;
                }
                Field::Mp => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.torques = true;
                }
                Field::QE => {
                    n.fluxes = true;
                    n.kinetic.energy_flux = true;
                    n.contact_stress = true;
                    n.torques = true;
                    n.powers = true;
                    n.walls = true;
                    n.wall_torques = true;
                }
                Field::Gamma => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.powers = true;
                    n.torques = true;
                }
                Field::ResMass | Field::ResMom => n.balance = true,
                Field::ResAng => {
                    n.balance = true;
                    n.torques = true;
                    n.wall_torques = true;
                }
                _ => {}
            }
        }
        if n.balance {
            n.walls = true;
        }
        if treatment == Treatment::None {
            n.walls = false;
        }
        n
    }
}

/// Wall contacts as the kernel sees them: one entry per contact and periodic shift.
#[derive(Clone, Debug, Default)]
struct WallEntries {
    /// Particle centre (shifted for periodic ghosts).
    centre: Vec<Vec3>,
    /// Index of the wall contact in the frame.
    source: Vec<u32>,
    /// The ray clipped to the probe domain (Zhu–Yu) or the branch to the contact point
    /// (Weinhart): a point probe farther than the support radius from it sees nothing.
    segment: Vec<Vec3>,
    /// Bins by the midpoint of the clipped ray (or of the centre→contact branch).
    cells: CellList,
    half_length_max: f64,
}

/// A frame with its cell lists and derived per-contact data, ready for averaging.
#[derive(Clone, Debug)]
pub struct PreparedFrame {
    /// The frame.
    pub frame: Frame,
    plain: ParticleEntries,
    plain_cells: CellList,
    /// Entries with mirror images (densities only), when mirror images are on.
    imaged: Option<(ParticleEntries, CellList)>,
    /// Pair contacts: start point r_i (shifted for ghosts) and source contact.
    contact_start: Vec<Vec3>,
    contact_source: Vec<u32>,
    contact_cells: CellList,
    branches: Vec<Vec3>,
    /// d_ij/|d_ij| and |d_ij| per contact (d/|d| = 0 for d = 0), computed once per frame.
    branch_unit: Vec<Vec3>,
    branch_len: Vec<f64>,
    half_length_max: f64,
    /// (W_ij, W_ji) per contact: from the input, or W_ij = f_ij·v_i + m_ij·ω_i and
    /// W_ji = −f_ij·v_j + m_ji·ω_j when the input has none.
    powers: Option<(Vec<f64>, Vec<f64>)>,
    /// (m_ij, m_ji) per contact, zero vectors when the fields need none.
    torques: (Vec<Vec3>, Vec<Vec3>),
    walls: WallEntries,
    /// m_i^b per wall contact (zero when not needed).
    wall_torque: Vec<Vec3>,
    /// W_i^b per wall contact: from the input or f·v_i + m·ω_i (static walls).
    wall_power: Vec<f64>,
}

/// The Zhu–Yu averager.
#[derive(Clone, Debug)]
pub struct Averager {
    space: SpaceKernel,
    time: TimeKernel,
    probes: ProbeSet,
    options: AveragerOptions,
    needs: Needs,
    /// Bounding box of every probe's reach (rays are clipped to it).
    domain: (Vec3, Vec3),
    /// The binned samples of the item-major traversal (point probes, unless probe-major is asked).
    samples: Option<scatter::SampleIndex>,
}

/// An error of [`Averager::run`]: from the frame source or from the averaging.
#[derive(Debug)]
pub enum RunError<E> {
    /// The frame source failed.
    Source(E),
    /// The averaging failed.
    Average(CgError),
}

impl<E: std::fmt::Display> std::fmt::Display for RunError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Source(e) => write!(f, "{e}"),
            RunError::Average(e) => write!(f, "{e}"),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for RunError<E> {}

/// Progress events of [`Averager::run`].
#[derive(Clone, Copy, Debug)]
pub enum Progress {
    /// Averaging output time number `index` (of `total`) starts, with `frames` in its window.
    Time {
        /// Index of the output time.
        index: usize,
        /// Number of output times.
        total: usize,
        /// Frames in the window.
        frames: usize,
    },
    /// `done` probes of `total` finished for the current time.
    Probes {
        /// Probes finished.
        done: usize,
        /// Probes in all.
        total: usize,
    },
}

/// How far (input length units) a wall contact point may lie from the nearest configured wall.
pub const WALL_CONTACT_TOLERANCE: f64 = 0.02;

/// Per-frame weight w_k and its time derivative ẇ_k.
type Weighted<'a> = (&'a PreparedFrame, f64, f64);

/// Frames a parallel [`Averager::run`] queues ahead of the averaging (read on a thread of
/// its own; one more may be in the reader's hands).
pub const READ_AHEAD: usize = 2;

impl Averager {
    /// An averager of the given kernels over the given probes.
    pub fn new(
        space: SpaceKernel,
        time: TimeKernel,
        probes: ProbeSet,
        options: AveragerOptions,
    ) -> Result<Self, CgError> {
        if options.fields.is_empty() {
            return Err(CgError::Probes("no fields requested".into()));
        }
        if let Some(rho_p) = options.particle_density {
            if !(rho_p.is_finite() && rho_p > 0.0) {
                return Err(CgError::Probes(format!(
                    "particle density must be positive, got {rho_p}"
                )));
            }
        }
        let needs = Needs::of(&options.fields, options.boundary.treatment);
        if needs.balance && !probes.footprint().is_point() {
            return Err(CgError::Probes(
                "balance residuals are computed at point probes; a grid with n = 1 in a direction integrates it out \
                 (use n > 1 there, or point or cylindrical probes)"
                    .into(),
            ));
        }
        let reach = probes.footprint().reach(&space);
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for p in 0..probes.len() {
            for s in probes.samples(p) {
                lo = lo.min(s.point - reach);
                hi = hi.max(s.point + reach);
            }
        }
        let samples = match options.traversal {
            Traversal::ProbeMajor => None,
            _ if !probes.footprint().is_point() || probes.is_empty() => None,
            _ => {
                // Enough slabs for the threads to balance; one when serial (fewer slabs visit
                // each item fewer times; the results do not depend on the count).
                let slabs = if options.parallel {
                    4 * rayon::current_num_threads()
                } else {
                    1
                };
                scatter::SampleIndex::new(&probes, space.support_radius(), slabs)
            }
        };
        Ok(Averager {
            space,
            time,
            probes,
            options,
            needs,
            domain: (lo, hi),
            samples,
        })
    }

    /// The space kernel.
    pub fn space_kernel(&self) -> &SpaceKernel {
        &self.space
    }

    /// The time kernel.
    pub fn time_kernel(&self) -> &TimeKernel {
        &self.time
    }

    /// The probes.
    pub fn probes(&self) -> &ProbeSet {
        &self.probes
    }

    /// The options.
    pub fn options(&self) -> &AveragerOptions {
        &self.options
    }

    fn missing(&self, fields: &[Field], needs: String) -> CgError {
        let field = self
            .options
            .fields
            .iter()
            .find(|f| fields.contains(f))
            .map(|f| f.name())
            .unwrap_or("?");
        CgError::MissingData {
            field: field.to_string(),
            needs,
        }
    }

    /// Builds entries (periodic ghosts, mirror images), cell lists and derived contact data of a
    /// frame; checks that the frame has what the fields need.
    pub fn prepare(&self, frame: Frame) -> Result<PreparedFrame, CgError> {
        let mut frame = frame;
        self.complete_wall_contacts(&mut frame)?;
        let c = self.space.support_radius();
        let reach = self.probes.footprint().reach(&self.space).max_element();
        let bopt = &self.options.boundary;
        let periodic = bopt.periodic_box(&frame);
        let ps = &frame.particles;
        let pc = &frame.pairs;
        let n = pc.len();

        let plain = plain_entries(&frame, periodic.as_ref(), reach);
        let plain_cells = CellList::new(&plain.position, 0.5 * c);
        let imaged = match bopt.mirror {
            MirrorMode::Off => None,
            mode => {
                let e = imaged_entries(&plain, &bopt.walls, mode, bopt.image_velocity, reach);
                let cells = CellList::new(&e.position, 0.5 * c);
                Some((e, cells))
            }
        };

        let needs_contacts = self.needs.contact_stress || self.needs.contact_sources || self.needs.balance;
        // Minimum-image branch vectors d_ij = r_j − r_i across the periodic directions in force.
        let branch = |k: usize| {
            let d = ps.position[pc.j[k] as usize] - ps.position[pc.i[k] as usize];
            periodic.as_ref().map_or(d, |b| b.minimum_image(d))
        };
        let branches: Vec<Vec3> = if needs_contacts {
            (0..n).map(branch).collect()
        } else {
            Vec::new()
        };
        let branch_len: Vec<f64> = branches.iter().map(|d| d.length_squared().sqrt()).collect();
        let branch_unit: Vec<Vec3> = branches
            .iter()
            .zip(&branch_len)
            .map(|(d, &l)| if l > 0.0 { *d / l } else { Vec3::ZERO })
            .collect();
        let half_length_max = branch_len.iter().map(|l| 0.5 * l).fold(0.0, f64::max);
        let (mut contact_start, mut contact_source, mut mids) = (Vec::new(), Vec::new(), Vec::new());
        for (k, d) in branches.iter().enumerate() {
            let start = ps.position[pc.i[k] as usize];
            let shifts = match &periodic {
                Some(b) => periodic_shifts(b, start.min(start + *d), start.max(start + *d), reach),
                None => vec![Vec3::ZERO],
            };
            for s in shifts {
                contact_start.push(start + s);
                contact_source.push(k as u32);
                mids.push(start + s + 0.5 * *d);
            }
        }
        let contact_cells = CellList::new(&mids, 0.5 * (c + half_length_max));

        let torques = if (self.needs.torques || self.needs.powers) && n > 0 {
            match (&pc.torque_i, &pc.torque_j) {
                (Some(a), Some(b)) => (a.clone(), b.clone()),
                _ if !self.needs.torques && pc.power_i.is_some() && pc.power_j.is_some() => {
                    (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n])
                }
                _ => {
                    return Err(self.missing(
                        &[Field::M, Field::MC, Field::Mp, Field::QE, Field::Gamma, Field::ResAng],
                        format!("pair contact torques m_ij and m_ji (frame at step {})", frame.step),
                    ))
                }
            }
        } else {
            (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n])
        };
        let powers = if self.needs.powers {
            Some(match (&pc.power_i, &pc.power_j) {
                (Some(a), Some(b)) => (a.clone(), b.clone()),
                _ => (0..n)
                    .map(|k| {
                        let (i, j) = (pc.i[k] as usize, pc.j[k] as usize);
                        let f = pc.force[k];
                        (
                            f.dot(ps.velocity[i]) + torques.0[k].dot(ps.spin[i]),
                            -f.dot(ps.velocity[j]) + torques.1[k].dot(ps.spin[j]),
                        )
                    })
                    .unzip(),
            })
        } else {
            None
        };

        // Wall contacts: each must touch one of the configured walls, if any are configured.
        let wc = &frame.walls;
        let nw = wc.len();
        if !bopt.walls.is_empty() {
            for k in 0..nw {
                let c = wc.point[k];
                let gap = bopt
                    .walls
                    .iter()
                    .map(|w| w.signed_distance(c).abs())
                    .fold(f64::INFINITY, f64::min);
                if gap > WALL_CONTACT_TOLERANCE {
                    return Err(CgError::Frames(format!(
                        "wall contact of particle {} at step {} (contact point {:?}) lies on no configured wall; the nearest is {gap:.3} away",
                        ps.id[wc.particle[k] as usize],
                        frame.step,
                        c.to_array()
                    )));
                }
            }
        }
        let wall_torque = if self.needs.walls && self.needs.wall_torques && nw > 0 {
            match (&wc.torque, bopt.derive_wall_torque) {
                (Some(t), _) => t.clone(),
                (None, true) => (0..nw)
                    .map(|k| (wc.point[k] - ps.position[wc.particle[k] as usize]).cross(wc.force[k]))
                    .collect(),
                (None, false) => {
                    return Err(self.missing(
                        &[Field::M, Field::MB, Field::TorqueDensity, Field::QE, Field::ResAng],
                        format!(
                            "wall-contact torques (frame at step {}); set boundary.derive_wall_torque = true to use \
                             (c − r_i) × f, which leaves out any rolling-resistance torque of the wall",
                            frame.step
                        ),
                    ))
                }
            }
        } else {
            vec![Vec3::ZERO; nw]
        };
        let wall_power: Vec<f64> = match &wc.power {
            Some(p) => p.clone(),
            None if self.needs.powers => (0..nw)
                .map(|k| {
                    let i = wc.particle[k] as usize;
                    wc.force[k].dot(ps.velocity[i]) + wall_torque[k].dot(ps.spin[i])
                })
                .collect(),
            None => vec![0.0; nw],
        };
        let walls = if self.needs.walls {
            self.wall_entries(&frame, periodic.as_ref(), reach)
        } else {
            WallEntries::default()
        };

        Ok(PreparedFrame {
            frame,
            plain,
            plain_cells,
            imaged,
            contact_start,
            contact_source,
            contact_cells,
            branches,
            branch_unit,
            branch_len,
            half_length_max,
            powers,
            torques,
            walls,
            wall_torque,
            wall_power,
        })
    }

    /// Fills wall contacts whose input had no contact point (NaN) from the configured walls:
    /// the nearest wall the particle touches gives the closest point and the normal from the
    /// centre to it. A contact on no configured wall is an error naming particle and frame.
    fn complete_wall_contacts(&self, frame: &mut Frame) -> Result<(), CgError> {
        let walls = &self.options.boundary.walls;
        let ps = &frame.particles;
        let wc = &mut frame.walls;
        for k in 0..wc.len() {
            if wc.point[k].is_finite() && wc.normal[k].is_finite() {
                continue;
            }
            let i = wc.particle[k] as usize;
            let (x, radius) = (ps.position[i], ps.radius[i]);
            if walls.is_empty() {
                return Err(CgError::Frames(format!(
                    "wall contact of particle {} at step {} has no contact point or normal in the input; \
                     configure the vessel's [[walls]] so they can be derived",
                    ps.id[i], frame.step
                )));
            }
            let touching = walls
                .iter()
                .filter_map(|w| w.contact(x, radius + WALL_CONTACT_TOLERANCE))
                .min_by(|a, b| b.overlap.total_cmp(&a.overlap));
            let Some(geometry) = touching else {
                return Err(CgError::Frames(format!(
                    "wall contact of particle {} at step {} (centre {:?}, radius {radius}) touches none of the configured walls",
                    ps.id[i],
                    frame.step,
                    x.to_array()
                )));
            };
            if !wc.point[k].is_finite() {
                wc.point[k] = geometry.point;
            }
            if !wc.normal[k].is_finite() {
                wc.normal[k] = geometry.normal;
            }
        }
        Ok(())
    }

    /// Wall entries: for Zhu–Yu the ray from the centre along n clipped to the probe domain,
    /// for Weinhart the branch from the centre to the contact point.
    fn wall_entries(&self, frame: &Frame, periodic: Option<&grainfield_core::SimBox>, reach: f64) -> WallEntries {
        let wc = &frame.walls;
        let ps = &frame.particles;
        let (lo, hi) = self.domain;
        let mut e = WallEntries::default();
        let mut mids = Vec::new();
        for k in 0..wc.len() {
            let x = ps.position[wc.particle[k] as usize];
            let seg = match self.options.boundary.treatment {
                Treatment::Weinhart => wc.point[k] - x,
                _ => {
                    // Exit of the ray x + λn from the box [lo, hi]: beyond it no probe sees it.
                    let n = wc.normal[k];
                    let mut lmax: f64 = 0.0;
                    for a in 0..3 {
                        if n[a] > 0.0 {
                            lmax = lmax.max((hi[a] - x[a]) / n[a]);
                        } else if n[a] < 0.0 {
                            lmax = lmax.max((lo[a] - x[a]) / n[a]);
                        }
                    }
                    n * lmax.max(0.0)
                }
            };
            let shifts = match periodic {
                Some(b) => periodic_shifts(b, x.min(x + seg), x.max(x + seg), reach),
                None => vec![Vec3::ZERO],
            };
            for s in shifts {
                e.centre.push(x + s);
                e.source.push(k as u32);
                e.segment.push(seg);
                mids.push(x + s + 0.5 * seg);
                e.half_length_max = e.half_length_max.max(0.5 * seg.length());
            }
        }
        e.cells = CellList::new(&mids, 0.5 * (self.space.support_radius() + e.half_length_max).max(1e-9));
        e
    }

    /// The material density ρ_p used for φ.
    pub fn particle_density(&self, frame: &Frame) -> Result<f64, CgError> {
        if let Some(r) = self.options.particle_density {
            return Ok(r);
        }
        let ps = &frame.particles;
        let dens = |i: usize| ps.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * ps.radius[i].powi(3));
        if ps.is_empty() {
            return Err(CgError::Frames(
                "cannot infer the particle density from an empty frame".into(),
            ));
        }
        let d0 = dens(0);
        if let Some(i) = (1..ps.len()).find(|&i| (dens(i) - d0).abs() > 1e-9 * d0) {
            return Err(CgError::Frames(format!(
                "particles {} and {} have different material densities ({d0} and {}); set the particle density explicitly",
                ps.id[0],
                ps.id[i],
                dens(i)
            )));
        }
        Ok(d0)
    }

    /// Averages one window of prepared frames (any order) for output time `t` and returns
    /// one row of field values per probe (without the time and coordinate columns).
    pub fn average_window(
        &self,
        frames: &[&PreparedFrame],
        t: f64,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<Vec<f64>>, CgError> {
        self.average_window_with(frames, t, None, progress)
    }

    /// [`Averager::average_window`], with pass 1 possibly done already frame by frame
    /// (`pass1`, used only when its frames and their f_k are exactly those the window's
    /// weights count, else pass 1 is done here).
    fn average_window_with(
        &self,
        frames: &[&PreparedFrame],
        t: f64,
        pass1: Option<&scatter::Pass1>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<Vec<f64>>, CgError> {
        let mut order: Vec<&PreparedFrame> = frames.to_vec();
        order.sort_by(|a, b| a.frame.time.total_cmp(&b.frame.time));
        let times: Vec<f64> = order.iter().map(|f| f.frame.time).collect();
        let weights = window_weights(&self.time, t, &times)?;
        let rates = self.weight_rates(t, &times, &weights);
        let window: Vec<Weighted> = order
            .iter()
            .zip(weights.iter().zip(&rates))
            .filter(|(_, (w, r))| **w > 0.0 || **r != 0.0)
            .map(|(f, (w, r))| (*f, *w, *r))
            .collect();
        let rho_p = self.particle_density(&window[0].0.frame)?;
        let at_particle = match self.options.fluctuation {
            Fluctuation::AtParticle if self.needs.fluxes => Some(self.fields_at_particles(&window)),
            _ => None,
        };
        let n = self.probes.len();
        if let Some(index) = &self.samples {
            let counted: Vec<(f64, f64)> = (times.iter().zip(&weights))
                .filter(|(_, w)| **w > 0.0)
                .map(|(s, _)| (*s, self.time.value(*s - t)))
                .collect();
            let pass1 = pass1.filter(|p| {
                p.t.to_bits() == t.to_bits()
                    && p.added.len() == counted.len()
                    && p.added
                        .iter()
                        .zip(&counted)
                        .all(|(a, b)| (a.0.to_bits(), a.1.to_bits()) == (b.0.to_bits(), b.1.to_bits()))
            });
            let (dens, flux) = self.scatter_sums(index, &window, at_particle.as_deref(), pass1, progress);
            let bal = if self.needs.balance {
                self.scatter_balance(index, &window)
            } else {
                vec![BalanceSums::default(); n]
            };
            let row = |p: usize| field_row(&self.options.fields, &dens[p], &flux[p], &bal[p], rho_p);
            return Ok(if self.options.parallel {
                (0..n).into_par_iter().map(row).collect()
            } else {
                (0..n).map(row).collect()
            });
        }
        let done = std::sync::atomic::AtomicUsize::new(0);
        let one = |p: usize| {
            let (d, f, b) = self.probe_sums(p, &window, at_particle.as_deref());
            let row = field_row(&self.options.fields, &d, &f, &b, rho_p);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if k.is_multiple_of(256) || k == n {
                progress(k);
            }
            row
        };
        Ok(if self.options.parallel {
            (0..n).into_par_iter().map(one).collect()
        } else {
            (0..n).map(one).collect()
        })
    }

    /// dw_k/dt of the renormalised weights w_k = f(s_k − t)/Σ_j f(s_j − t):
    /// ẇ_k = (−f′(s_k − t) + w_k Σ_j f′(s_j − t)) / Σ_j f(s_j − t). Zero for a single frame.
    fn weight_rates(&self, t: f64, times: &[f64], weights: &[f64]) -> Vec<f64> {
        if !self.needs.balance || matches!(self.time, TimeKernel::None) {
            return vec![0.0; times.len()];
        }
        let inside = |k: usize| weights[k] > 0.0;
        let total: f64 = (0..times.len())
            .filter(|&k| inside(k))
            .map(|k| self.time.value(times[k] - t))
            .sum();
        let dtotal: f64 = (0..times.len())
            .filter(|&k| inside(k))
            .map(|k| self.time.derivative(times[k] - t))
            .sum();
        (0..times.len())
            .map(|k| {
                if inside(k) {
                    (-self.time.derivative(times[k] - t) + weights[k] * dtotal) / total
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Streams `source` through the averager for every output time in `times` (sorted
    /// ascending here) and returns the table. Only the frames inside the current window are
    /// held in memory, plus, when the options ask for parallel work, up to [`READ_AHEAD`] + 1
    /// frames that a reader thread has already taken from `source` (so a parallel run may
    /// read up to that many frames past the last window; a serial one stops at the first
    /// frame beyond it).
    pub fn run<E: Send>(
        &self,
        source: impl Iterator<Item = Result<Frame, E>> + Send,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        if !self.options.parallel {
            return self.run_frames(source, times, progress);
        }
        // Read ahead: a thread reads (and parses) the next frames while this one prepares
        // and averages. It stops at the first error it passes on, or when the averaging no
        // longer listens (the receiver is dropped when `run_frames` returns).
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::sync_channel(READ_AHEAD);
            scope.spawn(move || {
                for item in source {
                    let failed = item.is_err();
                    if tx.send(item).is_err() || failed {
                        break;
                    }
                }
            });
            self.run_frames(rx.into_iter(), times, progress)
        })
    }

    /// [`Averager::run`] on the calling thread.
    fn run_frames<E>(
        &self,
        source: impl Iterator<Item = Result<Frame, E>>,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        let mut times = times.to_vec();
        times.sort_by(f64::total_cmp);
        let (columns, fields) = self.columns();
        let mut rows = Vec::with_capacity(times.len() * self.probes.len());
        let mut window: FrameWindow<PreparedFrame> = FrameWindow::new();
        let mut source = source;
        let half = self.time.half_width();
        for (ti, &t) in times.iter().enumerate() {
            // Item-major pass 1 frame by frame as frames arrive (a parallel run reads the next
            // ones meanwhile); the frames already held first, in time order.
            let mut pass1 = self
                .samples
                .as_ref()
                .filter(|_| !matches!(self.time, TimeKernel::None))
                .map(|index| scatter::Pass1::new(index, t));
            if let (Some(index), Some(acc)) = (&self.samples, pass1.as_mut()) {
                for pf in window.frames() {
                    self.pass1_add_frame(index, acc, pf);
                }
            }
            let mut prepare = |f: Frame| {
                let pf = self.prepare(f)?;
                if let (Some(index), Some(acc)) = (&self.samples, pass1.as_mut()) {
                    self.pass1_add_frame(index, acc, &pf);
                }
                Ok(pf)
            };
            window
                .advance(t, half, &mut source, &mut prepare, |p| p.frame.time)
                .map_err(|e| match e {
                    WindowError::Source(e) => RunError::Source(e),
                    WindowError::Order(e) => RunError::Average(e),
                })?;
            let frames: Vec<&PreparedFrame> = window.frames().collect();
            progress(Progress::Time {
                index: ti,
                total: times.len(),
                frames: frames.len(),
            });
            let n = self.probes.len();
            let values = self
                .average_window_with(&frames, t, pass1.as_ref(), &|done| {
                    progress(Progress::Probes { done, total: n })
                })
                .map_err(RunError::Average)?;
            for (p, v) in values.into_iter().enumerate() {
                let mut row = Vec::with_capacity(columns.len());
                row.push(t);
                row.extend_from_slice(self.probes.coords(p));
                row.extend(v);
                rows.push(row);
            }
        }
        Ok(FieldTable { columns, rows, fields })
    }

    /// Column names and the first column of each field.
    pub fn columns(&self) -> (Vec<String>, Vec<(Field, usize)>) {
        let mut columns = vec!["t".to_string()];
        columns.extend(self.probes.coord_names().iter().map(|s| s.to_string()));
        let mut fields = Vec::new();
        for f in &self.options.fields {
            fields.push((*f, columns.len()));
            columns.extend(f.columns(self.probes.components()));
        }
        (columns, fields)
    }

    /// Pass-1 mean velocity and spin at every particle of every window frame.
    fn fields_at_particles(&self, window: &[Weighted]) -> Vec<Vec<(Vec3, Vec3)>> {
        let point = Footprint::point();
        window
            .iter()
            .map(|(pf, _, _)| {
                let eval = |x: &Vec3| {
                    let d = self.density_sums(*x, &IDENTITY, &point, window);
                    (d.velocity(), d.spin_velocity())
                };
                if self.options.parallel {
                    pf.frame.particles.position.par_iter().map(eval).collect()
                } else {
                    pf.frame.particles.position.iter().map(eval).collect()
                }
            })
            .collect()
    }

    /// Both passes (and the residuals) for probe `p`, summed over its samples.
    fn probe_sums(
        &self,
        p: usize,
        window: &[Weighted],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> (DensitySums, FluxSums, BalanceSums) {
        let fp = self.probes.footprint();
        let samples = self.probes.samples(p);
        let mut dens = DensitySums::default();
        for s in samples {
            dens.add_scaled(&self.density_sums(s.point, &s.rotation, fp, window), s.weight);
        }
        let mut flux = FluxSums::default();
        if self.needs.fluxes {
            let (u, w) = (dens.velocity(), dens.spin_velocity());
            for s in samples {
                let f = self.flux_sums(s.point, &s.rotation, fp, window, u, w, at_particle);
                flux.add_scaled(&f, s.weight);
            }
        }
        let bal = if self.needs.balance {
            self.probe_balance(p, window)
        } else {
            BalanceSums::default()
        };
        (dens, flux, bal)
    }

    /// The balance residual sums of probe `p`, summed over its samples.
    fn probe_balance(&self, p: usize, window: &[Weighted]) -> BalanceSums {
        let mut bal = BalanceSums::default();
        for s in self.probes.samples(p) {
            bal.add_rotated(&self.balance_sums(s.point, window), &s.rotation, s.weight);
        }
        bal
    }

    /// Calls `f(k, h)` for every entry k of `entries` with non-zero weight h = W(x_k − point).
    #[inline]
    fn for_each_entry(
        &self,
        entries: &ParticleEntries,
        cells: &CellList,
        point: Vec3,
        fp: &Footprint,
        mut f: impl FnMut(usize, f64),
    ) {
        let reach = fp.reach(&self.space);
        let pos = &entries.position;
        let c2 = self.space.support_radius().powi(2);
        let is_point = fp.is_point();
        cells.for_each_in_box(point - reach, point + reach, |k| {
            let x = pos[k] - point;
            let h = if is_point {
                let r2 = x.length_squared();
                if r2 >= c2 {
                    return;
                }
                self.space.value_r2(r2)
            } else {
                fp.point_weight(&self.space, x)
            };
            if h != 0.0 {
                f(k, h);
            }
        });
    }

    /// Pass 1 at one sample point, vectors in the basis `q` (with images when they are on).
    fn density_sums(&self, point: Vec3, q: &Tensor3, fp: &Footprint, window: &[Weighted]) -> DensitySums {
        let mut acc = DensitySums::default();
        for (pf, wk, _) in window {
            if *wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            let (entries, cells) = match &pf.imaged {
                Some((e, c)) => (e, c),
                None => (&pf.plain, &pf.plain_cells),
            };
            let mut d = DensitySums::default();
            self.for_each_entry(entries, cells, point, fp, |k, h| {
                terms::add_density(&mut d, ps, entries, k, h)
            });
            acc.add_scaled(&d, *wk);
        }
        acc.rotate(q);
        acc
    }

    /// Pass 2 at one sample point; `u_loc`, `w_loc` are the probe's mean fields in basis `q`.
    #[allow(clippy::too_many_arguments)]
    fn flux_sums(
        &self,
        point: Vec3,
        q: &Tensor3,
        fp: &Footprint,
        window: &[Weighted],
        u_loc: Vec3,
        w_loc: Vec3,
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> FluxSums {
        let u = rotate_vector_back(q, u_loc);
        let w = rotate_vector_back(q, w_loc);
        let mut acc = FluxSums::default();
        for (k, (pf, wk, _)) in window.iter().enumerate() {
            if *wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            // Cartesian sums for this frame, rotated once at the end.
            let mut f = FluxSums::default();
            // K′ is an energy density: it sees the images, so that E = K + K′ + U holds.
            let (images_need_energy, kinetic_plain) = self.kinetic_needs(pf);
            if let (Some((entries, cells)), true) = (&pf.imaged, images_need_energy) {
                self.for_each_entry(entries, cells, point, fp, |e, h| {
                    let i = entries.source[e] as usize;
                    let mean = at_particle.map_or((u, w), |fields| fields[k][i]);
                    terms::add_image_fluctuation(&mut f, ps, entries, e, h, mean);
                });
            }
            if kinetic_plain.any() {
                self.for_each_entry(&pf.plain, &pf.plain_cells, point, fp, |e, h| {
                    let i = pf.plain.source[e] as usize;
                    let mean = at_particle.map_or((u, w), |fields| fields[k][i]);
                    terms::add_particle_flux(&mut f, ps, i, h, mean, kinetic_plain);
                });
            }
            if self.needs.contact_stress || self.needs.contact_sources {
                self.contact_flux_sums(pf, point, fp, u, w, &mut f);
            }
            if self.needs.walls {
                self.wall_flux_sums(pf, point, fp, u, w, &mut f);
            }
            acc.add_scaled(&f, *wk);
        }
        acc.rotate(q);
        acc
    }

    /// Calls `f(entry, a, d)` for pair-contact entries whose segment a + ρd (a = start − point)
    /// may come within the footprint's reach of `point`.
    #[inline]
    fn for_each_contact(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, mut f: impl FnMut(usize, Vec3, Vec3)) {
        let c2 = self.space.support_radius().powi(2);
        let reach = fp.reach(&self.space) + Vec3::splat(pf.half_length_max);
        let is_point = fp.is_point();
        pf.contact_cells.for_each_in_box(point - reach, point + reach, |e| {
            let k = pf.contact_source[e] as usize;
            let a = pf.contact_start[e] - point;
            let d = pf.branches[k];
            if is_point {
                let dd = d.length_squared();
                let rho = if dd > 0.0 {
                    (-a.dot(d) / dd).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if (a + rho * d).length_squared() >= c2 {
                    return;
                }
            }
            f(e, a, d);
        });
    }

    /// Pair-contact part of pass 2 (Cartesian).
    fn contact_flux_sums(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, u: Vec3, w: Vec3, f: &mut FluxSums) {
        let needs = self.contact_needs();
        self.for_each_contact(pf, point, fp, |e, a, d| {
            let k = pf.contact_source[e] as usize;
            let psi = if needs.stress {
                if fp.is_point() {
                    self.space.segment_weight_unit(a, pf.branch_unit[k], pf.branch_len[k])
                } else {
                    fp.segment_weight(&self.space, a, d)
                }
            } else {
                0.0
            };
            let hsum = if needs.sources {
                fp.point_weight(&self.space, a) + fp.point_weight(&self.space, a + d)
            } else {
                0.0
            };
            terms::add_contact(f, pf, k, needs, psi, hsum, (u, w));
        });
    }

    /// Whether the mirror images carry K′ in frame `pf`, and the kinetic sums the particles
    /// themselves owe (K′ only when there are no images).
    fn kinetic_needs(&self, pf: &PreparedFrame) -> (bool, terms::KineticNeeds) {
        let kinetic = self.needs.kinetic;
        let images = kinetic.fluctuation_energy && pf.imaged.is_some();
        let plain = terms::KineticNeeds {
            fluctuation_energy: kinetic.fluctuation_energy && pf.imaged.is_none(),
            ..kinetic
        };
        (images, plain)
    }

    /// The pair-contact sums the fields need.
    fn contact_needs(&self) -> terms::ContactNeeds {
        terms::ContactNeeds {
            stress: self.needs.contact_stress,
            torques: self.needs.torques,
            sources: self.needs.contact_sources,
        }
    }

    /// Calls `f(contact, a)` for wall-contact entries that may be seen from `point`
    /// (a = r_i − point).
    #[inline]
    fn for_each_wall_contact(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, mut f: impl FnMut(usize, Vec3)) {
        let reach = fp.reach(&self.space) + Vec3::splat(pf.walls.half_length_max);
        let c2 = self.space.support_radius().powi(2);
        let is_point = fp.is_point();
        pf.walls.cells.for_each_in_box(point - reach, point + reach, |e| {
            let a = pf.walls.centre[e] - point;
            if is_point {
                // Distance from the probe to the (clipped) ray or branch.
                let d = pf.walls.segment[e];
                let dd = d.length_squared();
                let rho = if dd > 0.0 {
                    (-a.dot(d) / dd).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if (a + rho * d).length_squared() >= c2 {
                    return;
                }
            }
            f(pf.walls.source[e] as usize, a);
        });
    }

    /// Wall-contact part of pass 2 (Cartesian): T_b, M_b and the wall part of q_E.
    fn wall_flux_sums(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, u: Vec3, w: Vec3, f: &mut FluxSums) {
        self.for_each_wall_contact(pf, point, fp, |k, a| {
            let (psi, d, hc) = self.wall_weights(pf, k, a, fp);
            terms::add_wall(f, pf, k, psi, d, hc, (u, w));
        });
    }

    /// (ψ, d, h_c) of wall contact `k` seen from a = r_i − point: Weinhart's branch to the
    /// contact point with its contact-point weight, or the Zhu–Yu ray along the normal.
    #[inline]
    fn wall_weights(&self, pf: &PreparedFrame, k: usize, a: Vec3, fp: &Footprint) -> (f64, Vec3, f64) {
        let wc = &pf.frame.walls;
        match self.options.boundary.treatment {
            Treatment::Weinhart => {
                let d = wc.point[k] - pf.frame.particles.position[wc.particle[k] as usize];
                let hc = fp.point_weight(&self.space, a + d);
                (fp.segment_weight(&self.space, a, d), d, hc)
            }
            _ => (fp.ray_weight(&self.space, a, wc.normal[k]), wc.normal[k], 0.0),
        }
    }

    /// Balance residuals at one point (Cartesian), from exact kernel derivatives with the
    /// plain kernel (the terms: `terms::add_balance_*`).
    fn balance_sums(&self, point: Vec3, window: &[Weighted]) -> BalanceSums {
        let treatment = self.options.boundary.treatment;
        let mut b = BalanceSums::default();
        let point_fp = Footprint::point();
        for (pf, wk, rk) in window {
            self.for_each_entry(&pf.plain, &pf.plain_cells, point, &point_fp, |e, h| {
                let x = pf.plain.position[e] - point;
                let i = pf.plain.source[e] as usize;
                terms::add_balance_particle(
                    &mut b,
                    &self.space,
                    &pf.frame.particles,
                    i,
                    x,
                    h,
                    (*wk, *rk),
                    self.options.gravity,
                );
            });
            if *wk == 0.0 {
                continue;
            }
            self.for_each_contact(pf, point, &point_fp, |e, a, d| {
                let k = pf.contact_source[e] as usize;
                terms::add_balance_contact(&mut b, &self.space, pf, k, a, d, *wk);
            });
            if treatment == Treatment::None {
                continue;
            }
            self.for_each_wall_contact(pf, point, &point_fp, |k, a| {
                terms::add_balance_wall(&mut b, &self.space, pf, k, a, treatment, *wk);
            });
        }
        b
    }
}
