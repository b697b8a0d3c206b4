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
