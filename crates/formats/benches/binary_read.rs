//! Size and read time of LAMMPS text dumps against binary `.gfb` (version 1: raw arrays;
//! version 2: predicted, byte-planed, packed or deflated; version 3: version 2 with constant,
//! sparse and rANS planes; version 4, the default: version 3 with zstd in place of rANS and a
//! CRC-32 per frame; version 4 single precision), side by side in one run, on two data sets:
//!
//! 1. one synthetic frame (10 000 particles, 28 000 pair contacts with points, torques and
//!    powers, 600 wall contacts on 3 walls), every value an independent full-precision random
//!    number: no structure for a predictor to find, the worst case;
//! 2. a real run when `GFB_BENCH_RUN` names a `grainfield simulate` output folder written with
//!    `[output] formats = ["lammps", "binary"]` (e.g. `examples/hopper-quick.toml` with that
//!    line, `--out /tmp/gfb-quick`): its text dumps, re-encoded here as v1, v2, v3, v4 and v4 single.
//!
//! Run with `GFB_BENCH_RUN=/tmp/gfb-quick cargo bench -p grainfield-formats --bench binary_read`;
//! prints sizes, best-of-N read times of every frame (text and binary reads interleaved in
//! rounds, so that they see the same load), and the ratios. Every binary read is
//! checked against the text frames (bit for bit for every lossless version).
//!
//! `GFB_BENCH_PROFILE=x.gfb` instead reads that one file 100 times and prints the fastest and
//! the median read (several files separated by `:` are read in turn, to compare them under
//! the same load): a fixed amount of work for `perf record` / `perf stat` or `time` (on a
//! shared machine the CPU time it reports moves far less than the wall time).
//! With `GFB_BENCH_RECODE=y.gfb` it first re-encodes the frames of x.gfb (any version) with
//! the default writer to y.gfb and reads that. `GFB_BENCH_KEEP=dir` keeps the `.gfb` files a
//! bench run writes (`run-1.gfb` is the run as v2, `run-2.gfb` as v3, `run-3.gfb` as v4) in `dir`, e.g. to
//! profile them.

use std::path::Path;
use std::time::{Duration, Instant};

use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};
use grainfield_formats::binary::{self, BinaryFrames, BinaryOptions, Precision};
use grainfield_formats::lammps_writer::{write_frame, DumpSelection};
use grainfield_formats::{open_path, FrameFormat, ReadOptions};

fn frame() -> Frame {
    let mut rng = grainfield_testkit::Rng::new(0x2545_f491_4f6c_dd1d);
    let mut u = move |a: f64, b: f64| rng.range(a, b);
    let (np, nc, nw) = (10_000usize, 28_000usize, 600usize);
    let mut p = Particles::default();
    let v = |u: &mut dyn FnMut(f64, f64) -> f64, x: f64| Vec3::new(u(-x, x), u(-x, x), u(-x, x));
    for k in 0..np {
        let r = u(0.4, 0.5);
        let (pos, vel, spin) = (v(&mut u, 10.0), v(&mut u, 1e-2), v(&mut u, 1e-1));
        p.push_sphere(k as u64 + 1, pos, vel, spin, r, 8.0 * r * r * r);
    }
    let vs = |n: usize, u: &mut dyn FnMut(f64, f64) -> f64| (0..n).map(|_| v(u, 1.0)).collect::<Vec<_>>();
    let ss = |n: usize, u: &mut dyn FnMut(f64, f64) -> f64| (0..n).map(|_| u(-1.0, 1.0)).collect::<Vec<_>>();
    let idx = |n: usize, u: &mut dyn FnMut(f64, f64) -> f64| (0..n).map(|_| u(0.0, np as f64) as u32).collect();
    // Random pairs, redrawn where a draw repeats a pair or pairs a particle with itself
    // (every reader refuses those: `Frame::validate`).
    let (mut ci, mut cj) = (Vec::with_capacity(nc), Vec::with_capacity(nc));
    let mut seen = std::collections::HashSet::new();
    while ci.len() < nc {
        let (a, b): (Vec<u32>, Vec<u32>) = (idx(1, &mut u), idx(1, &mut u));
        if a[0] != b[0] && seen.insert((a[0].min(b[0]), a[0].max(b[0]))) {
            ci.push(a[0]);
            cj.push(b[0]);
        }
    }
    let pairs = PairContacts {
        i: ci,
        j: cj,
        force: vs(nc, &mut u),
        point: Some(vs(nc, &mut u)),
        torque_i: Some(vs(nc, &mut u)),
        torque_j: Some(vs(nc, &mut u)),
        power_i: Some(ss(nc, &mut u)),
        power_j: Some(ss(nc, &mut u)),
        heat_i: None,
        heat_j: None,
    };
    let walls = WallContacts {
        particle: idx(nw, &mut u),
        wall: (0..nw).map(|k| (3 * k / nw) as u32).collect(),
        force: vs(nw, &mut u),
        point: vs(nw, &mut u),
        normal: (0..nw).map(|k| [Vec3::X, Vec3::Y, Vec3::Z][k % 3]).collect(),
        torque: Some(vs(nw, &mut u)),
        power: Some(ss(nw, &mut u)),
        heat: None,
    };
    Frame {
        step: 1000,
        time: 1.0,
        particles: p,
        pairs,
        walls,
        sim_box: Some(SimBox {
            lo: Vec3::splat(-10.0),
            hi: Vec3::splat(10.0),
            periodic: [true, true, false],
        }),
    }
}

fn best(n: usize, mut f: impl FnMut()) -> Duration {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn dumps_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry"))
        .filter(|e| e.file_name().to_string_lossy().ends_with(".dump"))
        .map(|e| e.metadata().expect("meta").len())
        .sum()
}

fn read_text(dir: &Path) -> Vec<Frame> {
    open_path(dir, FrameFormat::Lammps, &ReadOptions::default())
        .expect("open text")
        .collect::<Result<_, _>>()
        .expect("text frames")
}

fn read_gfb(path: &Path) -> Vec<Frame> {
    BinaryFrames::open(path)
        .expect("open gfb")
        .into_iter()
        .collect::<Result<_, _>>()
        .expect("gfb frames")
}

fn same_bits(a: &[Frame], b: &[Frame]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(a, b)| a == b && format!("{a:?}") == format!("{b:?}"))
}

/// Sizes and read times of the text folder `text` and of its frames as v1, v2, v3, v4 and v4
/// single.
fn compare(name: &str, text: &Path, scratch: &Path, runs: usize) {
    let frames = read_text(text);
    let count = |f: fn(&Frame) -> usize| frames.iter().map(f).sum::<usize>();
    println!(
        "\n== {name}: {} frames, {} particles, {} pair contacts, {} wall contacts in all",
        frames.len(),
        count(|f| f.particles.len()),
        count(|f| f.pairs.len()),
        count(|f| f.walls.len())
    );
    let variants = [
        (
            "v1 (raw)",
            BinaryOptions {
                version: 1,
                ..Default::default()
            },
        ),
        (
            "v2 (lossless)",
            BinaryOptions {
                version: 2,
                ..Default::default()
            },
        ),
        (
            "v3 (lossless)",
            BinaryOptions {
                version: 3,
                ..Default::default()
            },
        ),
        ("v4 (lossless)", BinaryOptions::default()),
        (
            "v4 single (lossy)",
            BinaryOptions {
                precision: Precision::Single,
                ..Default::default()
            },
        ),
    ];
    let ts = dumps_size(text);
    // Write and check every variant first, then time the reads in rounds (each round: the
    // text once, then each file runs/rounds times), so that text and binary reads see the same
    // load on a shared machine; best of all rounds.
    let mut files = Vec::new();
    for (k, (label, opts)) in variants.iter().enumerate() {
        let path = scratch.join(format!("{name}-{k}.gfb"));
        let t = Instant::now();
        binary::write_frames_with(&path, &frames, *opts).expect("write gfb");
        let tw = t.elapsed();
        let back = read_gfb(&path);
        if opts.precision == Precision::Double {
            assert!(same_bits(&frames, &back), "{label}: frames differ from the text");
        }
        files.push((label, path, tw));
    }
    let rounds = runs.div_ceil(3).max(2);
    let mut tt = Duration::MAX;
    let mut tb = vec![Duration::MAX; files.len()];
    for _ in 0..rounds {
        tt = tt.min(best(1, || {
            std::hint::black_box(read_text(text));
        }));
        for ((_, path, _), tb) in files.iter().zip(&mut tb) {
            *tb = (*tb).min(best(runs.div_ceil(rounds), || {
                std::hint::black_box(read_gfb(path));
            }));
        }
    }
    println!(
        "{:<20} {:>12} {:>8} {:>12} {:>8} {:>12}",
        "format", "bytes", "text/x", "read", "text/x", "write"
    );
    println!(
        "{:<20} {ts:>12} {:>8} {:>12.2?} {:>8} {:>12}",
        "LAMMPS text", "1.00", tt, "1.0", ""
    );
    for ((label, path, tw), tb) in files.iter().zip(tb) {
        let bs = std::fs::metadata(path).expect("meta").len();
        println!(
            "{label:<20} {bs:>12} {:>8.2} {tb:>12.2?} {:>8.1} {tw:>12.2?}",
            ts as f64 / bs as f64,
            tt.as_secs_f64() / tb.as_secs_f64()
        );
    }
}

fn main() {
    // Profiling aid: `GFB_BENCH_PROFILE=x.gfb` reads that file 100 times (a fixed amount of
    // work, for `perf stat`) and prints the fastest and the median read.
    if let Some(mut path) = std::env::var_os("GFB_BENCH_PROFILE") {
        if let Some(out) = std::env::var_os("GFB_BENCH_RECODE") {
            // Re-encode the frames of `path` with today's default writer first, to `out`.
            binary::write_frames(Path::new(&out), &read_gfb(Path::new(&path))).expect("recode");
            path = out;
        }
        // Several files separated by ':' are read in turn, 100 times each, so that they see
        // the same load.
        let paths: Vec<std::path::PathBuf> = std::env::split_paths(&path).collect();
        let mut t: Vec<Vec<Duration>> = vec![Vec::new(); paths.len()];
        for _ in 0..100 {
            for (p, t) in paths.iter().zip(&mut t) {
                let t0 = Instant::now();
                std::hint::black_box(read_gfb(p));
                t.push(t0.elapsed());
            }
        }
        for (p, t) in paths.iter().zip(&mut t) {
            t.sort();
            println!("{}: 100 reads: fastest {:.2?}, median {:.2?}", p.display(), t[0], t[50]);
        }
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let keep = std::env::var_os("GFB_BENCH_KEEP").map(std::path::PathBuf::from);
    let scratch = keep.as_deref().unwrap_or(dir.path());
    std::fs::create_dir_all(scratch).expect("mkdir");
    let text = dir.path().join("text");
    std::fs::create_dir_all(&text).expect("mkdir");
    write_frame(&text, &frame(), 3, None, DumpSelection::default()).expect("write text");
    println!("best of N reads, warm cache; read = open + decode every frame");
    compare("synthetic", &text, scratch, 30);
    match std::env::var_os("GFB_BENCH_RUN") {
        Some(run) => compare("run", Path::new(&run), scratch, 10),
        None => println!("\n(set GFB_BENCH_RUN to a simulate output folder with text dumps for the real-run rows)"),
    }
}
