//! Frame preparation: what a frame needs before it is averaged, built once per frame
//! whatever the number of output times it serves. Entries of the particles (with periodic
//! ghosts, and mirror images for the densities when asked, or the image-extended frame when
//! images enter every field), cell lists over particles,
//! contact midpoints and wall rays, the minimum-image branch vectors d_ij = r_j − r_i with
//! their unit vectors and lengths, contact torques and powers, wall torques and powers; wall
//! contacts missing their point or normal are completed from the configured walls, and a
//! frame lacking what the fields need is refused here, before any averaging.

use super::Averager;
use crate::boundary::image_frame::image_frame;
use crate::boundary::{
    imaged_entries, periodic_shifts, plain_entries, ImageScope, MirrorMode, ParticleEntries, Treatment,
};
use crate::error::CgError;
use crate::field::Field;
use crate::kernel::SpaceKernel;
use crate::neighbor::{CellGrid, CellList};
use crate::probe::ProbeSet;
use crate::species::{add_wall_ends, partial_frame, ContactEnds};
use grainfield_core::{Frame, Vec3};

/// How far (input length units) a wall contact point may lie from the nearest configured wall.
pub const WALL_CONTACT_TOLERANCE: f64 = 0.02;

/// A frame with its cell lists and derived per-contact data, ready for averaging.
#[derive(Clone, Debug)]
pub struct PreparedFrame {
    /// The frame: with `[averaging] species` the partial frame, whose pair contacts from
    /// `ends_from` on are contact ends (`crate::species`).
    pub frame: Frame,
    /// The first contact end among the frame's pair contacts (their number when none).
    pub(super) ends_from: usize,
    /// The particles with their periodic ghosts, binned by centre.
    pub(super) plain: ParticleEntries,
    pub(super) plain_cells: CellList,
    /// Entries with mirror images (densities only), when mirror images are on.
    pub(super) imaged: Option<(ParticleEntries, CellList)>,
    /// Pair contacts: start point r_i (shifted for ghosts) and source contact.
    pub(super) contact_start: Vec<Vec3>,
    pub(super) contact_source: Vec<u32>,
    /// Bins of the contact entries by the midpoint of their segment.
    pub(super) contact_cells: CellList,
    /// Minimum-image branch d_ij = r_j − r_i per contact (empty when no field needs contacts).
    pub(super) branches: Vec<Vec3>,
    /// d_ij/|d_ij| and |d_ij| per contact (d/|d| = 0 for d = 0), computed once per frame.
    pub(super) branch_unit: Vec<Vec3>,
    pub(super) branch_len: Vec<f64>,
    /// Half the longest branch: how far beyond the support a query box must reach.
    pub(super) half_length_max: f64,
    /// (W_ij, W_ji) per contact: from the input, or W_ij = f_ij·v_i + m_ij·ω_i and
    /// W_ji = −f_ij·v_j + m_ji·ω_j when the input has none.
    pub(super) powers: Option<(Vec<f64>, Vec<f64>)>,
    /// (m_ij, m_ji) per contact; empty when the fields need none ([`PreparedFrame::torque_pair`]
    /// then gives the zeros they held when stored, without two vectors per contact).
    pub(super) torques: (Vec<Vec3>, Vec<Vec3>),
    /// Wall contacts as the kernel sees them (empty when no field needs walls).
    pub(super) walls: WallEntries,
    /// m_i^b per wall contact (zero when not needed).
    pub(super) wall_torque: Vec<Vec3>,
    /// W_i^b per wall contact: from the input or f·v_i + m·ω_i (static walls).
    pub(super) wall_power: Vec<f64>,
    /// With images for every field, R g − g per particle of the extended frame (the image
    /// body force per unit mass) and the unopposed wall traction 2 f_t (a force); empty
    /// otherwise.
    pub(super) image_acceleration: Vec<Vec3>,
    pub(super) image_traction: Vec<Vec3>,
}

impl PreparedFrame {
    /// (m_ij, m_ji) of pair contact `k`: zeros when the fields need no torques.
    #[inline]
    pub(super) fn torque_pair(&self, k: usize) -> (Vec3, Vec3) {
        torque_pair(&self.torques, k)
    }

    /// The entries and cell list pass 1 sees: with the mirror images when they are on.
    #[inline]
    pub(super) fn density_entries(&self) -> (&ParticleEntries, &CellList) {
        match &self.imaged {
            Some((e, c)) => (e, c),
            None => (&self.plain, &self.plain_cells),
        }
    }

    /// (R g − g, 2 f_t) of particle `i` of the (possibly image-extended) frame: zero for real
    /// particles.
    #[inline]
    pub(super) fn image_terms(&self, i: usize) -> (Vec3, Vec3) {
        (
            self.image_acceleration.get(i).copied().unwrap_or(Vec3::ZERO),
            self.image_traction.get(i).copied().unwrap_or(Vec3::ZERO),
        )
    }
}

/// Wall contacts as the kernel sees them: one entry per contact and periodic shift.
#[derive(Clone, Debug, Default)]
pub(super) struct WallEntries {
    /// Particle centre (shifted for periodic ghosts).
    pub(super) centre: Vec<Vec3>,
    /// Index of the wall contact in the frame.
    pub(super) source: Vec<u32>,
    /// The ray clipped to the probe domain (Zhu–Yu) or the branch to the contact point
    /// (Weinhart): a point probe farther than the support radius from it sees nothing.
    pub(super) segment: Vec<Vec3>,
    /// Bins by the midpoint of the clipped ray (or of the centre→contact branch).
    pub(super) cells: CellList,
    /// Half the longest segment: how far beyond the support a query box must reach.
    pub(super) half_length_max: f64,
}

/// The grids of a prepared frame's cell lists and the half-lengths its queries reach beyond
/// the support ([`PreparedFrame::grids`]). A part of the frame prepared on the whole frame's
/// grids ([`Averager::prepare_on_grids`]) visits its items in the whole frame's order, so a
/// probe whose items all lie in the part gets the whole frame's sums bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameGrids {
    /// Particles with their periodic ghosts.
    pub plain: CellGrid,
    /// The same with mirror images, when images are on.
    pub imaged: Option<CellGrid>,
    /// Contact segments, binned by midpoint.
    pub contacts: CellGrid,
    /// Half the longest contact branch.
    pub contact_half_length: f64,
    /// Wall rays (or branches), binned by midpoint.
    pub walls: CellGrid,
    /// Half the longest wall segment.
    pub wall_half_length: f64,
}

impl PreparedFrame {
    /// The grids of this frame's cell lists, for preparing a part of it on them.
    pub fn grids(&self) -> FrameGrids {
        FrameGrids {
            plain: self.plain_cells.grid(),
            imaged: self.imaged.as_ref().map(|(_, c)| c.grid()),
            contacts: self.contact_cells.grid(),
            contact_half_length: self.half_length_max,
            walls: self.walls.cells.grid(),
            wall_half_length: self.walls.half_length_max,
        }
    }
}

/// A cell list of `points` with cells of `cell_size`, or on the given grid.
fn cells_on(points: &[Vec3], cell_size: f64, grid: Option<CellGrid>) -> CellList {
    match grid {
        Some(g) => CellList::on_grid(points, g),
        None => CellList::new(points, cell_size),
    }
}

/// A prepared frame of a window with its renormalised time weight w_k and its rate ẇ_k.
pub(super) type Weighted<'a> = (&'a PreparedFrame, f64, f64);

/// The bounding box of every probe's reach: wall rays are clipped to it, since no probe sees
/// a ray beyond it.
pub(super) fn probe_domain(probes: &ProbeSet, space: &SpaceKernel) -> (Vec3, Vec3) {
    let reach = probes.footprint().reach(space);
    let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
    for p in 0..probes.len() {
        for s in probes.samples(p) {
            lo = lo.min(s.point - reach);
            hi = hi.max(s.point + reach);
        }
    }
    (lo, hi)
}

impl Averager {
    /// [`Averager::prepare`].
    pub(super) fn prepare_frame(&self, frame: Frame) -> Result<PreparedFrame, CgError> {
        self.prepare_frame_on(frame, None)
    }

    /// [`Averager::prepare`], with the cell lists on given grids (of the whole frame this
    /// frame is a part of) when `grids` is set.
    pub(super) fn prepare_frame_on(&self, frame: Frame, grids: Option<&FrameGrids>) -> Result<PreparedFrame, CgError> {
        let mut frame = frame;
        self.complete_wall_contacts(&mut frame)?;
        self.check_wall_contacts(&frame)?;
        let c = self.space.support_radius();
        let reach = self.probes.footprint().reach(&self.space).max_element();
        let bopt = &self.options.boundary;
        // A partial average sees the partial frame (docs/method.md §13; images for every
        // field are refused with it in Averager::new).
        let mut ends = None;
        if let Some(species) = &self.options.species {
            let periodic = bopt.periodic_box(&frame);
            let (partial, e) = partial_frame(frame, species, periodic.as_ref())?;
            frame = partial;
            ends = Some(e);
        }
        // With images for every field the frame itself is extended; its plain entries are
        // then the image-extended ones, and no separate density images are built.
        let all_images = bopt.images == ImageScope::All && bopt.mirror != MirrorMode::Off;
        let (mut image_acceleration, mut image_traction) = (Vec::new(), Vec::new());
        if all_images {
            let extended = image_frame(
                &frame,
                &bopt.walls,
                bopt.mirror,
                bopt.image_velocity,
                self.options.gravity,
                reach,
            );
            frame = extended.frame;
            image_acceleration = extended.image_acceleration;
            image_traction = extended.image_traction;
        }
        let periodic = bopt.periodic_box(&frame);
        let mut ends = ends.unwrap_or_else(|| ContactEnds::none(frame.pairs.len()));
        if self.options.fabric_walls && self.needs.contact_fabric {
            add_wall_ends(&mut frame, &mut ends, periodic.as_ref());
        }
        let ps = &frame.particles;
        let pc = &frame.pairs;
        let n = pc.len();

        let plain = plain_entries(&frame, periodic.as_ref(), reach);
        let plain_cells = cells_on(&plain.position, 0.5 * c, grids.map(|g| g.plain));
        let imaged = match bopt.mirror {
            _ if all_images => None,
            MirrorMode::Off => None,
            mode => {
                let e = imaged_entries(&plain, &bopt.walls, mode, bopt.image_velocity, reach);
                let cells = cells_on(&e.position, 0.5 * c, grids.and_then(|g| g.imaged));
                Some((e, cells))
            }
        };

        let needs_contacts = self.needs.contacts();
        // Minimum-image branch vectors d_ij = r_j − r_i across the periodic directions in force.
        let branch = |k: usize| {
            let d = ps.position[pc.j[k] as usize] - ps.position[pc.i[k] as usize];
            periodic.as_ref().map_or(d, |b| b.minimum_image(d))
        };
        let branches: Vec<Vec3> = if needs_contacts {
            (0..n)
                .map(|k| match k.checked_sub(ends.from) {
                    None => branch(k),
                    Some(e) => ends.branch[e],
                })
                .collect()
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
        let half_length_max = grids.map_or(half_length_max, |g| g.contact_half_length.max(half_length_max));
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
        let contact_cells = cells_on(&mids, 0.5 * (c + half_length_max), grids.map(|g| g.contacts));

        let torques = if (self.needs.torques || self.needs.powers) && n > 0 {
            match (&pc.torque_i, &pc.torque_j) {
                (Some(a), Some(b)) => (a.clone(), b.clone()),
                _ if !self.needs.torques && pc.power_i.is_some() && pc.power_j.is_some() => (Vec::new(), Vec::new()),
                _ => {
                    return Err(self.missing(
                        &[
                            Field::M,
                            Field::MC,
                            Field::Mp,
                            Field::QE,
                            Field::Gamma,
                            Field::ResAng,
                            Field::ResEnergy,
                        ],
                        format!("pair contact torques m_ij and m_ji (frame at step {})", frame.step),
                    ))
                }
            }
        } else {
            (Vec::new(), Vec::new())
        };
        let powers = if self.needs.powers {
            Some(match (&pc.power_i, &pc.power_j) {
                (Some(a), Some(b)) => (a.clone(), b.clone()),
                _ => (0..n)
                    .map(|k| {
                        let (i, j) = (pc.i[k] as usize, pc.j[k] as usize);
                        let f = pc.force[k];
                        (
                            f.dot(ps.velocity[i]) + torque_pair(&torques, k).0.dot(ps.spin[i]),
                            -f.dot(ps.velocity[j]) + torque_pair(&torques, k).1.dot(ps.spin[j]),
                        )
                    })
                    .unzip(),
            })
        } else {
            None
        };

        let wc = &frame.walls;
        let nw = wc.len();
        let wall_torque = if self.needs.walls && self.needs.wall_torques && nw > 0 {
            match (&wc.torque, bopt.derive_wall_torque) {
                (Some(t), _) => t.clone(),
                (None, true) => (0..nw)
                    .map(|k| (wc.point[k] - ps.position[wc.particle[k] as usize]).cross(wc.force[k]))
                    .collect(),
                (None, false) => {
                    return Err(self.missing(
                        &[
                            Field::M,
                            Field::MB,
                            Field::TorqueDensity,
                            Field::QE,
                            Field::ResAng,
                            Field::ResEnergy,
                        ],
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
            self.wall_entries(&frame, periodic.as_ref(), reach, grids)
        } else {
            WallEntries::default()
        };

        Ok(PreparedFrame {
            ends_from: ends.from,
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
            image_acceleration,
            image_traction,
        })
    }

    /// Each wall contact of the real frame must touch one of the configured walls, if any are
    /// configured (checked before images are added: an image contact may lie beyond a wall's
    /// finite extent).
    fn check_wall_contacts(&self, frame: &Frame) -> Result<(), CgError> {
        let walls = &self.options.boundary.walls;
        if walls.is_empty() {
            return Ok(());
        }
        let wc = &frame.walls;
        for k in 0..wc.len() {
            let c = wc.point[k];
            let gap = walls
                .iter()
                .map(|w| w.signed_distance(c).abs())
                .fold(f64::INFINITY, f64::min);
            if gap > WALL_CONTACT_TOLERANCE {
                return Err(CgError::Frames(format!(
                    "wall contact of particle {} at step {} (contact point {:?}) lies on no configured wall; the nearest is {gap:.3} away",
                    frame.particles.id[wc.particle[k] as usize],
                    frame.step,
                    c.to_array()
                )));
            }
        }
        Ok(())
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
    fn wall_entries(
        &self,
        frame: &Frame,
        periodic: Option<&grainfield_core::SimBox>,
        reach: f64,
        grids: Option<&FrameGrids>,
    ) -> WallEntries {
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
        if let Some(g) = grids {
            e.half_length_max = e.half_length_max.max(g.wall_half_length);
        }
        let size = 0.5 * (self.space.support_radius() + e.half_length_max).max(1e-9);
        e.cells = cells_on(&mids, size, grids.map(|g| g.walls));
        e
    }

    /// [`Averager::particle_density`].
    pub(super) fn frame_particle_density(&self, frame: &Frame) -> Result<f64, CgError> {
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

    /// ρ_p for φ = ρ/ρ_p: the configured one, or the one all particles of `frame` share;
    /// `None` for mixed material densities, where φ = Σ h V_i takes each particle's own
    /// volume (polydisperse media, docs/method.md §13).
    pub(super) fn solid_density(&self, frame: &Frame) -> Result<Option<f64>, CgError> {
        match self.frame_particle_density(frame) {
            Ok(rho_p) => Ok(Some(rho_p)),
            Err(_) if !frame.particles.is_empty() => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The error for a frame that lacks what the first of `fields` among the requested ones
    /// needs (`needs` says what).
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
}

/// (m_ij, m_ji) of pair contact `k` from `torques`, zeros when they are not kept.
#[inline]
fn torque_pair(torques: &(Vec<Vec3>, Vec<Vec3>), k: usize) -> (Vec3, Vec3) {
    match (torques.0.get(k), torques.1.get(k)) {
        (Some(a), Some(b)) => (*a, *b),
        _ => (Vec3::ZERO, Vec3::ZERO),
    }
}
