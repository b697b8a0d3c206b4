//! The parallel path gives bit-identical results to the serial path, and a run is identical
//! from run to run. The pair forces are summed per particle in the same order with the same
//! operands whatever the thread count (see `contact::sphere_sphere`), the wall forces are
//! per particle, the neighbour lists are built in fixed chunks and concatenated in order, and
//! the only parallel reduction (the largest displacement) is a max, which does not depend on
//! the order. So the tolerance is zero: every bit must agree.

mod common;

use common::*;
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::plate::Plate;
use grainfield_core::wall::WallShape;
use grainfield_core::{Frame, Vec3};
use grainfield_dem::prelude::*;

/// A small hopper of 3000 spheres (several parallel chunks), the orifice opening at t = 0.5,
/// particles sunk below z = −3; Δt = 0.001, 2000 steps.
fn hopper_run(parallel: bool, threads: usize) -> (Frame, Vec<u8>) {
    let walls = vec![
        plane(Vec3::ZERO, Vec3::Z).active(None, Some(0.5)),
        Wall::new(WallShape::Plate(Plate::new(Vec3::ZERO, Vec3::Z, 2.0).unwrap())).active(Some(0.5), None),
        Wall::new(WallShape::Cylinder(
            Cylinder::new(Vec3::ZERO, Vec3::Z, 8.0, None).unwrap(),
        )),
    ];
    let region = InsertionRegion::Cylinder {
        center: [0.0, 0.0],
        radius: 8.0,
        z_min: 0.0,
        z_max: 24.0,
    };
    let mut specs = Insertion::new(
        region,
        3000,
        RadiusDistribution::Uniform { min: 0.45, max: 0.5 },
        6.0 / std::f64::consts::PI,
        9,
    )
    .generate(&[])
    .unwrap();
    for s in &mut specs {
        s.velocity = Vec3::new(0.0, 0.0, -6.0);
    }
    let mut p = params(1e-3, Vec3::new(0.0, 0.0, -1.0));
    p.parallel = parallel;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(specs, walls, paper_model(), p, Some(Sink { z: -3.0 })).unwrap();
        for _ in 0..1999 {
            sim.step();
        }
        sim.step_recorded();
        assert!(sim.counters().rebuilds > 5);
        (sim.frame(), sim.checkpoint_bytes())
    })
}

#[test]
fn serial_and_parallel_agree_bit_for_bit() {
    let (fs, cs) = hopper_run(false, 1);
    let (fp, cp) = hopper_run(true, 2);
    assert!(fs.pairs.len() > 1000, "{} contacts", fs.pairs.len());
    assert_eq!(fs, fp);
    assert!(cs == cp, "the full states (checkpoints) differ");
}

#[test]
fn runs_are_deterministic() {
    let (f1, c1) = hopper_run(true, 2);
    let (f2, c2) = hopper_run(true, 2);
    assert_eq!(f1, f2);
    assert!(c1 == c2);
}
