//! The contact law of docs/method.md §10 (the paper's "modified DEM").
//!
//! With n from i to j, overlap δ_n > 0, 1/m* = 1/m_i + 1/m_j, 1/R* = 1/R_i + 1/R_j, E* of the
//! material pair, v_c the relative velocity of i w.r.t. j at the contact, v_n = v_c·n and
//! v_t = v_c − v_n n, the forces **on i** are
//!
//! - normal, Hertz: F_cn = −a E* √R* δ_n^{3/2} n (a = 4/3);
//! - normal damping: F_dn = −c_n √(b m* E* √(R* δ_n)) v_n n (b = 8: c_n is a fraction of
//!   critical damping of the local stiffness 2E*√(R*δ_n));
//! - the total normal force F_n = F_cn + F_dn, clamped to be repulsive unless
//!   `clamp_normal = false`;
//! - tangential, simplified Mindlin–Deresiewicz: with δ_t the history (see [`super::tangential`]),
//!   δ_t,max = μ_s s δ_n (s = (2 − ν)/(2(1 − ν))), ξ = |δ_t|/δ_t,max:
//!   F_ct = −μ_s |F_cn| [1 − (1 − ξ)^{3/2}] δ̂_t and
//!   F_dt = −c_t √(6 μ_s m* |F_cn| √(1 − ξ)/δ_t,max) v_t (critical fraction of the local
//!   tangential stiffness), the sum capped at μ_s |F_cn| (Coulomb);
//! - sliding, |δ_t| ≥ δ_t,max: F_t = −μ_s |F_cn| δ̂_t and δ_t is cut back to δ_t,max;
//! - torque of the tangential force on i: R_i n × F_t; on j: R_j n × F_t;
//! - rolling friction on i: M_r = −μ_r |F_n| ω̂, in [`super::rolling`] (re-exported here).

use grainfield_core::{Real, Vec3};

pub use super::rolling::{rolling_factor_own, rolling_torque, rolling_torque_own};
use super::LawConstants;

/// Kinematics of one contact.
#[derive(Clone, Copy, Debug)]
pub struct ContactKinematics {
    /// Unit normal from i to j (from the particle into the wall).
    pub normal: Vec3,
    /// Overlap δ_n > 0.
    pub overlap: Real,
    /// Relative velocity v_c of i w.r.t. j at the contact.
    pub velocity: Vec3,
    /// Effective mass m*.
    pub mass: Real,
    /// Effective radius R*.
    pub radius: Real,
}

/// Forces of one contact, on i.
#[derive(Clone, Copy, Debug)]
pub struct ContactForces {
    /// Total force on i: −F_n n + F_t.
    pub force: Vec3,
    /// Signed normal force F_n along −n (repulsive positive; ≥ 0 when clamped).
    pub normal: Real,
    /// Tangential force F_t on i.
    pub tangential: Vec3,
    /// |F_cn|, the elastic part of the normal force.
    pub elastic_normal: Real,
}

/// The forces on i. `history` is δ_t of the previous step: it is rotated into the current
/// tangent plane (magnitude kept), advanced by v_t Δt and cut back when sliding.
///
/// [`contact_forces_uncapped`] after [`super::tangential::rotate_into_plane`], then the
/// Coulomb cap ([`ContactForces::capped`]); the batched pair loop runs the same three parts
/// (the rotation with its division merged into another, the cap on the few lanes that need
/// it), so both kinds of contact follow one implementation.
#[inline(always)]
pub fn contact_forces(
    c: &LawConstants,
    clamp_normal: bool,
    coulomb_cap: bool,
    k: &ContactKinematics,
    history: &mut Vec3,
    dt: Real,
) -> ContactForces {
    let rotated = super::tangential::rotate_into_plane(*history, k.normal);
    let (f, over) = contact_forces_uncapped(c, clamp_normal, k, rotated, history, dt);
    if coulomb_cap && over {
        f.capped(c.friction * f.elastic_normal, k.normal)
    } else {
        f
    }
}

/// The forces on i from the history already rotated into the tangent plane (`rotated`),
/// without the Coulomb cap of the sticking force; returns them and whether the sticking force
/// (spring + damping) exceeds μ_s |F_cn|, where the cap applies. `history` receives the new
/// δ_t.
///
/// Written without data-dependent branches (both the stick and the slide values are computed
/// and one is selected), so that the batched pair loop vectorises.
#[inline(always)]
pub fn contact_forces_uncapped(
    c: &LawConstants,
    clamp_normal: bool,
    k: &ContactKinematics,
    rotated: Vec3,
    history: &mut Vec3,
    dt: Real,
) -> (ContactForces, bool) {
    let n = k.normal;
    let delta = k.overlap;
    let sqrt_rd = (k.radius * delta).sqrt();
    let fcn = c.hertz * sqrt_rd * delta;
    let vn = k.velocity.dot(n);
    let fdn = c.damp_n * (k.mass * sqrt_rd).sqrt() * vn;
    let mut fnormal = fcn + fdn;
    if clamp_normal {
        fnormal = if fnormal > 0.0 { fnormal } else { 0.0 };
    }
    let vt = k.velocity - vn * n;
    let h = rotated + vt * dt;
    let dmax = c.slip * delta;
    let h2 = h.length_squared();
    let hmag = h2.sqrt();
    // 1/δ_t,max and 1/|δ_t| from one division, guarded against zeros by `max` (LLVM splits a
    // division by a select of the constant 1 into two divisions). δ_t,max ≥ μ_s s 10⁻¹⁶ for
    // any overlap a double resolves, so the floor only matters for δ_t,max = 0 (μ_s = 0: then
    // always sliding with zero force) and |δ_t| < 10⁻¹⁵⁰ (a force of that order).
    let sd = dmax.max(1e-150);
    let sh = hmag.max(1e-150);
    let inv = 1.0 / (sd * sh);
    let inv_dmax = sh * inv;
    let inv_hmag = if hmag > 0.0 { sd * inv } else { 0.0 };
    let mu_f = c.friction * fcn;
    // Stick: Mindlin spring and damping.
    let one = 1.0 - hmag * inv_dmax;
    let one = if one > 0.0 { one } else { 0.0 };
    let root = one.sqrt();
    let spring = h * (-mu_f * (1.0 - one * root) * inv_hmag);
    let damping = vt * (-c.damp_t * (k.mass * fcn * root * inv_dmax).sqrt());
    let stick = spring + damping;
    // Slide: Coulomb force along −δ̂_t, δ_t cut back to δ_t,max.
    let unit = h * inv_hmag;
    let sliding = h2 >= dmax * dmax;
    let over = !sliding && stick.length_squared() > mu_f * mu_f;
    let ft = if sliding { unit * -mu_f } else { stick };
    *history = if sliding { unit * dmax } else { h };
    (
        ContactForces {
            force: ft - fnormal * n,
            normal: fnormal,
            tangential: ft,
            elastic_normal: fcn,
        },
        over,
    )
}

impl ContactForces {
    /// The forces with the tangential force scaled down to magnitude `limit` (μ_s |F_cn|, the
    /// Coulomb cap); `n` is the contact normal.
    #[inline]
    pub fn capped(self, limit: Real, n: Vec3) -> ContactForces {
        let tangential = self.tangential * (limit / self.tangential.length_squared().sqrt());
        ContactForces {
            force: tangential - self.normal * n,
            tangential,
            ..self
        }
    }
}

/// Elastic energy stored in a contact: the Hertz part (2/5) F_cn δ_n plus the Mindlin spring
/// part μ_s |F_cn| δ_t,max [ξ − (2/5)(1 − (1 − ξ)^{5/2})].
pub fn elastic_energy(c: &LawConstants, radius: Real, overlap: Real, history: Vec3) -> Real {
    if overlap <= 0.0 {
        return 0.0;
    }
    let fcn = c.hertz * (radius * overlap).sqrt() * overlap;
    let normal = 0.4 * fcn * overlap;
    let dmax = c.slip * overlap;
    let tangential = if dmax > 0.0 && c.friction > 0.0 {
        let xi = (history.length() / dmax).min(1.0);
        c.friction * fcn * dmax * (xi - 0.4 * (1.0 - (1.0 - xi).powf(2.5)))
    } else {
        0.0
    };
    normal + tangential
}
