//! A run restarted from a checkpoint reproduces the uninterrupted run bit for bit: the
//! checkpoint holds the whole dynamic state (internal order, last forces, neighbour lists,
//! tangential histories, reference positions of the skin criterion, wall states, sink count).

mod common;

use common::*;
use grainfield_core::wall::plate::Plate;
use grainfield_core::wall::WallShape;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

fn setup() -> (Vec<ParticleSpec>, Vec<Wall>, SimulationParams, Option<Sink>) {
    let walls = vec![
        plane(Vec3::ZERO, Vec3::Z).active(None, Some(0.6)),
        Wall::new(WallShape::Plate(Plate::new(Vec3::ZERO, Vec3::Z, 1.5).unwrap())).active(Some(0.6), None),
        plane(Vec3::new(-4.0, -4.0, 0.0), Vec3::X),
        plane(Vec3::new(-4.0, -4.0, 0.0), Vec3::Y),
        plane(Vec3::new(4.0, 4.0, 0.0), -Vec3::X),
        plane(Vec3::new(4.0, 4.0, 0.0), -Vec3::Y),
    ];
    let region = InsertionRegion::Box {
        lo: Vec3::new(-4.0, -4.0, 0.0),
        hi: Vec3::new(4.0, 4.0, 12.0),
    };
    let mut specs = Insertion::new(
        region,
        400,
        RadiusDistribution::Uniform { min: 0.45, max: 0.5 },
        6.0 / std::f64::consts::PI,
        21,
    )
    .generate(&[])
    .unwrap();
    for s in &mut specs {
        s.velocity = Vec3::new(0.0, 0.0, -4.0);
    }
    (
        specs,
        walls,
        params(1e-3, Vec3::new(0.0, 0.0, -1.0)),
        Some(Sink { z: -2.0 }),
    )
}

#[test]
fn restart_reproduces_the_uninterrupted_run() {
    let (specs, walls, p, sink) = setup();
    let mut a = Simulation::new(specs, walls.clone(), paper_model(), p, sink).unwrap();
    for _ in 0..700 {
        a.step();
    }
    let dir = std::env::temp_dir().join(format!("grainfield-dem-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.ckpt");
    a.save_checkpoint(&path).unwrap();
    for _ in 0..1300 {
        a.step();
    }
    a.step_recorded();
    let mut b = Simulation::load_checkpoint(&path, walls, paper_model(), p, sink).unwrap();
    for _ in 0..1300 {
        b.step();
    }
    b.step_recorded();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(a.removed_count() > 0, "the test should exercise the sink");
    assert_eq!(a.removed_count(), b.removed_count());
    assert_eq!(a.frame(), b.frame());
    assert!(a.checkpoint_bytes() == b.checkpoint_bytes());
}

#[test]
fn bad_checkpoints_are_refused_with_a_reason() {
    let (specs, walls, p, sink) = setup();
    let a = Simulation::new(specs, walls.clone(), paper_model(), p, sink).unwrap();
    let bytes = a.checkpoint_bytes();
    let e = Simulation::restore(&bytes[..bytes.len() / 2], walls.clone(), paper_model(), p, sink)
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated or corrupt"), "{e}");
    let e = Simulation::restore(b"not a checkpoint", walls.clone(), paper_model(), p, sink)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad magic"), "{e}");
    let mut q = p;
    q.dt = 2e-3;
    let e = Simulation::restore(&bytes, walls, paper_model(), q, sink)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dt = 0.001") && e.contains("dt = 0.002"), "{e}");
}

/// Proves: every single flipped bit of a checkpoint is refused (docs: the version 4
/// checksum), each with a message that says the file is damaged. Without the checksum most
/// flips in the particle arrays restore a different state without a word.
#[test]
fn every_flipped_bit_is_refused() {
    let (_, walls, p, sink) = setup();
    let region = InsertionRegion::Box {
        lo: Vec3::new(-4.0, -4.0, 1.0),
        hi: Vec3::new(4.0, 4.0, 6.0),
    };
    let specs = Insertion::new(region, 12, RadiusDistribution::Monodisperse(0.5), 1.0, 5)
        .generate(&[])
        .unwrap();
    let mut a = Simulation::new(specs, walls.clone(), paper_model(), p, sink).unwrap();
    for _ in 0..50 {
        a.step();
    }
    let bytes = a.checkpoint_bytes();
    assert!(Simulation::restore(&bytes, walls.clone(), paper_model(), p, sink).is_ok());
    let mut flipped = bytes.clone();
    for bit in 0..8 * bytes.len() {
        flipped[bit / 8] ^= 1 << (bit % 8);
        match Simulation::restore(&flipped, walls.clone(), paper_model(), p, sink) {
            Ok(_) => panic!("bit {bit} of {} flipped: accepted", 8 * bytes.len()),
            Err(e) => {
                let e = e.to_string();
                let named = if bit < 64 {
                    e.contains("bad magic")
                } else if bit < 96 {
                    e.contains("version")
                } else {
                    e.contains("checksum mismatch: the file is truncated or corrupt")
                };
                assert!(named, "bit {bit}: {e}");
            }
        }
        flipped[bit / 8] ^= 1 << (bit % 8);
    }
}

/// Proves: after a restart the counters line divides this run's particle-steps by this
/// run's time: the counts of the checkpoint are carried on, but the rate's numerator starts
/// at zero (it once added the checkpoint's steps, printing 11× the real rate).
#[test]
fn counters_after_a_restart_count_this_run_only() {
    let (specs, walls, p, sink) = setup();
    let mut a = Simulation::new(specs, walls.clone(), paper_model(), p, sink).unwrap();
    for _ in 0..100 {
        a.step();
    }
    let n = a.particle_count() as u64;
    let mut b = Simulation::restore(&a.checkpoint_bytes(), walls, paper_model(), p, sink).unwrap();
    assert_eq!(b.counters().steps, 100);
    assert_eq!((b.counters().run_steps(), b.counters().run_particle_steps()), (0, 0));
    for _ in 0..10 {
        b.step();
    }
    let c = b.counters();
    assert_eq!((c.steps, c.run_steps()), (110, 10));
    // No particle reaches the sink in the first 110 steps (they start above z = 0 at -4 d/s).
    assert_eq!(c.run_particle_steps(), 10 * n);
    assert_eq!(c.particle_steps, 110 * n);
    assert!(c.to_string().starts_with("110 steps (10 since the restart), "), "{c}");
}
