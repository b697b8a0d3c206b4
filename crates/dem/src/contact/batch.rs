//! The batch of contacts, structure-of-arrays, that the pair and the wall loop share.
//!
//! A contact loop walks its candidates and *gathers* each touching one into the next lane of a
//! [`Batch`] (kinematics, history and law constants read from the particle arrays); when the
//! batch is full (or the candidates end) it runs the law over all lanes at once
//! ([`super::lanes::compute`]) and *flushes* the results back to the particles in lane order,
//! so that every force is summed in candidate order. Structure-of-arrays makes the law one
//! vectorisable loop over independent contacts: its divisions and square roots pipeline in
//! lock-step instead of forming one long dependency chain per contact.
//!
//! [`Batch`] holds the lanes both kinds of contact use; what only one kind needs (the branch
//! and spins of a pair, the wall index of a wall contact, …) is its `x` part. The Coulomb cap
//! of the sticking force ([`Batch::cap_lanes`]) runs after the law on the few lanes that need
//! it, so that the law itself stays free of rare branches.

use grainfield_core::{Real, Vec3};

use super::hertz_mindlin::ContactForces;
use super::LawConstants;

/// Lanes per batch. At most 32: the batches derive `Default`, which the standard library
/// provides for arrays of up to 32 elements.
pub(crate) const LANES: usize = 32;

/// `s[i]` without the bounds check (the gather and flush loops index a dozen arrays per
/// contact).
///
/// # Safety
/// `i < s.len()`: the callers check the invariants that guarantee it once per chunk.
#[inline(always)]
pub(crate) unsafe fn at<T: Copy>(s: &[T], i: usize) -> T {
    debug_assert!(i < s.len());
    *s.get_unchecked(i)
}

/// `&mut s[i]` without the bounds check.
///
/// # Safety
/// As [`at`].
#[inline(always)]
pub(crate) unsafe fn at_mut<T>(s: &mut [T], i: usize) -> &mut T {
    debug_assert!(i < s.len());
    s.get_unchecked_mut(i)
}

/// The law constants of each lane (when the particles have several materials).
#[derive(Clone, Debug, Default)]
pub(crate) struct ConstantLanes {
    hertz: [Real; LANES],
    damp_n: [Real; LANES],
    friction: [Real; LANES],
    slip: [Real; LANES],
    damp_t: [Real; LANES],
    /// μ_r of each lane (read by the wall flush as well).
    pub rolling: [Real; LANES],
}

impl ConstantLanes {
    /// Lane `l` takes the constants `c`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, c: &LawConstants) {
        self.hertz[l] = c.hertz;
        self.damp_n[l] = c.damp_n;
        self.friction[l] = c.friction;
        self.slip[l] = c.slip;
        self.damp_t[l] = c.damp_t;
        self.rolling[l] = c.rolling;
    }

    /// The constants of lane `l`: `uniform` when `UNIFORM` (one material: nothing gathered),
    /// else those set for the lane (without E*, which the law does not use).
    #[inline(always)]
    pub fn get<const UNIFORM: bool>(&self, l: usize, uniform: &LawConstants) -> LawConstants {
        if UNIFORM {
            *uniform
        } else {
            LawConstants {
                hertz: self.hertz[l],
                damp_n: self.damp_n[l],
                friction: self.friction[l],
                slip: self.slip[l],
                damp_t: self.damp_t[l],
                rolling: self.rolling[l],
                effective_modulus: 0.0,
            }
        }
    }
}

/// A batch of touching contacts: the lanes common to pair and wall contacts and the
/// kind-specific ones `x`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Batch<X> {
    /// Lanes in use.
    pub len: usize,
    /// Particle i.
    pub i: [u32; LANES],
    /// The contact's entry in its candidate list (the slot of its history).
    pub entry: [u32; LANES],
    // Inputs: velocity of i relative to j (pairs: of the centres, the spin part added in the
    // law once the normal is known; walls: at the contact), history δ_t, law constants.
    pub vx: [Real; LANES],
    pub vy: [Real; LANES],
    pub vz: [Real; LANES],
    pub hx: [Real; LANES],
    pub hy: [Real; LANES],
    pub hz: [Real; LANES],
    pub constants: ConstantLanes,
    // Normal and overlap: inputs of wall contacts, outputs of pairs (whose law derives them
    // from the branch).
    pub nx: [Real; LANES],
    pub ny: [Real; LANES],
    pub nz: [Real; LANES],
    pub overlap: [Real; LANES],
    // Outputs: force on i, its tangential part, the normal force, μ_s |F_cn| and the cap flag
    // (1: the Coulomb cap applies); the new history goes back into h*.
    pub fx: [Real; LANES],
    pub fy: [Real; LANES],
    pub fz: [Real; LANES],
    pub ftx: [Real; LANES],
    pub fty: [Real; LANES],
    pub ftz: [Real; LANES],
    pub fnorm: [Real; LANES],
    pub mu_f: [Real; LANES],
    pub over: [Real; LANES],
    /// The lanes only one kind of contact needs.
    pub x: X,
}

impl<X: Default> Batch<X> {
    /// An empty batch, on the heap (it is large).
    pub fn boxed() -> Box<Self> {
        Box::default()
    }
}

impl<X> Batch<X> {
    /// Stores the law's results of lane `l`: forces `f`, the cap flag (`over` when the Coulomb
    /// cap is on), μ_s |F_cn| and the new history `h`.
    #[inline(always)]
    pub fn store(&mut self, l: usize, f: &ContactForces, over: bool, cap: bool, friction: Real, h: Vec3) {
        self.over[l] = if cap && over { 1.0 } else { 0.0 };
        self.mu_f[l] = friction * f.elastic_normal;
        (self.fx[l], self.fy[l], self.fz[l]) = (f.force.x, f.force.y, f.force.z);
        (self.ftx[l], self.fty[l], self.ftz[l]) = (f.tangential.x, f.tangential.y, f.tangential.z);
        self.fnorm[l] = f.normal;
        (self.hx[l], self.hy[l], self.hz[l]) = (h.x, h.y, h.z);
    }

    /// The Coulomb cap ([`ContactForces::capped`]) on the lanes whose flag is set: their force
    /// and tangential force are replaced; then `then(batch, lane, normal, tangential force)`
    /// updates what the kind derives from them.
    #[inline]
    pub fn cap_lanes(&mut self, mut then: impl FnMut(&mut Self, usize, Vec3, Vec3)) {
        let len = self.len.min(LANES);
        for l in 0..len {
            if self.over[l] == 0.0 {
                continue;
            }
            let n = Vec3::new(self.nx[l], self.ny[l], self.nz[l]);
            let f = ContactForces {
                force: Vec3::ZERO,
                normal: self.fnorm[l],
                tangential: Vec3::new(self.ftx[l], self.fty[l], self.ftz[l]),
                elastic_normal: 0.0,
            }
            .capped(self.mu_f[l], n);
            (self.fx[l], self.fy[l], self.fz[l]) = (f.force.x, f.force.y, f.force.z);
            (self.ftx[l], self.fty[l], self.ftz[l]) = (f.tangential.x, f.tangential.y, f.tangential.z);
            then(self, l, n, f.tangential);
        }
    }
}
