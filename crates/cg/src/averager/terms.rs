//! What one particle, contact or wall contact adds to one sample's sums, given its kernel
//! weights, and the weights of a wall contact. Both traversals (probe-major in `gather.rs`,
//! item-major in `scatter.rs`) call these, so the physics of docs/method.md §3 is written once.
//!
//! Every contribution is linear in its weights (h, ψ, h_i + h_j, h_c): the item-major
//! traversal folds the frame's time weight w_k into them, the probe-major one scales each
//! frame's sums by w_k afterwards. Vectors are Cartesian; `u`, `w` are the sample's mean
//! velocity and spin (or, for fluctuations at the particle, the fields at the particle).
//! Pass-2 terms write through [`FluxTarget`]: a whole `FluxSums` (probe-major) or one slot of
//! the item-major traversal's per-sum arrays (`field/slots.rs`), the same arithmetic.

use super::needs::{ContactNeeds, KineticNeeds};
use super::prepare::PreparedFrame;
use crate::boundary::{ParticleEntries, Treatment};
use crate::field::derived::DerivedSums;
use crate::field::slots::{DensityLayout, DensityTarget, FluxTarget};
use crate::field::sums::{add_outer, BalanceSums};
use crate::kernel::SpaceKernel;
use crate::probe::footprint::Footprint;
use grainfield_core::{Particles, Tensor3, Vec3};

/// Pass 1: entry `e` (a particle or a mirror image) with weight `h`: the sums `layout` names.
#[inline]
pub(super) fn add_density(
    d: &mut impl DensityTarget,
    ps: &Particles,
    entries: &ParticleEntries,
    e: usize,
    h: f64,
    layout: DensityLayout,
) {
    let i = entries.source[e] as usize;
    let (v, w) = (entries.velocity[e], entries.spin[e]);
    let m = ps.mass[i];
    let inertia = ps.inertia[i];
    let eps = ps.intrinsic_energy.as_ref().map_or(0.0, |e| e[i]);
    if layout.mass {
        *d.mass() += h * m;
    }
    if layout.momentum {
        *d.momentum() += (h * m) * v;
    }
    if layout.inertia {
        *d.inertia() += h * inertia;
    }
    if layout.spin {
        *d.spin() += (h * inertia) * w;
    }
    if layout.energy {
        *d.energy() += h * (eps + 0.5 * (m * v.length_squared() + inertia * w.length_squared()));
    }
    if layout.intrinsic {
        *d.intrinsic() += h * eps;
    }
    if layout.number {
        *d.number() += h;
    }
    if layout.volume {
        *d.volume() += h * (4.0 / 3.0 * std::f64::consts::PI) * ps.radius[i].powi(3);
    }
    if let (true, Some(hs)) = (layout.heat, &ps.heat_source) {
        *d.heat() += h * hs[i];
    }
}

/// Pass 2, the energy-like sums of a mirror image entry `e` that `needs` asks for: K′ (an
/// energy density, it sees the images, so that E = K + K′ + U holds) and the translational
/// and rotational parts of the granular temperatures (the same entries, docs/method.md §13).
#[inline]
pub(super) fn add_image_fluctuation(
    f: &mut impl FluxTarget,
    ps: &Particles,
    entries: &ParticleEntries,
    e: usize,
    h: f64,
    (u, w): (Vec3, Vec3),
    needs: KineticNeeds,
) {
    let i = entries.source[e] as usize;
    let vf = entries.velocity[e] - u;
    let wf = entries.spin[e] - w;
    if needs.fluctuation_energy {
        *f.fluctuation_energy() += h * (ps.mass[i] * vf.length_squared() + ps.inertia[i] * wf.length_squared());
    }
    if needs.velocity_fluctuation {
        *f.velocity_fluctuation() += h * ps.mass[i] * vf.length_squared();
    }
    if needs.spin_fluctuation {
        *f.spin_fluctuation() += h * ps.inertia[i] * wf.length_squared();
    }
}

/// Pass 2, particle `i` with weight `h`: those of K′ (when the images do not carry it), T_kin,
/// M_kin and the kinetic part of q_E that `needs` asks for.
#[inline]
pub(super) fn add_particle_flux(
    f: &mut impl FluxTarget,
    ps: &Particles,
    i: usize,
    h: f64,
    (u, w): (Vec3, Vec3),
    needs: KineticNeeds,
) {
    let m = ps.mass[i];
    let inertia = ps.inertia[i];
    let vf = ps.velocity[i] - u;
    let wf = ps.spin[i] - w;
    let l = inertia * ps.spin[i];
    if needs.fluctuation_energy {
        *f.fluctuation_energy() += h * (m * vf.length_squared() + inertia * wf.length_squared());
    }
    if needs.stress {
        add_outer(f.stress_kinetic(), -h * m, vf, vf);
    }
    if needs.velocity_fluctuation {
        *f.velocity_fluctuation() += h * m * vf.length_squared();
    }
    if needs.spin_fluctuation {
        *f.spin_fluctuation() += h * inertia * wf.length_squared();
    }
    if needs.couple {
        add_outer(f.couple_kinetic(), -h, vf, l);
    }
    if needs.energy_flux {
        let eps = ps.intrinsic_energy.as_ref().map_or(0.0, |e| e[i]);
        *f.energy_flux_kinetic() -= h * (0.5 * m * vf.length_squared() + 0.5 * l.dot(wf - w) + eps) * vf;
    }
}

/// Pass 2, pair contact `k` with segment weight `psi` (T_c, M_c, q_E) and end-point weight sum
/// `hsum` = h_i + h_j (M′, Γ). `u`, `w` are the sample's mean fields.
#[inline(always)]
pub(super) fn add_contact(
    f: &mut impl FluxTarget,
    pf: &PreparedFrame,
    k: usize,
    needs: ContactNeeds,
    psi: f64,
    hsum: f64,
    (u, w): (Vec3, Vec3),
) {
    let pc = &pf.frame.pairs;
    let d = pf.branches[k];
    let force = pc.force[k];
    let (mi, mj) = pf.torque_pair(k);
    if psi != 0.0 {
        add_outer(f.stress_contact(), psi, d, force);
        if needs.torques {
            add_outer(f.couple_contact(), 0.5 * psi, d, mi - mj);
        }
        let n = pf.branch_unit[k];
        if needs.fabric {
            // A contact end (species.rs) is half a contact: one particle's end of it.
            let psi = if k < pf.ends_from { psi } else { 0.5 * psi };
            add_outer(f.fabric(), psi, n, n);
            *f.contact_number() += psi;
        }
        if needs.normal {
            add_outer(f.stress_contact_normal(), psi * force.dot(n), d, n);
        }
        if let Some((wi, wj)) = &pf.powers {
            let (qi, qj) = heat_pair(pc, k);
            let s = 0.5 * (wi[k] - wj[k] + qi - qj) - force.dot(u) - 0.5 * (mi - mj).dot(w);
            *f.energy_flux_contact() += (psi * s) * d;
        }
    }
    if hsum != 0.0 {
        *f.spin_supply() += (0.5 * hsum) * (mi + mj);
        if let Some((wi, wj)) = &pf.powers {
            let (qi, qj) = heat_pair(pc, k);
            *f.energy_source() += 0.5 * hsum * (wi[k] + wj[k] + qi + qj);
        }
    }
}

/// d ⊗ f of pair contact `k` (branch d_ij, force f_ij), for [`add_dyad`]: a contact that adds
/// to T_c alone adds ψ (d ⊗ f) at every sample (the same sum as [`add_contact`] up to
/// rounding: (ψ d_a) f_b there, ψ (d_a f_b) here).
#[inline]
pub(super) fn contact_dyad(pf: &PreparedFrame, k: usize) -> Tensor3 {
    let (d, f) = (pf.branches[k], pf.frame.pairs.force[k]);
    [0, 1, 2].map(|a| [d[a] * f.x, d[a] * f.y, d[a] * f.z])
}

/// acc += w g, componentwise.
#[inline(always)]
pub(super) fn add_dyad(acc: &mut Tensor3, w: f64, g: &Tensor3) {
    for (row, g) in acc.iter_mut().zip(g) {
        for (a, g) in row.iter_mut().zip(g) {
            *a += w * g;
        }
    }
}

/// Pass 2, wall contact `k` seen along `d` (the unit normal for Zhu–Yu rays, the branch to
/// the contact point for Weinhart) with line weight `psi`, and Weinhart's contact-point
/// weight `hc` (0 for Zhu–Yu): T_b, M_b, the wall part of q_E, t and its torque density.
#[inline]
pub(super) fn add_wall(
    f: &mut impl FluxTarget,
    pf: &PreparedFrame,
    k: usize,
    psi: f64,
    d: Vec3,
    hc: f64,
    (u, w): (Vec3, Vec3),
) {
    let wc = &pf.frame.walls;
    let force = wc.force[k];
    let torque = pf.wall_torque[k];
    if hc != 0.0 {
        *f.force_density() += hc * force;
        *f.torque_density() += hc * torque;
    }
    if psi != 0.0 {
        let heat = wc.heat.as_ref().map_or(0.0, |h| h[k]);
        add_outer(f.stress_boundary(), psi, d, force);
        add_outer(f.couple_boundary(), psi, d, torque);
        let s = pf.wall_power[k] + heat - force.dot(u) - torque.dot(w);
        *f.energy_flux_boundary() += (psi * s) * d;
    }
}

/// (ψ, d, h_c) of wall contact `k` seen from a = r_i − point through the footprint `fp`:
/// Weinhart's branch to the contact point with its contact-point weight, or the Zhu–Yu ray
/// along the normal (h_c = 0).
#[inline]
pub(super) fn wall_weights(
    space: &SpaceKernel,
    treatment: Treatment,
    fp: &Footprint,
    pf: &PreparedFrame,
    k: usize,
    a: Vec3,
) -> (f64, Vec3, f64) {
    let wc = &pf.frame.walls;
    match treatment {
        Treatment::Weinhart => {
            let d = wc.point[k] - pf.frame.particles.position[wc.particle[k] as usize];
            let hc = fp.point_weight(space, a + d);
            (fp.segment_weight(space, a, d), d, hc)
        }
        _ => (fp.ray_weight(space, a, wc.normal[k]), wc.normal[k], 0.0),
    }
}

/// Gradient pass (docs/method.md §13), density entry `e` (a particle, periodic copy or mirror
/// image) at x = x_e − r with (h, ∇φ) = `kernel.value_and_gradient(x)` and time weight `wk`:
/// ∇_r h = −∇φ(x), so ∂ρ += −w m ∇φ, ∂(ρu) += −w m ∇φ⊗v_e, and Σ h m d for the mean diameter.
#[inline]
pub(super) fn add_gradient(
    g: &mut DerivedSums,
    ps: &Particles,
    entries: &ParticleEntries,
    e: usize,
    (h, grad): (f64, Vec3),
    wk: f64,
) {
    let i = entries.source[e] as usize;
    let m = ps.mass[i];
    g.density_gradient -= (wk * m) * grad;
    add_outer(&mut g.momentum_gradient, -wk * m, grad, entries.velocity[e]);
    g.diameter += wk * h * m * 2.0 * ps.radius[i];
}

/// Balance residuals, particle `i` at x = r_i − r with h = φ(x), frame weight and rate
/// (w_k, ẇ_k): with ∇_r φ = −∇φ(x), the ∂_t terms from the weight rates, ∇·(ρu),
/// ∇·(Σ h m v⊗v), ∇·(Σ h v⊗Iω), −ρg and, for an image with `(g, (a, t))` = (gravity,
/// (R g − g, 2 f_t)), the image body force −h m a (summed on its own as `b_image`) and the
/// unopposed wall traction −h t (`t_image`). Energy likewise with
/// E_i = ε_i + ½(m v·v + I ω·ω): ∂_t(Σ h E_i) + ∇·(Σ h E_i v_i) − Σ h (m (g + a)·v_i + H_i).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn add_balance_particle(
    b: &mut BalanceSums,
    kernel: &SpaceKernel,
    ps: &Particles,
    i: usize,
    x: Vec3,
    h: f64,
    (wk, rk): (f64, f64),
    (g, (image_acceleration, image_traction)): (Vec3, (Vec3, Vec3)),
) {
    let (m, v, inertia, s) = (ps.mass[i], ps.velocity[i], ps.inertia[i], ps.spin[i]);
    let vg = v.dot(kernel.gradient(x));
    b.mass += rk * h * m - wk * m * vg;
    b.momentum += (rk * h * m) * v - (wk * m * vg) * v - (wk * h * m) * g;
    let eps = ps.intrinsic_energy.as_ref().map_or(0.0, |e| e[i]);
    let heat = ps.heat_source.as_ref().map_or(0.0, |e| e[i]);
    let energy = eps + 0.5 * (m * v.length_squared() + inertia * s.length_squared());
    b.energy += rk * h * energy - wk * vg * energy - wk * h * (m * g.dot(v) + heat);
    if image_acceleration != Vec3::ZERO {
        let body = (wk * h * m) * image_acceleration;
        b.momentum -= body;
        b.image_force += body;
        b.energy -= body.dot(v);
    }
    if image_traction != Vec3::ZERO {
        let t = (wk * h) * image_traction;
        b.momentum -= t;
        b.image_traction += t;
        b.energy -= t.dot(v);
    }
    b.angular += (rk * h * inertia) * s - (wk * vg * inertia) * s;
}

/// Balance residuals, pair contact `k` with segment a + ρd (a = r_i − r): −∇·T_c =
/// (d·∇_aψ) f = (φ(r_j − r) − φ(r_i − r)) f; likewise for M_c; −M′. Energy (when the frame
/// has powers): −∇·(ψ d ½(W_ij − W_ji + Q_ij − Q_ji)) − Γ, the u- and ω-free remainder of
/// −∇·(T_c·u + M_c·ω + q_E,c) (docs/method.md §9).
#[inline]
pub(super) fn add_balance_contact(
    b: &mut BalanceSums,
    kernel: &SpaceKernel,
    pf: &PreparedFrame,
    k: usize,
    a: Vec3,
    d: Vec3,
    wk: f64,
) {
    let dpsi = kernel.segment_weight_gradient(a, d).dot(d);
    let force = pf.frame.pairs.force[k];
    b.momentum += (wk * dpsi) * force;
    let (mi, mj) = pf.torque_pair(k);
    let (hi, hj) = (kernel.value(a), kernel.value(a + d));
    if k >= pf.ends_from {
        // A contact end's force acts at the contact point: the interspecies force density β
        // of the partial momentum balance (docs/method.md §13).
        b.momentum -= (wk * hj) * force;
    }
    b.angular += (wk * 0.5 * dpsi) * (mi - mj) - (wk * 0.5 * (hi + hj)) * (mi + mj);
    if let Some((wi, wj)) = &pf.powers {
        let (qi, qj) = heat_pair(&pf.frame.pairs, k);
        b.energy += wk * (0.5 * dpsi * (wi[k] - wj[k] + qi - qj) - 0.5 * (hi + hj) * (wi[k] + wj[k] + qi + qj));
    }
}

/// Balance residuals, wall contact `k` seen from a = r_i − r: −∇·T_b along the Zhu–Yu ray, or
/// Weinhart's branch minus its contact-point force density t; energy likewise with the wall's
/// power W_i^b + Q_i^b in place of the force.
#[inline]
pub(super) fn add_balance_wall(
    b: &mut BalanceSums,
    kernel: &SpaceKernel,
    pf: &PreparedFrame,
    k: usize,
    a: Vec3,
    treatment: Treatment,
    wk: f64,
) {
    let wc = &pf.frame.walls;
    let (force, torque) = (wc.force[k], pf.wall_torque[k]);
    let power = pf.wall_power[k] + wc.heat.as_ref().map_or(0.0, |h| h[k]);
    match treatment {
        Treatment::Weinhart => {
            let d = wc.point[k] - pf.frame.particles.position[wc.particle[k] as usize];
            let dpsi = kernel.segment_weight_gradient(a, d).dot(d);
            let hc = kernel.value(a + d);
            b.momentum += (wk * dpsi) * force - (wk * hc) * force;
            b.angular += (wk * dpsi) * torque - (wk * hc) * torque;
            b.energy += wk * (dpsi - hc) * power;
        }
        _ => {
            let n = wc.normal[k];
            let dpsi = kernel.ray_weight_gradient(a, n).dot(n);
            b.momentum += (wk * dpsi) * force;
            b.angular += (wk * dpsi) * torque;
            b.energy += wk * dpsi * power;
        }
    }
}

#[inline]
fn heat_pair(pc: &grainfield_core::PairContacts, k: usize) -> (f64, f64) {
    (
        pc.heat_i.as_ref().map_or(0.0, |h| h[k]),
        pc.heat_j.as_ref().map_or(0.0, |h| h[k]),
    )
}
