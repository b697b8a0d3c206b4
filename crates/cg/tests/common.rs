//! Shared builders for the averaging tests: lattices, random packings, single contacts.
#![allow(dead_code)]

use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::{Averager, AveragerOptions, FieldTable, Fluctuation, ProbeSet};
use grainfield_core::{Frame, PairContacts, Particles, Vec3, WallContacts};

#[allow(unused_imports)]
pub use grainfield_testkit::{Rng, RngExt};

/// A 3 × 3 tensor, row-major (T[a][b] = T_ab, the table's `NAME_ab` column).
pub type Tensor = [[f64; 3]; 3];

/// The tensor field `name` of a table's row (columns `NAME_xx` … `NAME_zz`).
pub fn tensor(table: &FieldTable, row: usize, name: &str) -> Tensor {
    let c = ["x", "y", "z"];
    let mut t = [[0.0; 3]; 3];
    for (a, ca) in c.iter().enumerate() {
        for (b, cb) in c.iter().enumerate() {
            t[a][b] = table.get(row, &format!("{name}_{ca}{cb}"));
        }
    }
    t
}

/// The vector field `name` of a table's row (columns `NAME_x`, `NAME_y`, `NAME_z`).
pub fn vector(table: &FieldTable, row: usize, name: &str) -> Vec3 {
    Vec3::new(
        table.get(row, &format!("{name}_x")),
        table.get(row, &format!("{name}_y")),
        table.get(row, &format!("{name}_z")),
    )
}

pub fn sb() -> SpaceKernel {
    SpaceKernel::johnson_sb(4.0, 1.0).unwrap()
}

/// Particles of unit diameter and unit mass at the given positions, at rest.
pub fn particles_at(points: &[Vec3]) -> Particles {
    let mut p = Particles::default();
    for (k, x) in points.iter().enumerate() {
        p.push_sphere(k as u64 + 1, *x, Vec3::ZERO, Vec3::ZERO, 0.5, 1.0);
    }
    p
}

/// Simple-cubic lattice n³ of the given spacing, starting at the origin.
pub fn simple_cubic(n: usize, spacing: f64) -> Vec<Vec3> {
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                v.push(Vec3::new(i as f64, j as f64, k as f64) * spacing);
            }
        }
    }
    v
}

/// FCC lattice with nearest-neighbour distance 1 (cube edge √2), `n` cells per side.
pub fn fcc(n: usize) -> Vec<Vec3> {
    let a = 2f64.sqrt();
    let basis = [
        Vec3::ZERO,
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::new(0.5, 0.0, 0.5),
        Vec3::new(0.0, 0.5, 0.5),
    ];
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for b in basis {
                    v.push((Vec3::new(i as f64, j as f64, k as f64) + b) * a);
                }
            }
        }
    }
    v
}

pub fn frame(particles: Particles) -> Frame {
    Frame {
        step: 0,
        time: 0.0,
        particles,
        ..Default::default()
    }
}

/// One averager run over one frame with no time averaging.
pub fn average(frames: Vec<Frame>, probes: ProbeSet, fields: &[Field], t: f64, time: TimeKernel) -> FieldTable {
    average_with(frames, probes, fields, t, time, sb(), Fluctuation::AtProbe, true)
}

#[allow(clippy::too_many_arguments)]
pub fn average_with(
    frames: Vec<Frame>,
    probes: ProbeSet,
    fields: &[Field],
    t: f64,
    time: TimeKernel,
    space: SpaceKernel,
    fluctuation: Fluctuation,
    parallel: bool,
) -> FieldTable {
    let options = AveragerOptions {
        fields: fields.to_vec(),
        fluctuation,
        particle_density: Some(6.0 / std::f64::consts::PI),
        parallel,
        ..Default::default()
    };
    let avg = Averager::new(space, time, probes, options).unwrap();
    avg.run(frames.into_iter().map(Ok::<_, String>), &[t], &|_| {}).unwrap()
}

pub fn points(p: &[[f64; 3]]) -> ProbeSet {
    ProbeSet::points(p).unwrap()
}

/// Net force and torque on each particle (pairs + walls; pair and wall torques required).
pub fn net_loads(f: &Frame) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = f.particles.len();
    let (mut force, mut torque) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
    for k in 0..f.pairs.len() {
        let (i, j) = (f.pairs.i[k] as usize, f.pairs.j[k] as usize);
        force[i] += f.pairs.force[k];
        force[j] -= f.pairs.force[k];
        torque[i] += f.pairs.torque_i.as_ref().unwrap()[k];
        torque[j] += f.pairs.torque_j.as_ref().unwrap()[k];
    }
    for k in 0..f.walls.len() {
        let i = f.walls.particle[k] as usize;
        force[i] += f.walls.force[k];
        torque[i] += f.walls.torque.as_ref().unwrap()[k];
    }
    (force, torque)
}

/// Pair contacts between the points closer than 1 (each pair once, i < j) with random forces
/// (σ = 1) and torques m_ij, m_ji (σ = 0.2), drawn pair by pair in that order.
pub fn random_pairs(rng: &mut Rng, pts: &[Vec3]) -> PairContacts {
    let mut pairs = PairContacts {
        torque_i: Some(Vec::new()),
        torque_j: Some(Vec::new()),
        ..Default::default()
    };
    for i in 0..pts.len() {
        for j in (i + 1)..pts.len() {
            if (pts[j] - pts[i]).length() < 1.0 {
                pairs.i.push(i as u32);
                pairs.j.push(j as u32);
                pairs.force.push(rng.normal_vec(1.0));
                pairs.torque_i.as_mut().unwrap().push(rng.normal_vec(0.2));
                pairs.torque_j.as_mut().unwrap().push(rng.normal_vec(0.2));
            }
        }
    }
    pairs
}

/// Wall contacts with the floor z = 0 (wall 0; n = −z into the wall, the contact point below
/// the centre) for the points below z = 0.5, with random forces pushing up and torques
/// (σ = 0.1), drawn contact by contact.
pub fn floor_contacts(rng: &mut Rng, pts: &[Vec3]) -> WallContacts {
    let mut walls = WallContacts {
        torque: Some(Vec::new()),
        ..Default::default()
    };
    for (i, x) in pts.iter().enumerate() {
        if x.z < 0.5 {
            walls.particle.push(i as u32);
            walls.wall.push(0);
            walls
                .force
                .push(Vec3::new(rng.normal() * 0.3, rng.normal() * 0.3, 1.0 + rng.uniform()));
            walls.point.push(Vec3::new(x.x, x.y, 0.0));
            walls.normal.push(-Vec3::Z);
            walls.torque.as_mut().unwrap().push(rng.normal_vec(0.1));
        }
    }
    walls
}
