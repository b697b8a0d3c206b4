//! Property tests of every reader and writer (proptest).
//!
//! What this proves:
//! - any bytes — random, or a valid file of the format with random bytes overwritten,
//!   inserted or cut off — make each reader (LAMMPS, LIGGGHTS, MercuryDPM, CSV, binary) return
//!   an error or frames that pass `Frame::validate`; never a panic (a panic fails the case);
//! - any valid frame written by each writer and read back by the matching reader is the same
//!   frame (an optional array of an empty table may come back missing): bit for bit through
//!   CSV and binary; through the LAMMPS folder layout bit for bit
//!   except that wall normals are renormalised (checked to 1e-15), a frame without a box
//!   gets the zero box the layout writes, and intrinsic energies and heat sources (which the
//!   layout has no column for) come back missing, never as zeros.
//!
//! Case counts: `PROPTEST_CASES` (default 256 per property); the figures are in
//! docs/benchmarks.md.

use std::path::{Path, PathBuf};

use grainfield_core::{Frame, PairContacts, SimBox, Vec3, WallContacts};
use grainfield_formats::binary::{write_frames, BinaryFrames};
use grainfield_formats::csv_frames::{CsvFrames, CsvInput, CsvOptions};
use grainfield_formats::lammps::{ColumnMap, ContactLayout, FrameStream, WallLayout};
use grainfield_formats::liggghts::{LiggghtsFrames, LocalGroups};
use grainfield_formats::mercury::{DataReader, FstatReader, MercuryFrames, MercuryOptions};
use grainfield_formats::{create_writer, FrameFormat, IoError, WriteOptions};
use proptest::prelude::*;

fn seed(rel: &str) -> Vec<u8> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds").join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Random bytes, or `base` with random edits: overwrites, insertions, a cut.
fn bytes_like(base: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let len = base.len().max(1);
    let edits = prop::collection::vec((0..len, any::<u8>(), 0u8..3), 0..8);
    prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..512),
        4 => (edits, 0..=len).prop_map(move |(edits, cut)| {
            let mut b = base.clone();
            for (at, byte, kind) in edits {
                let at = at.min(b.len());
                match kind {
                    0 if at < b.len() => b[at] = byte,
                    1 => b.insert(at, byte),
                    _ => b.insert(at, b"0123456789 .e-+\n"[byte as usize % 16]),
                }
            }
            b.truncate(cut.max(b.len().saturating_sub(len) + cut));
            b
        }),
    ]
}

/// Each frame read must be valid; the reader may stop with an error.
fn all_valid(frames: impl Iterator<Item = Result<Frame, IoError>>) -> Result<(), TestCaseError> {
    for f in frames.take(1000) {
        match f {
            Ok(f) => prop_assert!(
                f.validate().is_ok(),
                "reader returned an invalid frame: {:?}",
                f.validate()
            ),
            Err(_) => break,
        }
    }
    Ok(())
}

fn split_ff(b: &[u8]) -> (&[u8], &[u8]) {
    let cut = b.iter().position(|&x| x == 0xFF).unwrap_or(b.len());
    (&b[..cut], &b[(cut + 1).min(b.len())..])
}

fn temp_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

proptest! {
    #[test]
    fn lammps_reader_returns_errors_or_valid_frames(b in bytes_like(seed("lammps_dump/small.dump"))) {
        let dir = tempfile::tempdir().unwrap();
        let p = temp_file(dir.path(), "p.dump", &b);
        if let Ok(s) = FrameStream::builder(vec![p]).timestep(1.0).density(1.0).open() {
            all_valid(s)?;
        }
    }

    #[test]
    fn lammps_reader_with_contacts_returns_errors_or_valid_frames(
        b in bytes_like(b"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ENTRIES id1 id2 fx fy fz\n1 2 0.5 0 0\n2 3 0 0 1\n".to_vec())
    ) {
        let dir = tempfile::tempdir().unwrap();
        let parts = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz radius mass\n1 1 2 1 0 0 0 0 0 0 0.5 1\n2 1 2 2 0 0 0 0 0 0 0.5 1\n3 1 2 3 0 0 0 0 0 0 0.5 1\n";
        let p = temp_file(dir.path(), "p.dump", parts.as_bytes());
        let c = temp_file(dir.path(), "c.dump", &b);
        if let Ok(s) = FrameStream::builder(vec![p])
            .contacts(vec![c], ColumnMap::contacts(ContactLayout::Vector))
            .timestep(1.0)
            .open()
        {
            all_valid(s)?;
        }
    }

    #[test]
    fn liggghts_reader_returns_errors_or_valid_frames(b in bytes_like(seed("liggghts_local/stack"))) {
        let dir = tempfile::tempdir().unwrap();
        let parts = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n0 3\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n1 1 0 0 0.5 0 0 0 0 0 0 0.5 1\n2 1 0 0 1.5 0 0 0 0 0 0 0.5 1\n3 1 0 0 2.5 0 0 0 0 0 0 0.5 1\n";
        let part = temp_file(dir.path(), "particles.dump", parts.as_bytes());
        let (pairs, walls) = split_ff(&b);
        let pp = temp_file(dir.path(), "p.dump", pairs);
        let ww = temp_file(dir.path(), "w.dump", walls);
        let g = LocalGroups::default();
        if let Ok(s) = LiggghtsFrames::builder(&part).pairs(&pp, None, g).walls(&ww, None, g).timestep(1.0).open() {
            all_valid(s)?;
        }
    }

    #[test]
    fn mercury_reader_returns_errors_or_valid_frames(b in bytes_like(seed("mercury_frames/stack"))) {
        let (d, f) = split_ff(&b);
        let opts = MercuryOptions { density: Some(1.9098593171027443), ..MercuryOptions::default() };
        let dr = DataReader::new(Path::new("fuzz.data"), d);
        let fr = FstatReader::new(Path::new("fuzz.fstat"), f);
        if let Ok(s) = MercuryFrames::new(dr, Some(fr), opts) {
            all_valid(s)?;
        }
    }

    #[test]
    fn csv_reader_returns_errors_or_valid_frames(b in bytes_like(seed("csv_frames/set"))) {
        let mut parts = b.split(|&x| x == 0xFF);
        let input = |name: &str, b: &[u8]| vec![CsvInput::Text(PathBuf::from(name), b.to_vec())];
        let p = parts.next().unwrap_or(&[]);
        let c = parts.next().map(|b| input("f.contacts.csv", b));
        let w = parts.next().map(|b| input("f.walls.csv", b));
        let opts = CsvOptions { timestep: Some(0.001), density: Some(1.0) };
        if let Ok(s) = CsvFrames::new(input("f.particles.csv", p), c, w, opts) {
            all_valid(s)?;
        }
    }

    #[test]
    fn binary_reader_returns_errors_or_valid_frames(b in bytes_like(seed("binary_frames/seed-v2.gfb"))) {
        let dir = tempfile::tempdir().unwrap();
        let p = temp_file(dir.path(), "f.gfb", &b);
        if let Ok(mut s) = BinaryFrames::open(&p) {
            all_valid(s.iter())?;
        }
    }
}

/// A finite number of any magnitude a simulation writes, including subnormal-free extremes.
fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3f64..1e3,
        1 => prop::num::f64::NORMAL,
        1 => Just(0.0),
        1 => Just(-0.0),
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (num(), num(), num()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit() -> impl Strategy<Value = Vec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-6)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3f64..1e3, 1 => 1e-100f64..1e100]
}

/// Which optional arrays a frame has.
#[derive(Clone, Copy, Debug)]
struct Optional {
    point: bool,
    torques: bool,
    powers: bool,
    heats: bool,
    wall_torque: bool,
    wall_power: bool,
    wall_heat: bool,
    energy: bool,
}

fn optional() -> impl Strategy<Value = Optional> {
    prop::array::uniform8(any::<bool>()).prop_map(|b| Optional {
        point: b[0],
        torques: b[1],
        powers: b[2],
        heats: b[3],
        wall_torque: b[4],
        wall_power: b[5],
        wall_heat: b[6],
        energy: b[7],
    })
}

/// Any valid frame: up to 12 particles with distinct ids, distinct pairs of distinct particles,
/// wall contacts on two walls with unit normals, a box or none.
fn valid_frame() -> impl Strategy<Value = Frame> {
    (1usize..12)
        .prop_flat_map(|n| {
            let pairs = prop::collection::btree_set((0..n as u32, 0..n as u32), 0..2 * n)
                .prop_map(|s| s.into_iter().filter(|(i, j)| i < j).collect::<Vec<_>>());
            (
                prop::collection::btree_set(any::<u64>(), n..=n),
                prop::collection::vec((vec3(), vec3(), vec3(), positive(), positive(), num(), num()), n..=n),
                pairs,
                prop::collection::vec(
                    (0..n as u32, 0u32..2, vec3(), vec3(), unit(), vec3(), num(), num()),
                    0..n,
                ),
                (
                    any::<i64>(),
                    num(),
                    optional(),
                    prop::option::of((vec3(), vec3(), any::<[bool; 3]>())),
                ),
            )
        })
        .prop_flat_map(|(ids, parts, pairs, walls, head)| {
            let m = pairs.len();
            let extras = prop::collection::vec((vec3(), vec3(), vec3(), num(), num(), num(), num()), m..=m);
            (Just((ids, parts, pairs, walls, head)), extras)
        })
        .prop_map(|((ids, parts, pairs, walls, (step, time, o, bx)), extras)| {
            let mut f = Frame {
                step,
                time,
                ..Frame::default()
            };
            // Shuffle-free but unsorted ids: reversed order exercises the unsorted-id check.
            for (id, (x, v, w, r, m, e, _)) in ids.into_iter().rev().zip(parts.iter()) {
                f.particles.push_sphere(id, *x, *v, *w, *r, *m);
                let _ = e;
            }
            if o.energy {
                f.particles.intrinsic_energy = Some(parts.iter().map(|p| p.5).collect());
                f.particles.heat_source = Some(parts.iter().map(|p| p.6).collect());
            }
            let c = &mut f.pairs;
            *c = PairContacts {
                i: pairs.iter().map(|p| p.0).collect(),
                j: pairs.iter().map(|p| p.1).collect(),
                force: extras.iter().map(|e| e.0).collect(),
                ..PairContacts::default()
            };
            // Alternate the order of i and j so both orders occur.
            for k in (1..c.len()).step_by(2) {
                let (i, j) = (c.i[k], c.j[k]);
                c.i[k] = j;
                c.j[k] = i;
            }
            if o.point {
                c.point = Some(extras.iter().map(|e| e.1).collect());
            }
            if o.torques {
                c.torque_i = Some(extras.iter().map(|e| e.1).collect());
                c.torque_j = Some(extras.iter().map(|e| e.2).collect());
            }
            if o.powers {
                c.power_i = Some(extras.iter().map(|e| e.3).collect());
                c.power_j = Some(extras.iter().map(|e| e.4).collect());
            }
            if o.heats {
                c.heat_i = Some(extras.iter().map(|e| e.5).collect());
                c.heat_j = Some(extras.iter().map(|e| e.6).collect());
            }
            let mut w = WallContacts::default();
            for (p, wall, force, point, normal, torque, power, heat) in &walls {
                w.particle.push(*p);
                w.wall.push(*wall);
                w.force.push(*force);
                w.point.push(*point);
                w.normal.push(*normal);
                let _ = (torque, power, heat);
            }
            if o.wall_torque {
                w.torque = Some(walls.iter().map(|x| x.5).collect());
            }
            if o.wall_power {
                w.power = Some(walls.iter().map(|x| x.6).collect());
            }
            if o.wall_heat {
                w.heat = Some(walls.iter().map(|x| x.7).collect());
            }
            f.walls = w;
            f.sim_box = bx.map(|(a, b, periodic)| {
                let (lo, hi) = (a.min(b), a.max(b));
                let periodic = [0, 1, 2].map(|k| periodic[k] && hi[k] > lo[k] && (hi[k] - lo[k]).is_finite());
                SimBox::new(lo, hi, periodic)
            });
            f
        })
        .prop_filter("valid", |f| f.validate().is_ok())
}

fn write_read(f: &Frame, format: FrameFormat) -> Frame {
    let dir = tempfile::tempdir().unwrap();
    let opts = WriteOptions {
        walls: 2,
        ..WriteOptions::default()
    };
    let path = match format {
        FrameFormat::Csv => dir.path().join("f.particles.csv"),
        FrameFormat::Binary => dir.path().join("f.gfb"),
        _ => dir.path().join("lammps"),
    };
    if format == FrameFormat::Binary {
        write_frames(&path, [f]).unwrap();
        return BinaryFrames::open(&path).unwrap().into_iter().next().unwrap().unwrap();
    }
    let mut w = create_writer(&path, format, &opts).unwrap();
    w.write_frame(f).unwrap();
    w.finish().unwrap();
    let mut frames: Vec<Frame> = match format {
        FrameFormat::Csv => CsvFrames::open(
            &path,
            Some(&dir.path().join("f.contacts.csv")),
            Some(&dir.path().join("f.walls.csv")),
            CsvOptions::default(),
        )
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap(),
        _ => {
            let d = |name: String| vec![path.join(name)];
            use grainfield_formats::lammps_writer::{contact_file, particle_file, wall_file};
            FrameStream::builder(d(particle_file(f.step)))
                .contacts(d(contact_file(f.step)), ColumnMap::contacts(ContactLayout::Vector))
                .wall(d(wall_file(0, f.step)), ColumnMap::walls(WallLayout::Vector))
                .wall(d(wall_file(1, f.step)), ColumnMap::walls(WallLayout::Vector))
                .open()
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap()
        }
    };
    assert_eq!(frames.len(), 1);
    frames.remove(0)
}

/// `b` with the wall contacts in the order of `a` (readers of one-file-per-wall layouts group
/// them by wall).
fn walls_in_order_of(a: &Frame, b: &mut Frame) {
    let key = |w: &WallContacts, k: usize| (w.particle[k], w.wall[k], w.force[k].to_array().map(f64::to_bits));
    let order: Vec<usize> = (0..a.walls.len())
        .map(|k| {
            (0..b.walls.len())
                .find(|&m| key(&b.walls, m) == key(&a.walls, k))
                .expect("wall contact kept")
        })
        .collect();
    let w = &b.walls;
    let pick = |v: &Vec<Vec3>| order.iter().map(|&m| v[m]).collect::<Vec<_>>();
    let picks = |v: &Vec<f64>| order.iter().map(|&m| v[m]).collect::<Vec<_>>();
    b.walls = WallContacts {
        particle: order.iter().map(|&m| w.particle[m]).collect(),
        wall: order.iter().map(|&m| w.wall[m]).collect(),
        force: pick(&w.force),
        point: pick(&w.point),
        normal: pick(&w.normal),
        torque: w.torque.as_ref().map(pick),
        power: w.power.as_ref().map(picks),
        heat: w.heat.as_ref().map(picks),
    };
}

/// `f` with the optional arrays of empty tables as `None`: a table without rows carries no
/// values, and a reader that finds no rows for a frame has no columns to tell presence by.
fn empty_as_missing(mut f: Frame) -> Frame {
    fn clear<T>(v: &mut Option<Vec<T>>) {
        if v.as_ref().is_some_and(Vec::is_empty) {
            *v = None;
        }
    }
    let (p, c, w) = (&mut f.particles, &mut f.pairs, &mut f.walls);
    clear(&mut p.intrinsic_energy);
    clear(&mut p.heat_source);
    for v in [&mut c.point, &mut c.torque_i, &mut c.torque_j] {
        clear(v);
    }
    for v in [&mut c.power_i, &mut c.power_j, &mut c.heat_i, &mut c.heat_j] {
        clear(v);
    }
    clear(&mut w.torque);
    clear(&mut w.power);
    clear(&mut w.heat);
    f
}

proptest! {
    #[test]
    fn valid_frames_round_trip_through_csv(f in valid_frame()) {
        prop_assert_eq!(empty_as_missing(write_read(&f, FrameFormat::Csv)), empty_as_missing(f));
    }

    #[test]
    fn valid_frames_round_trip_through_binary(f in valid_frame()) {
        prop_assert_eq!(write_read(&f, FrameFormat::Binary), f);
    }

    #[test]
    fn valid_frames_round_trip_through_the_lammps_layout(f in valid_frame()) {
        let mut b = write_read(&f, FrameFormat::Lammps);
        // The layout has no intrinsic-energy or heat-source column: those come back missing.
        prop_assert!(b.particles.intrinsic_energy.is_none() && b.particles.heat_source.is_none());
        let mut f = f;
        f.particles.intrinsic_energy = None;
        f.particles.heat_source = None;
        walls_in_order_of(&f, &mut b);
        for (na, nb) in f.walls.normal.iter().zip(&b.walls.normal) {
            prop_assert!((*na - *nb).length() < 1e-15, "{na} vs {nb}");
        }
        b.walls.normal = f.walls.normal.clone();
        if f.sim_box.is_none() {
            prop_assert_eq!(b.sim_box, Some(SimBox::new(Vec3::ZERO, Vec3::ZERO, [false; 3])));
            b.sim_box = None;
        }
        prop_assert_eq!(empty_as_missing(b), empty_as_missing(f));
    }
}
