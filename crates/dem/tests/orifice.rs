//! The plate with an orifice (the hopper bottom, `grainfield_core::wall::plate`): a sphere
//! above the hole falls through untouched; a sphere above the plate comes to rest on it at
//! the static Hertz overlap; a sphere touching the rim edge is pushed along the rim normal
//! (from the rim point to its centre), not along the plate normal.

mod common;

use common::*;
use grainfield_core::wall::plate::Plate;
use grainfield_core::wall::WallShape;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

fn hopper_floor() -> Vec<Wall> {
    vec![Wall::new(WallShape::Plate(
        Plate::new(Vec3::ZERO, Vec3::Z, 2.0).unwrap(),
    ))]
}

fn sim_with(s: ParticleSpec) -> Simulation {
    Simulation::new(
        vec![s],
        hopper_floor(),
        paper_model(),
        params(1e-3, Vec3::new(0.0, 0.0, -1.0)),
        None,
    )
    .unwrap()
}

#[test]
fn sphere_over_the_hole_falls_through() {
    let mut sim = sim_with(sphere(1, Vec3::new(0.5, 0.3, 2.0), Vec3::ZERO));
    let mut touched = false;
    while sim.time() < 3.0 {
        sim.step_recorded();
        touched |= !sim.frame().walls.is_empty();
    }
    let z = sim.particles().position[0].z;
    assert!(!touched, "the sphere touched the plate");
    // Free fall: z = 2 − t²/2.
    assert!((z - (2.0 - 4.5)).abs() < 1e-9, "z = {z}");
}

#[test]
fn sphere_over_the_plate_rests_on_it() {
    let mut sim = sim_with(sphere(1, Vec3::new(3.5, 0.0, 1.0), Vec3::ZERO));
    sim.run_until(10.0);
    let p = sim.particles();
    let e = sim.model().effective_modulus(0, 0);
    let delta = (1.0 / (4.0 / 3.0 * e * 0.5f64.sqrt())).powf(2.0 / 3.0);
    assert!(
        (p.position[0].z - (0.5 - delta)).abs() < 1e-6,
        "z = {}",
        p.position[0].z
    );
    assert!(p.velocity[0].length() < 1e-6);
}

#[test]
fn sphere_on_the_rim_is_pushed_along_the_rim_normal() {
    // Centre 0.499 from the rim point (2, 0, 0) along (−0.6, 0, 0.8): over the hole.
    let dir = Vec3::new(-0.6, 0.0, 0.8);
    let x = Vec3::new(2.0, 0.0, 0.0) + 0.499 * dir;
    let mut sim = sim_with(sphere(1, x, Vec3::ZERO));
    let f = sim.frame();
    assert_eq!(f.walls.len(), 1);
    let (force, normal) = (f.walls.force[0], f.walls.normal[0]);
    assert!((normal + dir).length() < 1e-12, "normal {normal}");
    assert!(force.normalize().dot(dir) > 1.0 - 1e-12, "force {force}");
    assert!((f.walls.point[0] - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
    // It is pushed inwards, off the rim, and falls through the hole.
    sim.run_until(3.0);
    let p = sim.particles().position[0];
    assert!(p.x < x.x && p.z < -1.0, "position {p}");
}
