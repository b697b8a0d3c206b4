//! Sphere–wall contacts over the per-particle wall candidate lists.
//!
//! The geometry is [`grainfield_core::wall::WallShape::contact`]: contact point on the wall,
//! unit normal n from the particle centre into the wall, overlap. The wall is the body j of
//! the law, at rest, with m* = m_i, R* = R_i and v_c = v_i + R_i ω_i × n. Each particle's wall
//! contacts are added to its force after its pair contacts, in candidate order, so the serial
//! and parallel paths are bit-identical (each particle is handled by one thread only).
//!
//! Per chunk of particles the touching candidates are collected into batches (structure of
//! arrays), the law runs over a batch as one vectorisable loop (the Coulomb cap afterwards on
//! the lanes that need it, as in [`super::sphere_sphere`]), and the forces, torques and
//! histories are added back in candidate order.

use std::cell::RefCell;

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use super::hertz_mindlin::{contact_forces_uncapped, rolling_torque_own, ContactForces, ContactKinematics};
use super::sphere_sphere::RollingState;
use super::tangential::rotate_into_plane;
use super::{ContactModel, LawConstants, StepConstants, WallRecord};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::wall::Wall;

/// Lanes per batch of wall contacts.
const LANES: usize = 32;

/// A batch of touching wall candidates, structure-of-arrays.
struct WallBatch {
    len: usize,
    /// Particle (index in the chunk's rows), candidate entry, wall.
    i: [u32; LANES],
    entry: [u32; LANES],
    wall: [u32; LANES],
    // Inputs: normal, overlap, relative velocity at the contact, m_i, R_i, history,
    // law constants; the contact point (for records).
    nx: [Real; LANES],
    ny: [Real; LANES],
    nz: [Real; LANES],
    overlap: [Real; LANES],
    vx: [Real; LANES],
    vy: [Real; LANES],
    vz: [Real; LANES],
    mass: [Real; LANES],
    radius: [Real; LANES],
    hx: [Real; LANES],
    hy: [Real; LANES],
    hz: [Real; LANES],
    hertz: [Real; LANES],
    damp_n: [Real; LANES],
    friction: [Real; LANES],
    slip: [Real; LANES],
    damp_t: [Real; LANES],
    rolling: [Real; LANES],
    point: [Vec3; LANES],
    // Outputs: force, tangential force, normal force, μ_s |F_cn|, cap flag (history in h*).
    fx: [Real; LANES],
    fy: [Real; LANES],
    fz: [Real; LANES],
    tx: [Real; LANES],
    ty: [Real; LANES],
    tz: [Real; LANES],
    fnorm: [Real; LANES],
    mu_f: [Real; LANES],
    over: [Real; LANES],
}

impl WallBatch {
    fn new() -> Box<Self> {
        const Z: [Real; LANES] = [0.0; LANES];
        const U: [u32; LANES] = [0; LANES];
        Box::new(WallBatch {
            len: 0,
            i: U,
            entry: U,
            wall: U,
            nx: Z,
            ny: Z,
            nz: Z,
            overlap: Z,
            vx: Z,
            vy: Z,
            vz: Z,
            mass: Z,
            radius: Z,
            hx: Z,
            hy: Z,
            hz: Z,
            hertz: Z,
            damp_n: Z,
            friction: Z,
            slip: Z,
            damp_t: Z,
            rolling: Z,
            point: [Vec3::ZERO; LANES],
            fx: Z,
            fy: Z,
            fz: Z,
            tx: Z,
            ty: Z,
            tz: Z,
            fnorm: Z,
            mu_f: Z,
            over: Z,
        })
    }
}

thread_local! {
    /// One wall batch per worker thread, reused.
    static WALL_BATCH: RefCell<Box<WallBatch>> = RefCell::new(WallBatch::new());
}

/// The law on every lane, then the Coulomb cap where it applies.
#[inline(always)]
fn wall_lanes_body(b: &mut WallBatch, clamp: bool, cap: bool, dt: Real) {
    let len = b.len.min(LANES);
    for l in 0..len {
        let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
        let k = ContactKinematics {
            normal: n,
            overlap: b.overlap[l],
            velocity: Vec3::new(b.vx[l], b.vy[l], b.vz[l]),
            mass: b.mass[l],
            radius: b.radius[l],
        };
        let c = LawConstants {
            hertz: b.hertz[l],
            damp_n: b.damp_n[l],
            friction: b.friction[l],
            slip: b.slip[l],
            damp_t: b.damp_t[l],
            rolling: b.rolling[l],
            effective_modulus: 0.0,
        };
        let mut h = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        let rotated = rotate_into_plane(h, n);
        let (f, over) = contact_forces_uncapped(&c, clamp, &k, rotated, &mut h, dt);
        b.over[l] = if cap && over { 1.0 } else { 0.0 };
        b.mu_f[l] = c.friction * f.elastic_normal;
        b.fx[l] = f.force.x;
        b.fy[l] = f.force.y;
        b.fz[l] = f.force.z;
        b.tx[l] = f.tangential.x;
        b.ty[l] = f.tangential.y;
        b.tz[l] = f.tangential.z;
        b.fnorm[l] = f.normal;
        b.hx[l] = h.x;
        b.hy[l] = h.y;
        b.hz[l] = h.z;
    }
    for l in 0..len {
        if b.over[l] == 0.0 {
            continue;
        }
        let f = ContactForces {
            force: Vec3::ZERO,
            normal: b.fnorm[l],
            tangential: Vec3::new(b.tx[l], b.ty[l], b.tz[l]),
            elastic_normal: 0.0,
        }
        .capped(b.mu_f[l], Vec3::new(b.nx[l], b.ny[l], b.nz[l]));
        (b.fx[l], b.fy[l], b.fz[l]) = (f.force.x, f.force.y, f.force.z);
        (b.tx[l], b.ty[l], b.tz[l]) = (f.tangential.x, f.tangential.y, f.tangential.z);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn wall_lanes_avx2(b: &mut WallBatch, clamp: bool, cap: bool, dt: Real) {
    wall_lanes_body(b, clamp, cap, dt)
}

/// [`wall_lanes_body`], 4-wide with AVX2 when the CPU has it (the same IEEE operations).
fn wall_lanes(b: &mut WallBatch, clamp: bool, cap: bool, dt: Real) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { wall_lanes_avx2(b, clamp, cap, dt) };
        return;
    }
    wall_lanes_body(b, clamp, cap, dt)
}

/// What a chunk of particles reads.
struct WallContext<'a> {
    p: &'a ParticleSet,
    rolling: &'a RollingState,
    walls: &'a [Wall],
    model: &'a ContactModel,
    s: &'a StepConstants,
    wall_start: &'a [u32],
    wall_index: &'a [u32],
}

/// Computes the batch and adds its forces, torques (tangential lever and rolling friction)
/// and histories, in candidate order; `r0` is the chunk's first particle, `h0` its first
/// candidate entry.
#[allow(clippy::too_many_arguments)]
fn flush_walls(
    b: &mut WallBatch,
    cx: &WallContext,
    r0: usize,
    h0: usize,
    f: &mut [Vec3],
    t: &mut [Vec3],
    hist: &mut [Vec3],
    mut record: Option<&mut WallRecord>,
) {
    let s = cx.s;
    wall_lanes(b, s.clamp, s.cap, s.hist_dt);
    let (p, input) = (cx.p, cx.rolling);
    for l in 0..b.len.min(LANES) {
        let i = b.i[l] as usize;
        let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
        let force = Vec3::new(b.fx[l], b.fy[l], b.fz[l]);
        let ft = Vec3::new(b.tx[l], b.ty[l], b.tz[l]);
        let radius = b.radius[l];
        let arm = if s.lever_to_point {
            radius - b.overlap[l]
        } else {
            radius
        };
        let mut tw = arm * n.cross(ft);
        let mu_r = b.rolling[l];
        if mu_r > 0.0 {
            // The wall does not spin: own and relative modes coincide.
            tw += rolling_torque_own(
                mu_r,
                b.fnorm[l],
                p.spin[i],
                input.norm[i],
                input.inv_norm[i],
                s.rolling_k * p.inv_inertia[i],
                p.inertia[i] * s.rolling_lin,
                s.omega_min,
            );
        }
        f[i - r0] += force;
        t[i - r0] += tw;
        hist[b.entry[l] as usize - h0] = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        if let Some(r) = record.as_deref_mut() {
            r.particle.push(i as u32);
            r.wall.push(b.wall[l]);
            r.force.push(force);
            r.point.push(b.point[l]);
            r.normal.push(n);
            r.torque.push(tw);
        }
    }
    b.len = 0;
}

/// The particles `rows` (forces `f`, torques `t` and wall histories `hist` of the rows):
/// first the own-spin rolling torques of their pair contacts, then their wall contacts.
/// Returns the number of wall contacts.
fn wall_chunk(
    cx: &WallContext,
    rows: std::ops::Range<usize>,
    f: &mut [Vec3],
    t: &mut [Vec3],
    hist: &mut [Vec3],
    mut record: Option<&mut WallRecord>,
) -> usize {
    let (p, r0) = (cx.p, rows.start);
    let h0 = cx.wall_start[r0] as usize;
    let factor = &cx.rolling.factor;
    for i in rows.clone() {
        t[i - r0] -= factor[i] * p.spin[i];
    }
    let mut contacts = 0;
    WALL_BATCH.with(|cell| {
        let mut guard = cell.borrow_mut();
        let b: &mut WallBatch = &mut guard;
        b.len = 0;
        for i in rows.clone() {
            let (s, e) = (cx.wall_start[i] as usize, cx.wall_start[i + 1] as usize);
            if s == e {
                continue;
            }
            let (x, radius) = (p.position[i], p.radius[i]);
            for k in s..e {
                let w = cx.wall_index[k];
                let wall = &cx.walls[w as usize];
                let h = &mut hist[k - h0];
                let Some(g) = wall.shape.contact(x, radius) else {
                    if *h != Vec3::ZERO {
                        *h = Vec3::ZERO;
                    }
                    continue;
                };
                let n = g.normal;
                let c = cx.model.wall_constants(p.material[i], wall.material);
                let v = p.velocity[i] + (radius * p.spin[i]).cross(n);
                let l = b.len;
                b.i[l] = i as u32;
                b.entry[l] = k as u32;
                b.wall[l] = w;
                (b.nx[l], b.ny[l], b.nz[l]) = (n.x, n.y, n.z);
                b.overlap[l] = g.overlap;
                (b.vx[l], b.vy[l], b.vz[l]) = (v.x, v.y, v.z);
                b.mass[l] = p.mass[i];
                b.radius[l] = radius;
                (b.hx[l], b.hy[l], b.hz[l]) = (h.x, h.y, h.z);
                b.hertz[l] = c.hertz;
                b.damp_n[l] = c.damp_n;
                b.friction[l] = c.friction;
                b.slip[l] = c.slip;
                b.damp_t[l] = c.damp_t;
                b.rolling[l] = c.rolling;
                b.point[l] = g.point;
                b.len += 1;
                contacts += 1;
                if b.len == LANES {
                    flush_walls(b, cx, r0, h0, f, t, hist, record.as_deref_mut());
                }
            }
        }
        flush_walls(b, cx, r0, h0, f, t, hist, record);
    });
    contacts
}

/// Adds the own-spin rolling torques of the pair contacts, −(Σ f) ω_i from
/// `rolling.factor`, and then the wall forces and torques to `p.force`, `p.torque`; records
/// contacts when asked. Must follow [`super::sphere_sphere::pair_forces`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_forces(
    nl: &mut NeighborList,
    p: &mut ParticleSet,
    rolling: &RollingState,
    walls: &[Wall],
    model: &ContactModel,
    s: &StepConstants,
    parallel: bool,
    record: Option<&mut WallRecord>,
) -> usize {
    let NeighborList {
        wall_start,
        wall_index,
        wall_history,
        ..
    } = nl;
    let n = p.len();
    // The forces and torques are split off the particles; the chunk loop reads the rest.
    let mut force = std::mem::take(&mut p.force);
    let mut torque = std::mem::take(&mut p.torque);
    let cx = WallContext {
        p,
        rolling,
        walls,
        model,
        s,
        wall_start,
        wall_index,
    };
    let contacts = if parallel && record.is_none() {
        // Chunks of particles; the histories are split along.
        const CHUNK: usize = 2048;
        let mut chunks = Vec::with_capacity(n / CHUNK + 1);
        let mut hist: &mut [Vec3] = wall_history;
        let mut fs: &mut [Vec3] = &mut force;
        let mut ts: &mut [Vec3] = &mut torque;
        let mut r0 = 0;
        while r0 < n {
            let r1 = (r0 + CHUNK).min(n);
            let len = (wall_start[r1] - wall_start[r0]) as usize;
            let (h, hr) = std::mem::take(&mut hist).split_at_mut(len);
            let (f, fr) = std::mem::take(&mut fs).split_at_mut(r1 - r0);
            let (t, tr) = std::mem::take(&mut ts).split_at_mut(r1 - r0);
            hist = hr;
            fs = fr;
            ts = tr;
            chunks.push((r0..r1, h, f, t));
            r0 = r1;
        }
        chunks
            .into_par_iter()
            .map(|(rows, h, f, t)| wall_chunk(&cx, rows, f, t, h, None))
            .sum()
    } else {
        wall_chunk(&cx, 0..n, &mut force, &mut torque, wall_history, record)
    };
    p.force = force;
    p.torque = torque;
    contacts
}
