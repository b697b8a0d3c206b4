//! MercuryDPM `.data`/`.fstat` reading, writing and `.stat` output, on hand-made files.
//!
//! What this proves: the readers apply MercuryDPM's conventions (pair rows written twice, one
//! kept with the force on i; wall rows with j = −(wall+1), normal from the particle into the
//! wall and force on the particle −(fn n + ft t); mass from the density; 2-D files hold −ω_z),
//! shown by a force balance that closes particle by particle; the writer's files read back to
//! the same frames; and the `.stat` writer produces MercuryCG's header lines, column order,
//! point order and compression-positive stresses.

use std::path::{Path, PathBuf};

use grainfield_core::{FieldColumns, FieldTable};
use grainfield_core::{Frame, Vec3};
use grainfield_formats::mercury::{
    write_stat, DataDimension, MercuryFrameStream, MercuryOptions, MercuryWriter, ParticleShape, StatGrid,
};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mercury")
}

fn options(density: f64) -> MercuryOptions {
    MercuryOptions {
        density: Some(density),
        ..MercuryOptions::default()
    }
}

fn read(data: &Path, fstat: Option<&Path>, opts: MercuryOptions) -> Vec<Frame> {
    MercuryFrameStream::open(data, fstat, opts)
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
}

/// Σ_j f_ij + Σ_b f_i^b + m_i g per particle.
fn residuals(frame: &Frame, g: Vec3) -> Vec<Vec3> {
    let p = &frame.particles;
    let mut r: Vec<Vec3> = (0..p.len()).map(|k| p.mass[k] * g).collect();
    for k in 0..frame.pairs.len() {
        let f = frame.pairs.force[k];
        r[frame.pairs.i[k] as usize] += f;
        r[frame.pairs.j[k] as usize] -= f;
    }
    for k in 0..frame.walls.len() {
        r[frame.walls.particle[k] as usize] += frame.walls.force[k];
    }
    r
}

// Proves: on a three-sphere stack resting on a floor (wall 0) and pushed sideways by a side
// wall (wall 1), with friction, the contact forces read from .fstat plus gravity sum to zero
// for every particle in both snapshots: each pair is kept once with f_ij on i, and the wall
// force is −(fn n + ft t) with n from the particle into the wall. Mass = ρ (4/3)π R³ = 1.
#[test]
fn stack_force_balance_closes_per_particle() {
    let d = data_dir();
    let frames = read(
        &d.join("stack.data"),
        Some(&d.join("stack.fstat")),
        options(6.0 / std::f64::consts::PI),
    );
    assert_eq!(frames.len(), 2);
    for (s, f) in frames.iter().enumerate() {
        assert_eq!(f.step, s as i64);
        assert_eq!(f.time, 0.5 * s as f64);
        assert_eq!(f.particles.id, [0, 1, 2]);
        for m in &f.particles.mass {
            assert!((m - 1.0).abs() < 1e-14, "mass {m}");
        }
        assert!((f.particles.inertia[0] - 0.1).abs() < 1e-14);
        assert_eq!(f.pairs.len(), 2, "each pair kept once");
        assert_eq!((f.pairs.i.clone(), f.pairs.j.clone()), (vec![0, 1], vec![1, 2]));
        assert_eq!(f.pairs.force[0], Vec3::new(0.5, 0.0, -2.0), "force on 0 from 1");
        assert_eq!(f.pairs.point.as_ref().unwrap()[1], Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(f.walls.wall, [0, 1]);
        assert_eq!(
            f.walls.normal[0],
            Vec3::new(0.0, 0.0, -1.0),
            "floor normal points into the floor"
        );
        assert_eq!(f.walls.normal[1], Vec3::new(-1.0, 0.0, 0.0));
        assert_eq!(f.walls.force[0], Vec3::new(-0.5, 0.0, 3.0), "floor pushes up");
        for (k, r) in residuals(f, Vec3::new(0.0, 0.0, -1.0)).iter().enumerate() {
            assert!(r.length() < 1e-12, "snapshot {s} particle {k}: residual {r:?}");
        }
        let b = f.sim_box.unwrap();
        assert_eq!((b.lo, b.hi), (Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 3.0)));
        assert_eq!(f.particles.spin[2], Vec3::new(0.1, 0.0, -0.3));
        assert!(f.pairs.torque_i.is_none() && f.walls.torque.is_none());
    }
}

// Proves: the 2-D format (8 columns) is detected from its 6-value header, positions and
// velocities lie in the x–y plane, the omega column is −ω_z (MercuryDPM's readNextDataFile),
// discs get m = ρπR² and I = ½mR², and a 2-D wall row maps like a 3-D one.
#[test]
fn two_dimensional_data_file() {
    let d = data_dir();
    let opts = MercuryOptions {
        density: Some(2.0),
        shape: ParticleShape::Disc,
        ..MercuryOptions::default()
    };
    let frames = read(&d.join("disc2d.data"), Some(&d.join("disc2d.fstat")), opts);
    assert_eq!(frames.len(), 1);
    let p = &frames[0].particles;
    assert_eq!(frames[0].time, 0.25);
    assert_eq!(p.position[1], Vec3::new(0.2, 1.5, 0.0));
    assert_eq!(p.velocity[0], Vec3::new(0.1, -0.2, 0.0));
    assert_eq!(p.spin[0], Vec3::new(0.0, 0.0, 0.3));
    assert_eq!(p.spin[1], Vec3::new(0.0, 0.0, -0.4));
    let m0 = 2.0 * std::f64::consts::PI * 0.25;
    assert!((p.mass[0] - m0).abs() < 1e-14 && (p.inertia[0] - 0.5 * m0 * 0.25).abs() < 1e-14);
    let w = &frames[0].walls;
    assert_eq!(w.wall, [0]);
    assert_eq!(w.force[0], Vec3::new(0.0, 1.5, 0.0));
    let b = frames[0].sim_box.unwrap();
    assert_eq!((b.lo, b.hi), (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 0.0)));
}

fn assert_frames_close(a: &Frame, b: &Frame) {
    let close = |x: Vec3, y: Vec3| (x - y).length() <= 1e-12 * (1.0 + x.length());
    assert_eq!(a.time, b.time);
    assert_eq!(a.particles.len(), b.particles.len());
    for k in 0..a.particles.len() {
        assert_eq!(a.particles.position[k], b.particles.position[k]);
        assert_eq!(a.particles.velocity[k], b.particles.velocity[k]);
        assert_eq!(a.particles.spin[k], b.particles.spin[k]);
        assert_eq!(a.particles.radius[k], b.particles.radius[k]);
        assert_eq!(a.particles.mass[k], b.particles.mass[k]);
    }
    assert_eq!((&a.pairs.i, &a.pairs.j), (&b.pairs.i, &b.pairs.j));
    for k in 0..a.pairs.len() {
        assert!(
            close(a.pairs.force[k], b.pairs.force[k]),
            "{:?} {:?}",
            a.pairs.force[k],
            b.pairs.force[k]
        );
        assert_eq!(a.pairs.point.as_ref().unwrap()[k], b.pairs.point.as_ref().unwrap()[k]);
    }
    assert_eq!((&a.walls.particle, &a.walls.wall), (&b.walls.particle, &b.walls.wall));
    for k in 0..a.walls.len() {
        assert!(close(a.walls.force[k], b.walls.force[k]));
        assert!(close(a.walls.normal[k], b.walls.normal[k]));
        assert_eq!(a.walls.point[k], b.walls.point[k]);
    }
}

// Proves: frames written by MercuryWriter (3-D and 2-D) read back to the same particles,
// pair forces, contact points and wall contacts (forces to 1e-12 relative: they are rebuilt
// from fn n + ft t).
#[test]
fn writer_round_trip() {
    let d = data_dir();
    let tmp = tempfile::tempdir().unwrap();
    let rho = 6.0 / std::f64::consts::PI;
    let frames = read(&d.join("stack.data"), Some(&d.join("stack.fstat")), options(rho));
    let (dp, fp) = (tmp.path().join("out.data"), tmp.path().join("out.fstat"));
    let mut w = MercuryWriter::create(&dp, Some(&fp), DataDimension::Three).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    w.finish().unwrap();
    let back = read(&dp, Some(&fp), options(rho));
    assert_eq!(back.len(), frames.len());
    for (a, b) in frames.iter().zip(&back) {
        assert_frames_close(a, b);
    }

    let opts = || MercuryOptions {
        density: Some(2.0),
        shape: ParticleShape::Disc,
        ..MercuryOptions::default()
    };
    let frames = read(&d.join("disc2d.data"), Some(&d.join("disc2d.fstat")), opts());
    let (dp, fp) = (tmp.path().join("d2.data"), tmp.path().join("d2.fstat"));
    let mut w = MercuryWriter::create(&dp, Some(&fp), DataDimension::Two).unwrap();
    w.write_frame(&frames[0]).unwrap();
    w.finish().unwrap();
    let back = read(&dp, Some(&fp), opts());
    assert_frames_close(&frames[0], &back[0]);
}

/// A 2 × 1 × 2 grid table (x fastest) at two times with rho, phi, u, T, T_kin.
fn stat_table() -> FieldTable {
    let mut columns: Vec<String> = ["t", "x", "y", "z", "rho", "phi", "u_x", "u_y", "u_z"]
        .map(String::from)
        .to_vec();
    let comps = ["x", "y", "z"];
    for base in ["T", "T_kin"] {
        for a in comps {
            for b in comps {
                columns.push(format!("{base}_{a}{b}"));
            }
        }
    }
    let fields = vec![("rho", 4, 1), ("phi", 5, 1), ("u", 6, 3), ("T", 9, 9), ("T_kin", 18, 9)]
        .into_iter()
        .map(|(name, start, width)| FieldColumns {
            name: name.to_string(),
            start,
            width,
        })
        .collect();
    let mut rows = Vec::new();
    for t in [0.0, 1.0] {
        for kz in 0..2 {
            for kx in 0..2 {
                let (x, z) = (0.25 + 0.5 * kx as f64, 0.5 + kz as f64);
                let rho = 1.0 + x + 10.0 * z + 100.0 * t;
                let mut r = vec![t, x, 0.5, z, rho, rho / 2.0, 0.1, 0.2, 0.3];
                for k in 0..9 {
                    r.push(-(k as f64) - rho); // T_ab = −(3a + b) − rho
                }
                for k in 0..9 {
                    r.push(-0.01 * (k as f64 + 1.0)); // T_kin
                }
                rows.push(r);
            }
        }
    }
    FieldTable { columns, rows, fields }
}

// Proves: the .stat file has MercuryCG's two header lines (CG<XZ>, min/max/n/width keys, the
// numbered field names shifted for two resolved coordinates), only the resolved coordinate
// columns, MercuryCG's point order (z fastest), Momentum = ρu, MomentumFlux = ρuu − T_kin in
// the symmetric order, ContactStress = −(T − T_kin)ᵀ row-major, and nan for the fields
// grainfield does not compute.
#[test]
fn stat_file_matches_mercurycg_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("fields.stat");
    let grid = StatGrid {
        min: [0.0, 0.0, 0.0],
        max: [1.0, 1.0, 2.0],
        n: [2, 1, 2],
        width: 0.5,
        kernel: "JohnsonSB sigma 1 L 4".into(),
    };
    write_stat(&path, &stat_table(), &grid).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "CG<XZ> min 0.0 0.0 0.0 max 1.0 1.0 2.0 n 2 1 2 width 0.5 JohnsonSB sigma 1 L 4"
    );
    assert_eq!(
        lines[1],
        "time x z 4:VolumeFraction 5:Density 6-8:Momentum 9-14:MomentumFlux 15-23:ContactStress 24-26:InteractionForce 27-32:ParticleSize "
    );
    assert_eq!(lines.len(), 2 + 8);
    let rows: Vec<Vec<f64>> = lines[2..]
        .iter()
        .map(|l| l.split_whitespace().map(|t| t.parse::<f64>().unwrap()).collect())
        .collect();
    for r in &rows {
        assert_eq!(r.len(), 32);
    }
    // z fastest: second row is x = 0.25, z = 1.5.
    assert_eq!((rows[0][1], rows[0][2]), (0.25, 0.5));
    assert_eq!((rows[1][1], rows[1][2]), (0.25, 1.5));
    assert_eq!((rows[2][1], rows[2][2]), (0.75, 0.5));
    assert_eq!(rows[4][0], 1.0);
    let r = &rows[1];
    let rho = 1.0 + 0.25 + 15.0;
    assert_eq!(r[3], rho / 2.0);
    assert_eq!(r[4], rho);
    assert!((r[5] - 0.1 * rho).abs() < 1e-12 && (r[7] - 0.3 * rho).abs() < 1e-12);
    // MomentumFlux XY = ρ u_x u_y − T_kin_xy (T_kin_xy = −0.02).
    assert!((r[9] - (rho * 0.1 * 0.2 + 0.02)).abs() < 1e-12);
    // MomentumFlux YY (4th of XX XY XZ YY YZ ZZ) = ρ u_y² − T_kin_yy (−0.05).
    assert!((r[11] - (rho * 0.04 + 0.05)).abs() < 1e-12);
    // ContactStress XY (index 1 of the 9) = −(T_yx − T_kin_yx) = −(−3 − rho + 0.04).
    assert!((r[15] - (3.0 + rho - 0.04)).abs() < 1e-12, "{}", r[15]);
    // ContactStress XZ = −(T_zx − T_kin_zx) = 6 + rho − 0.07.
    assert!((r[16] - (6.0 + rho - 0.07)).abs() < 1e-12);
    assert!(r[23..].iter().all(|v| v.is_nan()));
}
