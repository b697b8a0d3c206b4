//! CSV frames: writing and reading back, and the documented column rules.
//!
//! What this proves: the real LAMMPS reference frames (pair-local contacts with reconstructed
//! torques and contact points, two wall/gran walls, boxes) written as CSV tables with a
//! `frame` column read back to *equal* frames (every number bit for bit, every optional
//! quantity present or absent as before); per-frame files without a `frame` column, columns in
//! any order, mass from a density and time from a timestep are read as documented.

mod reference;

use std::path::PathBuf;

use grainfield_core::{Frame, Vec3};
use grainfield_formats::csv_frames::{CsvFrameWriter, CsvFrames, CsvInput, CsvOptions};

/// The reference LAMMPS frames (two frames, 100 particles, pair and wall contacts).
fn reference_frames() -> Vec<Frame> {
    reference::reference_frames("particles.dump")
}

// Proves: reference frames → CSV (frame column) → frames is the identity (Frame equality).
#[test]
fn reference_frames_round_trip_exactly() {
    let frames = reference_frames();
    assert_eq!(frames.len(), 2);
    assert!(frames[0].pairs.torque_i.is_some() && !frames[0].walls.is_empty());
    let tmp = tempfile::tempdir().unwrap();
    let (p, c, w) = (
        tmp.path().join("r.particles.csv"),
        tmp.path().join("r.contacts.csv"),
        tmp.path().join("r.walls.csv"),
    );
    let mut wr = CsvFrameWriter::create(&p, Some(&c), Some(&w)).unwrap();
    for f in &frames {
        wr.write_frame(f).unwrap();
    }
    wr.finish().unwrap();
    let back: Vec<Frame> = CsvFrames::open(&p, Some(&c), Some(&w), CsvOptions::default())
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(back, frames);
}

// Proves: per-frame inputs without a frame column (k-th contact file with the k-th particle
// file), columns in any order, mass = ρ(4/3)πR³ from a density, time = step × timestep, the
// box comment, optional groups absent → None, and a frame whose contact file has only a header.
#[test]
fn per_frame_files_and_defaults() {
    let p0 = "# box 0 0 0 10 10 10 1 0 0\nradius,id,x,y,z,vx,vy,vz,omegax,omegay,omegaz,step\n0.5,7,1,1,1,0,0,0,0,0,0,20\n0.5,9,2,1,1,0.5,0,0,0,0,1,20\n";
    let p1 = "id,x,y,z,vx,vy,vz,omegax,omegay,omegaz,radius,step\n7,1,1,1,0,0,0,0,0,0,0.5,30\n";
    let c0 = "id2,id1,fx,fy,fz\n9,7,1.5,0,-2\n";
    let c1 = "id1,id2,fx,fy,fz\n";
    let text = |n: &str, s: &str| CsvInput::Text(PathBuf::from(n), s.as_bytes().to_vec());
    let opts = CsvOptions {
        timestep: Some(0.01),
        density: Some(6.0 / std::f64::consts::PI),
    };
    let frames: Vec<Frame> = CsvFrames::new(
        vec![text("p0.csv", p0), text("p1.csv", p1)],
        Some(vec![text("c0.csv", c0), text("c1.csv", c1)]),
        None,
        opts,
    )
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap();
    assert_eq!(frames.len(), 2);
    let f = &frames[0];
    assert_eq!((f.step, f.time), (20, 0.2));
    assert_eq!(f.particles.id, [7, 9]);
    assert!((f.particles.mass[0] - 1.0).abs() < 1e-15);
    assert_eq!(f.particles.spin[1], Vec3::new(0.0, 0.0, 1.0));
    let b = f.sim_box.unwrap();
    assert_eq!((b.hi, b.periodic), (Vec3::splat(10.0), [true, false, false]));
    assert_eq!((f.pairs.i[0], f.pairs.j[0]), (0, 1), "id1 = 7 is index 0");
    assert_eq!(f.pairs.force[0], Vec3::new(1.5, 0.0, -2.0));
    assert!(f.pairs.point.is_none() && f.pairs.torque_i.is_none());
    assert_eq!((frames[1].step, frames[1].pairs.len()), (30, 0));
    assert!(frames[1].sim_box.is_none());
}
