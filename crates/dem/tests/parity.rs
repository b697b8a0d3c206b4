//! The parallel path gives bit-identical results to the serial path, and a run is identical
//! from run to run. The pair forces are summed per particle in the same order with the same
//! operands whatever the thread count (see `contact::sphere_sphere`), the wall forces are
//! per particle, the neighbour lists are built in fixed chunks and concatenated in order, and
//! the only parallel reduction (the largest displacement) is a max, which does not depend on
//! the order. So the tolerance is zero: every bit must agree, with or without periodic axes
//! (the minimum image is one more fixed sequence of operations per pair).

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

/// A bed of 3000 spheres falling onto a floor in a box periodic in x and y (16 × 16, no side
/// walls), Δt = 0.001, 1500 steps: many pairs across the seams, several chunks.
fn periodic_run(parallel: bool, threads: usize) -> (Frame, Vec<u8>) {
    let w = 16.0;
    let region = InsertionRegion::Box {
        lo: Vec3::ZERO,
        hi: Vec3::new(w, w, 24.0),
    };
    let mut specs = Insertion::new(
        region,
        3000,
        RadiusDistribution::Uniform { min: 0.45, max: 0.5 },
        6.0 / std::f64::consts::PI,
        11,
    )
    .generate(&[])
    .unwrap();
    for (k, s) in specs.iter_mut().enumerate() {
        // Lateral drift in both directions, so particles keep crossing the seams.
        let a = k as f64 * 0.7;
        s.velocity = Vec3::new(3.0 * a.cos(), 3.0 * a.sin(), -6.0);
    }
    let mut p = params(1e-3, Vec3::new(0.0, 0.0, -1.0));
    p.parallel = parallel;
    p.periodic = Some(PeriodicBox::new(Vec3::ZERO, Vec3::new(w, w, 0.0), [true, true, false]));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(specs, vec![plane(Vec3::ZERO, Vec3::Z)], paper_model(), p, None).unwrap();
        for _ in 0..1499 {
            sim.step();
        }
        sim.step_recorded();
        assert!(sim.counters().rebuilds > 5);
        assert!(
            sim.neighbors().max_forward() * 2 < sim.particle_count(),
            "a single chunk would not test the parallel path"
        );
        (sim.frame(), sim.checkpoint_bytes())
    })
}

#[test]
fn serial_and_parallel_agree_bit_for_bit_with_periodic_axes() {
    let (fs, cs) = periodic_run(false, 1);
    let (fp, cp) = periodic_run(true, 2);
    let seam = (0..fs.pairs.len())
        .filter(|&k| {
            let raw = fs.particles.position[fs.pairs.j[k] as usize] - fs.particles.position[fs.pairs.i[k] as usize];
            raw.x.abs() > 8.0 || raw.y.abs() > 8.0
        })
        .count();
    eprintln!("{} pair contacts, {seam} across a seam", fs.pairs.len());
    assert!(
        fs.pairs.len() > 1000 && seam > 50,
        "{} contacts, {seam} across a seam",
        fs.pairs.len()
    );
    assert_eq!(fs, fp);
    assert!(cs == cp, "the full states (checkpoints) differ");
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
