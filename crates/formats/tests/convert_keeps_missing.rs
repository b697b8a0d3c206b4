//! `convert` invents nothing: what the input lacks stays missing in every output format, or
//! the conversion refuses.
//!
//! What this proves: the real LAMMPS reference frames have no wall torques, wall powers, pair
//! powers or heat flows (`None`); after conversion to each re-readable format (LAMMPS folder,
//! CSV, binary, MercuryDPM) and reading back, each of them is still `None` — not zeros — so an
//! averaging that needs them refuses the converted data exactly as it refuses the original
//! (`crates/cli/tests/average_formats.rs` runs that refusal through the binary). Wall
//! contacts whose point and normal are unknown (NaN: a wall dump without contact points) stay
//! unknown through the LAMMPS folder layout and the binary format, and are refused with a
//! message by CSV and MercuryDPM, which cannot mark them unknown. A frame whose inertias are
//! not 2/5 m R² is refused by the LAMMPS layout, which has no inertia column.

mod reference;

use std::path::{Path, PathBuf};

use grainfield_core::{Frame, Vec3};
use grainfield_formats::{create_writer, open_path, FrameFormat, ReadOptions, WriteOptions};

/// Writes `frames` as `format` under `dir`; returns the path to read back, or the error.
fn write(frames: &[Frame], dir: &Path, format: FrameFormat) -> Result<PathBuf, String> {
    let path = match format {
        FrameFormat::Lammps => dir.join("lammps"),
        FrameFormat::Csv => dir.join("f.particles.csv"),
        FrameFormat::Binary => dir.join("f.gfb"),
        FrameFormat::Mercury => dir.join("f.data"),
        _ => unreachable!("not re-readable"),
    };
    let walls = frames
        .iter()
        .flat_map(|f| f.walls.wall.iter())
        .max()
        .map_or(0, |&m| m as usize + 1);
    let opts = WriteOptions {
        walls,
        ..WriteOptions::default()
    };
    let mut w = create_writer(&path, format, &opts).map_err(|e| e.to_string())?;
    for f in frames {
        w.write_frame(f).map_err(|e| e.to_string())?;
    }
    w.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

fn read(path: &Path, format: FrameFormat, n_walls: usize) -> Vec<Frame> {
    let mut r = ReadOptions::default();
    if format == FrameFormat::Lammps {
        let (_, c, w) = grainfield_formats::lammps_writer::input_globs(&path.to_string_lossy(), n_walls);
        r.contacts = Some(c.into());
        r.walls = w.into_iter().map(PathBuf::from).collect();
        let p = path.join("particles.*.dump");
        return open_path(&p, format, &r).unwrap().collect::<Result<_, _>>().unwrap();
    }
    if format == FrameFormat::Mercury {
        r.density = Some(1.0);
    }
    open_path(path, format, &r).unwrap().collect::<Result<_, _>>().unwrap()
}

/// Which optional quantities a frame has, by name.
fn present(f: &Frame) -> Vec<(&'static str, bool)> {
    let (p, c, w) = (&f.particles, &f.pairs, &f.walls);
    vec![
        ("intrinsic_energy", p.intrinsic_energy.is_some()),
        ("heat_source", p.heat_source.is_some()),
        ("pair torque_i", c.torque_i.is_some()),
        ("pair torque_j", c.torque_j.is_some()),
        ("pair power_i", c.power_i.is_some()),
        ("pair power_j", c.power_j.is_some()),
        ("pair heat_i", c.heat_i.is_some()),
        ("pair heat_j", c.heat_j.is_some()),
        ("wall torque", w.torque.is_some()),
        ("wall power", w.power.is_some()),
        ("wall heat", w.heat.is_some()),
    ]
}

// Proves: every quantity the reference frames lack (wall torques and powers among them) is
// still missing after a round trip through each writable, re-readable format.
#[test]
fn missing_quantities_stay_missing_in_every_format() {
    let frames = reference::reference_frames("particles.dump");
    let lacks: Vec<&str> = present(&frames[0]).into_iter().filter(|x| !x.1).map(|x| x.0).collect();
    for needed in ["wall torque", "wall power", "pair power_i"] {
        assert!(
            lacks.contains(&needed),
            "the reference must lack {needed} for this test to mean anything"
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    for format in [
        FrameFormat::Lammps,
        FrameFormat::Csv,
        FrameFormat::Binary,
        FrameFormat::Mercury,
    ] {
        let dir = tmp.path().join(format.name());
        std::fs::create_dir_all(&dir).unwrap();
        let path = write(&frames, &dir, format).unwrap_or_else(|e| panic!("{}: {e}", format.name()));
        let back = read(&path, format, 2);
        assert_eq!(back.len(), frames.len(), "{}", format.name());
        for f in &back {
            for (name, has) in present(f) {
                if lacks.contains(&name) {
                    assert!(
                        !has,
                        "{}: '{name}' was missing in the input but is present after conversion",
                        format.name()
                    );
                }
            }
        }
    }
}

/// The first reference frame with its wall contacts' points and normals unknown.
fn frame_with_unknown_wall_points() -> Frame {
    let mut f = reference::reference_frames("particles.dump").swap_remove(0);
    assert!(!f.walls.is_empty());
    f.walls.point.fill(Vec3::NAN);
    f.walls.normal.fill(Vec3::NAN);
    f
}

// Proves: unknown wall points stay unknown (NaN) through the LAMMPS folder and binary, and CSV
// and MercuryDPM refuse them naming the row instead of writing NaN.
#[test]
fn unknown_wall_points_stay_unknown_or_are_refused() {
    let f = frame_with_unknown_wall_points();
    let tmp = tempfile::tempdir().unwrap();
    for format in [FrameFormat::Lammps, FrameFormat::Binary] {
        let path = write(std::slice::from_ref(&f), tmp.path(), format).unwrap();
        let back = read(&path, format, 2);
        let w = &back[0].walls;
        assert_eq!(w.len(), f.walls.len());
        assert!(
            w.point.iter().chain(&w.normal).all(|v| v.is_nan()),
            "{}: unknown wall points became numbers",
            format.name()
        );
    }
    for (format, what) in [
        (FrameFormat::Csv, "CSV wall"),
        (FrameFormat::Mercury, "MercuryDPM .fstat"),
    ] {
        let e = write(std::slice::from_ref(&f), tmp.path(), format).unwrap_err();
        for fragment in [
            "wall contact row 1 (particle id",
            "has no contact point or normal",
            &format!("{what} files cannot mark them unknown"),
        ] {
            assert!(e.contains(fragment), "{}: {e}\n  lacks {fragment}", format.name());
        }
    }
}

// Proves: a frame whose inertia is not 2/5 m R² is refused by the LAMMPS layout (which would
// silently give it 2/5 m R² on reading), naming the particle; CSV and binary keep it.
#[test]
fn inertias_the_lammps_layout_cannot_hold_are_refused() {
    let mut f = reference::reference_frames("particles.dump").swap_remove(0);
    f.particles.inertia[3] *= 1.25; // a disc's 1/2 m R²
    let id = f.particles.id[3];
    let tmp = tempfile::tempdir().unwrap();
    let e = write(std::slice::from_ref(&f), tmp.path(), FrameFormat::Lammps).unwrap_err();
    assert!(e.contains(&format!("particle id {id} (step {})", f.step)), "{e}");
    assert!(e.contains("LAMMPS dumps have no inertia column"), "{e}");
    for format in [FrameFormat::Csv, FrameFormat::Binary] {
        let path = write(std::slice::from_ref(&f), tmp.path(), format).unwrap();
        assert_eq!(read(&path, format, 2)[0].particles.inertia, f.particles.inertia);
    }
}
