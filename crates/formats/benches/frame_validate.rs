//! Cost of the value check every reader applies (`Frame::validate`) against the read it
//! follows: one synthetic frame of 10 000 particles (ids unsorted, so the id check sorts),
//! 28 000 distinct random pair contacts with points, torques and powers and 600 wall contacts,
//! read from a version 3 `.gfb` file (`BinaryFrames::decode`, no check) and checked. The two
//! are measured in one criterion group, interleaved per sample by criterion's own schedule;
//! the figures are in docs/benchmarks.md.

use std::collections::HashSet;

use criterion::{criterion_group, criterion_main, Criterion};
use grainfield_core::{Frame, PairContacts, Vec3, WallContacts};
use grainfield_formats::binary::{write_frames, BinaryFrames};

fn frame() -> Frame {
    let mut rng = grainfield_testkit::Rng::new(0x5eed_1234);
    let mut u = move |a: f64, b: f64| rng.range(a, b);
    let (np, nc, nw) = (10_000u32, 28_000usize, 600usize);
    let mut f = Frame::default();
    let v = |u: &mut dyn FnMut(f64, f64) -> f64, x: f64| Vec3::new(u(-x, x), u(-x, x), u(-x, x));
    for k in 0..np {
        let r = u(0.4, 0.5);
        let (pos, vel, spin) = (v(&mut u, 10.0), v(&mut u, 1e-2), v(&mut u, 1e-1));
        // Ids in reverse order: the check cannot take its one-pass sorted-ids path.
        f.particles
            .push_sphere(u64::from(np - k), pos, vel, spin, r, 8.0 * r * r * r);
    }
    let mut c = PairContacts::default();
    let mut seen = HashSet::new();
    while c.len() < nc {
        let (a, b) = (u(0.0, np as f64) as u32, u(0.0, np as f64) as u32);
        if a != b && seen.insert((a.min(b), a.max(b))) {
            c.i.push(a);
            c.j.push(b);
            c.force.push(v(&mut u, 1.0));
        }
    }
    c.point = Some((0..nc).map(|_| v(&mut u, 10.0)).collect());
    c.torque_i = Some((0..nc).map(|_| v(&mut u, 1.0)).collect());
    c.torque_j = Some((0..nc).map(|_| v(&mut u, 1.0)).collect());
    c.power_i = Some((0..nc).map(|_| u(-1.0, 1.0)).collect());
    c.power_j = Some((0..nc).map(|_| u(-1.0, 1.0)).collect());
    f.pairs = c;
    f.walls = WallContacts {
        particle: (0..nw).map(|_| u(0.0, np as f64) as u32).collect(),
        wall: (0..nw).map(|k| (k % 3) as u32).collect(),
        force: (0..nw).map(|_| v(&mut u, 1.0)).collect(),
        point: (0..nw).map(|_| v(&mut u, 10.0)).collect(),
        normal: (0..nw).map(|_| v(&mut u, 1.0).normalize()).collect(),
        ..WallContacts::default()
    };
    f
}

fn bench(c: &mut Criterion) {
    let f = frame();
    assert_eq!(f.validate(), Ok(()));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame.gfb");
    write_frames(&path, [&f]).unwrap();
    let mut r = BinaryFrames::open(&path).unwrap();
    let mut g = c.benchmark_group("frame_validate");
    g.bench_function("binary decode (v3)", |b| b.iter(|| r.decode(0).unwrap()));
    g.bench_function("Frame::validate", |b| b.iter(|| f.validate().unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
