//! Sphere–wall contacts over the per-particle wall candidate lists.
//!
//! The geometry is [`grainfield_core::wall::WallShape::contact`]: contact point on the wall,
//! unit normal n from the particle centre into the wall, overlap. The wall is the body j of
//! the law, at rest, with m* = m_i, R* = R_i and v_c = v_i + R_i ω_i × n. Each particle's wall
//! contacts are added to its force after its pair contacts, in candidate order, so the serial
//! and parallel paths are bit-identical (each particle is handled by one thread only).

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use super::hertz_mindlin::{contact_forces, rolling_torque_own, ContactKinematics};
use super::sphere_sphere::RollingState;
use super::{ContactModel, StepConstants, WallRecord};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::wall::Wall;

/// One wall contact of particle i: (force, torque, point, normal), updating `hist`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn wall_contact(
    x: Vec3,
    v: Vec3,
    w: Vec3,
    radius: Real,
    mass: Real,
    inertia: Real,
    inv_inertia: Real,
    norm: (Real, Real),
    material: u16,
    wall: &Wall,
    model: &ContactModel,
    s: &StepConstants,
    hist: &mut Vec3,
) -> Option<(Vec3, Vec3, Vec3, Vec3)> {
    let Some(g) = wall.shape.contact(x, radius) else {
        if *hist != Vec3::ZERO {
            *hist = Vec3::ZERO;
        }
        return None;
    };
    let n = g.normal;
    let c = model.wall_constants(material, wall.material);
    let k = ContactKinematics {
        normal: n,
        overlap: g.overlap,
        velocity: v + (radius * w).cross(n),
        mass,
        radius,
    };
    let f = contact_forces(c, s.clamp, s.cap, &k, hist, s.hist_dt);
    let arm = if s.lever_to_point { radius - g.overlap } else { radius };
    let mut t = arm * n.cross(f.tangential);
    if c.rolling > 0.0 {
        // The wall does not spin: own and relative modes coincide.
        t += rolling_torque_own(
            c.rolling,
            f.normal,
            w,
            norm.0,
            norm.1,
            s.rolling_k * inv_inertia,
            inertia * s.rolling_lin,
            s.omega_min,
        );
    }
    Some((f.force, t, g.point, n))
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
    mut record: Option<&mut WallRecord>,
) -> usize {
    let NeighborList {
        wall_start,
        wall_index,
        wall_history,
        ..
    } = nl;
    let ParticleSet {
        position,
        velocity,
        spin,
        force,
        torque,
        radius,
        mass,
        inertia,
        inv_inertia,
        material,
        ..
    } = p;
    let (norm, inv_norm, factor) = (&rolling.norm, &rolling.inv_norm, &rolling.factor);
    let n = position.len();
    if parallel && record.is_none() {
        // Particles with candidates are few: chunk the particles, split the histories along.
        const CHUNK: usize = 2048;
        let mut chunks = Vec::with_capacity(n / CHUNK + 1);
        let mut hist: &mut [Vec3] = wall_history;
        let mut fs: &mut [Vec3] = force;
        let mut ts: &mut [Vec3] = torque;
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
        return chunks
            .into_par_iter()
            .map(|(rows, h, f, t)| {
                let base = wall_start[rows.start] as usize;
                let mut count = 0usize;
                for i in rows.clone() {
                    t[i - rows.start] -= factor[i] * spin[i];
                    for k in wall_start[i] as usize..wall_start[i + 1] as usize {
                        let wall = &walls[wall_index[k] as usize];
                        if let Some((fw, tw, _, _)) = wall_contact(
                            position[i],
                            velocity[i],
                            spin[i],
                            radius[i],
                            mass[i],
                            inertia[i],
                            inv_inertia[i],
                            (norm[i], inv_norm[i]),
                            material[i],
                            wall,
                            model,
                            s,
                            &mut h[k - base],
                        ) {
                            f[i - rows.start] += fw;
                            t[i - rows.start] += tw;
                            count += 1;
                        }
                    }
                }
                count
            })
            .sum();
    }
    let mut contacts = 0;
    for i in 0..n {
        torque[i] -= factor[i] * spin[i];
        for k in wall_start[i] as usize..wall_start[i + 1] as usize {
            let wi = wall_index[k];
            let wall = &walls[wi as usize];
            if let Some((fw, tw, point, normal)) = wall_contact(
                position[i],
                velocity[i],
                spin[i],
                radius[i],
                mass[i],
                inertia[i],
                inv_inertia[i],
                (norm[i], inv_norm[i]),
                material[i],
                wall,
                model,
                s,
                &mut wall_history[k],
            ) {
                force[i] += fw;
                torque[i] += tw;
                contacts += 1;
                if let Some(r) = record.as_deref_mut() {
                    r.particle.push(i as u32);
                    r.wall.push(wi);
                    r.force.push(fw);
                    r.point.push(point);
                    r.normal.push(normal);
                    r.torque.push(tw);
                }
            }
        }
    }
    contacts
}
