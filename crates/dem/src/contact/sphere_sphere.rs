//! Sphere–sphere contacts over the half neighbour list: what is specific to pairs.
//!
//! Each entry (i, j), j > i, adds f_ij to i and −f_ij to j (and m_ij, m_ji); the chunks of rows
//! and their two colours are `schedule::colour_chunks`. Within a chunk the entries
//! are walked in order in three passes per batch of `LANES` touching pairs:
//!
//! 1. *select*: the overlap test |r_j − r_i| < R_i + R_j of each entry, without a branch (the
//!    entry is always written to the next free lane, and the lane count advances by 0 or 1),
//!    so the unpredictable contact/no-contact outcome costs no mispredictions;
//! 2. *gather*: the touching pairs' data into the `Batch`; the histories of the entries
//!    walked are then cleared (open contacts keep zero);
//! 3. *law* (`lanes::compute`): the contact law, torques and own-spin rolling factors
//!    over the lanes; *flush*: forces, torques, rolling factors and histories added back in
//!    lane order.
//!
//! The own-spin rolling torques are only summed here as factors ([`super::rolling`]); the
//! recorded per-contact torques include their own −f ω terms.
//!
//! In a periodic box the branch d = r_j − r_i is the minimum image
//! ([`crate::periodic::MinimumImage`]) in the select and gather passes, so
//! forces, torques, contact points (r_i + (R_i − δ_n/2) n, possibly outside the box) and
//! branches are those of the nearest image. The chunk loop is compiled twice (a const
//! generic): without a periodic axis it does no periodic work at all.

use std::cell::RefCell;

use grainfield_core::{Real, Vec3};

use super::batch::{at, at_mut, Batch, LANES};
use super::hertz_mindlin::{contact_forces_uncapped, ContactKinematics};
use super::lanes::{compute, LaneLaw, LawOptions};
use super::rolling::{relative_torque, rolling_factor_own, RollingState};
use super::schedule::{colour_chunks, PairWrites};
use super::{ContactModel, LawConstants, PairRecord, RollingMode, StepConstants};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::periodic::MinimumImage;

/// The lanes only pairs have.
#[derive(Clone, Debug, Default)]
struct PairLanes {
    /// Particle j.
    j: [u32; LANES],
    // Inputs: branch d = r_j − r_i, R_i, R_j, 1/m_i + 1/m_j, R_i ω_i + R_j ω_j; |ω|, 1/|ω|,
    // k, lin of i and j (rolling).
    dx: [Real; LANES],
    dy: [Real; LANES],
    dz: [Real; LANES],
    ri: [Real; LANES],
    rj: [Real; LANES],
    im: [Real; LANES],
    wx: [Real; LANES],
    wy: [Real; LANES],
    wz: [Real; LANES],
    norm_i: [Real; LANES],
    inv_i: [Real; LANES],
    k_i: [Real; LANES],
    lin_i: [Real; LANES],
    norm_j: [Real; LANES],
    inv_j: [Real; LANES],
    k_j: [Real; LANES],
    lin_j: [Real; LANES],
    // Outputs: torques of the tangential force on i and j, own-spin rolling factors of i and
    // j.
    tix: [Real; LANES],
    tiy: [Real; LANES],
    tiz: [Real; LANES],
    tjx: [Real; LANES],
    tjy: [Real; LANES],
    tjz: [Real; LANES],
    roll_i: [Real; LANES],
    roll_j: [Real; LANES],
}

type PairBatch = Batch<PairLanes>;

thread_local! {
    /// One batch per worker thread, reused (its contents never outlive a [`flush`]).
    static BATCH: RefCell<Box<PairBatch>> = RefCell::new(PairBatch::boxed());
}

/// The pair law's options.
#[derive(Clone, Copy)]
struct PairOptions {
    law: LawOptions,
    lever_to_point: bool,
    /// Own-spin rolling factors wanted (false: relative mode, handled in the flush).
    own_rolling: bool,
    omega_min: Real,
    inv_omega_min: Real,
}

/// The lever arms of the tangential force on i and j.
#[inline(always)]
fn levers(ri: Real, rj: Real, overlap: Real, lever_to_point: bool) -> (Real, Real) {
    if lever_to_point {
        (ri - 0.5 * overlap, rj - 0.5 * overlap)
    } else {
        (ri, rj)
    }
}

impl LaneLaw for PairBatch {
    type Options = PairOptions;

    #[inline(always)]
    fn law<const UNIFORM: bool>(&mut self, uniform: &LawConstants, o: PairOptions) {
        let b = self;
        let len = b.len;
        assert!(len <= LANES);
        for l in 0..len {
            let x = &mut b.x;
            let d = Vec3::new(x.dx[l], x.dy[l], x.dz[l]);
            let d2 = d.length_squared();
            let dist = d2.sqrt();
            // Guards by `max`, not by selecting 1.0: LLVM splits a division by a select of a
            // constant into two divisions, the costliest vector operation here.
            let sdist = dist.max(1e-100);
            let (ri, rj, a) = (x.ri[l], x.rj[l], x.im[l]);
            let rs = ri + rj;
            // The history rotated into the plane normal to d, magnitude kept
            // (`tangential::rotate_into_plane` with n = d/|d|): with P = h|d|² − (h·d)d it is
            // P √(|h|²/|P|²). 1/|d|, m* = 1/a, R* = R_i R_j/(R_i + R_j) and 1/|P|² come from
            // one division.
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
            let v = Vec3::new(b.vx[l], b.vy[l], b.vz[l]) + Vec3::new(x.wx[l], x.wy[l], x.wz[l]).cross(n);
            let overlap = rs - dist;
            let k = ContactKinematics {
                normal: n,
                overlap,
                velocity: v,
                mass: rs * inv_ars,
                radius: ri * rj * a * inv_ars,
            };
            let c = b.constants.get::<UNIFORM>(l, uniform);
            let mut h = h0;
            let (f, over) = contact_forces_uncapped(&c, o.law.clamp, &k, rotated, &mut h, o.law.dt);
            let (ai, aj) = levers(ri, rj, overlap, o.lever_to_point);
            let nxt = n.cross(f.tangential);
            let m = c.rolling * f.normal.abs();
            let own = o.own_rolling && c.rolling > 0.0;
            let x = &mut b.x;
            let fi = rolling_factor_own(
                m,
                x.norm_i[l],
                x.inv_i[l],
                x.k_i[l],
                x.lin_i[l],
                o.omega_min,
                o.inv_omega_min,
            );
            let fj = rolling_factor_own(
                m,
                x.norm_j[l],
                x.inv_j[l],
                x.k_j[l],
                x.lin_j[l],
                o.omega_min,
                o.inv_omega_min,
            );
            x.roll_i[l] = if own { fi } else { 0.0 };
            x.roll_j[l] = if own { fj } else { 0.0 };
            (x.tix[l], x.tiy[l], x.tiz[l]) = (ai * nxt.x, ai * nxt.y, ai * nxt.z);
            (x.tjx[l], x.tjy[l], x.tjz[l]) = (aj * nxt.x, aj * nxt.y, aj * nxt.z);
            (b.nx[l], b.ny[l], b.nz[l]) = (n.x, n.y, n.z);
            b.overlap[l] = overlap;
            b.store(l, &f, over, o.law.cap, c.friction, h);
        }
    }

    /// The torques of the capped lanes are recomputed from the capped tangential force as in
    /// the law.
    fn cap(&mut self, o: PairOptions) {
        self.cap_lanes(|b, l, n, ft| {
            let x = &mut b.x;
            let (ai, aj) = levers(x.ri[l], x.rj[l], b.overlap[l], o.lever_to_point);
            let nxt = n.cross(ft);
            (x.tix[l], x.tiy[l], x.tiz[l]) = (ai * nxt.x, ai * nxt.y, ai * nxt.z);
            (x.tjx[l], x.tjy[l], x.tjz[l]) = (aj * nxt.x, aj * nxt.y, aj * nxt.z);
        });
    }
}

/// Read-only particle data the pair loop needs.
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

/// The per-call context of the chunk loop.
struct Context<'a> {
    v: Views<'a>,
    model: &'a ContactModel,
    s: &'a StepConstants,
    /// The law constants when the model has one material.
    uniform: Option<LawConstants>,
    lanes: PairOptions,
    /// The minimum image (used by the `PERIODIC = true` instances only).
    image: MinimumImage,
}

/// Gathers the selected lanes' inputs (their indices are in `b.i`, `b.x.j`, `b.entry`).
///
/// Requires (checked by [`run_chunk`]): every `b.i`, `b.x.j` < the particle count (the length
/// of every view) and every `b.entry` in `out`'s history range.
fn gather<const PERIODIC: bool>(b: &mut PairBatch, cx: &Context, out: &PairWrites) {
    let v = &cx.v;
    let len = b.len.min(LANES);
    for l in 0..len {
        let (i, j, e) = (b.i[l] as usize, b.x.j[l] as usize, b.entry[l] as usize - out.hist_base);
        // SAFETY: i, j < n = the length of every view and e < out.hist.len() (see above).
        unsafe {
            let d = at(v.pos, j) - at(v.pos, i);
            let d = if PERIODIC { cx.image.apply(d) } else { d };
            let (ri, rj) = (at(v.radius, i), at(v.radius, j));
            let dv = at(v.vel, i) - at(v.vel, j);
            let w = ri * at(v.spin, i) + rj * at(v.spin, j);
            let h = at(out.hist, e);
            let x = &mut b.x;
            (x.dx[l], x.dy[l], x.dz[l]) = (d.x, d.y, d.z);
            x.ri[l] = ri;
            x.rj[l] = rj;
            x.im[l] = at(v.inv_mass, i) + at(v.inv_mass, j);
            (x.wx[l], x.wy[l], x.wz[l]) = (w.x, w.y, w.z);
            x.norm_i[l] = at(v.norm, i);
            x.inv_i[l] = at(v.inv_norm, i);
            x.k_i[l] = at(v.k, i);
            x.lin_i[l] = at(v.lin, i);
            x.norm_j[l] = at(v.norm, j);
            x.inv_j[l] = at(v.inv_norm, j);
            x.k_j[l] = at(v.k, j);
            x.lin_j[l] = at(v.lin, j);
            (b.vx[l], b.vy[l], b.vz[l]) = (dv.x, dv.y, dv.z);
            (b.hx[l], b.hy[l], b.hz[l]) = (h.x, h.y, h.z);
            if cx.uniform.is_none() {
                let c = cx.model.pair_constants(at(v.material, i), at(v.material, j));
                b.constants.set(l, c);
            }
        }
    }
}

/// Computes the batch and adds its forces, torques, rolling factors and histories in lane
/// order; records every contact when asked.
fn flush(b: &mut PairBatch, cx: &Context, out: &mut PairWrites, mut record: Option<&mut PairRecord>) {
    compute(b, cx.uniform.as_ref(), cx.lanes);
    let (v, s) = (&cx.v, cx.s);
    let relative = s.rolling == RollingMode::Relative;
    let len = b.len.min(LANES);
    for l in 0..len {
        let x = &b.x;
        let (i, j) = (b.i[l] as usize, x.j[l] as usize);
        let force = Vec3::new(b.fx[l], b.fy[l], b.fz[l]);
        let mut ti = Vec3::new(x.tix[l], x.tiy[l], x.tiz[l]);
        let mut tj = Vec3::new(x.tjx[l], x.tjy[l], x.tjz[l]);
        if relative {
            let mu_r = cx.model.pair_constants(v.material[i], v.material[j]).rolling;
            if mu_r > 0.0 {
                let m = relative_torque(
                    mu_r,
                    b.fnorm[l],
                    (v.spin[i], v.spin[j]),
                    (v.inertia[i], v.inertia[j]),
                    s,
                );
                ti += m;
                tj -= m;
            }
        }
        let (fi, fj) = (x.roll_i[l], x.roll_j[l]);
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
    mut out: PairWrites,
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
        let b: &mut PairBatch = &mut guard;
        while k < k_end {
            // 1. Select: entries k0..k, until the batch is full or the chunk ends; one flat
            //    loop over the entries with their rows from `row` (a loop per row would
            //    mispredict once per particle at its variable-length exit).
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
                    b.x.j[l] = j as u32;
                    b.entry[l] = kk as u32;
                    b.len = l + (d.length_squared() < rs * rs) as usize;
                }
                k = stop;
            }
            // 2. Gather, then clear the walked histories (the touching ones are rewritten).
            gather::<PERIODIC>(b, cx, &out);
            out.hist[k0 - out.hist_base..k - out.hist_base].fill(Vec3::ZERO);
            contacts += b.len;
            // 3. Law and flush.
            flush(b, cx, &mut out, record.as_deref_mut());
        }
    });
    contacts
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
    record: Option<&mut PairRecord>,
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
        lanes: PairOptions {
            law: LawOptions::new(s),
            lever_to_point: s.lever_to_point,
            own_rolling: s.rolling == RollingMode::Own,
            omega_min: s.omega_min,
            inv_omega_min: 1.0 / s.omega_min,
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
    let run = |rows: std::ops::Range<usize>, writes: PairWrites, record: Option<&mut PairRecord>| {
        if periodic {
            run_chunk::<true>(&cx, start, row, nbr, rows, writes, record)
        } else {
            run_chunk::<false>(&cx, start, row, nbr, rows, writes, record)
        }
    };
    colour_chunks(
        start,
        *max_forward,
        force,
        torque,
        factor,
        history,
        parallel,
        record,
        run,
    )
}
