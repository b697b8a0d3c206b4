//! Rolling friction: the torque law and the per-particle spin data the contact loops read.
//!
//! The torque on i is M_r = −μ_r |F_n| ω̂ (docs/method.md §10), ω the particle's own spin or
//! the relative spin ω_i − ω_j ([`super::RollingMode`]), with ω̂ = ω/max(|ω|, ω₀) and
//! ω₀ = max(ω_min, n_max μ_r |F_n| Δt/I): linear in ω near rest, so that the torque cannot
//! reverse the spin within one step while a particle has at most n_max rolling contacts.
//!
//! The own-spin torque of a contact is −f ω_i with a scalar factor f ≥ 0
//! ([`rolling_factor_own`]): the pair loop only sums the factors per particle in
//! `RollingState::factor`, and the wall loop adds −(Σ f) ω_i to each particle's torque before
//! its wall contacts (`RollingState::add_pair_torques`). A wall does not spin, so for wall
//! contacts the own and the relative mode coincide.

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use super::StepConstants;
use crate::particles::ParticleSet;

/// Rolling-friction torque −μ_r |F_n| ω̂ for the angular velocity `omega` (own or relative) of
/// a body of inertia `inertia` (for relative spin the reduced inertia), regularised as in the
/// module head.
#[inline(always)]
pub fn rolling_torque(
    mu_r: Real,
    normal: Real,
    omega: Vec3,
    inertia: Real,
    dt: Real,
    omega_min: Real,
    max_contacts: Real,
) -> Vec3 {
    let m = mu_r * normal.abs();
    if m == 0.0 {
        return Vec3::ZERO;
    }
    let w0 = (max_contacts * m * dt / inertia).max(omega_min);
    let w = omega.length().max(w0);
    omega * (-m / w)
}

/// The own-spin rolling torque −μ_r |F_n| ω̂ with |ω| and 1/|ω| precomputed (`norm`,
/// `inv_norm`; 1/|ω| = 0 for ω = 0): the same regularisation as [`rolling_torque`], without a
/// division. `k = n_max Δt / I`, `lin = I/(n_max Δt)`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rolling_torque_own(
    mu_r: Real,
    normal: Real,
    omega: Vec3,
    norm: Real,
    inv_norm: Real,
    k: Real,
    lin: Real,
    omega_min: Real,
) -> Vec3 {
    let m = mu_r * normal.abs();
    omega * (-rolling_factor_own(m, norm, inv_norm, k, lin, omega_min, 1.0 / omega_min))
}

/// The factor f ≥ 0 of the own-spin rolling torque −f ω for m = μ_r |F_n|:
/// f = m / max(|ω|, k m, ω_min), evaluated without a division as m/|ω| (`inv_norm`), `lin`
/// (= 1/k, the linear regime) or m/ω_min (`inv_omega_min` = 1/ω_min). Branch-free (it runs in
/// the vectorised pair loop).
#[inline(always)]
pub fn rolling_factor_own(
    m: Real,
    norm: Real,
    inv_norm: Real,
    k: Real,
    lin: Real,
    omega_min: Real,
    inv_omega_min: Real,
) -> Real {
    let km = k * m;
    let slow = if km >= omega_min { lin } else { m * inv_omega_min };
    if norm >= km && norm >= omega_min {
        m * inv_norm
    } else {
        slow
    }
}

/// The relative-spin rolling torque on i of a pair contact (on j it is the opposite), from
/// the spins and inertias of the two particles; the reduced inertia I_i I_j/(I_i + I_j).
#[inline]
pub(crate) fn relative_torque(
    mu_r: Real,
    normal: Real,
    spin: (Vec3, Vec3),
    inertia: (Real, Real),
    s: &StepConstants,
) -> Vec3 {
    let (ii, ij) = inertia;
    rolling_torque(
        mu_r,
        normal,
        spin.0 - spin.1,
        ii * ij / (ii + ij),
        s.dt,
        s.omega_min,
        s.max_contacts,
    )
}

/// Per-particle spin data of the rolling friction at the force evaluation, and the summed
/// own-spin rolling factors of the pair contacts.
#[derive(Clone, Debug, Default)]
pub(crate) struct RollingState {
    /// |ω_i|.
    pub norm: Vec<Real>,
    /// 1/|ω_i| (0 for ω = 0).
    pub inv_norm: Vec<Real>,
    /// n_max Δt / I_i (ω₀ = k μ_r |F_n|, the linear regime's threshold).
    pub k: Vec<Real>,
    /// I_i/(n_max Δt), the factor of the linear regime.
    pub lin: Vec<Real>,
    /// Σ over pair contacts of the own-spin rolling factor f (torque −(Σ f) ω_i).
    pub factor: Vec<Real>,
}

impl RollingState {
    /// Recomputes the per-particle data for the current spins; `rolling_k` = n_max Δt and
    /// `rolling_lin` = 1/(n_max Δt) (from [`StepConstants`]).
    pub fn update(&mut self, p: &ParticleSet, rolling_k: Real, rolling_lin: Real, parallel: bool) {
        let n = p.len();
        for v in [&mut self.norm, &mut self.inv_norm, &mut self.k, &mut self.lin] {
            v.resize(n, 0.0);
        }
        let (spin, inertia, inv_inertia) = (&p.spin[..], &p.inertia[..], &p.inv_inertia[..]);
        let one = |base: usize, norm: &mut [Real], inv: &mut [Real], k: &mut [Real], lin: &mut [Real]| {
            let m = norm.len();
            let (spin, inertia, inv_inertia) = (
                &spin[base..base + m],
                &inertia[base..base + m],
                &inv_inertia[base..base + m],
            );
            let (inv, k, lin) = (&mut inv[..m], &mut k[..m], &mut lin[..m]);
            for a in 0..m {
                let l = spin[a].length();
                norm[a] = l;
                inv[a] = if l > 0.0 { 1.0 / l } else { 0.0 };
                k[a] = rolling_k * inv_inertia[a];
                lin[a] = inertia[a] * rolling_lin;
            }
        };
        const CHUNK: usize = 4096;
        if parallel {
            self.norm
                .par_chunks_mut(CHUNK)
                .zip(self.inv_norm.par_chunks_mut(CHUNK))
                .zip(self.k.par_chunks_mut(CHUNK))
                .zip(self.lin.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (((a, b), k), l))| one(c * CHUNK, a, b, k, l));
        } else {
            one(0, &mut self.norm, &mut self.inv_norm, &mut self.k, &mut self.lin);
        }
    }

    /// Adds the own-spin rolling torques of the pair contacts, −(Σ f) ω_i, to the torques `t`
    /// of the particles `rows` (`t[0]` is particle `rows.start`).
    #[inline]
    pub fn add_pair_torques(&self, spin: &[Vec3], rows: std::ops::Range<usize>, t: &mut [Vec3]) {
        let r0 = rows.start;
        for i in rows {
            t[i - r0] -= self.factor[i] * spin[i];
        }
    }

    /// The rolling torque of a wall contact of particle `i` with normal force `normal`.
    #[inline]
    pub fn wall_torque(&self, i: usize, mu_r: Real, normal: Real, spin: Vec3, s: &StepConstants) -> Vec3 {
        rolling_torque_own(
            mu_r,
            normal,
            spin,
            self.norm[i],
            self.inv_norm[i],
            self.k[i],
            self.lin[i],
            s.omega_min,
        )
    }
}
