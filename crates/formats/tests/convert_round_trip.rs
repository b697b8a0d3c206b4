//! `grainfield convert` between LAMMPS text, MercuryDPM, CSV and VTU.
//!
//! What this proves: conversions A → B → A keep every number the formats share: the real
//! LAMMPS reference frames through CSV and the LAMMPS folder layout come back bit for bit
//! (positions, velocities, spins, radii, masses, times, boxes, pair forces, contact points,
//! torques, wall forces and points; wall normals to 1 ulp, as the LAMMPS reader renormalises
//! them); the MercuryDPM stack through CSV and through
//! LAMMPS comes back with the same particles and forces (to 1e-12, since .fstat stores
//! fn n + ft t); VTU output writes the particle and contact series with their .pvd files; and
//! formats are detected from the file names.

mod reference;

use std::path::{Path, PathBuf};

use grainfield_core::{Frame, Vec3};
use grainfield_formats::convert::convert;
use grainfield_formats::csv_frames::CsvFrameWriter;
use grainfield_formats::{detect_format, open_path, FrameFormat, ReadOptions, WriteOptions};

fn ref_frames() -> Vec<Frame> {
    reference::reference_frames("particles.dump")
}

fn read_all(path: &Path, format: FrameFormat, opts: &ReadOptions) -> Vec<Frame> {
    open_path(path, format, opts)
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
}

/// Every number `a` has is in `b`, equal within `tol` relative (0: bit for bit).
fn assert_same_numbers(a: &Frame, b: &Frame, tol: f64, ids: bool) {
    let v = |x: Vec3, y: Vec3, what: &str| {
        assert!((x - y).length() <= tol * x.length().max(1.0), "{what}: {x:?} vs {y:?}");
    };
    assert_eq!((a.step, a.time), (b.step, b.time));
    assert_eq!(a.sim_box, b.sim_box);
    let (p, q) = (&a.particles, &b.particles);
    assert_eq!(p.len(), q.len());
    if ids {
        assert_eq!(p.id, q.id);
    }
    assert_eq!((&p.position, &p.velocity, &p.spin), (&q.position, &q.velocity, &q.spin));
    assert_eq!((&p.radius, &p.mass, &p.inertia), (&q.radius, &q.mass, &q.inertia));
    assert_eq!((&a.pairs.i, &a.pairs.j), (&b.pairs.i, &b.pairs.j));
    for k in 0..a.pairs.len() {
        v(a.pairs.force[k], b.pairs.force[k], "pair force");
    }
    if let Some(pt) = &a.pairs.point {
        assert_eq!(pt, b.pairs.point.as_ref().unwrap());
    }
    if let Some(t) = &a.pairs.torque_i {
        assert_eq!(t, b.pairs.torque_i.as_ref().unwrap());
        assert_eq!(a.pairs.torque_j, b.pairs.torque_j);
    }
    let (w, x) = (&a.walls, &b.walls);
    assert_eq!((&w.particle, &w.wall, &w.point), (&x.particle, &x.wall, &x.point));
    for k in 0..w.len() {
        v(w.force[k], x.force[k], "wall force");
        // The LAMMPS reader renormalises wall normals: allow one rounding step.
        assert!(
            (w.normal[k] - x.normal[k]).length() <= tol.max(1e-15),
            "wall normal {k}"
        );
    }
}

fn write_csv(frames: &[Frame], stem: &Path) -> PathBuf {
    let s = stem.to_string_lossy();
    let p = PathBuf::from(format!("{s}.particles.csv"));
    let mut w = CsvFrameWriter::create(
        &p,
        Some(Path::new(&format!("{s}.contacts.csv"))),
        Some(Path::new(&format!("{s}.walls.csv"))),
    )
    .unwrap();
    for f in frames {
        w.write_frame(f).unwrap();
    }
    w.finish().unwrap();
    p
}

// Proves: LAMMPS reference → CSV → LAMMPS folder → CSV → frames keeps every number bit for bit.
#[test]
fn lammps_csv_lammps_round_trip_is_exact() {
    let frames = ref_frames();
    let tmp = tempfile::tempdir().unwrap();
    let csv = write_csv(&frames, &tmp.path().join("ref"));
    let dir = tmp.path().join("lammps");
    let (r, w) = (ReadOptions::default(), WriteOptions::default());
    let s = convert(&csv, FrameFormat::Csv, &dir, FrameFormat::Lammps, &r, &w).unwrap();
    assert_eq!(s.frames, 2);
    assert!(dir.join("particles.5000.dump").is_file() && dir.join("wall1.5100.dump").is_file());
    for (a, b) in frames.iter().zip(&read_all(&dir, FrameFormat::Lammps, &r)) {
        assert_same_numbers(a, b, 0.0, true);
    }
    let back_csv = tmp.path().join("back.csv");
    convert(&dir, FrameFormat::Lammps, &back_csv, FrameFormat::Csv, &r, &w).unwrap();
    let back = read_all(&tmp.path().join("back.particles.csv"), FrameFormat::Csv, &r);
    for (a, b) in frames.iter().zip(&back) {
        assert_same_numbers(a, b, 0.0, true);
    }
}

fn mercury_opts() -> ReadOptions {
    ReadOptions {
        density: Some(6.0 / std::f64::consts::PI),
        ..ReadOptions::default()
    }
}

// Proves: MercuryDPM → CSV → MercuryDPM and MercuryDPM → LAMMPS → MercuryDPM give back the
// particles and the pair and wall forces (1e-12 relative), contact points and normals.
#[test]
fn mercury_round_trips() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mercury/stack.data");
    let r = mercury_opts();
    let w = WriteOptions::default();
    let orig = read_all(&d, FrameFormat::Mercury, &r);
    let tmp = tempfile::tempdir().unwrap();

    let csv = tmp.path().join("m.csv");
    convert(&d, FrameFormat::Mercury, &csv, FrameFormat::Csv, &r, &w).unwrap();
    let back = tmp.path().join("m2.data");
    convert(
        &tmp.path().join("m.particles.csv"),
        FrameFormat::Csv,
        &back,
        FrameFormat::Mercury,
        &r,
        &w,
    )
    .unwrap();
    assert!(tmp.path().join("m2.fstat").is_file());
    let again = read_all(&back, FrameFormat::Mercury, &r);
    assert_eq!(again.len(), orig.len());
    for (a, b) in orig.iter().zip(&again) {
        assert_same_numbers(a, b, 1e-12, true);
    }

    let dir = tmp.path().join("lmp/");
    convert(&d, FrameFormat::Mercury, &dir, FrameFormat::Lammps, &r, &w).unwrap();
    let back = tmp.path().join("m3.data");
    convert(&dir, FrameFormat::Lammps, &back, FrameFormat::Mercury, &r, &w).unwrap();
    for (a, b) in orig.iter().zip(&read_all(&back, FrameFormat::Mercury, &r)) {
        assert_same_numbers(a, b, 1e-12, true);
    }
}

// Proves: VTU output writes one particle and one contact file per frame and both .pvd
// collections; format detection follows the documented names.
#[test]
fn vtu_output_and_detection() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mercury/stack.data");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("viz/run.vtu");
    let s = convert(
        &d,
        FrameFormat::Mercury,
        &out,
        FrameFormat::Vtu,
        &mercury_opts(),
        &WriteOptions::default(),
    )
    .unwrap();
    assert_eq!(s.frames, 2);
    for f in [
        "run.particles.000000.vtu",
        "run.particles.000001.vtu",
        "run.contacts.000001.vtu",
        "run.particles.pvd",
        "run.contacts.pvd",
    ] {
        assert!(tmp.path().join("viz").join(f).is_file(), "{f}");
    }
    for (name, fmt) in [
        ("a/particles.dump", FrameFormat::Lammps),
        ("x.lammpstrj", FrameFormat::Lammps),
        ("run.data", FrameFormat::Mercury),
        ("run.fstat", FrameFormat::Mercury),
        ("run.particles.csv", FrameFormat::Csv),
        ("out.pvd", FrameFormat::Vtu),
        ("outdir/", FrameFormat::Lammps),
    ] {
        assert_eq!(detect_format(Path::new(name)).unwrap(), fmt, "{name}");
    }
    let e = detect_format(Path::new("run.xyz")).unwrap_err().to_string();
    assert!(e.contains("--from/--to"), "{e}");
    let e = read_mercury_without_density(&d);
    assert!(e.contains("density"), "{e}");
}

fn read_mercury_without_density(d: &Path) -> String {
    match open_path(d, FrameFormat::Mercury, &ReadOptions::default()) {
        Ok(_) => "opened".into(),
        Err(e) => e.to_string(),
    }
}
