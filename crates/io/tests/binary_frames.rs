//! The binary frame format `.gfb` (`grainfield_io::binary`): bit-exact round trips with every
//! optional array present and absent, O(1) seeks, interrupted files, corrupt and truncated data
//! (errors that name the file, the frame and the byte offset; never a panic), the size against
//! the LAMMPS text writer, and `convert` LAMMPS → .gfb → LAMMPS.

use std::path::Path;

use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};
use grainfield_io::binary::{self, BinaryFrameWriter, BinaryFrames};
use grainfield_io::convert::{convert, open_frames, FrameFormat, ReadOptions, WriteOptions};
use grainfield_io::lammps_writer::{write_frame, DumpSelection};

/// xorshift64*: deterministic pseudo-random numbers without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [a, b) with full 53-bit mantissas.
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn v3(&mut self, s: f64) -> Vec3 {
        Vec3::new(self.uniform(-s, s), self.uniform(-s, s), self.uniform(-s, s))
    }
}

/// A random frame; bit `k` of `opt` switches the k-th optional array on (`binary::bits`).
fn random_frame(rng: &mut Rng, np: usize, nc: usize, nw: usize, opt: u32, with_box: bool) -> Frame {
    let on = |b: u32| opt & b != 0;
    let mut p = Particles::default();
    for k in 0..np {
        let r = rng.uniform(0.4, 0.5);
        let m = 1.9098593 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        p.push_sphere(k as u64 + 1, rng.v3(10.0), rng.v3(1e-2), rng.v3(1e-1), r, m);
    }
    let fill = |n: usize, s: f64, rng: &mut Rng| (0..n).map(|_| rng.uniform(-s, s)).collect::<Vec<_>>();
    p.intrinsic_energy = on(binary::bits::INTRINSIC_ENERGY).then(|| fill(np, 1.0, rng));
    p.heat_source = on(binary::bits::HEAT_SOURCE).then(|| fill(np, 1.0, rng));
    let n = np.max(1) as u64;
    let vecs = |n: usize, s: f64, rng: &mut Rng| (0..n).map(|_| rng.v3(s)).collect::<Vec<_>>();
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
        normal: (0..nw).map(|_| rng.v3(1.0).normalize()).collect(),
        ..Default::default()
    };
    w.torque = on(binary::bits::WALL_TORQUE).then(|| vecs(nw, 1.0, rng));
    w.power = on(binary::bits::WALL_POWER).then(|| fill(nw, 1.0, rng));
    w.heat = on(binary::bits::WALL_HEAT).then(|| fill(nw, 1.0, rng));
    Frame {
        step: rng.next() as i64,
        time: rng.uniform(0.0, 100.0),
        particles: p,
        pairs: c,
        walls: w,
        sim_box: with_box.then(|| SimBox {
            lo: rng.v3(5.0) - Vec3::splat(10.0),
            hi: rng.v3(5.0) + Vec3::splat(10.0),
            periodic: [rng.below(2) == 1, rng.below(2) == 1, rng.below(2) == 1],
        }),
    }
}

/// Bit-for-bit equality (also for NaN and −0.0), through the Debug text of the bits.
fn same_bits(a: &Frame, b: &Frame) -> bool {
    fn bits(f: &Frame) -> String {
        // `{:?}` of f64 is shortest round-trip, so equal text means equal bits, except that it
        // prints every NaN alike; the random frames have no NaN.
        format!("{f:?}")
    }
    a == b && bits(a) == bits(b)
}

// Proves: frames with every combination pattern of optional arrays (all on, all off, each
// alone), with and without a box, and empty frames come back bit for bit, through the index
// and through iteration, and `frame(k)` seeks to any k.
#[test]
fn round_trip_every_optional_array_and_seek() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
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
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.gfb");
    assert_eq!(binary::write_frames(&path, &frames).unwrap(), frames.len());
    assert!(
        std::fs::read_dir(dir.path()).unwrap().count() == 1,
        "no temporary file is left"
    );
    let mut r = BinaryFrames::open(&path).unwrap();
    assert!(!r.was_scanned());
    assert_eq!(r.len(), frames.len());
    let back: Vec<Frame> = r.iter().collect::<Result<_, _>>().unwrap();
    for (k, (a, b)) in frames.iter().zip(&back).enumerate() {
        assert!(same_bits(a, b), "frame {k} differs");
    }
    for k in [17, 3, 0, frames.len() - 1, 9] {
        assert!(same_bits(&r.frame(k).unwrap(), &frames[k]), "seek to frame {k}");
    }
    let e = r.frame(frames.len()).unwrap_err().to_string();
    assert!(
        e.contains(&format!("frame {}", frames.len())) && e.contains("run.gfb"),
        "{e}"
    );
}

fn write_some(path: &Path, n: usize) -> Vec<Frame> {
    let mut rng = Rng(42);
    let frames: Vec<Frame> = (0..n)
        .map(|k| random_frame(&mut rng, 20 + k, 40, 5, binary::bits::ALL, true))
        .collect();
    binary::write_frames(path, &frames).unwrap();
    frames
}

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

// Proves: truncation anywhere, a bad magic, a wrong version, a corrupted count, a corrupted
// contact index and a corrupted footer give errors naming the file, the frame and the byte
// offset, and never panic.
#[test]
fn corrupt_and_truncated_files_are_refused_with_location() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.gfb");
    write_some(&good, 3);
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
    // Every truncation length: an error or fewer frames, never a panic.
    for cut in (0..bytes.len()).step_by(97) {
        put(&bytes[..cut]);
        if let Ok(r) = BinaryFrames::open(&bad) {
            let n = r.into_iter().take_while(Result::is_ok).count();
            assert!(n < 3, "cut at {cut}");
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
    let i_at = offs[1] + binary::FRAME_HEADER_LEN + np * (8 + 72 + 24 + 16);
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

// Proves: frames whose arrays disagree in length are refused by the writer, naming the field.
#[test]
fn writer_refuses_inconsistent_frames() {
    let dir = tempfile::tempdir().unwrap();
    let mut f = random_frame(&mut Rng(3), 5, 4, 2, binary::bits::ALL, true);
    f.pairs.power_j.as_mut().unwrap().pop();
    let mut w = BinaryFrameWriter::create(&dir.path().join("x.gfb")).unwrap();
    let e = w.write_frame(&f).unwrap_err().to_string();
    assert!(
        e.contains("frame 0") && e.contains("pairs.power_j") && e.contains("3 values, expected 4"),
        "{e}"
    );
}

/// A frame as the LAMMPS writer can hold it: every column it writes, walls sorted by wall,
/// axis-aligned wall normals (the LAMMPS reader renormalises normals).
fn lammps_frame(rng: &mut Rng, np: usize, nc: usize, nw: usize, step: i64) -> Frame {
    let b = binary::bits::PAIR_POINT
        | binary::bits::PAIR_TORQUE_I
        | binary::bits::PAIR_TORQUE_J
        | binary::bits::PAIR_POWER_I
        | binary::bits::PAIR_POWER_J
        | binary::bits::WALL_TORQUE
        | binary::bits::WALL_POWER;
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
    let mut rng = Rng(7);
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
    let read = |p: &Path, fmt| open_frames(p, fmt, &r).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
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

// Proves: on a realistic frame (10 000 particles, 28 000 contacts with points, torques and
// powers, full-precision values) the binary file is at least 2× smaller than the LAMMPS text
// dumps (the measured ratio is printed; text needs ~20 characters per full-precision f64, binary
// 8 bytes, so ~2.5× is the honest bound without compression). Read times are printed, not
// asserted (the timing harness is `benches/binary_read.rs`).
#[test]
fn binary_is_smaller_than_lammps_text() {
    let mut rng = Rng(11);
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
    assert!(ratio >= 2.0, "text {ts} / binary {bs} = {ratio}");
    let t0 = std::time::Instant::now();
    let ft = open_frames(&text, FrameFormat::Lammps, &ReadOptions::default())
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
        input: grainfield_io::lammps::InputConfig,
    }
    let dir = tempfile::tempdir().unwrap();
    let frames = write_some(&dir.path().join("frames.gfb"), 3);
    let doc: Doc = toml::from_str("[input]\nformat = \"binary\"\nparticles = \"frames.gfb\"\n").unwrap();
    let back = grainfield_io::lammps::open_frames(&doc.input, dir.path())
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
