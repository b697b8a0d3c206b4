//! Sphere–sphere contacts over the half neighbour list.
//!
//! Each entry (i, j), j > i, adds f_ij to i and −f_ij to j (and m_ij, m_ji). Rows are cut into
//! chunks of at least L rows, L the largest j − i of the list (after the spatial sort, about
//! two layers of cells), so a chunk's rows only write to itself and the next chunk. The chunks
//! are processed in two colours: first every even chunk (in parallel: their write ranges
//! [chunk k, chunk k + 2) are disjoint), then every odd one.
//!
//! Within a chunk the entries are walked in order in three passes per batch of `LANES`
//! touching pairs:
//!
//! 1. *select*: the overlap test |r_j − r_i| < R_i + R_j of each entry, without a branch (the
//!    entry is always written to the next free lane, and the lane count advances by 0 or 1),
//!    so the unpredictable contact/no-contact outcome costs no mispredictions;
//! 2. *gather*: the touching pairs' data into the batch (structure-of-arrays); the histories
//!    of the entries walked are then cleared (open contacts keep zero);
//! 3. *law*: the contact law, torques and rolling-friction factors as one vectorisable loop
//!    over the lanes; *scatter*: forces, torques, rolling factors and histories added back in
//!    lane order.
//!
//! The own-spin rolling torque of a contact is −f ω_i with a scalar factor f ≥ 0 (see
//! [`super::hertz_mindlin::rolling_factor_own`]); the pair loop sums the factors per particle
//! in `RollingState::factor` and the wall loop (`sphere_wall::wall_forces`) adds −(Σ f) ω_i
//! to the torque of each particle (before its wall contacts). The recorded per-contact
//! torques include their own −f ω terms.
//!
//! In a periodic box the branch d = r_j − r_i is the minimum image
//! ([`crate::periodic::PeriodicBox::minimum_image`]) in the select and gather passes, so
//! forces, torques, contact points (r_i + (R_i − δ_n/2) n, possibly outside the box) and
//! branches are those of the nearest image. The chunk loop is compiled twice (a const
//! generic): without a periodic axis it does no periodic work at all.
//!
//! The chunking depends only on the list, never on the thread count, and the serial path runs
//! the same schedule on one thread: every force is summed in the same order with the same
//! operands, so serial and parallel results agree to the last bit, for any thread count.

use std::cell::RefCell;

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use super::hertz_mindlin::{
    contact_forces_uncapped, rolling_factor_own, rolling_torque, ContactForces, ContactKinematics,
};
use super::{ContactModel, LawConstants, PairRecord, RollingMode, StepConstants};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::periodic::MinimumImage;

/// Smallest chunk (rows).
const MIN_CHUNK: usize = 1024;

/// `s[i]` without the bounds check (the hot loops below index a dozen arrays per contact;
/// the checks were a third of their instructions).
///
/// # Safety
/// `i < s.len()`: every index used comes from the invariants checked in [`run_chunk`].
#[inline(always)]
unsafe fn at<T: Copy>(s: &[T], i: usize) -> T {
    debug_assert!(i < s.len());
    *s.get_unchecked(i)
}

/// `&mut s[i]` without the bounds check.
///
/// # Safety
/// As [`at`].
#[inline(always)]
unsafe fn at_mut<T>(s: &mut [T], i: usize) -> &mut T {
    debug_assert!(i < s.len());
    s.get_unchecked_mut(i)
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
}

/// Lanes per batch of contacts.
const LANES: usize = 32;

/// A batch of touching pairs, structure-of-arrays, so that the law runs as a vectorisable
/// loop over independent contacts (the divisions and square roots dominate the cost; in
/// lock-step they pipeline instead of forming one long dependency chain per contact).
struct Batch {
    len: usize,
    i: [u32; LANES],
    j: [u32; LANES],
    entry: [u32; LANES],
    // Inputs: branch d = r_j − r_i, R_i, R_j, 1/m_i + 1/m_j, v_i − v_j, R_i ω_i + R_j ω_j,
    // history; |ω|, 1/|ω|, k, lin of i and j (rolling); law constants (several materials).
    dx: [Real; LANES],
    dy: [Real; LANES],
    dz: [Real; LANES],
    ri: [Real; LANES],
    rj: [Real; LANES],
    im: [Real; LANES],
    vx: [Real; LANES],
    vy: [Real; LANES],
    vz: [Real; LANES],
    wx: [Real; LANES],
    wy: [Real; LANES],
    wz: [Real; LANES],
    hx: [Real; LANES],
    hy: [Real; LANES],
    hz: [Real; LANES],
    norm_i: [Real; LANES],
    inv_i: [Real; LANES],
    k_i: [Real; LANES],
    lin_i: [Real; LANES],
    norm_j: [Real; LANES],
    inv_j: [Real; LANES],
    k_j: [Real; LANES],
    lin_j: [Real; LANES],
    hertz: [Real; LANES],
    damp_n: [Real; LANES],
    friction: [Real; LANES],
    slip: [Real; LANES],
    damp_t: [Real; LANES],
    rolling: [Real; LANES],
    // Outputs: force on i, torques of the tangential force on i and j, own-spin rolling
    // factors of i and j, tangential force, μ_s |F_cn| and the cap flag (1: the cap applies),
    // normal force, normal, overlap (history in h*).
    fx: [Real; LANES],
    fy: [Real; LANES],
    fz: [Real; LANES],
    tix: [Real; LANES],
    tiy: [Real; LANES],
    tiz: [Real; LANES],
    tjx: [Real; LANES],
    tjy: [Real; LANES],
    tjz: [Real; LANES],
    roll_i: [Real; LANES],
    roll_j: [Real; LANES],
    ftx: [Real; LANES],
    fty: [Real; LANES],
    ftz: [Real; LANES],
    mu_f: [Real; LANES],
    over: [Real; LANES],
    fnorm: [Real; LANES],
    nx: [Real; LANES],
    ny: [Real; LANES],
    nz: [Real; LANES],
    overlap: [Real; LANES],
}

impl Batch {
    fn new() -> Box<Self> {
        const Z: [Real; LANES] = [0.0; LANES];
        const U: [u32; LANES] = [0; LANES];
        Box::new(Batch {
            len: 0,
            i: U,
            j: U,
            entry: U,
            dx: Z,
            dy: Z,
            dz: Z,
            ri: Z,
            rj: Z,
            im: Z,
            vx: Z,
            vy: Z,
            vz: Z,
            wx: Z,
            wy: Z,
            wz: Z,
            hx: Z,
            hy: Z,
            hz: Z,
            norm_i: Z,
            inv_i: Z,
            k_i: Z,
            lin_i: Z,
            norm_j: Z,
            inv_j: Z,
            k_j: Z,
            lin_j: Z,
            hertz: Z,
            damp_n: Z,
            friction: Z,
            slip: Z,
            damp_t: Z,
            rolling: Z,
            fx: Z,
            fy: Z,
            fz: Z,
            tix: Z,
            tiy: Z,
            tiz: Z,
            tjx: Z,
            tjy: Z,
            tjz: Z,
            roll_i: Z,
            roll_j: Z,
            ftx: Z,
            fty: Z,
            ftz: Z,
            mu_f: Z,
            over: Z,
            fnorm: Z,
            nx: Z,
            ny: Z,
            nz: Z,
            overlap: Z,
        })
    }
}

thread_local! {
    /// One batch per worker thread, reused (its contents never outlive a [`flush`]).
    static BATCH: RefCell<Box<Batch>> = RefCell::new(Batch::new());
}

/// The lane loop's options.
#[derive(Clone, Copy)]
struct LaneOptions {
    clamp: bool,
    cap: bool,
    lever_to_point: bool,
    /// Own-spin rolling factors wanted (false: relative mode, handled in the scatter).
    own_rolling: bool,
    omega_min: Real,
    inv_omega_min: Real,
    dt: Real,
}

/// The law on every lane (see [`compute_lanes`]); `uniform` holds the constants when every
/// pair has the same (one material), otherwise they are per lane.
#[inline(always)]
fn lanes_body<const UNIFORM: bool>(b: &mut Batch, uniform: &LawConstants, o: LaneOptions) {
    let len = b.len;
    assert!(len <= LANES);
    for l in 0..len {
        let d = Vec3::new(b.dx[l], b.dy[l], b.dz[l]);
        let d2 = d.length_squared();
        let dist = d2.sqrt();
        // Guards by `max`, not by selecting 1.0: LLVM splits a division by a select of a
        // constant into two divisions, the costliest vector operation here.
        let sdist = dist.max(1e-100);
        let (ri, rj, a) = (b.ri[l], b.rj[l], b.im[l]);
        let rs = ri + rj;
        // The history rotated into the plane normal to d, magnitude kept
        // (`tangential::rotate_into_plane` with n = d/|d|): with P = h|d|² − (h·d)d it is
        // P √(|h|²/|P|²). 1/|d|, m* = 1/a, R* = R_i R_j/(R_i + R_j) and 1/|P|² come from one
        // division.
        let h0 = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        let p = h0 * d2 - d * h0.dot(d);
        let p2 = p.length_squared();
        let ok = p2 > 1e-200;
        let sp2 = p2.max(1e-200);
        let ars = sdist * a * rs;
        let inv_all = 1.0 / (ars * sp2);
        let inv = inv_all * sp2;
        let rotated = p * if ok {
            (h0.length_squared() * (inv_all * ars)).sqrt()
        } else {
            0.0
        };
        let n = d * (a * rs * inv);
        let inv_ars = sdist * inv;
        let v = Vec3::new(b.vx[l], b.vy[l], b.vz[l]) + Vec3::new(b.wx[l], b.wy[l], b.wz[l]).cross(n);
        let overlap = rs - dist;
        let k = ContactKinematics {
            normal: n,
            overlap,
            velocity: v,
            mass: rs * inv_ars,
            radius: ri * rj * a * inv_ars,
        };
        let c = if UNIFORM {
            *uniform
        } else {
            LawConstants {
                hertz: b.hertz[l],
                damp_n: b.damp_n[l],
                friction: b.friction[l],
                slip: b.slip[l],
                damp_t: b.damp_t[l],
                rolling: b.rolling[l],
                effective_modulus: 0.0,
            }
        };
        let mut h = h0;
        let (f, over) = contact_forces_uncapped(&c, o.clamp, &k, rotated, &mut h, o.dt);
        // The Coulomb cap is applied afterwards to the few lanes that need it ([`cap_lanes`]).
        b.over[l] = if o.cap && over { 1.0 } else { 0.0 };
        b.mu_f[l] = c.friction * f.elastic_normal;
        b.ftx[l] = f.tangential.x;
        b.fty[l] = f.tangential.y;
        b.ftz[l] = f.tangential.z;
        let (ai, aj) = if o.lever_to_point {
            (ri - 0.5 * overlap, rj - 0.5 * overlap)
        } else {
            (ri, rj)
        };
        let nxt = n.cross(f.tangential);
        let m = c.rolling * f.normal.abs();
        let own = o.own_rolling && c.rolling > 0.0;
        let fi = rolling_factor_own(
            m,
            b.norm_i[l],
            b.inv_i[l],
            b.k_i[l],
            b.lin_i[l],
            o.omega_min,
            o.inv_omega_min,
        );
        let fj = rolling_factor_own(
            m,
            b.norm_j[l],
            b.inv_j[l],
            b.k_j[l],
            b.lin_j[l],
            o.omega_min,
            o.inv_omega_min,
        );
        b.roll_i[l] = if own { fi } else { 0.0 };
        b.roll_j[l] = if own { fj } else { 0.0 };
        b.fx[l] = f.force.x;
        b.fy[l] = f.force.y;
        b.fz[l] = f.force.z;
        b.tix[l] = ai * nxt.x;
        b.tiy[l] = ai * nxt.y;
        b.tiz[l] = ai * nxt.z;
        b.tjx[l] = aj * nxt.x;
        b.tjy[l] = aj * nxt.y;
        b.tjz[l] = aj * nxt.z;
        b.fnorm[l] = f.normal;
        b.nx[l] = n.x;
        b.ny[l] = n.y;
        b.nz[l] = n.z;
        b.overlap[l] = overlap;
        b.hx[l] = h.x;
        b.hy[l] = h.y;
        b.hz[l] = h.z;
    }
}

/// The Coulomb cap on the lanes whose sticking force exceeds μ_s |F_cn|
/// ([`ContactForces::capped`]), with their force and torques recomputed as in the lane loop.
fn cap_lanes(b: &mut Batch, lever_to_point: bool) {
    let len = b.len.min(LANES);
    for l in 0..len {
        if b.over[l] == 0.0 {
            continue;
        }
        let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
        let f = ContactForces {
            force: Vec3::ZERO,
            normal: b.fnorm[l],
            tangential: Vec3::new(b.ftx[l], b.fty[l], b.ftz[l]),
            elastic_normal: 0.0,
        }
        .capped(b.mu_f[l], n);
        let overlap = b.overlap[l];
        let (ai, aj) = if lever_to_point {
            (b.ri[l] - 0.5 * overlap, b.rj[l] - 0.5 * overlap)
        } else {
            (b.ri[l], b.rj[l])
        };
        let nxt = n.cross(f.tangential);
        (b.fx[l], b.fy[l], b.fz[l]) = (f.force.x, f.force.y, f.force.z);
        (b.tix[l], b.tiy[l], b.tiz[l]) = (ai * nxt.x, ai * nxt.y, ai * nxt.z);
        (b.tjx[l], b.tjy[l], b.tjz[l]) = (aj * nxt.x, aj * nxt.y, aj * nxt.z);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lanes_avx2<const UNIFORM: bool>(b: &mut Batch, uniform: &LawConstants, o: LaneOptions) {
    lanes_body::<UNIFORM>(b, uniform, o)
}

/// Runs the law on every lane, then the Coulomb cap where needed. Uses 4-wide AVX2 when the
/// CPU has it; the operations are the same IEEE operations lane by lane (no fused
/// multiply-add), so results do not depend on it.
fn compute_lanes(b: &mut Batch, uniform: Option<&LawConstants>, o: LaneOptions) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe {
            match uniform {
                Some(c) => lanes_avx2::<true>(b, c, o),
                None => lanes_avx2::<false>(b, &LawConstants::default(), o),
            }
        }
        cap_lanes(b, o.lever_to_point);
        return;
    }
    match uniform {
        Some(c) => lanes_body::<true>(b, c, o),
        None => lanes_body::<false>(b, &LawConstants::default(), o),
    }
    cap_lanes(b, o.lever_to_point);
}

/// Read-only particle data the pair kernel needs.
struct Views<'a> {
    pos: &'a [Vec3],
    vel: &'a [Vec3],
    spin: &'a [Vec3],
    radius: &'a [Real],
    inv_mass: &'a [Real],
    inertia: &'a [Real],
    material: &'a [u16],
    norm: &'a [Real],
    inv_norm: &'a [Real],
    k: &'a [Real],
    lin: &'a [Real],
}

/// Where a chunk writes: forces, torques and rolling factors from particle `base` on,
/// histories from entry `hist_base` on.
struct Sink<'a> {
    /// Zero `f`, `t` and `roll` before adding (the first colour, whose chunks' write ranges
    /// cover every particle).
    zero: bool,
    base: usize,
    f: &'a mut [Vec3],
    t: &'a mut [Vec3],
    roll: &'a mut [Real],
    hist_base: usize,
    hist: &'a mut [Vec3],
}

/// The per-call context of the chunk loop.
struct Context<'a> {
    v: Views<'a>,
    model: &'a ContactModel,
    s: &'a StepConstants,
    /// The law constants when the model has one material.
    uniform: Option<LawConstants>,
    lanes: LaneOptions,
    /// The minimum image (used by the `PERIODIC = true` instances only).
    image: MinimumImage,
}

/// Gathers the selected lanes' inputs (their indices are in `b.i`, `b.j`, `b.entry`).
///
/// Requires (checked by [`run_chunk`]): every `b.i`, `b.j` < the particle count (the length
/// of every view) and every `b.entry` in `out`'s history range.
fn gather<const PERIODIC: bool>(b: &mut Batch, cx: &Context, out: &Sink) {
    let v = &cx.v;
    let len = b.len.min(LANES);
    for l in 0..len {
        let (i, j, e) = (b.i[l] as usize, b.j[l] as usize, b.entry[l] as usize - out.hist_base);
        // SAFETY: i, j < n = the length of every view and e < out.hist.len() (see above).
        unsafe {
            let d = at(v.pos, j) - at(v.pos, i);
            let d = if PERIODIC { cx.image.apply(d) } else { d };
            let (ri, rj) = (at(v.radius, i), at(v.radius, j));
            let dv = at(v.vel, i) - at(v.vel, j);
            let w = ri * at(v.spin, i) + rj * at(v.spin, j);
            let h = at(out.hist, e);
            (b.dx[l], b.dy[l], b.dz[l]) = (d.x, d.y, d.z);
            b.ri[l] = ri;
            b.rj[l] = rj;
            b.im[l] = at(v.inv_mass, i) + at(v.inv_mass, j);
            (b.vx[l], b.vy[l], b.vz[l]) = (dv.x, dv.y, dv.z);
            (b.wx[l], b.wy[l], b.wz[l]) = (w.x, w.y, w.z);
            (b.hx[l], b.hy[l], b.hz[l]) = (h.x, h.y, h.z);
            b.norm_i[l] = at(v.norm, i);
            b.inv_i[l] = at(v.inv_norm, i);
            b.k_i[l] = at(v.k, i);
            b.lin_i[l] = at(v.lin, i);
            b.norm_j[l] = at(v.norm, j);
            b.inv_j[l] = at(v.inv_norm, j);
            b.k_j[l] = at(v.k, j);
            b.lin_j[l] = at(v.lin, j);
            if cx.uniform.is_none() {
                let c = cx.model.pair_constants(at(v.material, i), at(v.material, j));
                b.hertz[l] = c.hertz;
                b.damp_n[l] = c.damp_n;
                b.friction[l] = c.friction;
                b.slip[l] = c.slip;
                b.damp_t[l] = c.damp_t;
                b.rolling[l] = c.rolling;
            }
        }
    }
}

/// Computes the batch and adds its forces, torques, rolling factors and histories in lane
/// order; records every contact when asked.
fn flush(b: &mut Batch, cx: &Context, out: &mut Sink, mut record: Option<&mut PairRecord>) {
    compute_lanes(b, cx.uniform.as_ref(), cx.lanes);
    let (v, s) = (&cx.v, cx.s);
    let relative = s.rolling == RollingMode::Relative;
    let len = b.len.min(LANES);
    for l in 0..len {
        let (i, j) = (b.i[l] as usize, b.j[l] as usize);
        let force = Vec3::new(b.fx[l], b.fy[l], b.fz[l]);
        let mut ti = Vec3::new(b.tix[l], b.tiy[l], b.tiz[l]);
        let mut tj = Vec3::new(b.tjx[l], b.tjy[l], b.tjz[l]);
        if relative {
            let mu_r = cx.model.pair_constants(v.material[i], v.material[j]).rolling;
            if mu_r > 0.0 {
                let (ii, ij) = (v.inertia[i], v.inertia[j]);
                let m = rolling_torque(
                    mu_r,
                    b.fnorm[l],
                    v.spin[i] - v.spin[j],
                    ii * ij / (ii + ij),
                    s.dt,
                    s.omega_min,
                    s.max_contacts,
                );
                ti += m;
                tj -= m;
            }
        }
        let (fi, fj) = (b.roll_i[l], b.roll_j[l]);
        let (a, c, e) = (i - out.base, j - out.base, b.entry[l] as usize - out.hist_base);
        // SAFETY: a, c < out.f.len() = out.t.len() = out.roll.len() and e < out.hist.len()
        // (checked by `run_chunk` for every selected lane).
        unsafe {
            *at_mut(out.f, a) += force;
            *at_mut(out.f, c) -= force;
            *at_mut(out.t, a) += ti;
            *at_mut(out.t, c) += tj;
            *at_mut(out.roll, a) += fi;
            *at_mut(out.roll, c) += fj;
            *at_mut(out.hist, e) = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        }
        if let Some(r) = record.as_deref_mut() {
            let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
            r.i.push(i as u32);
            r.j.push(j as u32);
            r.force.push(force);
            r.torque_i.push(ti - fi * v.spin[i]);
            r.torque_j.push(tj - fj * v.spin[j]);
            r.point.push(v.pos[i] + (v.radius[i] - 0.5 * b.overlap[l]) * n);
        }
    }
    b.len = 0;
}

/// One chunk: rows `rows`, in batches of touching pairs (see the module head).
///
/// Checks the invariants the unchecked accesses of [`gather`] and [`flush`] rely on: the
/// rows lie inside the particles and inside `out`'s write range, the history slice is the
/// rows' entry range, and every selected j satisfies i < j < the end of the write range.
#[allow(clippy::too_many_arguments)]
fn run_chunk<const PERIODIC: bool>(
    cx: &Context,
    start: &[u32],
    row: &[u32],
    nbr: &[u32],
    rows: std::ops::Range<usize>,
    mut out: Sink,
    mut record: Option<&mut PairRecord>,
) -> usize {
    let v = &cx.v;
    let n = v.pos.len();
    let hi = out.base + out.f.len();
    assert!(rows.start == out.base && rows.end <= hi && hi <= n);
    assert!(out.t.len() == out.f.len() && out.roll.len() == out.f.len());
    let k_end = start[rows.end] as usize;
    assert!(out.hist_base == start[rows.start] as usize && out.hist.len() == k_end - out.hist_base);
    if out.zero {
        out.f.fill(Vec3::ZERO);
        out.t.fill(Vec3::ZERO);
        out.roll.fill(0.0);
    }
    let mut k = start[rows.start] as usize;
    let mut contacts = 0;
    BATCH.with(|cell| {
        let mut guard = cell.borrow_mut();
        let b: &mut Batch = &mut guard;
        while k < k_end {
            // 1. Select: entries k0..k, until the batch is full or the chunk ends; one flat
            //    loop over the entries with their rows from `row` (a loop per row cost a
            //    misprediction per particle at its variable-length exit).
            let k0 = k;
            b.len = 0;
            while k < k_end && b.len < LANES {
                // Each entry adds at most one lane.
                let stop = k_end.min(k + (LANES - b.len));
                for ((kk, &i), &j) in (k..stop).zip(&row[k..stop]).zip(&nbr[k..stop]) {
                    let (i, j) = (i as usize, j as usize);
                    assert!(
                        i >= rows.start && i < j && j < hi,
                        "neighbour list entry outside the chunk's write range"
                    );
                    // SAFETY: i < j < hi <= n.
                    let (d, rs) = unsafe { (at(v.pos, j) - at(v.pos, i), at(v.radius, i) + at(v.radius, j)) };
                    let d = if PERIODIC { cx.image.apply(d) } else { d };
                    let l = b.len.min(LANES - 1);
                    b.i[l] = i as u32;
                    b.j[l] = j as u32;
                    b.entry[l] = kk as u32;
                    b.len = l + (d.length_squared() < rs * rs) as usize;
                }
                k = stop;
            }
            // 2. Gather, then clear the walked histories (the touching ones are rewritten).
            gather::<PERIODIC>(b, cx, &out);
            out.hist[k0 - out.hist_base..k - out.hist_base].fill(Vec3::ZERO);
            contacts += b.len;
            // 3. Law and scatter.
            flush(b, cx, &mut out, record.as_deref_mut());
        }
    });
    contacts
}

/// Splits `data` at the sorted `cuts` (each ≤ len) into consecutive pieces.
fn split_at_cuts<'a, T>(mut data: &'a mut [T], cuts: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(cuts.len() + 1);
    let mut at = 0;
    for &c in cuts {
        let (a, b) = std::mem::take(&mut data).split_at_mut(c - at);
        out.push(a);
        data = b;
        at = c;
    }
    out.push(data);
    out
}

/// Pair forces and torques into `p.force`, `p.torque` (overwritten; the own-spin rolling
/// torques as summed factors in `rolling.factor`, applied by the wall loop); records every
/// contact into `record` when given (then serially). Returns the number of contacts.
pub(crate) fn pair_forces(
    nl: &mut NeighborList,
    p: &mut ParticleSet,
    rolling: &mut RollingState,
    model: &ContactModel,
    s: &StepConstants,
    parallel: bool,
    mut record: Option<&mut PairRecord>,
) -> usize {
    let n = p.len();
    let ParticleSet {
        position,
        velocity,
        spin: w,
        force,
        torque,
        radius,
        inv_mass,
        inertia,
        material,
        ..
    } = p;
    // Sized here, zeroed by the first colour's chunks (their write ranges cover every row).
    force.resize(n, Vec3::ZERO);
    torque.resize(n, Vec3::ZERO);
    let RollingState {
        norm,
        inv_norm,
        k,
        lin,
        factor,
    } = rolling;
    factor.resize(n, 0.0);
    let uniform = (model.n_materials() == 1).then(|| *model.pair_constants(0, 0));
    // The unchecked accesses of the chunk loop rely on every view having length n.
    for len in [
        position.len(),
        velocity.len(),
        w.len(),
        radius.len(),
        inv_mass.len(),
        inertia.len(),
        material.len(),
        norm.len(),
        inv_norm.len(),
        k.len(),
        lin.len(),
    ] {
        assert_eq!(len, n, "particle arrays of different lengths");
    }
    let cx = Context {
        v: Views {
            pos: position,
            vel: velocity,
            spin: w,
            radius,
            inv_mass,
            inertia,
            material,
            norm,
            inv_norm,
            k,
            lin,
        },
        model,
        s,
        uniform,
        lanes: LaneOptions {
            clamp: s.clamp,
            cap: s.cap,
            lever_to_point: s.lever_to_point,
            own_rolling: s.rolling == RollingMode::Own,
            omega_min: s.omega_min,
            inv_omega_min: 1.0 / s.omega_min,
            dt: s.hist_dt,
        },
        image: s.image.unwrap_or(MinimumImage::NONE),
    };
    let NeighborList {
        start,
        row,
        nbr,
        history,
        max_forward,
        ..
    } = nl;
    let (start, row, nbr): (&[u32], &[u32], &[u32]) = (start, row, nbr);
    let periodic = s.image.is_some();
    let run = |rows: std::ops::Range<usize>, sink: Sink, record: Option<&mut PairRecord>| {
        if periodic {
            run_chunk::<true>(&cx, start, row, nbr, rows, sink, record)
        } else {
            run_chunk::<false>(&cx, start, row, nbr, rows, sink, record)
        }
    };
    let chunk = (*max_forward).max(MIN_CHUNK);
    let bounds: Vec<usize> = (0..n).step_by(chunk).chain(std::iter::once(n)).collect();
    let m = bounds.len() - 1;
    let mut contacts = 0;
    for colour in 0..2 {
        // Write ranges [b_k, b_{k+2}) of this colour's chunks k, and their history ranges.
        let ks: Vec<usize> = (colour..m).step_by(2).collect();
        if ks.is_empty() {
            continue;
        }
        let cuts: Vec<usize> = ks.iter().map(|&k| bounds[k]).collect();
        let mut fs = split_at_cuts(force, &cuts).into_iter().skip(1);
        let mut ts = split_at_cuts(torque, &cuts).into_iter().skip(1);
        let mut rs = split_at_cuts(factor, &cuts).into_iter().skip(1);
        let hcuts: Vec<usize> = (1..m).map(|k| start[bounds[k]] as usize).collect();
        let mut hs: Vec<Option<&mut [Vec3]>> = split_at_cuts(history, &hcuts).into_iter().map(Some).collect();
        let jobs: Vec<_> = ks
            .iter()
            .map(|&k| {
                let rows = bounds[k]..bounds[k + 1];
                let sink = Sink {
                    zero: colour == 0,
                    base: bounds[k],
                    f: fs.next().unwrap(),
                    t: ts.next().unwrap(),
                    roll: rs.next().unwrap(),
                    hist_base: start[rows.start] as usize,
                    hist: hs[k].take().unwrap(),
                };
                (rows, sink)
            })
            .collect();
        contacts += if parallel && record.is_none() && jobs.len() > 1 {
            jobs.into_par_iter()
                .with_max_len(1)
                .map(|(rows, sink)| run(rows, sink, None))
                .sum::<usize>()
        } else {
            let mut c = 0;
            for (rows, sink) in jobs {
                c += run(rows, sink, record.as_deref_mut());
            }
            c
        };
    }
    contacts
}
