//! Sphere–wall contacts over the per-particle wall candidate lists: what is specific to walls.
//!
//! The geometry is [`grainfield_core::wall::WallShape::contact`]: contact point on the wall,
//! unit normal n from the particle centre into the wall, overlap. The wall is the body j of
//! the law, at rest, with m* = m_i, R* = R_i and v_c = v_i + R_i ω_i × n. Each particle's wall
//! contacts are added to its force after its pair contacts, in candidate order; the chunks of
//! particles are `schedule::particle_chunks` (each particle is handled by one thread
//! only). Per chunk the touching candidates are gathered into a `Batch`, the law runs over it
//! (`lanes::compute`) and the forces, torques and histories are flushed back in
//! candidate order.

use std::cell::RefCell;

use grainfield_core::{Real, Vec3};

use super::batch::{Batch, LANES};
use super::hertz_mindlin::{contact_forces_uncapped, ContactKinematics};
use super::lanes::{compute, LaneLaw, LawOptions};
use super::rolling::RollingState;
use super::schedule::particle_chunks;
use super::tangential::rotate_into_plane;
use super::{ContactModel, LawConstants, StepConstants, WallRecord};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::wall::Wall;

/// The lanes only wall contacts have.
#[derive(Clone, Debug, Default)]
struct WallLanes {
    /// Wall index.
    wall: [u32; LANES],
    /// m_i, R_i, the contact point (for records).
    mass: [Real; LANES],
    radius: [Real; LANES],
    point: [Vec3; LANES],
}

type WallBatch = Batch<WallLanes>;

thread_local! {
    /// One wall batch per worker thread, reused.
    static WALL_BATCH: RefCell<Box<WallBatch>> = RefCell::new(WallBatch::boxed());
}

impl LaneLaw for WallBatch {
    type Options = LawOptions;

    #[inline(always)]
    fn law<const UNIFORM: bool>(&mut self, uniform: &LawConstants, o: LawOptions) {
        let b = self;
        let len = b.len.min(LANES);
        for l in 0..len {
            let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
            let k = ContactKinematics {
                normal: n,
                overlap: b.overlap[l],
                velocity: Vec3::new(b.vx[l], b.vy[l], b.vz[l]),
                mass: b.x.mass[l],
                radius: b.x.radius[l],
            };
            let c = b.constants.get::<UNIFORM>(l, uniform);
            let mut h = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
            let rotated = rotate_into_plane(h, n);
            let (f, over) = contact_forces_uncapped(&c, o.clamp, &k, rotated, &mut h, o.dt);
            b.store(l, &f, over, o.cap, c.friction, h);
        }
    }

    /// The torque of a wall contact is computed in the flush, from the capped force.
    fn cap(&mut self, _: LawOptions) {
        self.cap_lanes(|_, _, _, _| {});
    }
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
fn flush(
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
    compute(b, None, LawOptions::new(s));
    let p = cx.p;
    for l in 0..b.len.min(LANES) {
        let i = b.i[l] as usize;
        let n = Vec3::new(b.nx[l], b.ny[l], b.nz[l]);
        let force = Vec3::new(b.fx[l], b.fy[l], b.fz[l]);
        let ft = Vec3::new(b.ftx[l], b.fty[l], b.ftz[l]);
        let radius = b.x.radius[l];
        let arm = if s.lever_to_point {
            radius - b.overlap[l]
        } else {
            radius
        };
        let mut tw = arm * n.cross(ft);
        let mu_r = b.constants.rolling[l];
        if mu_r > 0.0 {
            tw += cx.rolling.wall_torque(i, mu_r, b.fnorm[l], p.spin[i], s);
        }
        f[i - r0] += force;
        t[i - r0] += tw;
        hist[b.entry[l] as usize - h0] = Vec3::new(b.hx[l], b.hy[l], b.hz[l]);
        if let Some(r) = record.as_deref_mut() {
            r.particle.push(i as u32);
            r.wall.push(b.x.wall[l]);
            r.force.push(force);
            r.point.push(b.x.point[l]);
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
    cx.rolling.add_pair_torques(&p.spin, rows.clone(), t);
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
                (b.nx[l], b.ny[l], b.nz[l]) = (n.x, n.y, n.z);
                b.overlap[l] = g.overlap;
                (b.vx[l], b.vy[l], b.vz[l]) = (v.x, v.y, v.z);
                (b.hx[l], b.hy[l], b.hz[l]) = (h.x, h.y, h.z);
                b.constants.set(l, c);
                b.x.wall[l] = w;
                b.x.mass[l] = p.mass[i];
                b.x.radius[l] = radius;
                b.x.point[l] = g.point;
                b.len += 1;
                contacts += 1;
                if b.len == LANES {
                    flush(b, cx, r0, h0, f, t, hist, record.as_deref_mut());
                }
            }
        }
        flush(b, cx, r0, h0, f, t, hist, record);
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
    let run = |rows, f: &mut [Vec3], t: &mut [Vec3], h: &mut [Vec3], record: Option<&mut WallRecord>| {
        wall_chunk(&cx, rows, f, t, h, record)
    };
    let contacts = particle_chunks(wall_start, &mut force, &mut torque, wall_history, parallel, record, run);
    p.force = force;
    p.torque = torque;
    contacts
}
