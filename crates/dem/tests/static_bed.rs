//! A bed settled on a floor is in static equilibrium: the floor carries exactly its weight
//! (Newton: Σ F_floor = Σ m g once every acceleration has died out). The box is made of walls,
//! not laterally periodic (the engine has no periodic boundaries): its side walls are
//! frictionless (μ_s = μ_r = 0) so that they carry no vertical load and the balance is still
//! floor force = weight. Claim: to 1e-6 relative once settled (issue 4).

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

#[test]
fn settled_bed_floor_force_equals_weight() {
    let w = 5.0;
    let floor = plane(Vec3::ZERO, Vec3::Z);
    let side = |p: Vec3, n: Vec3| plane(p, n).with_material(1);
    let walls = vec![
        floor,
        side(Vec3::ZERO, Vec3::X),
        side(Vec3::ZERO, Vec3::Y),
        side(Vec3::new(w, w, 0.0), -Vec3::X),
        side(Vec3::new(w, w, 0.0), -Vec3::Y),
    ];
    let mut model = ContactModel::new(
        vec![PAPER_MATERIAL, PAPER_MATERIAL],
        interaction(0.6, 0.001, 0.1, 0.3),
        interaction(0.3, 0.001, 0.1, 0.3),
        ContactOptions::default(),
    );
    model.set_wall(0, 1, interaction(0.0, 0.0, 0.1, 0.0));
    let region = InsertionRegion::Box {
        lo: Vec3::ZERO,
        hi: Vec3::new(w, w, 12.0),
    };
    let specs = Insertion::new(
        region,
        100,
        RadiusDistribution::Uniform { min: 0.45, max: 0.5 },
        6.0 / std::f64::consts::PI,
        5,
    )
    .generate(&[])
    .unwrap();
    let weight: f64 = specs.iter().map(|s| s.mass).sum();
    let mut sim = Simulation::new(specs, walls, model, params(1e-3, Vec3::new(0.0, 0.0, -1.0)), None).unwrap();
    sim.run_until(60.0);
    sim.step_recorded();
    let f = sim.frame();
    let floor_force: f64 = (0..f.walls.len())
        .filter(|&k| f.walls.wall[k] == 0)
        .map(|k| f.walls.force[k].z)
        .sum();
    let side_vertical: f64 = (0..f.walls.len())
        .filter(|&k| f.walls.wall[k] != 0)
        .map(|k| f.walls.force[k].z.abs())
        .sum();
    let e = sim.energies();
    eprintln!(
        "floor force {floor_force:.12}, weight {weight:.12}, relative error {:.3e}; kinetic {:.3e}, side walls vertical {side_vertical:.1e}",
        floor_force / weight - 1.0,
        e.translational + e.rotational
    );
    assert!(side_vertical < 1e-12);
    assert!(
        (floor_force / weight - 1.0).abs() < 1e-6,
        "floor {floor_force}, weight {weight}"
    );
}
