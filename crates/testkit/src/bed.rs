//! Synthetic beds: frames with particles on a jittered cubic lattice, pair contacts between
//! lattice neighbours and wall contacts at a floor, side planes or a cylinder, built to be
//! averaged (their forces are random, not in equilibrium: the averaging does not care).
//!
//! Conventions: lattice spacing 1 = the diameter d, radius 0.5, mass 1 (ρ_p = 6/π), inertia
//! 0.1; site (i, j, k) at ((i, j, k) + ½) + a jitter of ±0.05 per axis, so the box is
//! [0, n_a] per axis; a contact joins each site to its +x, +y, +z neighbours (across the box
//! in a periodic direction, where the minimum image makes it short). Wall contacts lie on the
//! wall exactly, their normal pointing into it (`grainfield_core::frame`).

use crate::{Rng, RngExt};
use grainfield_core::{Frame, SimBox, Vec3};

/// The walls a bed touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BedWalls {
    /// None.
    None,
    /// The floor z = 0 (wall 0) and, on non-periodic x, the planes x = 0 and x = n_x (1, 2).
    Planes,
    /// The floor z = 0 (wall 0) and the cylinder of this radius about the z axis through the
    /// box centre (wall 1); only the sites inside it are filled.
    Cylinder(f64),
}

/// What a bed is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedSpec {
    /// Lattice sites per axis.
    pub sites: [usize; 3],
    /// Periodic axes of the box.
    pub periodic: [bool; 3],
    /// Walls touched.
    pub walls: BedWalls,
    /// Seed of the jitter, velocities and forces.
    pub seed: u64,
}

impl BedSpec {
    /// The bed's frame at `step`, time `time` (a new jitter per step, same particles).
    pub fn frame(&self, step: i64, time: f64) -> Frame {
        let mut rng = Rng::new(self.seed.wrapping_mul(1_000_003).wrapping_add(step as u64));
        let [nx, ny, nz] = self.sites;
        let hi = Vec3::new(nx as f64, ny as f64, nz as f64);
        let centre = 0.5 * hi;
        let inside = |i: usize, j: usize| match self.walls {
            BedWalls::Cylinder(r) => {
                let d = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, 0.0) - Vec3::new(centre.x, centre.y, 0.0);
                d.length() <= r - 0.6
            }
            _ => true,
        };
        let mut f = Frame {
            step,
            time,
            sim_box: Some(SimBox::new(Vec3::ZERO, hi, self.periodic)),
            ..Frame::default()
        };
        let mut index = vec![u32::MAX; nx * ny * nz];
        let site = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if !inside(i, j) {
                        continue;
                    }
                    let lattice = Vec3::new(i as f64, j as f64, k as f64) + Vec3::splat(0.5);
                    let mut x = lattice + rng.cube_vec(0.05);
                    if k == 0 {
                        x.z = 0.5; // resting on the floor
                    }
                    index[site(i, j, k)] = f.particles.len() as u32;
                    let id = 1 + site(i, j, k) as u64;
                    f.particles
                        .push_sphere(id, x, rng.normal_vec(0.3), rng.normal_vec(0.5), 0.5, 1.0);
                }
            }
        }
        f.particles.inertia.iter_mut().for_each(|v| *v = 0.1);
        let mut torques = (Vec::new(), Vec::new());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let a = index[site(i, j, k)];
                    if a == u32::MAX {
                        continue;
                    }
                    for (axis, (ni, nj, nk)) in [(0, (i + 1, j, k)), (1, (i, j + 1, k)), (2, (i, j, k + 1))] {
                        let n = [nx, ny, nz][axis];
                        let at = [ni, nj, nk][axis];
                        let wrapped = at == n && self.periodic[axis] && n > 2;
                        if at == n && !wrapped {
                            continue;
                        }
                        let (ni, nj, nk) = match axis {
                            0 => (ni % nx, nj, nk),
                            1 => (ni, nj % ny, nk),
                            _ => (ni, nj, nk % nz),
                        };
                        let b = index[site(ni, nj, nk)];
                        if b == u32::MAX {
                            continue;
                        }
                        let mut unit = Vec3::ZERO;
                        unit[axis] = 1.0;
                        f.pairs.i.push(a);
                        f.pairs.j.push(b);
                        f.pairs.force.push(-unit * rng.range(0.5, 2.0) + rng.normal_vec(0.2));
                        torques.0.push(rng.normal_vec(0.05));
                        torques.1.push(rng.normal_vec(0.05));
                    }
                }
            }
        }
        f.pairs.torque_i = Some(torques.0);
        f.pairs.torque_j = Some(torques.1);
        let mut wall_torque = Vec::new();
        let mut push_wall = |f: &mut Frame, p: u32, wall: u32, point: Vec3, normal: Vec3, rng: &mut Rng| {
            f.walls.particle.push(p);
            f.walls.wall.push(wall);
            f.walls.point.push(point);
            f.walls.normal.push(normal);
            f.walls.force.push(-normal * rng.range(0.5, 2.0) + rng.normal_vec(0.1));
            wall_torque.push(rng.normal_vec(0.05));
        };
        for p in 0..f.particles.len() as u32 {
            let x = f.particles.position[p as usize];
            match self.walls {
                BedWalls::None => {}
                BedWalls::Planes | BedWalls::Cylinder(_) if x.z == 0.5 => {
                    push_wall(&mut f, p, 0, Vec3::new(x.x, x.y, 0.0), Vec3::NEG_Z, &mut rng);
                }
                _ => {}
            }
            match self.walls {
                BedWalls::Planes if !self.periodic[0] => {
                    if x.x < 0.6 {
                        push_wall(&mut f, p, 1, Vec3::new(0.0, x.y, x.z), Vec3::NEG_X, &mut rng);
                    }
                    if x.x > hi.x - 0.6 {
                        push_wall(&mut f, p, 2, Vec3::new(hi.x, x.y, x.z), Vec3::X, &mut rng);
                    }
                }
                BedWalls::Cylinder(r) => {
                    let d = Vec3::new(x.x - centre.x, x.y - centre.y, 0.0);
                    if d.length() > r - 1.2 {
                        let n = d / d.length();
                        let point = Vec3::new(centre.x, centre.y, x.z) + n * r;
                        push_wall(&mut f, p, 1, point, n, &mut rng);
                    }
                }
                _ => {}
            }
        }
        f.walls.torque = Some(wall_torque);
        f
    }
}
