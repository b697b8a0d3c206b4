//! Time integration: velocity Verlet for translation and rotation of spheres.
//!
//! One step of Δt, with a = F/m + g and α = M/I (I = 2/5 m R², scalar):
//!
//! 1. [`kick_drift`]: v ← v + ½Δt a(t), ω ← ω + ½Δt α(t), r ← r + Δt v (the forces of the
//!    previous evaluation); returns the largest displacement since the last rebuild. In a
//!    periodic box the centres are then wrapped into it and their reference positions
//!    (`ParticleSet::position_at_rebuild`) shifted by the same amount, so the displacement
//!    is measured unwrapped;
//! 2. forces at r(t + Δt) with v, ω at t + ½Δt;
//! 3. [`kick`]: v ← v + ½Δt a(t + Δt), ω ← ω + ½Δt α(t + Δt).
//!
//! Second order, time-reversible and symplectic for conservative forces.
//! [`timestep`] estimates the Rayleigh time and the Hertz contact time and warns about Δt.

pub mod timestep;

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use crate::particles::ParticleSet;
use crate::periodic::PeriodicBox;

/// Particles per chunk: the arrays are cut into chunks of this many particles, each updated
/// by one plain loop over equal-length slices (no bounds checks, vectorisable); in parallel
/// the chunks are spread over the pool. The chunking does not depend on the thread count.
const CHUNK: usize = 2048;

/// First half kick and drift, wrapping into `periodic` when given; returns the largest squared
/// (unwrapped) displacement since the last rebuild among particles not removed.
pub fn kick_drift(
    p: &mut ParticleSet,
    gravity: Vec3,
    dt: Real,
    periodic: Option<&PeriodicBox>,
    parallel: bool,
) -> Real {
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
    let (force, torque, inv_mass, inv_inertia, removed) =
        (&force[..], &torque[..], &inv_mass[..], &inv_inertia[..], &removed[..]);
    let periodic = periodic.filter(|b| b.any_periodic()).copied();
    let chunk = |c: usize, x: &mut [Vec3], v: &mut [Vec3], w: &mut [Vec3], x0: &mut [Vec3]| -> Real {
        let (a, m) = (c * CHUNK, x.len());
        let (v, w, x0) = (&mut v[..m], &mut w[..m], &mut x0[..m]);
        let (f, t, im, ii, r) = (
            &force[a..a + m],
            &torque[a..a + m],
            &inv_mass[a..a + m],
            &inv_inertia[a..a + m],
            &removed[a..a + m],
        );
        let mut max: Real = 0.0;
        // The periodic case is decided once per chunk: the plain loop stays as it was.
        match periodic {
            None => {
                for k in 0..m {
                    if r[k] {
                        continue;
                    }
                    v[k] += (f[k] * im[k] + gravity) * h;
                    w[k] += t[k] * (ii[k] * h);
                    x[k] += v[k] * dt;
                    max = max.max((x[k] - x0[k]).length_squared());
                }
            }
            Some(b) => {
                for k in 0..m {
                    if r[k] {
                        continue;
                    }
                    v[k] += (f[k] * im[k] + gravity) * h;
                    w[k] += t[k] * (ii[k] * h);
                    x[k] += v[k] * dt;
                    max = max.max((x[k] - x0[k]).length_squared());
                    let y = b.wrap(x[k]);
                    if y != x[k] {
                        x0[k] += y - x[k];
                        x[k] = y;
                    }
                }
            }
        }
        max
    };
    if parallel {
        position
            .par_chunks_mut(CHUNK)
            .zip(velocity.par_chunks_mut(CHUNK))
            .zip(spin.par_chunks_mut(CHUNK))
            .zip(position_at_rebuild.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (((x, v), w), x0))| chunk(c, x, v, w, x0))
            .reduce(|| 0.0, Real::max)
    } else {
        position
            .chunks_mut(CHUNK)
            .zip(velocity.chunks_mut(CHUNK))
            .zip(spin.chunks_mut(CHUNK))
            .zip(position_at_rebuild.chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (((x, v), w), x0))| chunk(c, x, v, w, x0))
            .fold(0.0, Real::max)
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
    let (force, torque, inv_mass, inv_inertia, removed) =
        (&force[..], &torque[..], &inv_mass[..], &inv_inertia[..], &removed[..]);
    let chunk = |c: usize, v: &mut [Vec3], w: &mut [Vec3]| {
        let (a, m) = (c * CHUNK, v.len());
        let w = &mut w[..m];
        let (f, t, im, ii, r) = (
            &force[a..a + m],
            &torque[a..a + m],
            &inv_mass[a..a + m],
            &inv_inertia[a..a + m],
            &removed[a..a + m],
        );
        for k in 0..m {
            if !r[k] {
                v[k] += (f[k] * im[k] + gravity) * h;
                w[k] += t[k] * (ii[k] * h);
            }
        }
    };
    if parallel {
        velocity
            .par_chunks_mut(CHUNK)
            .zip(spin.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (v, w))| chunk(c, v, w));
    } else {
        velocity
            .chunks_mut(CHUNK)
            .zip(spin.chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (v, w))| chunk(c, v, w));
    }
}
