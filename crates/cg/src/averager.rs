//! The averager: kernels, probes and a field list configure it; frames stream through it; a
//! [`FieldTable`] comes out (METHOD.md §3, §7).
//!
//! For each output time t the frames in the window get their renormalised weights w_k
//! ([`crate::time`]). Each probe then makes two passes over those frames:
//! 1. densities ρ, ρu, ρι, ρι·ω, ρE, ρU, ρη, giving u and ω;
//! 2. fluctuations v′ = v_i − u, ω′ = ω_i − ω (at the probe, or with
//!    [`Fluctuation::AtParticle`] against u and ω evaluated at each particle's position) and
//!    the contact sums T_c, M_c, M′, q_E, Γ.
//!
//! Probes are independent, so the parallel path (rayon over probes) runs exactly the same
//! arithmetic in the same order per probe as the serial path: the two agree bit for bit.

use crate::error::CgError;
use crate::field::sums::{add_outer, field_values, DensitySums, FluxSums};
use crate::field::{Field, FieldTable};
use crate::kernel::{SpaceKernel, TimeKernel};
use crate::neighbor::CellList;
use crate::probe::footprint::Footprint;
use crate::probe::{ProbeSet, IDENTITY};
use crate::time::{window_weights, FrameWindow, WindowError};
use grainfield_core::math::{rotate_vector, rotate_vector_back, Tensor3};
use grainfield_core::{Frame, Vec3};
use rayon::prelude::*;

/// Against which mean velocity fluctuations are taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fluctuation {
    /// v′ = v_i − u(r, t), the field at the probe point (Zhu & Yu; default).
    #[default]
    AtProbe,
    /// v′ = v_i − u(r_i, t), the field at the particle (Artoni & Richard 2015).
    AtParticle,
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
}

impl Default for AveragerOptions {
    fn default() -> Self {
        AveragerOptions {
            fields: vec![Field::Rho, Field::U, Field::T],
            fluctuation: Fluctuation::AtProbe,
            particle_density: None,
            parallel: true,
        }
    }
}

/// What the requested fields need computed.
#[derive(Clone, Copy, Debug, Default)]
struct Needs {
    /// Pass 2 at all.
    fluxes: bool,
    /// Pair contact sums with ψ (T_c, M_c, q_E).
    contact_stress: bool,
    /// Pair torques (M_c, M′, q_E).
    torques: bool,
    /// Pair point weights h_i + h_j (M′, Γ).
    contact_sources: bool,
    /// Contact powers (q_E, Γ).
    powers: bool,
}

impl Needs {
    fn of(fields: &[Field]) -> Self {
        let mut n = Needs::default();
        for f in fields {
            match f {
                Field::Kf | Field::T | Field::TKin | Field::M | Field::MKin => n.fluxes = true,
                Field::TC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                }
                Field::MC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    n.torques = true;
                }
                Field::Mp => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.torques = true;
                }
                Field::QE => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    n.torques = true;
                    n.powers = true;
                }
                Field::Gamma => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.powers = true;
                    n.torques = true;
                }
                _ => {}
            }
        }
        if fields.contains(&Field::T) {
            n.contact_stress = true;
        }
        if fields.contains(&Field::M) {
            n.contact_stress = true;
            n.torques = true;
        }
        n
    }
}

/// A frame with its cell lists and derived per-contact data, ready for averaging.
#[derive(Clone, Debug)]
pub struct PreparedFrame {
    /// The frame.
    pub frame: Frame,
    particle_cells: CellList,
    contact_cells: CellList,
    branches: Vec<Vec3>,
    half_length_max: f64,
    /// (W_ij, W_ji) per contact: from the input, or W_ij = f_ij·v_i + m_ij·ω_i and
    /// W_ji = −f_ij·v_j + m_ji·ω_j when the input has none.
    powers: Option<(Vec<f64>, Vec<f64>)>,
    /// (m_ij, m_ji) per contact, zero vectors when the fields need none.
    torques: (Vec<Vec3>, Vec<Vec3>),
}

/// The Zhu–Yu averager.
#[derive(Clone, Debug)]
pub struct Averager {
    space: SpaceKernel,
    time: TimeKernel,
    probes: ProbeSet,
    options: AveragerOptions,
    needs: Needs,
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

impl Averager {
    /// An averager of the given kernels over the given probes.
    pub fn new(space: SpaceKernel, time: TimeKernel, probes: ProbeSet, options: AveragerOptions) -> Result<Self, CgError> {
        if options.fields.is_empty() {
            return Err(CgError::Probes("no fields requested".into()));
        }
        if let Some(rho_p) = options.particle_density {
            if !(rho_p.is_finite() && rho_p > 0.0) {
                return Err(CgError::Probes(format!("particle density must be positive, got {rho_p}")));
            }
        }
        let needs = Needs::of(&options.fields);
        Ok(Averager { space, time, probes, options, needs })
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

    /// Builds cell lists and derived contact data of a frame; checks that the frame has what
    /// the fields need.
    pub fn prepare(&self, frame: Frame) -> Result<PreparedFrame, CgError> {
        let c = self.space.support_radius();
        let ps = &frame.particles;
        let pc = &frame.pairs;
        let needs_contacts = self.needs.contact_stress || self.needs.contact_sources;
        let (branches, mids): (Vec<Vec3>, Vec<Vec3>) = if needs_contacts {
            (0..pc.len())
                .map(|k| {
                    let d = frame.branch(k);
                    (d, ps.position[pc.i[k] as usize] + 0.5 * d)
                })
                .unzip()
        } else {
            (Vec::new(), Vec::new())
        };
        let half_length_max = branches.iter().map(|d| 0.5 * d.length()).fold(0.0, f64::max);
        let field_needing = |pred: fn(&Field) -> bool| {
            self.options.fields.iter().find(|f| pred(f)).map(|f| f.name().to_string()).unwrap_or_default()
        };
        let n = pc.len();
        let torques = if self.needs.torques && n > 0 {
            match (&pc.torque_i, &pc.torque_j) {
                (Some(a), Some(b)) => (a.clone(), b.clone()),
                _ => {
                    return Err(CgError::MissingData {
                        field: field_needing(|f| matches!(f, Field::M | Field::MC | Field::Mp | Field::QE | Field::Gamma)),
                        needs: format!("pair contact torques m_ij and m_ji (frame at step {})", frame.step),
                    })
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
        let particle_cells = CellList::new(&ps.position, 0.5 * c);
        let contact_cells = CellList::new(&mids, 0.5 * (c + half_length_max));
        Ok(PreparedFrame { frame, particle_cells, contact_cells, branches, half_length_max, powers, torques })
    }

    /// The material density ρ_p used for φ.
    pub fn particle_density(&self, frame: &Frame) -> Result<f64, CgError> {
        if let Some(r) = self.options.particle_density {
            return Ok(r);
        }
        let ps = &frame.particles;
        let dens = |i: usize| ps.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * ps.radius[i].powi(3));
        if ps.is_empty() {
            return Err(CgError::Frames("cannot infer the particle density from an empty frame".into()));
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
        let mut order: Vec<&PreparedFrame> = frames.to_vec();
        order.sort_by(|a, b| a.frame.time.total_cmp(&b.frame.time));
        let times: Vec<f64> = order.iter().map(|f| f.frame.time).collect();
        let weights = window_weights(&self.time, t, &times)?;
        let window: Vec<(&PreparedFrame, f64)> =
            order.iter().zip(&weights).filter(|(_, w)| **w > 0.0).map(|(f, w)| (*f, *w)).collect();
        let rho_p = self.particle_density(&window[0].0.frame)?;
        let at_particle = match self.options.fluctuation {
            Fluctuation::AtParticle if self.needs.fluxes => Some(self.fields_at_particles(&window)),
            _ => None,
        };
        let n = self.probes.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let one = |p: usize| {
            let (d, f) = self.probe_sums(p, &window, at_particle.as_deref());
            let mut row = Vec::new();
            for field in &self.options.fields {
                field_values(*field, &d, &f, rho_p, &mut row);
            }
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if k % 256 == 0 || k == n {
                progress(k);
            }
            row
        };
        Ok(if self.options.parallel { (0..n).into_par_iter().map(one).collect() } else { (0..n).map(one).collect() })
    }

    /// Streams `source` through the averager for every output time in `times` (sorted
    /// ascending here) and returns the table. Only the frames inside the current window are
    /// held in memory.
    pub fn run<E>(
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
            let mut prepare = |f: Frame| self.prepare(f);
            window
                .advance(t, half, &mut source, &mut prepare, |p| p.frame.time)
                .map_err(|e| match e {
                    WindowError::Source(e) => RunError::Source(e),
                    WindowError::Order(e) => RunError::Average(e),
                })?;
            let frames: Vec<&PreparedFrame> = window.frames().collect();
            progress(Progress::Time { index: ti, total: times.len(), frames: frames.len() });
            let n = self.probes.len();
            let values = self
                .average_window(&frames, t, &|done| progress(Progress::Probes { done, total: n }))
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
    fn fields_at_particles(&self, window: &[(&PreparedFrame, f64)]) -> Vec<Vec<(Vec3, Vec3)>> {
        let point = Footprint::point();
        window
            .iter()
            .map(|(pf, _)| {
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

    /// Both passes for probe `p`, summed over its samples.
    fn probe_sums(
        &self,
        p: usize,
        window: &[(&PreparedFrame, f64)],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> (DensitySums, FluxSums) {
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
                add_flux(&mut flux, &f, s.weight);
            }
        }
        (dens, flux)
    }

    /// Calls `f(i, h)` for every particle of `pf` with non-zero weight h = W(r_i − point).
    #[inline]
    fn for_each_particle(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, mut f: impl FnMut(usize, f64)) {
        let reach = fp.reach(&self.space);
        let pos = &pf.frame.particles.position;
        let c2 = self.space.support_radius().powi(2);
        let is_point = fp.is_point();
        pf.particle_cells.for_each_in_box(point - reach, point + reach, |i| {
            let x = pos[i] - point;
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
                f(i, h);
            }
        });
    }

    /// Pass 1 at one sample point, vectors in the basis `q`.
    fn density_sums(&self, point: Vec3, q: &Tensor3, fp: &Footprint, window: &[(&PreparedFrame, f64)]) -> DensitySums {
        let mut acc = DensitySums::default();
        for (pf, wk) in window {
            let ps = &pf.frame.particles;
            let mut d = DensitySums::default();
            self.for_each_particle(pf, point, fp, |i, h| {
                let m = ps.mass[i];
                let inertia = ps.inertia[i];
                let eps = ps.intrinsic_energy.as_ref().map_or(0.0, |e| e[i]);
                d.mass += h * m;
                d.momentum += (h * m) * ps.velocity[i];
                d.inertia += h * inertia;
                d.spin += (h * inertia) * ps.spin[i];
                d.energy += h * (eps + ps.kinetic_energy(i));
                d.intrinsic += h * eps;
                if let Some(hs) = &ps.heat_source {
                    d.heat += h * hs[i];
                }
            });
            acc.add_scaled(&d, *wk);
        }
        acc.momentum = rotate_vector(q, acc.momentum);
        acc.spin = rotate_vector(q, acc.spin);
        acc
    }

    /// Pass 2 at one sample point; `u_loc`, `w_loc` are the probe's mean fields in basis `q`.
    #[allow(clippy::too_many_arguments)]
    fn flux_sums(
        &self,
        point: Vec3,
        q: &Tensor3,
        fp: &Footprint,
        window: &[(&PreparedFrame, f64)],
        u_loc: Vec3,
        w_loc: Vec3,
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> FluxSums {
        let u = rotate_vector_back(q, u_loc);
        let w = rotate_vector_back(q, w_loc);
        let mut acc = FluxSums::default();
        for (k, (pf, wk)) in window.iter().enumerate() {
            let ps = &pf.frame.particles;
            // Cartesian sums for this frame, rotated once at the end.
            let mut f = FluxSums::default();
            self.for_each_particle(pf, point, fp, |i, h| {
                let (ui, wi) = match at_particle {
                    Some(fields) => fields[k][i],
                    None => (u, w),
                };
                let m = ps.mass[i];
                let inertia = ps.inertia[i];
                let vf = ps.velocity[i] - ui;
                let wf = ps.spin[i] - wi;
                let l = inertia * ps.spin[i];
                f.fluctuation_energy += h * (m * vf.length_squared() + inertia * wf.length_squared());
                add_outer(&mut f.stress_kinetic, -h * m, vf, vf);
                add_outer(&mut f.couple_kinetic, -h, vf, l);
                let eps = ps.intrinsic_energy.as_ref().map_or(0.0, |e| e[i]);
                f.energy_flux_kinetic -= h * (0.5 * m * vf.length_squared() + 0.5 * l.dot(wf - wi) + eps) * vf;
            });
            if self.needs.contact_stress || self.needs.contact_sources {
                self.contact_flux_sums(pf, point, fp, u, w, &mut f);
            }
            add_flux(&mut acc, &f, *wk);
        }
        rotate_flux(q, &mut acc);
        acc
    }

    /// Pair-contact part of pass 2 (Cartesian).
    fn contact_flux_sums(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, u: Vec3, w: Vec3, f: &mut FluxSums) {
        let ps = &pf.frame.particles;
        let pc = &pf.frame.pairs;
        let c = self.space.support_radius();
        let c2 = c * c;
        let reach = fp.reach(&self.space) + Vec3::splat(pf.half_length_max);
        let is_point = fp.is_point();
        let needs = self.needs;
        pf.contact_cells.for_each_in_box(point - reach, point + reach, |k| {
            let i = pc.i[k] as usize;
            let a = ps.position[i] - point;
            let d = pf.branches[k];
            if is_point {
                // Distance from the probe to the segment a + ρd, ρ ∈ [0, 1].
                let dd = d.length_squared();
                let rho = if dd > 0.0 { (-a.dot(d) / dd).clamp(0.0, 1.0) } else { 0.0 };
                if (a + rho * d).length_squared() >= c2 {
                    return;
                }
            }
            let force = pc.force[k];
            let (mi, mj) = (pf.torques.0[k], pf.torques.1[k]);
            if needs.contact_stress {
                let psi = fp.segment_weight(&self.space, a, d);
                if psi != 0.0 {
                    add_outer(&mut f.stress_contact, psi, d, force);
                    if needs.torques {
                        add_outer(&mut f.couple_contact, 0.5 * psi, d, mi - mj);
                    }
                    if let Some((wi, wj)) = &pf.powers {
                        let (qi, qj) = heat_pair(pc, k);
                        let s = 0.5 * (wi[k] - wj[k] + qi - qj) - force.dot(u) - 0.5 * (mi - mj).dot(w);
                        f.energy_flux_contact += (psi * s) * d;
                    }
                }
            }
            if needs.contact_sources {
                let j = pc.j[k] as usize;
                let hi = fp.point_weight(&self.space, a);
                let hj = fp.point_weight(&self.space, ps.position[j] - point);
                let hsum = hi + hj;
                if hsum != 0.0 {
                    f.spin_supply += (0.5 * hsum) * (mi + mj);
                    if let Some((wi, wj)) = &pf.powers {
                        let (qi, qj) = heat_pair(pc, k);
                        f.energy_source += 0.5 * hsum * (wi[k] + wj[k] + qi + qj);
                    }
                }
            }
        });
    }
}

#[inline]
fn heat_pair(pc: &grainfield_core::PairContacts, k: usize) -> (f64, f64) {
    (pc.heat_i.as_ref().map_or(0.0, |h| h[k]), pc.heat_j.as_ref().map_or(0.0, |h| h[k]))
}

fn add_flux(acc: &mut FluxSums, f: &FluxSums, w: f64) {
    acc.fluctuation_energy += w * f.fluctuation_energy;
    for (a, b) in [
        (&mut acc.stress_kinetic, &f.stress_kinetic),
        (&mut acc.stress_contact, &f.stress_contact),
        (&mut acc.couple_kinetic, &f.couple_kinetic),
        (&mut acc.couple_contact, &f.couple_contact),
    ] {
        for k in 0..3 {
            for l in 0..3 {
                a[k][l] += w * b[k][l];
            }
        }
    }
    acc.spin_supply += w * f.spin_supply;
    acc.energy_flux_kinetic += w * f.energy_flux_kinetic;
    acc.energy_flux_contact += w * f.energy_flux_contact;
    acc.energy_source += w * f.energy_source;
}

fn rotate_flux(q: &Tensor3, f: &mut FluxSums) {
    if *q == IDENTITY {
        return;
    }
    use grainfield_core::math::rotate_tensor;
    f.stress_kinetic = rotate_tensor(q, &f.stress_kinetic);
    f.stress_contact = rotate_tensor(q, &f.stress_contact);
    f.couple_kinetic = rotate_tensor(q, &f.couple_kinetic);
    f.couple_contact = rotate_tensor(q, &f.couple_contact);
    f.spin_supply = rotate_vector(q, f.spin_supply);
    f.energy_flux_kinetic = rotate_vector(q, f.energy_flux_kinetic);
    f.energy_flux_contact = rotate_vector(q, f.energy_flux_contact);
}
