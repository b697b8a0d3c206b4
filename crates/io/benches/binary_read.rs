//! Read time of one realistic frame (10 000 particles, 28 000 pair contacts with points,
//! torques and powers, 600 wall contacts on 3 walls): LAMMPS text dumps vs binary `.gfb`.
//! Run with `cargo bench -p grainfield-io --bench binary_read`; prints sizes, best-of-N times
//! and the ratios.

use std::time::{Duration, Instant};

use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};
use grainfield_io::binary::{self, BinaryFrames};
use grainfield_io::convert::{open_frames, FrameFormat, ReadOptions};
use grainfield_io::lammps_writer::{write_frame, DumpSelection};

fn frame() -> Frame {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut u = move |a: f64, b: f64| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        a + (b - a) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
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
    let pairs = PairContacts {
        i: idx(nc, &mut u),
        j: idx(nc, &mut u),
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

fn main() {
    let f = frame();
    let dir = tempfile::tempdir().expect("tempdir");
    let text = dir.path().join("text");
    std::fs::create_dir_all(&text).expect("mkdir");
    write_frame(&text, &f, 3, None, DumpSelection::default()).expect("write text");
    let gfb = dir.path().join("f.gfb");
    binary::write_frames(&gfb, [&f]).expect("write gfb");
    let size: u64 = std::fs::read_dir(&text)
        .expect("ls")
        .map(|e| e.expect("entry").metadata().expect("meta").len())
        .sum();
    let bsize = std::fs::metadata(&gfb).expect("meta").len();
    let read_text = || {
        let fr = open_frames(&text, FrameFormat::Lammps, &ReadOptions::default())
            .expect("open")
            .next()
            .expect("a frame")
            .expect("ok");
        std::hint::black_box(fr);
    };
    let read_bin = || {
        let fr = BinaryFrames::open(&gfb).expect("open").frame(0).expect("ok");
        std::hint::black_box(fr);
    };
    let (tt, tb) = (best(10, read_text), best(30, read_bin));
    println!(
        "size: text {size} B, binary {bsize} B, ratio {:.2}",
        size as f64 / bsize as f64
    );
    println!(
        "read (best of N, warm cache): text {tt:?}, binary {tb:?}, ratio {:.1}",
        tt.as_secs_f64() / tb.as_secs_f64()
    );
}
