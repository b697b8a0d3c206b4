//! Time integration: velocity Verlet for translation and rotation of spheres.
//!
//! One step of Δt, with a = F/m + g and α = M/I (I = 2/5 m R², scalar):
//!
//! 1. [`kick_drift`]: v ← v + ½Δt a(t), ω ← ω + ½Δt α(t), r ← r + Δt v (the forces of the
//!    previous evaluation); returns the largest displacement since the last rebuild;
//! 2. forces at r(t + Δt) with v, ω at t + ½Δt;
//! 3. [`kick`]: v ← v + ½Δt a(t + Δt), ω ← ω + ½Δt α(t + Δt).
//!
//! Second order, time-reversible and symplectic for conservative forces.
//! [`timestep`] estimates the Rayleigh time and the Hertz contact time and warns about Δt.

pub mod timestep;

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use crate::particles::ParticleSet;

/// Particles per parallel chunk.
const CHUNK: usize = 1024;

/// First half kick and drift; returns the largest squared displacement since the last rebuild
/// among particles not removed.
pub fn kick_drift(p: &mut ParticleSet, gravity: Vec3, dt: Real, parallel: bool) -> Real {
    let h = 0.5 * dt;
    let ParticleSet {
        position,
        velocity,
        spin,
        force,
        torque,
        inv_mass,
        inv_inertia,
        position_at_rebuild,
        removed,
        ..
    } = p;
    let one = |x: &mut Vec3,
               v: &mut Vec3,
               w: &mut Vec3,
               f: &Vec3,
               t: &Vec3,
               im: &Real,
               ii: &Real,
               x0: &Vec3,
               r: &bool|
     -> Real {
        if *r {
            return 0.0;
        }
        *v += (*f * *im + gravity) * h;
        *w += *t * (*ii * h);
        *x += *v * dt;
        (*x - *x0).length_squared()
    };
    if parallel {
        position
            .par_iter_mut()
            .zip(velocity.par_iter_mut())
            .zip(spin.par_iter_mut())
            .zip(force.par_iter())
            .zip(torque.par_iter())
            .zip(inv_mass.par_iter())
            .zip(inv_inertia.par_iter())
            .zip(position_at_rebuild.par_iter())
            .zip(removed.par_iter())
            .with_min_len(CHUNK)
            .map(|((((((((x, v), w), f), t), im), ii), x0), r)| one(x, v, w, f, t, im, ii, x0, r))
            .reduce(|| 0.0, Real::max)
    } else {
        let mut m: Real = 0.0;
        for i in 0..position.len() {
            let d = one(
                &mut position[i],
                &mut velocity[i],
                &mut spin[i],
                &force[i],
                &torque[i],
                &inv_mass[i],
                &inv_inertia[i],
                &position_at_rebuild[i],
                &removed[i],
            );
            m = m.max(d);
        }
        m
    }
}

/// Second half kick with the new forces.
pub fn kick(p: &mut ParticleSet, gravity: Vec3, dt: Real, parallel: bool) {
    let h = 0.5 * dt;
    let ParticleSet {
        velocity,
        spin,
        force,
        torque,
        inv_mass,
        inv_inertia,
        removed,
        ..
    } = p;
    let one = |v: &mut Vec3, w: &mut Vec3, f: &Vec3, t: &Vec3, im: &Real, ii: &Real, r: &bool| {
        if !*r {
            *v += (*f * *im + gravity) * h;
            *w += *t * (*ii * h);
        }
    };
    if parallel {
        velocity
            .par_iter_mut()
            .zip(spin.par_iter_mut())
            .zip(force.par_iter())
            .zip(torque.par_iter())
            .zip(inv_mass.par_iter())
            .zip(inv_inertia.par_iter())
            .zip(removed.par_iter())
            .with_min_len(CHUNK)
            .for_each(|((((((v, w), f), t), im), ii), r)| one(v, w, f, t, im, ii, r));
    } else {
        for i in 0..velocity.len() {
            one(
                &mut velocity[i],
                &mut spin[i],
                &force[i],
                &torque[i],
                &inv_mass[i],
                &inv_inertia[i],
                &removed[i],
            );
        }
    }
}
