//! A frictionless, undamped gas of spheres in a box of walls conserves its total energy
//! (kinetic + rotational + elastic Hertz energy): velocity Verlet is symplectic for the
//! conservative Hertz force, so the energy error stays bounded. Claim: relative drift below
//! 1e-4 over 10⁵ steps.

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::insert::Rng;
use grainfield_dem::prelude::*;

#[test]
fn undamped_gas_in_a_box_conserves_energy() {
    let l = 6.0;
    let walls = vec![
        plane(Vec3::ZERO, Vec3::X),
        plane(Vec3::ZERO, Vec3::Y),
        plane(Vec3::ZERO, Vec3::Z),
        plane(Vec3::splat(l), -Vec3::X),
        plane(Vec3::splat(l), -Vec3::Y),
        plane(Vec3::splat(l), -Vec3::Z),
    ];
    let region = InsertionRegion::Box {
        lo: Vec3::ZERO,
        hi: Vec3::splat(l),
    };
    let mut specs = Insertion::new(
        region,
        40,
        RadiusDistribution::Monodisperse(0.5),
        6.0 / std::f64::consts::PI,
        3,
    )
    .generate(&[])
    .unwrap();
    let mut rng = Rng::new(11);
    for s in &mut specs {
        s.velocity = Vec3::new(rng.normal(), rng.normal(), rng.normal());
    }
    let model = model_with(interaction(0.0, 0.0, 0.0, 0.0), ContactOptions::default());
    let mut sim = Simulation::new(specs, walls, model, params(5e-4, Vec3::ZERO), None).unwrap();
    let e0 = sim.energies().total();
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        for _ in 0..1000 {
            sim.step();
        }
        worst = worst.max((sim.energies().total() - e0).abs() / e0);
    }
    let drift = (sim.energies().total() - e0) / e0;
    eprintln!(
        "energy: initial {e0:.6}, final drift {drift:.3e}, worst {worst:.3e}, {} rebuilds",
        sim.counters().rebuilds
    );
    assert!(drift.abs() < 1e-4 && worst < 1e-4, "drift {drift:e}, worst {worst:e}");
    assert!(
        sim.counters().rebuilds > 10,
        "the gas should have forced neighbour-list rebuilds"
    );
}
