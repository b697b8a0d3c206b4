//! The binary frame format `.gfb` (`grainfield_formats::binary`): bit-exact round trips with every
//! optional array present and absent in version 2 (default, predicted and compressed; also with
//! compression or prediction off) and version 1, single precision as the nearest f32, a version
//! 1 file written before version 2 existed, O(1) seeks, interrupted files, corrupt and truncated
//! data in both versions (errors that name the file, the frame and the byte offset; never a
//! panic, never an allocation a count asks for but the bytes do not back), the size against the
//! LAMMPS text writer, and `convert` LAMMPS → .gfb → LAMMPS.

use std::path::Path;

use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};
use grainfield_formats::binary::{self, BinaryFrameWriter, BinaryFrames, BinaryOptions, Precision};
use grainfield_formats::convert::convert;
use grainfield_formats::lammps_writer::{write_frame, DumpSelection};
use grainfield_formats::{open_path, FrameFormat, ReadOptions, WriteOptions};
use grainfield_testkit::{frame_text, Rng, RngExt};

/// A random frame; bit `k` of `opt` switches the k-th optional array on (`binary::bits`).
/// Its pair contacts are those of [`random_frame_raw`] without self-contacts and repeated
/// pairs, which every reader refuses (`Frame::validate`).
fn random_frame(rng: &mut Rng, np: usize, nc: usize, nw: usize, opt: u32, with_box: bool) -> Frame {
    without_repeated_pairs(random_frame_raw(rng, np, nc, nw, opt, with_box))
}

/// `f` without its self-contacts and repeated pairs (the first of each pair kept).
fn without_repeated_pairs(mut f: Frame) -> Frame {
    let c = &f.pairs;
    let mut seen = std::collections::HashSet::new();
    let keep: Vec<usize> = (0..c.len())
        .filter(|&k| c.i[k] != c.j[k] && seen.insert((c.i[k].min(c.j[k]), c.i[k].max(c.j[k]))))
        .collect();
    fn pick<T: Copy>(v: &[T], keep: &[usize]) -> Vec<T> {
        keep.iter().map(|&k| v[k]).collect()
    }
    let c = &mut f.pairs;
    c.i = pick(&c.i, &keep);
    c.j = pick(&c.j, &keep);
    c.force = pick(&c.force, &keep);
    for v in [&mut c.point, &mut c.torque_i, &mut c.torque_j].into_iter().flatten() {
        *v = pick(v, &keep);
    }
    for v in [&mut c.power_i, &mut c.power_j, &mut c.heat_i, &mut c.heat_j]
        .into_iter()
        .flatten()
    {
        *v = pick(v, &keep);
    }
    f
}

/// A random frame as the codec tests and the fixtures of old versions use it (pairs drawn at
/// random, self-contacts and repeats included: read those with `BinaryFrames::decode`, which
/// skips the value check).
fn random_frame_raw(rng: &mut Rng, np: usize, nc: usize, nw: usize, opt: u32, with_box: bool) -> Frame {
    let on = |b: u32| opt & b != 0;
    let mut p = Particles::default();
    for k in 0..np {
        let r = rng.range(0.4, 0.5);
        let m = 1.9098593 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        p.push_sphere(
            k as u64 + 1,
            rng.cube_vec(10.0),
            rng.cube_vec(1e-2),
            rng.cube_vec(1e-1),
            r,
            m,
        );
    }
    let fill = |n: usize, s: f64, rng: &mut Rng| (0..n).map(|_| rng.range(-s, s)).collect::<Vec<_>>();
    p.intrinsic_energy = on(binary::bits::INTRINSIC_ENERGY).then(|| fill(np, 1.0, rng));
    p.heat_source = on(binary::bits::HEAT_SOURCE).then(|| fill(np, 1.0, rng));
    p.species = on(binary::bits::SPECIES).then(|| (0..np).map(|_| rng.below(70_000).min(65_535) as u16).collect());
    let n = np.max(1) as u64;
    let vecs = |n: usize, s: f64, rng: &mut Rng| (0..n).map(|_| rng.cube_vec(s)).collect::<Vec<_>>();
    let mut c = PairContacts {
        i: (0..nc).map(|_| rng.below(n) as u32).collect(),
        j: (0..nc).map(|_| rng.below(n) as u32).collect(),
        force: vecs(nc, 10.0, rng),
        ..Default::default()
    };
    c.point = on(binary::bits::PAIR_POINT).then(|| vecs(nc, 10.0, rng));
    c.torque_i = on(binary::bits::PAIR_TORQUE_I).then(|| vecs(nc, 1.0, rng));
    c.torque_j = on(binary::bits::PAIR_TORQUE_J).then(|| vecs(nc, 1.0, rng));
    c.power_i = on(binary::bits::PAIR_POWER_I).then(|| fill(nc, 1.0, rng));
    c.power_j = on(binary::bits::PAIR_POWER_J).then(|| fill(nc, 1.0, rng));
    c.heat_i = on(binary::bits::PAIR_HEAT_I).then(|| fill(nc, 1.0, rng));
    c.heat_j = on(binary::bits::PAIR_HEAT_J).then(|| fill(nc, 1.0, rng));
    let mut w = WallContacts {
        particle: (0..nw).map(|_| rng.below(n) as u32).collect(),
        wall: (0..nw).map(|_| rng.below(3) as u32).collect(),
        force: vecs(nw, 10.0, rng),
        point: vecs(nw, 10.0, rng),
        normal: (0..nw).map(|_| rng.cube_vec(1.0).normalize()).collect(),
        ..Default::default()
    };
    w.torque = on(binary::bits::WALL_TORQUE).then(|| vecs(nw, 1.0, rng));
    w.power = on(binary::bits::WALL_POWER).then(|| fill(nw, 1.0, rng));
    w.heat = on(binary::bits::WALL_HEAT).then(|| fill(nw, 1.0, rng));
    Frame {
        step: rng.next_u64() as i64,
        time: rng.range(0.0, 100.0),
        particles: p,
        pairs: c,
        walls: w,
        sim_box: with_box.then(|| SimBox {
            lo: rng.cube_vec(5.0) - Vec3::splat(10.0),
            hi: rng.cube_vec(5.0) + Vec3::splat(10.0),
            periodic: [rng.below(2) == 1, rng.below(2) == 1, rng.below(2) == 1],
        }),
    }
}

/// Every number of a frame as bits, in a fixed order, with the presence of each optional array.
fn frame_bits(f: &Frame) -> Vec<u64> {
    let mut out = vec![f.step as u64, f.time.to_bits()];
    let s = |out: &mut Vec<u64>, v: &[f64]| {
        out.push(v.len() as u64);
        out.extend(v.iter().map(|x| x.to_bits()));
    };
    let v = |out: &mut Vec<u64>, v: &[Vec3]| {
        out.push(v.len() as u64);
        out.extend(v.iter().flat_map(|a| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()]));
    };
    let u = |out: &mut Vec<u64>, v: &[u32]| {
        out.push(v.len() as u64);
        out.extend(v.iter().map(|&x| u64::from(x)));
    };
    let os = |out: &mut Vec<u64>, o: &Option<Vec<f64>>| match o {
        Some(x) => s(out, x),
        None => out.push(u64::MAX),
    };
    let ov = |out: &mut Vec<u64>, o: &Option<Vec<Vec3>>| match o {
        Some(x) => v(out, x),
        None => out.push(u64::MAX),
    };
    let (p, c, w) = (&f.particles, &f.pairs, &f.walls);
    out.extend(p.id.iter().copied());
    for a in [&p.position, &p.velocity, &p.spin] {
        v(&mut out, a);
    }
    for a in [&p.radius, &p.mass, &p.inertia] {
        s(&mut out, a);
    }
    os(&mut out, &p.intrinsic_energy);
    os(&mut out, &p.heat_source);
    match &p.species {
        Some(x) => {
            out.push(x.len() as u64);
            out.extend(x.iter().map(|&k| u64::from(k)));
        }
        None => out.push(u64::MAX),
    }
    u(&mut out, &c.i);
    u(&mut out, &c.j);
    v(&mut out, &c.force);
    for a in [&c.point, &c.torque_i, &c.torque_j] {
        ov(&mut out, a);
    }
    for a in [&c.power_i, &c.power_j, &c.heat_i, &c.heat_j] {
        os(&mut out, a);
    }
    u(&mut out, &w.particle);
    u(&mut out, &w.wall);
    for a in [&w.force, &w.point, &w.normal] {
        v(&mut out, a);
    }
    ov(&mut out, &w.torque);
    os(&mut out, &w.power);
    os(&mut out, &w.heat);
    match &f.sim_box {
        Some(b) => {
            out.extend(
                [b.lo, b.hi]
                    .iter()
                    .flat_map(|a| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()]),
            );
            out.extend(b.periodic.iter().map(|&x| u64::from(x)));
        }
        None => out.push(u64::MAX),
    }
    out
}

/// Bit-for-bit equality (also for NaN payloads and −0.0).
fn same_bits(a: &Frame, b: &Frame) -> bool {
    frame_bits(a) == frame_bits(b)
}

// Proves: frames with every combination pattern of optional arrays (all on, all off, each
// alone), with and without a box, and empty frames come back bit for bit, through the index
// and through iteration, and `frame(k)` seeks to any k.
#[test]
fn round_trip_every_optional_array_and_seek() {
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    let mut frames = vec![
        random_frame(&mut rng, 0, 0, 0, 0, false),
        random_frame(&mut rng, 50, 120, 20, binary::bits::ALL, true),
        random_frame(&mut rng, 50, 120, 20, 0, true),
        random_frame(&mut rng, 7, 0, 0, binary::bits::ALL, false),
    ];
    for b in 0..12 {
        frames.push(random_frame(&mut rng, 30, 60, 10, 1 << b, b % 2 == 0));
        frames.push(random_frame(
            &mut rng,
            30,
            60,
            10,
            binary::bits::ALL & !(1 << b),
            b % 2 == 1,
        ));
    }
    // Special values too: ±0, ±∞, NaN payloads, subnormals, huge and tiny magnitudes.
    let specials = [
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::from_bits(0x7ff8_dead_beef_0001),
        5e-324,
        1e308,
        -1e-300,
    ];
    let mut f = random_frame(&mut rng, 12, 30, 8, binary::bits::ALL, true);
    for (k, x) in specials.iter().enumerate() {
        f.particles.velocity[k].y = *x;
        f.pairs.force[k].z = *x;
        f.pairs.point.as_mut().unwrap()[k].x = *x;
        f.pairs.power_i.as_mut().unwrap()[k] = *x;
        f.walls.normal[k].x = *x;
    }
    frames.push(f);
    let variants = [
        ("v2 default", BinaryOptions::default()),
        (
            "v2 stored planes",
            BinaryOptions {
                level: 0,
                ..Default::default()
            },
        ),
        (
            "v2 without predictors",
            BinaryOptions {
                predict: false,
                ..Default::default()
            },
        ),
        (
            "v1",
            BinaryOptions {
                version: 1,
                ..Default::default()
            },
        ),
    ];
    for (name, opts) in variants {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.gfb");
        assert_eq!(binary::write_frames_with(&path, &frames, opts).unwrap(), frames.len());
        assert!(
            std::fs::read_dir(dir.path()).unwrap().count() == 1,
            "no temporary file is left"
        );
        let mut r = BinaryFrames::open(&path).unwrap();
        assert_eq!(r.version(), opts.version);
        assert!(!r.was_scanned());
        assert_eq!(r.len(), frames.len());
        let back: Vec<Frame> = (0..r.len()).map(|k| r.decode(k)).collect::<Result<_, _>>().unwrap();
        for (k, (a, b)) in frames.iter().zip(&back).enumerate() {
            assert!(same_bits(a, b), "{name}: frame {k} differs");
        }
        for k in [17, 3, 0, frames.len() - 1, 9] {
            assert!(
                same_bits(&r.decode(k).unwrap(), &frames[k]),
                "{name}: seek to frame {k}"
            );
        }
        let e = r.decode(frames.len()).unwrap_err().to_string();
        assert!(
            e.contains(&format!("frame {}", frames.len())) && e.contains("run.gfb"),
            "{e}"
        );
    }
}

fn round_f32(f: &Frame) -> Frame {
    let r = |x: &mut f64| *x = *x as f32 as f64;
    let v = |v: &mut [Vec3]| {
        for a in v {
            r(&mut a.x);
            r(&mut a.y);
            r(&mut a.z);
        }
    };
    let s = |v: &mut [f64]| v.iter_mut().for_each(r);
    let mut f = f.clone();
    let (p, c, w) = (&mut f.particles, &mut f.pairs, &mut f.walls);
    for a in [
        &mut p.position,
        &mut p.velocity,
        &mut p.spin,
        &mut c.force,
        &mut w.force,
        &mut w.point,
        &mut w.normal,
    ] {
        v(a);
    }
    for a in [&mut c.point, &mut c.torque_i, &mut c.torque_j, &mut w.torque]
        .into_iter()
        .flatten()
    {
        v(a);
    }
    for a in [&mut p.radius, &mut p.mass, &mut p.inertia] {
        s(a);
    }
    for a in [
        &mut p.intrinsic_energy,
        &mut p.heat_source,
        &mut c.power_i,
        &mut c.power_j,
        &mut c.heat_i,
        &mut c.heat_j,
        &mut w.power,
        &mut w.heat,
    ]
    .into_iter()
    .flatten()
    {
        s(a);
    }
    f
}

// Proves: `Precision::Single` gives back every float as the nearest f32 (exactly what
// `x as f32 as f64` is), with ids, indices, step, time and box exact; with every optional array
// on and off; and a frame already in single precision comes back bit for bit.
#[test]
fn single_precision_gives_the_nearest_f32() {
    let mut rng = Rng::new(0x51_6e_61_e1);
    let frames: Vec<Frame> = (0..13u32)
        .map(|b| {
            let opt = if b == 12 {
                binary::bits::ALL
            } else {
                binary::bits::ALL & !(1 << b)
            };
            random_frame(&mut rng, 25, 50, 9, opt, b % 2 == 0)
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("single.gfb");
    let opts = BinaryOptions {
        precision: Precision::Single,
        ..Default::default()
    };
    binary::write_frames_with(&path, &frames, opts).unwrap();
    let back: Vec<Frame> = BinaryFrames::open(&path)
        .unwrap()
        .into_iter()
        .collect::<Result<_, _>>()
        .unwrap();
    for (k, (a, b)) in frames.iter().zip(&back).enumerate() {
        let want = round_f32(a);
        assert!(same_bits(&want, b), "frame {k}");
        assert_eq!((a.step, a.time, &a.sim_box), (b.step, b.time, &b.sim_box));
    }
    binary::write_frames_with(&path, &back, opts).unwrap();
    let again: Vec<Frame> = BinaryFrames::open(&path)
        .unwrap()
        .into_iter()
        .collect::<Result<_, _>>()
        .unwrap();
    assert!(back.iter().zip(&again).all(|(a, b)| same_bits(a, b)));
    // Version 1 has no single precision.
    let e = BinaryFrameWriter::create_with(&dir.path().join("x.gfb"), BinaryOptions { version: 1, ..opts })
        .unwrap_err()
        .to_string();
    assert!(e.contains("double precision"), "{e}");
}

// Proves: a version 1 file written by the version 1 writer (commit 657ec24, before version 2
// existed; `tests/data/binary/v1-three-frames.gfb`) still reads, bit for bit, as the frames
// kept as text beside it.
#[test]
fn reads_version_1_files_written_before_version_2() {
    let frames = fixture_frames("v1-three-frames.txt");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/binary/v1-three-frames.gfb");
    let mut r = BinaryFrames::open(&path).unwrap();
    assert_eq!((r.version(), r.len(), r.was_scanned()), (1, 3, false));
    for (k, f) in frames.iter().enumerate() {
        assert!(same_bits(&r.decode(k).unwrap(), f), "frame {k}");
    }
}

fn write_some_with(path: &Path, n: usize, opts: BinaryOptions) -> Vec<Frame> {
    let mut rng = Rng::new(42);
    let frames: Vec<Frame> = (0..n)
        .map(|k| random_frame(&mut rng, 20 + k, 40, 5, binary::bits::ALL, true))
        .collect();
    binary::write_frames_with(path, &frames, opts).unwrap();
    frames
}

fn write_some(path: &Path, n: usize) -> Vec<Frame> {
    write_some_with(path, n, BinaryOptions::default())
}

const V1: BinaryOptions = BinaryOptions {
    version: 1,
    precision: Precision::Double,
    level: 6,
    predict: true,
};

// Proves: a file without its footer (an interrupted run: the writer's temporary file before
// `finish`) is read by scanning the frame headers, and gives the same frames.
#[test]
fn missing_footer_falls_back_to_scanning() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.gfb");
    let frames = write_some(&path, 4);
    let mut w = BinaryFrameWriter::create(&dir.path().join("partial.gfb")).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    let tmp = w.temp_path().to_path_buf();
    drop(w); // interrupted: flushed by BufWriter's drop, but no index, no footer, no rename
    assert!(!dir.path().join("partial.gfb").exists());
    let mut r = BinaryFrames::open(&tmp).unwrap();
    assert!(r.was_scanned());
    assert_eq!(r.len(), 4);
    assert!(same_bits(&r.frame(2).unwrap(), &frames[2]));
    assert_eq!(r.iter().filter(|f| f.is_ok()).count(), 4);
    assert!(r.tail_error().is_none());
}

fn expect_err(path: &Path, file: &Path, parts: &[&str]) -> String {
    let e = match BinaryFrames::open(path) {
        Err(e) => e,
        Ok(r) => match r.into_iter().find_map(Result::err) {
            Some(e) => e,
            None => panic!("{}: expected an error", path.display()),
        },
    };
    let s = e.to_string();
    assert!(s.starts_with(&file.display().to_string()), "names the file: {s}");
    for p in parts {
        assert!(s.contains(p), "expected '{p}' in: {s}");
    }
    s
}

// Proves (version 1): truncation anywhere, a bad magic, a wrong version, a corrupted count, a
// corrupted contact index and a corrupted footer give errors naming the file, the frame and the
// byte offset, and never panic.
#[test]
fn corrupt_and_truncated_v1_files_are_refused_with_location() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    write_some_with(&good, 3, V1);
    let bytes = std::fs::read(&good).unwrap();
    let r = BinaryFrames::open(&good).unwrap();
    let offs: Vec<u64> = (0..3).map(|k| r.offset(k).unwrap()).collect();
    let bad = dir.path().join("bad.gfb");
    let put = |b: &[u8]| std::fs::write(&bad, b).unwrap();

    // Truncated in the middle of frame 2: frames 0 and 1 are read, then the error.
    put(&bytes[..offs[2] as usize + 300]);
    let mut r = BinaryFrames::open(&bad).unwrap();
    assert!(r.was_scanned());
    assert_eq!(r.len(), 2);
    assert!(r.frame(1).is_ok());
    let s = expect_err(
        &bad,
        &bad,
        &["frame 2", &format!("byte {}", offs[2]), "only 300 bytes remain"],
    );
    assert!(s.contains("length"), "{s}");
    // Truncated inside a frame header.
    put(&bytes[..offs[1] as usize + 50]);
    expect_err(&bad, &bad, &["frame 1", &format!("byte {}", offs[1]), "header"]);
    // Every truncation length: an error or fewer frames, never a panic; a cut inside the
    // index or footer (F × u64 and 24 bytes, docs/formats.md) leaves all three frames whole.
    let frames_end = bytes.len() - 3 * 8 - 24;
    for cut in (0..bytes.len()).step_by(97) {
        put(&bytes[..cut]);
        if let Ok(r) = BinaryFrames::open(&bad) {
            let n = r.into_iter().take_while(Result::is_ok).count();
            assert!(n < 3 || cut >= frames_end, "cut at {cut}");
        }
    }
    // Bad magic, wrong version.
    let mut b = bytes.clone();
    b[0..4].copy_from_slice(b"GFBX");
    put(&b);
    expect_err(&bad, &bad, &["byte 0", "magic"]);
    let mut b = bytes.clone();
    b[4..8].copy_from_slice(&7u32.to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["byte 4", "version 7 is not supported"]);
    // Corrupted particle count of frame 1 (huge: must not allocate).
    for count in [u64::MAX, 1 << 40, 22] {
        let mut b = bytes.clone();
        let at = offs[1] as usize + 24;
        b[at..at + 8].copy_from_slice(&count.to_le_bytes());
        put(&b);
        expect_err(&bad, &bad, &["frame 1", &format!("byte {}", offs[1]), "counts"]);
    }
    // Corrupted frame length.
    let mut b = bytes.clone();
    let at = offs[0] as usize;
    b[at..at + 8].copy_from_slice(&(1u64 << 62).to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["frame 0", &format!("byte {}", offs[0]), "length"]);
    // A pair index out of range: named with its array and byte.
    let mut b = bytes.clone();
    let np = 21u64; // frame 1 has 21 particles
    let i_at = offs[1] + binary::FRAME_HEADER_LEN + np * (8 + 72 + 24 + 16 + 4); // with species
    b[i_at as usize..i_at as usize + 4].copy_from_slice(&1000u32.to_le_bytes());
    put(&b);
    expect_err(
        &bad,
        &bad,
        &["frame 1", &format!("byte {i_at}"), "pairs.i", "index 1000 out of range"],
    );
    // Unknown optional bits.
    let mut b = bytes.clone();
    let at = offs[2] as usize + 48;
    b[at..at + 4].copy_from_slice(&(1u32 << 20).to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["frame 2", "optional"]);
    // A footer whose index does not fit.
    let mut b = bytes.clone();
    let at = b.len() - 16;
    b[at..at + 8].copy_from_slice(&999u64.to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["footer"]);
    // Not a file at all / shorter than the header.
    put(b"GF");
    expect_err(&bad, &bad, &["byte 0", "shorter than"]);
}

/// Byte offsets (within the frame bytes `f`) of the blocks of a version 2 frame, walking the
/// block heads and plane descriptors as `docs/formats.md` describes them.
fn v2_blocks(f: &[u8]) -> Vec<usize> {
    let mut at = binary::FRAME_HEADER_LEN as usize;
    let mut blocks = Vec::new();
    while at < f.len() {
        blocks.push(at);
        let width = f[at] as usize;
        at += 2;
        for _ in 0..width {
            let len = u32::from_le_bytes(f[at + 1..at + 5].try_into().unwrap()) as usize;
            at += 5 + len;
        }
    }
    assert_eq!(at, f.len(), "blocks fill the frame");
    blocks
}

// Proves (versions 2 and 3): truncation anywhere, corrupted counts (huge and off by one), a bad
// word width, predictor flag and plane codec, a lying plane length, a contact index out of
// range, a frame length that cuts the last block and a bad footer give errors naming the file,
// the frame, the array and the byte offset; nothing panics.
#[test]
fn corrupt_and_truncated_v2_files_are_refused_with_location() {
    for version in [2, 3] {
        corrupt_and_truncated_planed_files(version);
    }
}

fn corrupt_and_truncated_planed_files(version: u32) {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    let opts = BinaryOptions {
        version,
        ..Default::default()
    };
    write_some_with(&good, 3, opts);
    let bytes = std::fs::read(&good).unwrap();
    let r = BinaryFrames::open(&good).unwrap();
    assert_eq!(r.version(), version);
    let offs: Vec<usize> = (0..3).map(|k| r.offset(k).unwrap() as usize).collect();
    let bad = dir.path().join("bad.gfb");
    let put = |b: &[u8]| std::fs::write(&bad, b).unwrap();

    // Truncated in the middle of frame 2: frames 0 and 1 are read, then the error.
    put(&bytes[..offs[2] + 300]);
    let mut r = BinaryFrames::open(&bad).unwrap();
    assert!(r.was_scanned());
    assert_eq!(r.len(), 2);
    assert!(r.frame(1).is_ok());
    expect_err(
        &bad,
        &bad,
        &[
            "frame 2",
            &format!("byte {}", offs[2]),
            "length",
            "only 300 bytes remain",
        ],
    );
    // Every truncation length: an error or fewer frames, never a panic (a cut in the index
    // or footer leaves the three frames, found by scanning).
    let frame_end = bytes.len() - 24 - 3 * 8;
    for cut in (0..bytes.len()).step_by(41) {
        put(&bytes[..cut]);
        if let Ok(r) = BinaryFrames::open(&bad) {
            let n = r.into_iter().take_while(Result::is_ok).count();
            assert!(n < 3 || cut >= frame_end, "cut at {cut}");
        }
    }
    // A huge particle count: refused from the header, before any allocation.
    for count in [u64::MAX, 1 << 40] {
        let mut b = bytes.clone();
        b[offs[1] + 24..offs[1] + 32].copy_from_slice(&count.to_le_bytes());
        put(&b);
        expect_err(
            &bad,
            &bad,
            &["frame 1", &format!("byte {}", offs[1]), "counts", "cannot fit"],
        );
    }
    // One particle too many (frame 1 has 21): the first plane of the ids does not hold it:
    // its deflate stream (version 2: after the 2-byte block head and the 5-byte plane
    // descriptor) or its descriptor (version 3 stores so small a plane).
    let blocks1 = v2_blocks(&bytes[offs[1]..offs[2]]);
    let id_plane = offs[1] + blocks1[0] + 2;
    let id_error_at = match bytes[id_plane] {
        1 => id_plane + 5,
        _ => id_plane,
    };
    let mut b = bytes.clone();
    b[offs[1] + 24..offs[1] + 32].copy_from_slice(&22u64.to_le_bytes());
    put(&b);
    expect_err(
        &bad,
        &bad,
        &[
            "frame 1",
            &format!("byte {id_error_at}"),
            "particles.id",
            "plane 0",
            "22",
        ],
    );
    // Word width, predictor flag, plane codec of the positions of frame 0.
    let blocks0 = v2_blocks(&bytes[offs[0]..offs[1]]);
    let pos = offs[0] + blocks0[1];
    for (at, value, msg) in [
        (pos, 5u8, "word width 5, expected 8 or 4"),
        (pos + 1, 7, "predictor flag 7, expected 0 or 1"),
        (pos + 1, 1, "predictor flag set on an array without a predictor"),
        (pos + 2, 9, "plane 0: unknown plane codec 9"),
    ] {
        let mut b = bytes.clone();
        b[at] = value;
        put(&b);
        expect_err(
            &bad,
            &bad,
            &["frame 0", &format!("byte {at}"), "particles.position", msg],
        );
    }
    // A plane length beyond the frame.
    let mut b = bytes.clone();
    b[pos + 3..pos + 7].copy_from_slice(&(1u32 << 30).to_le_bytes());
    put(&b);
    expect_err(
        &bad,
        &bad,
        &[
            "frame 0",
            &format!("byte {}", pos + 2),
            "plane 0",
            "remain in the frame",
        ],
    );
    // A frame length one byte short: the last block is cut, the frame is refused.
    let mut b = bytes.clone();
    let len = (offs[1] - offs[0]) as u64;
    b[offs[0]..offs[0] + 8].copy_from_slice(&(len - 1).to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["frame 0"]);
    // A pair index out of range (all planes stored, no predictors: the bytes are the indices).
    let raw = dir.path().join("raw.gfb");
    write_some_with(
        &raw,
        2,
        BinaryOptions {
            level: 0,
            predict: false,
            ..opts
        },
    );
    let rb = std::fs::read(&raw).unwrap();
    let r = BinaryFrames::open(&raw).unwrap();
    let (o0, o1) = (r.offset(0).unwrap() as usize, r.offset(1).unwrap() as usize);
    let i_block = o0 + v2_blocks(&rb[o0..o1])[10]; // after the 10 particle arrays (species last)
    let mut b = rb.clone();
    assert_eq!(b[i_block + 2], 0, "pairs.i plane 0 is stored");
    b[i_block + 7] = 200; // plane 0 byte of row 0
    put(&b);
    expect_err(
        &bad,
        &bad,
        &[
            "frame 0",
            &format!("byte {i_block}"),
            "pairs.i",
            "index 200 out of range",
        ],
    );
    // A footer whose index does not fit.
    let mut b = bytes.clone();
    let at = b.len() - 16;
    b[at..at + 8].copy_from_slice(&999u64.to_le_bytes());
    put(&b);
    expect_err(&bad, &bad, &["footer"]);
}

/// (byte offset of the plane descriptor, codec) of every plane of a version 2 or 3 frame `f`.
fn planes_of(f: &[u8]) -> Vec<(usize, u8)> {
    let mut out = Vec::new();
    for b in v2_blocks(f) {
        let mut at = b + 2;
        for _ in 0..f[b] {
            out.push((at, f[at]));
            at += 5 + u32::from_le_bytes(f[at + 1..at + 5].try_into().unwrap()) as usize;
        }
    }
    out
}

// Proves (version 3): DEM-like frames get constant and rANS planes and read back bit for bit;
// a corrupt rANS frequency table, a rANS plane whose words do not end cleanly, and the version
// 3 codecs in a file that claims version 2 give errors naming the file, the frame, the array,
// the plane and the byte offset; flipping any byte of the file never panics.
#[test]
fn version_3_constant_and_rans_planes_round_trip_and_refuse_corruption() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    let mut rng = Rng::new(0x5eed_0003);
    let mut frames: Vec<Frame> = (0..2).map(|_| dem_like_frame(&mut rng, 300, 800, 40)).collect();
    for f in &mut frames {
        f.particles.mass.iter_mut().for_each(|m| *m = 1.0);
    }
    let v3 = BinaryOptions {
        version: 3,
        ..BinaryOptions::default()
    };
    binary::write_frames_with(&good, &frames, v3).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let mut r = BinaryFrames::open(&good).unwrap();
    assert_eq!(r.version(), 3);
    for (k, f) in frames.iter().enumerate() {
        assert!(same_bits(&r.decode(k).unwrap(), f), "frame {k}");
    }
    let (o0, o1) = (r.offset(0).unwrap() as usize, r.offset(1).unwrap() as usize);
    let planes = planes_of(&bytes[o0..o1]);
    let codecs: std::collections::BTreeSet<u8> = planes.iter().map(|p| p.1).collect();
    assert!(codecs.contains(&4) && codecs.contains(&5), "{codecs:?}");
    let bad = dir.path().join("bad.gfb");
    let put = |b: &[u8]| std::fs::write(&bad, b).unwrap();
    // The first rANS plane of frame 0: which array and plane it is, from the block walk.
    let blocks = v2_blocks(&bytes[o0..o1]);
    let (d, _) = *planes.iter().find(|p| p.1 == 5).unwrap();
    let block = blocks.iter().rposition(|&b| b < d).unwrap();
    let plane = planes.iter().filter(|p| p.0 > blocks[block] && p.0 < d).count();
    let names = [
        "particles.id",
        "particles.position",
        "particles.velocity",
        "particles.spin",
        "particles.radius",
        "particles.mass",
        "particles.inertia",
        "pairs.i",
        "pairs.j",
        "pairs.force",
        "pairs.point",
        "pairs.torque_i",
        "pairs.torque_j",
        "pairs.power_i",
        "pairs.power_j",
        "walls.particle",
        "walls.wall",
        "walls.force",
        "walls.point",
        "walls.normal",
        "walls.torque",
        "walls.power",
    ];
    let name = names[block];
    let data = o0 + d + 5;
    // The first frequency (after the 32-byte symbol set) set to 0.
    let mut b = bytes.clone();
    b[data + 32] = 0;
    put(&b);
    expect_err(
        &bad,
        &bad,
        &[
            "frame 0",
            &format!("byte {}", data + 32),
            name,
            &format!("plane {plane}"),
            "rANS frequency 0",
        ],
    );
    // The last word of the plane changed: the states do not end at 2^16.
    let len = u32::from_le_bytes(bytes[o0 + d + 1..o0 + d + 5].try_into().unwrap()) as usize;
    let mut b = bytes.clone();
    b[data + len - 1] ^= 0x40;
    put(&b);
    expect_err(
        &bad,
        &bad,
        &["frame 0", name, &format!("plane {plane}"), "does not end cleanly"],
    );
    // The same bytes claiming version 2: the new codecs are unknown there.
    let mut b = bytes.clone();
    b[4] = 2;
    put(&b);
    let e = expect_err(
        &bad,
        &bad,
        &[
            "frame 0",
            "unknown plane codec",
            "(0 stored, 1 deflate, 2 zero, 3 packed)",
        ],
    );
    assert!(e.contains("codec 4") || e.contains("codec 5"), "{e}");
    // Every byte flipped (every 7th offset, three patterns): frames or an error, never a panic.
    for at in (0..bytes.len()).step_by(7) {
        for x in [0x01u8, 0x80, 0xff] {
            let mut b = bytes.clone();
            b[at] ^= x;
            put(&b);
            if let Ok(r) = BinaryFrames::open(&bad) {
                for f in r.into_iter() {
                    if f.is_err() {
                        break;
                    }
                }
            }
        }
    }
}

/// Replaces the CRC-32 at the end of the version 4 frame `b[o0..o1]` by the checksum of its
/// bytes, as a writer that made the same bytes would.
fn reseal(b: &mut [u8], o0: usize, o1: usize) {
    let crc = crc32fast::hash(&b[o0..o1 - 4]);
    b[o1 - 4..o1].copy_from_slice(&crc.to_le_bytes());
}

// Proves (version 4, the default): DEM-like frames get constant and zstd planes and read back
// bit for bit; every single-bit flip inside a frame is refused (by the checksum, or by the
// header check when the flip changes the length) instead of giving a frame with other
// numbers, which versions 2 and 3 cannot promise for a flipped mantissa byte; a corrupt zstd
// plane behind a matching checksum names the array and the plane; the version 4 bytes
// claiming version 3 are refused.
#[test]
fn version_4_zstd_planes_and_checksums_refuse_every_flipped_bit() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    let mut rng = Rng::new(0x5eed_0004);
    let mut frames: Vec<Frame> = (0..2)
        .map(|_| without_repeated_pairs(dem_like_frame(&mut rng, 300, 800, 40)))
        .collect();
    for f in &mut frames {
        f.particles.mass.iter_mut().for_each(|m| *m = 1.0);
    }
    binary::write_frames(&good, &frames).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let mut r = BinaryFrames::open(&good).unwrap();
    assert_eq!(r.version(), 4);
    for (k, f) in frames.iter().enumerate() {
        assert!(same_bits(&r.frame(k).unwrap(), f), "frame {k}");
    }
    let (o0, o1) = (r.offset(0).unwrap() as usize, r.offset(1).unwrap() as usize);
    let planes = planes_of(&bytes[o0..o1 - 4]);
    let codecs: std::collections::BTreeSet<u8> = planes.iter().map(|p| p.1).collect();
    assert!(codecs.contains(&4) && codecs.contains(&7), "{codecs:?}");
    assert!(!codecs.contains(&5), "no rANS in version 4: {codecs:?}");

    // One bit of every byte of frame 0 flipped in turn (bit at mod 8, so every bit position
    // is met on every kind of byte): frame 0 never comes back.
    let bad = dir.path().join("bad.gfb");
    let mut b = bytes[..o1].to_vec();
    for at in o0..o1 {
        let bit = at % 8;
        b[at] ^= 1 << bit;
        std::fs::write(&bad, &b).unwrap();
        let read = BinaryFrames::open(&bad).and_then(|mut r| r.frame(0));
        assert!(read.is_err(), "bit {bit} of byte {at} flipped, frame 0 still read");
        b[at] ^= 1 << bit;
    }
    // A payload byte flipped: the checksum names the frame and where the checksum is.
    let mut b = bytes.clone();
    b[o0 + 200] ^= 0x10;
    std::fs::write(&bad, &b).unwrap();
    expect_err(
        &bad,
        &bad,
        &["frame 0", &format!("byte {}", o1 - 4), "checksum", "does not match"],
    );

    // A corrupt zstd plane whose checksum matches: the plane decoder names it.
    let (d, _) = *planes.iter().find(|p| p.1 == 7).unwrap();
    let blocks = v2_blocks(&bytes[o0..o1 - 4]);
    let block = blocks.iter().rposition(|&x| x < d).unwrap();
    let plane = planes.iter().filter(|p| p.0 > blocks[block] && p.0 < d).count();
    let mut b = bytes.clone();
    // The zstd magic number of the plane's frame.
    b[o0 + d + 5] ^= 0xff;
    reseal(&mut b, o0, o1);
    std::fs::write(&bad, &b).unwrap();
    expect_err(
        &bad,
        &bad,
        &["frame 0", &format!("plane {plane}"), "zstd frame", "corrupt"],
    );

    // The same bytes claiming version 3: zstd planes are unknown there.
    let mut b = bytes.clone();
    b[4] = 3;
    std::fs::write(&bad, &b).unwrap();
    expect_err(&bad, &bad, &["frame 0", "unknown plane codec", "5 rANS, 6 sparse)"]);
}

// Proves: flipping any single byte of a version 2 file (each of several values at every
// offset) gives frames or an error, never a panic; the frames that do come back from a
// corrupted payload have the right counts (a flipped mantissa byte is not detectable: there
// is no checksum).
#[test]
fn any_byte_flip_in_a_v2_file_gives_frames_or_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    let mut rng = Rng::new(99);
    let frames: Vec<Frame> = (0..2)
        .map(|k| random_frame(&mut rng, 6 + k, 9, 3, binary::bits::ALL, true))
        .collect();
    binary::write_frames(&good, &frames).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let bad = dir.path().join("bad.gfb");
    let mut refused = 0;
    for at in 0..bytes.len() {
        for x in [0x01u8, 0x80, 0xff] {
            let mut b = bytes.clone();
            b[at] ^= x;
            std::fs::write(&bad, &b).unwrap();
            match BinaryFrames::open(&bad) {
                Err(_) => refused += 1,
                Ok(r) => {
                    for f in r.into_iter() {
                        match f {
                            Ok(f) => assert!(f.particles.len() < 64 && f.pairs.len() < 64),
                            Err(_) => {
                                refused += 1;
                                break;
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(refused > bytes.len(), "most flips are caught: {refused}");
}

/// The optional arrays the DEM writes: contact points, both torques, both powers, wall torques
/// and powers.
const DEM_ARRAYS: u32 = binary::bits::PAIR_POINT
    | binary::bits::PAIR_TORQUE_I
    | binary::bits::PAIR_TORQUE_J
    | binary::bits::PAIR_POWER_I
    | binary::bits::PAIR_POWER_J
    | binary::bits::WALL_TORQUE
    | binary::bits::WALL_POWER;

/// A frame whose derived arrays follow the DEM's formulas: contact points in the middle of the
/// overlap along the branch, torques R n × F (no rolling friction), powers F·v + m·ω, wall
/// normals from centre to contact point.
fn dem_like_frame(rng: &mut Rng, np: usize, nc: usize, nw: usize) -> Frame {
    let b = DEM_ARRAYS;
    let mut f = random_frame_raw(rng, np, nc, nw, b, false);
    let (p, c, w) = (&f.particles, &mut f.pairs, &mut f.walls);
    for k in 0..c.len() {
        if c.i[k] == c.j[k] {
            c.j[k] = (c.i[k] + 1) % np as u32;
        }
        let (i, j) = (c.i[k] as usize, c.j[k] as usize);
        let d = p.position[j] - p.position[i];
        let n = d / d.length();
        let overlap = p.radius[i] + p.radius[j] - d.length();
        c.point.as_mut().unwrap()[k] = p.position[i] + (p.radius[i] - 0.5 * overlap) * n;
        let nf = n.cross(c.force[k]);
        let (ti, tj) = (p.radius[i] * nf, p.radius[j] * nf);
        c.torque_i.as_mut().unwrap()[k] = ti;
        c.torque_j.as_mut().unwrap()[k] = tj;
        c.power_i.as_mut().unwrap()[k] = c.force[k].dot(p.velocity[i]) + ti.dot(p.spin[i]);
        c.power_j.as_mut().unwrap()[k] = -c.force[k].dot(p.velocity[j]) + tj.dot(p.spin[j]);
    }
    for k in 0..w.len() {
        let i = w.particle[k] as usize;
        w.normal[k] = (w.point[k] - p.position[i]).normalize();
        let t = p.radius[i] * w.normal[k].cross(w.force[k]);
        w.torque.as_mut().unwrap()[k] = t;
        w.power.as_mut().unwrap()[k] = w.force[k].dot(p.velocity[i]) + t.dot(p.spin[i]);
    }
    f
}

// Proves: the predictors work: on a frame whose points, torques, powers and wall normals follow
// the DEM's formulas, those arrays cost at most a few bits per value (residuals of a rounding
// step or two), against ~7 bytes each without the predictors; the file is still bit-exact.
#[test]
fn predicted_arrays_cost_almost_nothing_when_the_predictors_hit() {
    let mut rng = Rng::new(5);
    let (np, nc, nw) = (2000usize, 5000usize, 300usize);
    let f = dem_like_frame(&mut rng, np, nc, nw);
    let dir = tempfile::tempdir().unwrap();
    let (with, without) = (dir.path().join("with.gfb"), dir.path().join("without.gfb"));
    binary::write_frames(&with, [&f]).unwrap();
    binary::write_frames_with(
        &without,
        [&f],
        BinaryOptions {
            predict: false,
            ..Default::default()
        },
    )
    .unwrap();
    let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64;
    let (a, b) = (size(&with), size(&without));
    // Predicted: pair point 3, torques 6, powers 2 values per contact; wall normal 3, torque 3,
    // power 1 per wall contact.
    let values = (11 * nc + 7 * nw) as f64;
    let saved = (b - a) / values;
    println!("with predictors {a} bytes, without {b}: {saved:.2} bytes saved per predicted value");
    assert!(saved > 6.0, "{saved}");
    let back = BinaryFrames::open(&with).unwrap().decode(0).unwrap();
    assert!(same_bits(&back, &f));
}

// Proves: frames whose arrays disagree in length are refused by the writer, naming the field.
#[test]
fn writer_refuses_inconsistent_frames() {
    let dir = tempfile::tempdir().unwrap();
    let mut f = random_frame(&mut Rng::new(3), 5, 12, 2, binary::bits::ALL, true);
    let n = f.pairs.len();
    assert!(n >= 2, "the frame needs pair contacts");
    f.pairs.power_j.as_mut().unwrap().pop();
    let mut w = BinaryFrameWriter::create(&dir.path().join("x.gfb")).unwrap();
    let e = w.write_frame(&f).unwrap_err().to_string();
    let counts = format!("{} values, expected {n}", n - 1);
    assert!(
        e.contains("frame 0") && e.contains("pairs.power_j") && e.contains(&counts),
        "{e}"
    );
}

/// A frame as the LAMMPS writer can hold it: every column it writes, walls sorted by wall,
/// axis-aligned wall normals (the LAMMPS reader renormalises normals).
fn lammps_frame(rng: &mut Rng, np: usize, nc: usize, nw: usize, step: i64) -> Frame {
    let b = DEM_ARRAYS;
    let mut f = random_frame(rng, np, nc, nw, b, true);
    f.step = step;
    f.time = step as f64 * 1e-3;
    f.walls.wall.sort_unstable();
    for (k, n) in f.walls.normal.iter_mut().enumerate() {
        *n = [Vec3::X, Vec3::NEG_Y, Vec3::Z][k % 3];
    }
    f
}

// Proves: `convert` LAMMPS folder → .gfb → LAMMPS folder keeps every number: the frames read
// from both folders are bit-identical, and so are the dump files themselves.
#[test]
fn convert_lammps_to_binary_and_back_keeps_every_number() {
    let mut rng = Rng::new(7);
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    std::fs::create_dir_all(&a).unwrap();
    for s in [100, 200, 300] {
        let f = lammps_frame(&mut rng, 40, 90, 12, s);
        write_frame(&a, &f, 3, None, DumpSelection::default()).unwrap();
    }
    let gfb = dir.path().join("run.gfb");
    let b = dir.path().join("b");
    let (r, w) = (ReadOptions::default(), WriteOptions::default());
    assert_eq!(
        convert(&a, FrameFormat::Lammps, &gfb, FrameFormat::Binary, &r, &w)
            .unwrap()
            .frames,
        3
    );
    assert_eq!(
        convert(&gfb, FrameFormat::Binary, &b, FrameFormat::Lammps, &r, &w)
            .unwrap()
            .frames,
        3
    );
    let read = |p: &Path, fmt| open_path(p, fmt, &r).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    let (fa, fg, fb) = (
        read(&a, FrameFormat::Lammps),
        read(&gfb, FrameFormat::Binary),
        read(&b, FrameFormat::Lammps),
    );
    assert_eq!(fa.len(), 3);
    for k in 0..3 {
        assert!(same_bits(&fa[k], &fg[k]) && same_bits(&fa[k], &fb[k]), "frame {k}");
    }
    let mut names: Vec<_> = std::fs::read_dir(&a).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert_eq!(names.len(), 3 * 5);
    for n in names {
        assert_eq!(
            std::fs::read(a.join(&n)).unwrap(),
            std::fs::read(b.join(&n)).unwrap(),
            "{n:?}"
        );
    }
}

fn dir_size(d: &Path) -> u64 {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum()
}

// Proves: on a frame of 10 000 particles and 28 000 contacts with points, torques and powers,
// every value an independent full-precision random number (no structure for the predictors),
// the version 2 file is at least 2.5× smaller than the LAMMPS text dumps (text needs ~20
// characters per full-precision f64; a random mantissa costs ~6.5 bytes in any lossless
// coding) and reads back bit for bit. The 4× of version 2 is on real DEM output (benches/
// binary_read.rs with GFB_BENCH_RUN, docs/formats.md); read times are printed, not asserted.
#[test]
fn binary_is_smaller_than_lammps_text() {
    let mut rng = Rng::new(11);
    let f = lammps_frame(&mut rng, 10_000, 28_000, 600, 1000);
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("text");
    std::fs::create_dir_all(&text).unwrap();
    write_frame(&text, &f, 3, None, DumpSelection::default()).unwrap();
    let gfb = dir.path().join("f.gfb");
    binary::write_frames(&gfb, [&f]).unwrap();
    let (ts, bs) = (dir_size(&text), std::fs::metadata(&gfb).unwrap().len());
    let ratio = ts as f64 / bs as f64;
    println!("LAMMPS text {ts} bytes, binary {bs} bytes: {ratio:.2}x smaller");
    assert!(ratio >= 2.5, "text {ts} / binary {bs} = {ratio}");
    let t0 = std::time::Instant::now();
    let ft = open_path(&text, FrameFormat::Lammps, &ReadOptions::default())
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    let t1 = std::time::Instant::now();
    let fb = BinaryFrames::open(&gfb).unwrap().frame(0).unwrap();
    let t2 = std::time::Instant::now();
    assert!(same_bits(&ft, &fb));
    println!(
        "read: text {:?}, binary {:?} ({:.1}x, debug build; see benches/binary_read.rs)",
        t1 - t0,
        t2 - t1,
        (t1 - t0).as_secs_f64() / (t2 - t1).as_secs_f64()
    );
}

// Proves: the averaging config's `[input] format = "binary"` streams the .gfb file named by
// `particles` (relative to the config folder), and refuses the keys binary input does not use.
#[test]
fn input_config_reads_binary() {
    #[derive(serde::Deserialize)]
    struct Doc {
        input: grainfield_formats::InputConfig,
    }
    let dir = tempfile::tempdir().unwrap();
    let frames = write_some(&dir.path().join("frames.gfb"), 3);
    let doc: Doc = toml::from_str("[input]\nformat = \"binary\"\nparticles = \"frames.gfb\"\n").unwrap();
    let back = grainfield_formats::open_frames(&doc.input, dir.path())
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(back.len(), 3);
    assert!(same_bits(&back[1], &frames[1]));
    let doc: Doc =
        toml::from_str("[input]\nformat = \"binary\"\nparticles = \"frames.gfb\"\ncontacts = \"c.dump\"\n").unwrap();
    let e = doc.input.validate(Path::new("avg.toml")).unwrap_err().to_string();
    assert!(
        e.starts_with("avg.toml: input.contacts: not used with format = \"binary\""),
        "{e}"
    );
}

/// The frames a committed fixture decodes to, from the exact text kept beside it
/// (`tests/data/binary/*.txt`, `grainfield_testkit::frame_text`).
fn fixture_frames(name: &str) -> Vec<Frame> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/binary")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    frame_text::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// Proves: version 2 files written by the version 2 writer before version 3 existed (commit
// 9285758: stored, zero, packed and deflated planes, predicted arrays, lossless and single
// precision) still read, bit for bit, as the frames kept as text beside them.
#[test]
fn reads_version_2_files_written_before_version_3() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/binary");
    let frames = fixture_frames("v2-three-frames.txt");
    for (name, single) in [("v2-three-frames.gfb", false), ("v2-single-three-frames.gfb", true)] {
        let mut r = BinaryFrames::open(&d.join(name)).unwrap();
        assert_eq!((r.version(), r.len(), r.was_scanned()), (2, 3, false), "{name}");
        for (k, f) in frames.iter().enumerate() {
            let want = if single { round_f32(f) } else { f.clone() };
            assert!(same_bits(&r.decode(k).unwrap(), &want), "{name}: frame {k}");
        }
    }
}

// Proves: readers sharing a time range of a file each decode frame j of the range when
// j % readers is theirs and see the others as `None`; together they get the range's frames
// bit for bit. In a file cut short, the tail error goes to the reader of the frame after
// the last complete one, and only to it.
#[test]
fn readers_sharing_a_time_range_decode_each_frame_once() {
    use grainfield_formats::RangeShare;
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng::new(7);
    let frames: Vec<Frame> = (0..6)
        .map(|k| {
            let mut f = random_frame(&mut rng, 20, 40, 5, binary::bits::ALL, true);
            (f.step, f.time) = (k, 0.1 * k as f64);
            f
        })
        .collect();
    let mut w = BinaryFrameWriter::create(&dir.path().join("run.gfb")).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
    }
    let tmp = w.temp_path().to_path_buf();
    drop(w); // no footer: the frames are found by scanning
    let full = std::fs::read(&tmp).unwrap();
    let (whole, cut) = (dir.path().join("whole.gfb"), dir.path().join("cut.gfb"));
    std::fs::write(&whole, &full).unwrap();
    std::fs::write(&cut, &full[..full.len() - 10]).unwrap(); // frame 5 cut short
    for readers in [1, 2, 3] {
        for reader in 0..readers {
            let share = RangeShare { reader, readers };
            let got: Vec<Option<Frame>> = BinaryFrames::open(&whole)
                .unwrap()
                .between(0.05, 0.45, share)
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
            assert_eq!(got.len(), 4, "reader {reader} of {readers}");
            for (j, g) in got.iter().enumerate() {
                assert_eq!(
                    g.is_some(),
                    j % readers == reader,
                    "frame {j}, reader {reader} of {readers}"
                );
                if let Some(f) = g {
                    assert!(same_bits(f, &frames[j + 1]), "frame {j}, reader {reader} of {readers}");
                }
            }
            // The cut file's complete frames 0..=4 are the range; frame 5 is the tail.
            let got: Vec<_> = BinaryFrames::open(&cut)
                .unwrap()
                .between(0.0, 9.0, share)
                .unwrap()
                .collect();
            let errors = got.iter().filter(|g| g.is_err()).count();
            assert_eq!(
                errors,
                usize::from(reader == 5 % readers),
                "reader {reader} of {readers}"
            );
        }
    }
}
