//! Sphere–sphere contacts over the half neighbour list.
//!
//! Each entry (i, j), j > i, adds f_ij to i and −f_ij to j (and m_ij, m_ji). Rows are cut into
//! chunks of at least L rows, L the largest j − i of the list (after the spatial sort, about
//! two layers of cells), so a chunk's rows only write to itself and the next chunk. The chunks
//! are processed in two colours: first every even chunk (in parallel: their write ranges
//! [chunk k, chunk k + 2) are disjoint), then every odd one. Within a chunk the rows run in
//! order; the touching pairs they find are collected into batches of 64, the law runs over a
//! batch as one vectorisable loop, and the batch's forces are added in the order found.
//!
//! The chunking depends only on the list, never on the thread count, and the serial path runs
//! the same schedule on one thread: every force is summed in the same order with the same
//! operands, so serial and parallel results agree to the last bit, for any thread count.

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use super::hertz_mindlin::{contact_forces, rolling_torque, rolling_torque_own, ContactKinematics};
use super::{ContactModel, LawConstants, PairRecord, RollingMode, StepConstants};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;

/// Smallest chunk (rows).
const MIN_CHUNK: usize = 1024;

/// Per-particle |ω| and 1/|ω| (0 for ω = 0) at the force evaluation.
#[derive(Clone, Debug, Default)]
pub(crate) struct SpinNorms {
    pub norm: Vec<Real>,
    pub inv_norm: Vec<Real>,
}

impl SpinNorms {
    pub fn update(&mut self, spin: &[Vec3], parallel: bool) {
        let n = spin.len();
        self.norm.resize(n, 0.0);
        self.inv_norm.resize(n, 0.0);
        let one = |(w, (a, b)): (&Vec3, (&mut Real, &mut Real))| {
            let l = w.length();
            *a = l;
            *b = if l > 0.0 { 1.0 / l } else { 0.0 };
        };
        if parallel {
            spin.par_iter()
                .zip(self.norm.par_iter_mut().zip(self.inv_norm.par_iter_mut()))
                .with_min_len(4096)
                .for_each(one);
        } else {
            spin.iter()
                .zip(self.norm.iter_mut().zip(self.inv_norm.iter_mut()))
                .for_each(one);
        }
    }
}

/// Lanes per batch of contacts.
const LANES: usize = 64;

/// A batch of touching pairs, structure-of-arrays, so that the law runs as a vectorisable
/// loop over independent contacts (the divisions and square roots dominate the cost; in
/// lock-step they pipeline instead of forming one long dependency chain per contact).
struct Batch {
    len: usize,
    i: [u32; LANES],
    j: [u32; LANES],
    entry: [u32; LANES],
    // Inputs: branch d = r_j − r_i, R_i + R_j, 1/m_i + 1/m_j, R_i R_j, v_i − v_j,
    // R_i ω_i + R_j ω_j, history, law constants.
    dx: [Real; LANES],
    dy: [Real; LANES],
    dz: [Real; LANES],
    rs: [Real; LANES],
    im: [Real; LANES],
    rr: [Real; LANES],
    vx: [Real; LANES],
    vy: [Real; LANES],
    vz: [Real; LANES],
    wx: [Real; LANES],
    wy: [Real; LANES],
    wz: [Real; LANES],
    hx: [Real; LANES],
    hy: [Real; LANES],
    hz: [Real; LANES],
    hertz: [Real; LANES],
    damp_n: [Real; LANES],
    friction: [Real; LANES],
    slip: [Real; LANES],
    damp_t: [Real; LANES],
    // Outputs: force on i, tangential force, normal force, normal, overlap (history in h*).
    fx: [Real; LANES],
    fy: [Real; LANES],
    fz: [Real; LANES],
    tx: [Real; LANES],
    ty: [Real; LANES],
    tz: [Real; LANES],
    fnorm: [Real; LANES],
    nx: [Real; LANES],
    ny: [Real; LANES],
    nz: [Real; LANES],
    overlap: [Real; LANES],
}

impl Batch {
    fn new() -> Box<Self> {
        const Z: [Real; LANES] = [0.0; LANES];
        Box::new(Batch {
            len: 0,
            i: [0; LANES],
            j: [0; LANES],
            entry: [0; LANES],
            dx: Z,
            dy: Z,
            dz: Z,
            rs: Z,
            im: Z,
            rr: Z,
            vx: Z,
            vy: Z,
            vz: Z,
            wx: Z,
            wy: Z,
            wz: Z,
            hx: Z,
            hy: Z,
            hz: Z,
            hertz: Z,
            damp_n: Z,
            friction: Z,
            slip: Z,
            damp_t: Z,
            fx: Z,
            fy: Z,
            fz: Z,
            tx: Z,
            ty: Z,
            tz: Z,
            fnorm: Z,
            nx: Z,
            ny: Z,
            nz: Z,
            overlap: Z,
        })
    }
}

/// The law on every lane (see [`compute_lanes`]).
#[inline(always)]
fn lanes_body(b: &mut Batch, clamp: bool, cap: bool, dt: Real) {
    let len = b.len;
    assert!(len <= LANES);
    for l in 0..len {
        let d = Vec3::new(b.dx[l], b.dy[l], b.dz[l]);
        let dist = d.length_squared().sqrt();
        let sdist = if dist > 0.0 { dist } else { 1.0 };
        let (a, rs) = (b.im[l], b.rs[l]);
        // 1/|d|, m* = 1/a and R* = R_i R_j/(R_i + R_j) from one division.
        let inv = 1.0 / (sdist * a * rs);
        let n = d * (a * rs * inv);
        let inv_ars = sdist * inv;
        let v = Vec3::new(b.vx[l], b.vy[l], b.vz[l]) + Vec3::new(b.wx[l], b.wy[l], b.wz[l]).cross(n);
        let k = ContactKinematics {
            normal: n,
            overlap: rs - dist,
            velocity: v,
            mass: rs * inv_ars,
            radius: b.rr[l] * a * inv_ars,
        };
        let c = LawConstants {
            hertz: b.hertz[l],
            damp_n: b.damp_n[l],
            friction: b.friction[l],
            slip: b.slip[l],
            damp_t: b.damp_t[l],
            rolling: 0.0,
            effective_modulus: 0.0,
        };
        let mut h = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        let f = contact_forces(&c, clamp, cap, &k, &mut h, dt);
        b.fx[l] = f.force.x;
        b.fy[l] = f.force.y;
        b.fz[l] = f.force.z;
        b.tx[l] = f.tangential.x;
        b.ty[l] = f.tangential.y;
        b.tz[l] = f.tangential.z;
        b.fnorm[l] = f.normal;
        b.nx[l] = n.x;
        b.ny[l] = n.y;
        b.nz[l] = n.z;
        b.overlap[l] = k.overlap;
        b.hx[l] = h.x;
        b.hy[l] = h.y;
        b.hz[l] = h.z;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lanes_avx2(b: &mut Batch, clamp: bool, cap: bool, dt: Real) {
    lanes_body(b, clamp, cap, dt)
}

/// Runs the law on every lane. Uses 4-wide AVX2 when the CPU has it; the operations are the
/// same IEEE operations lane by lane (no fused multiply-add), so results do not depend on it.
fn compute_lanes(b: &mut Batch, clamp: bool, cap: bool, dt: Real) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { lanes_avx2(b, clamp, cap, dt) };
        return;
    }
    lanes_body(b, clamp, cap, dt)
}

/// Read-only particle data the pair kernel needs.
struct Views<'a> {
    pos: &'a [Vec3],
    vel: &'a [Vec3],
    spin: &'a [Vec3],
    radius: &'a [Real],
    inv_mass: &'a [Real],
    inertia: &'a [Real],
    inv_inertia: &'a [Real],
    material: &'a [u16],
    norm: &'a [Real],
    inv_norm: &'a [Real],
}

/// Where a chunk writes: forces and torques from particle `base` on, histories from entry
/// `hist_base` on.
struct Sink<'a> {
    base: usize,
    f: &'a mut [Vec3],
    t: &'a mut [Vec3],
    hist_base: usize,
    hist: &'a mut [Vec3],
}

/// Computes the batch and adds its forces and torques in lane order.
fn flush(
    b: &mut Batch,
    v: &Views,
    model: &ContactModel,
    s: &StepConstants,
    out: &mut Sink,
    mut record: Option<&mut PairRecord>,
) {
    compute_lanes(b, s.clamp, s.cap, s.hist_dt);
    for l in 0..b.len {
        let (i, j) = (b.i[l] as usize, b.j[l] as usize);
        let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
        let force = Vec3::new(b.fx[l], b.fy[l], b.fz[l]);
        let ft = Vec3::new(b.tx[l], b.ty[l], b.tz[l]);
        let overlap = b.overlap[l];
        let (ri, rj) = (v.radius[i], v.radius[j]);
        let (ai, aj) = if s.lever_to_point {
            (ri - 0.5 * overlap, rj - 0.5 * overlap)
        } else {
            (ri, rj)
        };
        let nxt = n.cross(ft);
        let mut ti = ai * nxt;
        let mut tj = aj * nxt;
        let mu_r = model.pair_constants(v.material[i], v.material[j]).rolling;
        if mu_r > 0.0 {
            let fnorm = b.fnorm[l];
            let (wi, wj) = (v.spin[i], v.spin[j]);
            match s.rolling {
                RollingMode::Own => {
                    ti += rolling_torque_own(
                        mu_r,
                        fnorm,
                        wi,
                        v.norm[i],
                        v.inv_norm[i],
                        s.rolling_k * v.inv_inertia[i],
                        v.inertia[i] * s.rolling_lin,
                        s.omega_min,
                    );
                    tj += rolling_torque_own(
                        mu_r,
                        fnorm,
                        wj,
                        v.norm[j],
                        v.inv_norm[j],
                        s.rolling_k * v.inv_inertia[j],
                        v.inertia[j] * s.rolling_lin,
                        s.omega_min,
                    );
                }
                RollingMode::Relative => {
                    let (ii, ij) = (v.inertia[i], v.inertia[j]);
                    let m = rolling_torque(
                        mu_r,
                        fnorm,
                        wi - wj,
                        ii * ij / (ii + ij),
                        s.dt,
                        s.omega_min,
                        s.max_contacts,
                    );
                    ti += m;
                    tj -= m;
                }
            }
        }
        out.f[i - out.base] += force;
        out.f[j - out.base] -= force;
        out.t[i - out.base] += ti;
        out.t[j - out.base] += tj;
        out.hist[b.entry[l] as usize - out.hist_base] = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        if let Some(r) = record.as_deref_mut() {
            r.i.push(i as u32);
            r.j.push(j as u32);
            r.force.push(force);
            r.torque_i.push(ti);
            r.torque_j.push(tj);
            r.point.push(v.pos[i] + (ri - 0.5 * overlap) * n);
        }
    }
    b.len = 0;
}

/// One chunk: rows `rows`; touching pairs are collected into batches, computed, and added in
/// the order they were found.
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn run_chunk(
    v: &Views,
    model: &ContactModel,
    s: &StepConstants,
    start: &[u32],
    nbr: &[u32],
    rows: std::ops::Range<usize>,
    mut out: Sink,
    mut record: Option<&mut PairRecord>,
) -> usize {
    let mut b = Batch::new();
    let mut contacts = 0;
    for i in rows {
        let (xi, ri) = (v.pos[i], v.radius[i]);
        let (vi, wi, imi, mi) = (v.vel[i], ri * v.spin[i], v.inv_mass[i], v.material[i]);
        for k in start[i] as usize..start[i + 1] as usize {
            let j = nbr[k] as usize;
            let rj = v.radius[j];
            let d = v.pos[j] - xi;
            let rs = ri + rj;
            let hist = &mut out.hist[k - out.hist_base];
            if d.length_squared() >= rs * rs {
                if *hist != Vec3::ZERO {
                    *hist = Vec3::ZERO;
                }
                continue;
            }
            contacts += 1;
            let l = b.len;
            let c = model.pair_constants(mi, v.material[j]);
            let dv = vi - v.vel[j];
            let w = wi + rj * v.spin[j];
            b.i[l] = i as u32;
            b.j[l] = j as u32;
            b.entry[l] = k as u32;
            (b.dx[l], b.dy[l], b.dz[l]) = (d.x, d.y, d.z);
            b.rs[l] = rs;
            b.im[l] = imi + v.inv_mass[j];
            b.rr[l] = ri * rj;
            (b.vx[l], b.vy[l], b.vz[l]) = (dv.x, dv.y, dv.z);
            (b.wx[l], b.wy[l], b.wz[l]) = (w.x, w.y, w.z);
            (b.hx[l], b.hy[l], b.hz[l]) = (hist.x, hist.y, hist.z);
            b.hertz[l] = c.hertz;
            b.damp_n[l] = c.damp_n;
            b.friction[l] = c.friction;
            b.slip[l] = c.slip;
            b.damp_t[l] = c.damp_t;
            b.len += 1;
            if b.len == LANES {
                flush(&mut b, v, model, s, &mut out, record.as_deref_mut());
            }
        }
    }
    flush(&mut b, v, model, s, &mut out, record);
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

/// Pair forces and torques into `p.force`, `p.torque` (overwritten); records every contact
/// into `record` when given (then serially). Returns the number of contacts.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_forces(
    nl: &mut NeighborList,
    p: &mut ParticleSet,
    spin: &SpinNorms,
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
        inv_inertia,
        material,
        ..
    } = p;
    force.clear();
    force.resize(n, Vec3::ZERO);
    torque.clear();
    torque.resize(n, Vec3::ZERO);
    let v = Views {
        pos: position,
        vel: velocity,
        spin: w,
        radius,
        inv_mass,
        inertia,
        inv_inertia,
        material,
        norm: &spin.norm,
        inv_norm: &spin.inv_norm,
    };
    let NeighborList {
        start,
        nbr,
        history,
        max_forward,
        ..
    } = nl;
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
        let hcuts: Vec<usize> = (1..m).map(|k| start[bounds[k]] as usize).collect();
        let mut hs: Vec<Option<&mut [Vec3]>> = split_at_cuts(history, &hcuts).into_iter().map(Some).collect();
        let jobs: Vec<_> = ks
            .iter()
            .map(|&k| {
                (
                    bounds[k]..bounds[k + 1],
                    bounds[k],
                    fs.next().unwrap(),
                    ts.next().unwrap(),
                    hs[k].take().unwrap(),
                )
            })
            .collect();
        contacts += if parallel && record.is_none() && jobs.len() > 1 {
            jobs.into_par_iter()
                .map(|(rows, base, f, t, hist)| {
                    let hist_base = start[rows.start] as usize;
                    run_chunk(
                        &v,
                        model,
                        s,
                        start,
                        nbr,
                        rows,
                        Sink {
                            base,
                            f,
                            t,
                            hist_base,
                            hist,
                        },
                        None,
                    )
                })
                .sum::<usize>()
        } else {
            let mut c = 0;
            for (rows, base, f, t, hist) in jobs {
                let hist_base = start[rows.start] as usize;
                c += run_chunk(
                    &v,
                    model,
                    s,
                    start,
                    nbr,
                    rows,
                    Sink {
                        base,
                        f,
                        t,
                        hist_base,
                        hist,
                    },
                    record.as_deref_mut(),
                );
            }
            c
        };
    }
    contacts
}
