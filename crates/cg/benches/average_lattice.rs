//! End-to-end benchmark of the averaging engine on LAMMPS dumps of a lattice (docs/benchmarks.md).
//!
//! The scene (fixed; do not change it, or the numbers in docs/benchmarks.md stop being comparable):
//! - a simple-cubic lattice of 20 × 20 × 25 spheres, d = 1, m = 1, spacing 0.99 (overlap 0.01),
//!   positions jittered per frame (uniform in ±0.002 per coordinate), random velocities and
//!   spins (normal, std 0.1 per component) from the seeded generator of `grainfield_testkit`
//!   (the project's one RNG; the scene's distributions are those of every earlier version,
//!   its particular values and the result digest changed when the bench moved to it);
//! - nearest-neighbour contacts only, pairs at lattice distance 1 along x, y, z: 28 600 per
//!   frame. f_ij (on i from j) = −K_N (1 − |d_ij|) d̂_ij (K_N = 100, so ≈ 1) plus a random
//!   tangential part (std 0.05, projected ⊥ d̂); torques t1, t2 random (std 0.01);
//! - 5 frames, steps 0, 100, …, 400, timestep 0.001, written once (outside the timed region) as
//!   LAMMPS text dumps with 10 significant digits (`%.10g`) in the reader's default layouts
//!   (`ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass`,
//!   `ITEM: ENTRIES id1 id2 fx fy fz t1x t1y t1z t2x t2y t2z`), one file per frame;
//! - probes: `ProbeSet::grid` of 40 × 40 × 40 over [0, 19 × 0.99]² × [0, 24 × 0.99];
//! - fields rho, u, T (T = T_kin + T_c), time kernel uniform with half-width 0.25 around
//!   t = 0.2, so all 5 frames get weight 1/5.
//!
//! Timed, end to end: open the dumps with `FrameStream`, stream the 5 frames through
//! `Averager::run`, get the `FieldTable`. Cases:
//! - `gauss_w0.5_parallel`: Gaussian w = 0.5 (cutoff 1.5), rayon over probes on all cores;
//! - `gauss_w0.5_serial`: the same with `AveragerOptions::parallel = false` (one thread);
//! - `gauss_w0.5_serial_probe_major`: the serial case with `Traversal::ProbeMajor`, the
//!   reference path (the default for these point probes is item-major), for the ratio;
//! - `read_only`: the 5 frames through `FrameStream` and nothing else (the I/O share);
//! - `sb_L4_parallel`: Johnson S_B L = 4, σ = 1, all cores. Tens of seconds per run, so it is
//!   timed by a manual loop (criterion wants at least 10 samples): 3 runs (env
//!   `GRAINFIELD_BENCH_SB_RUNS`; 1 in criterion's test mode), median printed with the kernel
//!   evaluations per second.
//!
//! Every averaging result is checked against the lattice (mean ρ, T_xx, T_yy, T_zz over the
//! interior probes within 2 %, no interior probe far off, u ≈ 0; serial bit-identical to
//! parallel): the Gaussian in an untimed run before criterion starts, S_B on its first timed
//! run. So a broken run cannot give a fast but wrong number. The kernel evaluations are counted
//! from the generated data by testing every particle and contact against every probe
//! (independent of the engine's cell lists).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::{black_box, Criterion, SamplingMode};
use grainfield_cg::kernel::SB_PANEL_FRACTION;
use grainfield_cg::{Averager, AveragerOptions, Field, FieldTable, ProbeSet, SpaceKernel, TimeKernel, Traversal};
use grainfield_core::{Frame, Vec3};
use grainfield_formats::lammps::{ColumnMap, ContactLayout, FrameStream};
use grainfield_testkit::{Rng, RngExt};

/// Lattice sites per axis.
const N: [usize; 3] = [20, 20, 25];
/// Lattice spacing (d = 1, so neighbours overlap by 0.01).
const SPACING: f64 = 0.99;
const RADIUS: f64 = 0.5;
const MASS: f64 = 1.0;
const FRAMES: usize = 5;
const STEPS_PER_FRAME: i64 = 100;
const TIMESTEP: f64 = 0.001;
/// Per-frame position jitter about the lattice site: uniform in ±JITTER per coordinate (bounded,
/// so every neighbour pair keeps an overlap of at least 0.01 − 2 × 0.002).
const JITTER: f64 = 0.002;
const SIGMA_V: f64 = 0.1;
const SIGMA_OMEGA: f64 = 0.1;
/// Normal stiffness: f_n = K_N × overlap ≈ 1.
const K_N: f64 = 100.0;
const SIGMA_FT: f64 = 0.05;
const SIGMA_TORQUE: f64 = 0.01;
/// Probes per axis.
const PROBES: usize = 40;
/// Output time (the middle frame) and the uniform window's half-width (covers all 5 frames).
const T_OUT: f64 = 0.2;
const HALF_WIDTH: f64 = 0.25;
const SEED: u64 = 0x6772_6169_6e66;

/// One frame of the scene, as generated (before the text round trip).
struct FrameData {
    step: i64,
    pos: Vec<Vec3>,
    vel: Vec<Vec3>,
    spin: Vec<Vec3>,
    force: Vec<Vec3>,
    t1: Vec<Vec3>,
    t2: Vec<Vec3>,
}

/// The generated scene and the dump files written from it.
struct Scene {
    /// (i, j, axis) of each contact, particle indices (ids are index + 1).
    pairs: Vec<(u32, u32, usize)>,
    frames: Vec<FrameData>,
    particle_files: Vec<PathBuf>,
    contact_files: Vec<PathBuf>,
    bytes_written: u64,
    _dir: tempfile::TempDir,
}

fn site(ix: usize, iy: usize, iz: usize) -> usize {
    (iz * N[1] + iy) * N[0] + ix
}

/// Upper corner of the lattice (sites at 0 … (n − 1) × spacing).
fn lattice_max() -> [f64; 3] {
    N.map(|n| (n - 1) as f64 * SPACING)
}

/// `%.10g`: 10 significant digits, fixed notation for exponents −5 < e < 10, trailing zeros
/// removed (what LAMMPS `dump_modify format float %.10g` writes).
fn fmt_g(out: &mut String, x: f64) {
    if x == 0.0 {
        out.push('0');
        return;
    }
    let sci = format!("{x:.9e}");
    let (mant, exp) = sci.split_once('e').expect("exponent");
    let e: i32 = exp.parse().expect("exponent");
    if (-5..10).contains(&e) {
        let fixed = format!("{:.*}", (9 - e) as usize, x);
        let t = if fixed.contains('.') {
            fixed.trim_end_matches('0').trim_end_matches('.')
        } else {
            &fixed
        };
        out.push_str(t);
    } else {
        let m = if mant.contains('.') {
            mant.trim_end_matches('0').trim_end_matches('.')
        } else {
            mant
        };
        let _ = write!(out, "{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
    }
}

fn push_vec(out: &mut String, v: Vec3) {
    for c in v.to_array() {
        out.push(' ');
        fmt_g(out, c);
    }
}

fn header(out: &mut String, step: i64, count_item: &str, rows: usize, columns_item: &str, columns: &str) {
    let hi = lattice_max();
    let _ = writeln!(
        out,
        "ITEM: TIMESTEP\n{step}\nITEM: {count_item}\n{rows}\nITEM: BOX BOUNDS ff ff ff"
    );
    for h in hi {
        fmt_g(out, -RADIUS);
        out.push(' ');
        fmt_g(out, h + RADIUS);
        out.push('\n');
    }
    let _ = writeln!(out, "ITEM: {columns_item} {columns}");
}

fn write_file(path: &Path, text: &str) -> u64 {
    let mut f = std::fs::File::create(path).expect("create dump");
    f.write_all(text.as_bytes()).expect("write dump");
    text.len() as u64
}

impl Scene {
    fn build() -> Scene {
        let mut rng = Rng::new(SEED);
        let n = N[0] * N[1] * N[2];
        let mut pairs = Vec::new();
        for iz in 0..N[2] {
            for iy in 0..N[1] {
                for ix in 0..N[0] {
                    let i = site(ix, iy, iz) as u32;
                    if ix + 1 < N[0] {
                        pairs.push((i, site(ix + 1, iy, iz) as u32, 0));
                    }
                    if iy + 1 < N[1] {
                        pairs.push((i, site(ix, iy + 1, iz) as u32, 1));
                    }
                    if iz + 1 < N[2] {
                        pairs.push((i, site(ix, iy, iz + 1) as u32, 2));
                    }
                }
            }
        }
        assert_eq!(pairs.len(), 28_600, "the issue's scene has 28 600 contacts per frame");
        let mut sites = Vec::with_capacity(n);
        for iz in 0..N[2] {
            for iy in 0..N[1] {
                for ix in 0..N[0] {
                    sites.push(Vec3::new(ix as f64, iy as f64, iz as f64) * SPACING);
                }
            }
        }
        let frames: Vec<FrameData> = (0..FRAMES)
            .map(|k| {
                let pos: Vec<Vec3> = sites.iter().map(|s| *s + rng.cube_vec(JITTER)).collect();
                let vel = (0..n).map(|_| rng.normal_vec(SIGMA_V)).collect();
                let spin = (0..n).map(|_| rng.normal_vec(SIGMA_OMEGA)).collect();
                let mut force = Vec::with_capacity(pairs.len());
                let (mut t1, mut t2) = (Vec::with_capacity(pairs.len()), Vec::with_capacity(pairs.len()));
                for &(i, j, _) in &pairs {
                    let d = pos[j as usize] - pos[i as usize];
                    let len = d.length();
                    let nhat = d / len;
                    let f_n = K_N * (2.0 * RADIUS - len);
                    assert!(f_n > 0.0, "every lattice contact overlaps");
                    let mut ft = rng.normal_vec(SIGMA_FT);
                    ft -= nhat * ft.dot(nhat);
                    force.push(-f_n * nhat + ft);
                    t1.push(rng.normal_vec(SIGMA_TORQUE));
                    t2.push(rng.normal_vec(SIGMA_TORQUE));
                }
                FrameData {
                    step: k as i64 * STEPS_PER_FRAME,
                    pos,
                    vel,
                    spin,
                    force,
                    t1,
                    t2,
                }
            })
            .collect();

        let dir = tempfile::Builder::new()
            .prefix("grainfield-bench-")
            .tempdir()
            .expect("tempdir");
        let mut particle_files = Vec::new();
        let mut contact_files = Vec::new();
        let mut bytes = 0;
        for fd in &frames {
            let mut s = String::with_capacity(n * 160);
            header(
                &mut s,
                fd.step,
                "NUMBER OF ATOMS",
                n,
                "ATOMS",
                "id type x y z vx vy vz omegax omegay omegaz radius mass",
            );
            for i in 0..n {
                let _ = write!(s, "{} 1", i + 1);
                push_vec(&mut s, fd.pos[i]);
                push_vec(&mut s, fd.vel[i]);
                push_vec(&mut s, fd.spin[i]);
                s.push(' ');
                fmt_g(&mut s, RADIUS);
                s.push(' ');
                fmt_g(&mut s, MASS);
                s.push('\n');
            }
            let p = dir.path().join(format!("particles.{}.dump", fd.step));
            bytes += write_file(&p, &s);
            particle_files.push(p);

            let mut s = String::with_capacity(pairs.len() * 180);
            header(
                &mut s,
                fd.step,
                "NUMBER OF ENTRIES",
                pairs.len(),
                "ENTRIES",
                "id1 id2 fx fy fz t1x t1y t1z t2x t2y t2z",
            );
            for (k, &(i, j, _)) in pairs.iter().enumerate() {
                let _ = write!(s, "{} {}", i + 1, j + 1);
                push_vec(&mut s, fd.force[k]);
                push_vec(&mut s, fd.t1[k]);
                push_vec(&mut s, fd.t2[k]);
                s.push('\n');
            }
            let p = dir.path().join(format!("contacts.{}.dump", fd.step));
            bytes += write_file(&p, &s);
            contact_files.push(p);
        }
        Scene {
            pairs,
            frames,
            particle_files,
            contact_files,
            bytes_written: bytes,
            _dir: dir,
        }
    }

    fn open(&self) -> FrameStream {
        FrameStream::builder(self.particle_files.clone())
            .contacts(self.contact_files.clone(), ColumnMap::contacts(ContactLayout::Vector))
            .timestep(TIMESTEP)
            .open()
            .expect("open the dumps")
    }
}

fn probe_set() -> ProbeSet {
    ProbeSet::grid([0.0; 3], lattice_max(), [PROBES; 3]).expect("probe grid")
}

fn probe_points() -> Vec<Vec3> {
    let hi = lattice_max();
    let c = |a: usize, k: usize| hi[a] * (k as f64 + 0.5) / PROBES as f64;
    let mut v = Vec::with_capacity(PROBES.pow(3));
    for kz in 0..PROBES {
        for ky in 0..PROBES {
            for kx in 0..PROBES {
                v.push(Vec3::new(c(0, kx), c(1, ky), c(2, kz)));
            }
        }
    }
    v
}

/// The timed region: read the dumps, average, return the table.
fn average(scene: &Scene, space: &SpaceKernel, parallel: bool) -> FieldTable {
    average_by(scene, space, parallel, Traversal::Auto)
}

/// [`average`] with a given traversal (the default, item-major for these point probes, or the
/// probe-major reference path).
fn average_by(scene: &Scene, space: &SpaceKernel, parallel: bool, traversal: Traversal) -> FieldTable {
    let options = AveragerOptions {
        fields: vec![Field::Rho, Field::U, Field::T],
        parallel,
        traversal,
        ..Default::default()
    };
    let time = TimeKernel::uniform(HALF_WIDTH).expect("time kernel");
    let avg = Averager::new(space.clone(), time, probe_set(), options).expect("averager");
    avg.run(scene.open(), &[T_OUT], &|_| {}).expect("averaging run")
}

/// The timed region of `read_only`: every frame through the reader, nothing else.
fn read_only(scene: &Scene) -> (usize, usize) {
    let mut rows = (0, 0);
    for f in scene.open() {
        let f = f.expect("frame");
        rows.0 += f.particles.len();
        rows.1 += f.pairs.len();
        black_box(&f);
    }
    rows
}

/// Checks a run against the lattice: mean ρ, T_xx, T_yy, T_zz over the probes at least
/// `margin` inside the lattice within 2 %, every such probe within `spread`, u ≈ 0.
fn check(table: &FieldTable, scene: &Scene, margin: f64, spread: f64, label: &str) {
    assert_eq!(table.rows.len(), PROBES.pow(3), "{label}: one row per probe");
    let col = |name: &str| {
        table
            .column(name)
            .unwrap_or_else(|| panic!("{label}: no column {name}"))
    };
    let (cx, cy, cz) = (col("x"), col("y"), col("z"));
    let hi = lattice_max();
    let inside = |r: &Vec<f64>| {
        [r[cx], r[cy], r[cz]]
            .iter()
            .zip(hi)
            .all(|(&v, h)| v >= margin && v <= h - margin)
    };
    let rows: Vec<&Vec<f64>> = table.rows.iter().filter(|r| inside(r)).collect();
    assert!(rows.len() > 1000, "{label}: only {} interior probes", rows.len());

    // Expected values from the generated data: ρ = m/a³; T_c,aa = Σ over the three contact
    // directions of ⟨d_a f_a⟩ / a³ (one contact of each direction per lattice cell);
    // T_kin,aa ≈ −ρ ⟨v_a²⟩ (u ≈ 0; its local fluctuation changes T by < 0.1 %).
    let rho = MASS / SPACING.powi(3);
    let mut expect_t = [0.0; 3];
    for fd in &scene.frames {
        let mut sums = [[0.0; 3]; 3];
        let mut counts = [0usize; 3];
        for (k, &(i, j, axis)) in scene.pairs.iter().enumerate() {
            let d = fd.pos[j as usize] - fd.pos[i as usize];
            for (a, s) in sums[axis].iter_mut().enumerate() {
                *s += d[a] * fd.force[k][a];
            }
            counts[axis] += 1;
        }
        let n = fd.vel.len() as f64;
        for (a, e) in expect_t.iter_mut().enumerate() {
            let contact: f64 = (0..3).map(|axis| sums[axis][a] / counts[axis] as f64).sum::<f64>() / SPACING.powi(3);
            let kinetic = -rho * fd.vel.iter().map(|v| v[a] * v[a]).sum::<f64>() / n;
            *e += (contact + kinetic) / FRAMES as f64;
        }
    }
    let names = [
        ("rho", rho),
        ("T_xx", expect_t[0]),
        ("T_yy", expect_t[1]),
        ("T_zz", expect_t[2]),
    ];
    let mut report = String::new();
    for (name, want) in names {
        let k = col(name);
        let vals: Vec<f64> = rows.iter().map(|r| r[k]).collect();
        assert!(
            vals.iter().all(|v| v.is_finite()),
            "{label}: non-finite {name} at an interior probe"
        );
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        assert!(
            ((mean - want) / want).abs() < 0.02,
            "{label}: mean {name} over interior probes is {mean}, expected {want} (2 %)"
        );
        let worst = vals.iter().map(|v| ((v - want) / want).abs()).fold(0.0, f64::max);
        assert!(
            worst < spread,
            "{label}: an interior {name} is {worst:.3} off {want} (allowed {spread})"
        );
        let _ = write!(
            report,
            " {name} {mean:.5} (expected {want:.5}, worst probe {:.2} %);",
            100.0 * worst
        );
    }
    for name in ["u_x", "u_y", "u_z"] {
        let k = col(name);
        let mean = rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
        assert!(mean.abs() < 0.01, "{label}: mean {name} = {mean}, expected ≈ 0");
    }
    eprintln!("check {label}: {} interior probes;{report} ok", rows.len());
}

/// Particles and contacts in the support of each probe, summed over probes and frames.
#[derive(Clone, Copy, Debug, Default)]
struct Reach {
    particles: u64,
    contacts: u64,
}

/// Items binned by the lower corner of their bounding box into unit cubes over the lattice.
struct Bins {
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Bins {
    /// Origin of the bins, one unit below the lattice (the jitter is far smaller).
    const ORIGIN: f64 = -1.0;

    fn cell(a: usize, v: f64, dims: [usize; 3]) -> usize {
        ((v - Self::ORIGIN).floor().max(0.0) as usize).min(dims[a] - 1)
    }

    fn new(corners: &[Vec3]) -> Bins {
        let dims = lattice_max().map(|h| (h - Self::ORIGIN + 1.0).ceil() as usize + 1);
        let index = |p: &Vec3| {
            (Self::cell(2, p.z, dims) * dims[1] + Self::cell(1, p.y, dims)) * dims[0] + Self::cell(0, p.x, dims)
        };
        let mut start = vec![0u32; dims.iter().product::<usize>() + 1];
        for p in corners {
            start[index(p) + 1] += 1;
        }
        for k in 1..start.len() {
            start[k] += start[k - 1];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; corners.len()];
        for (k, p) in corners.iter().enumerate() {
            let c = index(p);
            items[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        Bins { dims, start, items }
    }

    /// Every item whose lower corner lies in a cell overlapping [lo, hi] (a superset of those
    /// with the corner inside the box).
    fn visit(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(usize)) {
        let r = |a: usize| Self::cell(a, lo[a], self.dims)..=Self::cell(a, hi[a], self.dims);
        for iz in r(2) {
            for iy in r(1) {
                let row = (iz * self.dims[1] + iy) * self.dims[0];
                let (x0, x1) = (Self::cell(0, lo.x, self.dims), Self::cell(0, hi.x, self.dims));
                let (a, b) = (self.start[row + x0] as usize, self.start[row + x1 + 1] as usize);
                for &k in &self.items[a..b] {
                    f(k as usize);
                }
            }
        }
    }
}

/// Counts, for support radius `c`, the particles with |r_i − p| < c and the contacts whose
/// segment r_i + ρ d_ij (ρ ∈ [0, 1]) passes closer than c to p — the same tests the engine
/// applies before it evaluates a kernel — for every probe p and frame, from the generated data.
/// Each particle and contact is tested exactly; unit-cube bins of the lower corners of their
/// bounding boxes only skip those that cannot be within c.
fn count_reach(scene: &Scene, probes: &[Vec3], c: f64) -> Reach {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let c2 = c * c;
    let mut total = Reach::default();
    for fd in &scene.frames {
        let segs: Vec<(Vec3, Vec3)> = scene
            .pairs
            .iter()
            .map(|&(i, j, _)| (fd.pos[i as usize], fd.pos[j as usize] - fd.pos[i as usize]))
            .collect();
        let lows: Vec<Vec3> = segs.iter().map(|(a, d)| a.min(*a + *d)).collect();
        let ext = segs.iter().fold(Vec3::ZERO, |m, (_, d)| m.max(d.abs()));
        let (pbins, sbins) = (Bins::new(&fd.pos), Bins::new(&lows));
        let chunk = probes.len().div_ceil(threads);
        let partial: Vec<Reach> = std::thread::scope(|s| {
            let handles: Vec<_> = probes
                .chunks(chunk)
                .map(|ps| {
                    let (pbins, sbins, segs) = (&pbins, &sbins, &segs);
                    s.spawn(move || {
                        let mut r = Reach::default();
                        let reach = Vec3::splat(c);
                        for &p in ps {
                            pbins.visit(p - reach, p + reach, |i| {
                                if (fd.pos[i] - p).length_squared() < c2 {
                                    r.particles += 1;
                                }
                            });
                            sbins.visit(p - reach - ext, p + reach, |k| {
                                let (start, d) = segs[k];
                                let a = start - p;
                                let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
                                if (a + t * d).length_squared() < c2 {
                                    r.contacts += 1;
                                }
                            });
                        }
                        r
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("count thread")).collect()
        });
        for r in partial {
            total.particles += r.particles;
            total.contacts += r.contacts;
        }
    }
    total
}

/// The same count for a few probes with no bins at all (every item against every probe): the
/// check that the bins skip nothing they should not.
fn count_reach_plain(scene: &Scene, probes: &[Vec3], c: f64) -> Reach {
    let c2 = c * c;
    let mut r = Reach::default();
    for fd in &scene.frames {
        for &p in probes {
            r.particles += fd.pos.iter().filter(|x| (**x - p).length_squared() < c2).count() as u64;
            for &(i, j, _) in &scene.pairs {
                let (a, d) = (fd.pos[i as usize] - p, fd.pos[j as usize] - fd.pos[i as usize]);
                let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
                r.contacts += u64::from((a + t * d).length_squared() < c2);
            }
        }
    }
    r
}

/// Bytes held by a frame as read (its vectors' lengths × element sizes).
fn frame_bytes(f: &Frame) -> usize {
    use std::mem::size_of_val as s;
    let o = |v: &Option<Vec<Vec3>>| v.as_ref().map_or(0, |v| s(v.as_slice()));
    let of = |v: &Option<Vec<f64>>| v.as_ref().map_or(0, |v| s(v.as_slice()));
    let p = &f.particles;
    let c = &f.pairs;
    s(p.id.as_slice())
        + s(p.position.as_slice())
        + s(p.velocity.as_slice())
        + s(p.spin.as_slice())
        + s(p.radius.as_slice())
        + s(p.mass.as_slice())
        + s(p.inertia.as_slice())
        + of(&p.intrinsic_energy)
        + of(&p.heat_source)
        + s(c.i.as_slice())
        + s(c.j.as_slice())
        + s(c.force.as_slice())
        + o(&c.point)
        + o(&c.torque_i)
        + o(&c.torque_j)
        + of(&c.power_i)
        + of(&c.power_j)
        + of(&c.heat_i)
        + of(&c.heat_j)
}

fn mb(b: f64) -> String {
    format!("{:.2} MB", b / 1e6)
}

/// Command-line filters (criterion's positional FILTER) and whether criterion runs in test mode.
fn cli() -> (Vec<String>, bool) {
    const WITH_VALUE: &[&str] = &[
        "--save-baseline",
        "-s",
        "--baseline",
        "-b",
        "--baseline-lenient",
        "--load-baseline",
        "--sample-size",
        "--warm-up-time",
        "--measurement-time",
        "--nresamples",
        "--noise-threshold",
        "--confidence-level",
        "--significance-level",
        "--profile-time",
        "--color",
        "-c",
        "--output-format",
        "--plotting-backend",
        "--format",
        "--logfile",
    ];
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut filters, mut bench, mut test) = (Vec::new(), false, false);
    let mut k = 0;
    while k < args.len() {
        let a = args[k].as_str();
        if a == "--bench" {
            bench = true;
        } else if a == "--test" {
            test = true;
        } else if WITH_VALUE.contains(&a) {
            k += 1;
        } else if !a.starts_with('-') {
            filters.push(a.to_string());
        }
        k += 1;
    }
    (filters, test || !bench)
}

/// CPU time of the calling thread so far, in seconds (`/proc/thread-self/schedstat`: time on a
/// CPU in ns; Linux).
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|t| t.parse::<u64>().ok()))
        .map_or(f64::NAN, |ns| ns as f64 * 1e-9)
}

/// CPU time of the whole process so far (all threads), in seconds (`/proc/self/stat` utime +
/// stime, in clock ticks of 10 ms; Linux).
fn process_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command name (which is in parentheses): utime is the 12th.
            let rest = &s[s.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?) as f64 / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// `GRAINFIELD_BENCH_CPU=N`: N rounds of the Gaussian cases (those the filters select: the
/// parallel one and the two serial ones; no guard runs, no criterion), interleaved, timed by
/// the CPU time (the thread's for the serial cases, the process's for the parallel one) as
/// well as the wall clock, and their medians. On a shared machine the
/// CPU time of a serial run moves far less with the load than its wall time, so this is the
/// way to compare two builds or the two traversals when the machine is busy. Each run prints a
/// digest of its result's bits, so two builds can also be shown to compute the same numbers.
fn cpu_rounds(scene: &Scene, gauss: &SpaceKernel, rounds: usize, wants: &dyn Fn(&str) -> bool) {
    let cases: Vec<(&str, Traversal, bool)> = [
        ("gauss_w0.5_parallel", Traversal::Auto, true),
        ("gauss_w0.5_serial", Traversal::Auto, false),
        ("gauss_w0.5_serial_probe_major", Traversal::ProbeMajor, false),
    ]
    .into_iter()
    .filter(|(name, _, _)| wants(&format!("average_lattice/{name}")))
    .collect();
    let mut cpu = vec![Vec::new(); cases.len()];
    let mut wall = vec![Vec::new(); cases.len()];
    for round in 0..rounds {
        for (k, (name, traversal, parallel)) in cases.iter().enumerate() {
            let cpu_now = if *parallel {
                process_cpu_seconds
            } else {
                thread_cpu_seconds
            };
            let (c0, t0) = (cpu_now(), Instant::now());
            let table = black_box(average_by(scene, gauss, *parallel, *traversal));
            let (c, t) = (cpu_now() - c0, t0.elapsed().as_secs_f64());
            // equal for two builds that compute the same table
            let digest = grainfield_testkit::digest(table.rows.iter().flatten().copied());
            eprintln!(
                "cpu round {}/{rounds} {name}: cpu {c:.3} s, wall {t:.3} s, result digest {digest:016x}",
                round + 1
            );
            cpu[k].push(c);
            wall[k].push(t);
        }
    }
    for (k, (name, _, _)) in cases.iter().enumerate() {
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[0], v[v.len() - 1])
        };
        let ((c, c_lo, c_hi), (t, _, _)) = (med(&mut cpu[k]), med(&mut wall[k]));
        eprintln!(
            "average_lattice/{name}: median cpu {c:.3} s ({c_lo:.3}-{c_hi:.3}), median wall {t:.3} s, {rounds} rounds"
        );
    }
}

fn main() {
    let (filters, test_mode) = cli();
    // A filter matches a name that contains it; with a trailing `$` (criterion's filters are
    // regular expressions) a name that ends with it; `a|b` matches what a or b matches.
    let wants = |name: &str| {
        filters.is_empty()
            || filters
                .iter()
                .flat_map(|f| f.split('|'))
                .any(|f| match f.strip_suffix('$') {
                    Some(end) => name.ends_with(end),
                    None => name.contains(f),
                })
    };
    let cpu_rounds_wanted = std::env::var("GRAINFIELD_BENCH_CPU")
        .ok()
        .and_then(|s| s.parse::<usize>().ok());
    if let Some(rounds) = cpu_rounds_wanted {
        let gauss = SpaceKernel::gaussian(0.5).expect("gaussian");
        cpu_rounds(&Scene::build(), &gauss, rounds.max(1), &wants);
        return;
    }

    let t0 = Instant::now();
    let scene = Scene::build();
    let gauss = SpaceKernel::gaussian(0.5).expect("gaussian");
    let sb = SpaceKernel::johnson_sb(4.0, 1.0).expect("johnson sb");
    eprintln!(
        "scene: {} particles, {} contacts per frame, {} frames, {} of dumps written in {:.2} s",
        scene.frames[0].pos.len(),
        scene.pairs.len(),
        FRAMES,
        mb(scene.bytes_written as f64),
        t0.elapsed().as_secs_f64()
    );

    // Memory per frame, as read and as the averager prepares it (crates/cg/src/averager.rs:
    // branch vectors 24 B and the two torque arrays 2 × 24 B per contact, copied or zero-filled,
    // plus two cell lists of 4 B per point and per cell).
    let first = scene.open().next().expect("a frame").expect("frame");
    let read = frame_bytes(&first) as f64;
    let prepared = read + (scene.pairs.len() * (24 + 48) + 4 * (scene.frames[0].pos.len() + scene.pairs.len())) as f64;
    eprintln!(
        "memory: frame as read {}, prepared ≈ {} (+ cell arrays), window of {FRAMES} frames ≈ {}; output table {} rows",
        mb(read),
        mb(prepared),
        mb(FRAMES as f64 * prepared),
        PROBES.pow(3)
    );

    // Guards: each averaging case once, untimed, checked against the lattice.
    let g = gauss.support_radius();
    if wants("average_lattice/gauss_w0.5_parallel") || wants("average_lattice/gauss_w0.5_serial") {
        let t = Instant::now();
        let table = average(&scene, &gauss, true);
        eprintln!("guard run gauss parallel: {:.3} s", t.elapsed().as_secs_f64());
        check(&table, &scene, g + 0.5, 0.2, "gauss w=0.5");
        let serial = average(&scene, &gauss, false);
        assert!(
            serial
                .rows
                .iter()
                .flatten()
                .zip(table.rows.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "serial and parallel runs differ"
        );
        eprintln!("check gauss serial: bit-identical to parallel, ok");
        let probe_major = average_by(&scene, &gauss, false, Traversal::ProbeMajor);
        let worst = probe_major
            .rows
            .iter()
            .flatten()
            .zip(table.rows.iter().flatten())
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "probe-major and item-major runs differ by {worst:e}");
        eprintln!("check gauss probe-major: equal to item-major within {worst:.1e} (round-off), ok");
    }

    // Evaluation counts, by testing every particle and contact against every probe.
    let probes = probe_points();
    let probe_frames = (probes.len() * FRAMES) as f64;
    let t = Instant::now();
    let gr = count_reach(&scene, &probes, g);
    eprintln!(
        "gauss (cutoff {g}): per probe and frame {:.1} particles, {:.1} contacts within reach",
        gr.particles as f64 / probe_frames,
        gr.contacts as f64 / probe_frames
    );
    // S_B: counted only when the S_B case runs (≈ 10 s). Its chords (≤ 0.994 long) must each
    // be one Gauss–Legendre panel for the count N_p + 16 N_c to be the engine's.
    let sb_wanted = wants("average_lattice/sb_L4_parallel");
    let (sr, gl) = if sb_wanted {
        let gl = sb.quadrature_points().expect("S_B uses Gauss-Legendre") as u64;
        let longest = scene
            .frames
            .iter()
            .flat_map(|fd| {
                scene
                    .pairs
                    .iter()
                    .map(|&(i, j, _)| (fd.pos[j as usize] - fd.pos[i as usize]).length())
            })
            .fold(0.0, f64::max);
        assert!(
            longest <= SB_PANEL_FRACTION * sb.support_radius(),
            "every S_B chord fits one Gauss-Legendre panel"
        );
        let sr = count_reach(&scene, &probes, sb.support_radius());
        let sample: Vec<Vec3> = probes.iter().step_by(probes.len() / 40 + 1).copied().collect();
        for (c, label) in [(g, "gauss"), (sb.support_radius(), "S_B")] {
            let (binned, plain) = (count_reach(&scene, &sample, c), count_reach_plain(&scene, &sample, c));
            assert_eq!(
                (binned.particles, binned.contacts),
                (plain.particles, plain.contacts),
                "{label} count"
            );
        }
        let evals = sr.particles + gl * sr.contacts;
        eprintln!(
            "S_B (L = 4): per probe and frame {:.1} particles, {:.1} contacts within reach; kernel \
             evaluations N_p + {gl} N_c = {evals} ({:.3e}; the engine evaluates particles in both \
             passes: 2 N_p + {gl} N_c = {:.3e}) [counted in {:.1} s]",
            sr.particles as f64 / probe_frames,
            sr.contacts as f64 / probe_frames,
            evals as f64,
            (2 * sr.particles + gl * sr.contacts) as f64,
            t.elapsed().as_secs_f64()
        );
        (sr, gl)
    } else {
        (Reach::default(), 0)
    };
    let sb_evals = sr.particles + gl * sr.contacts;

    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    {
        let mut group = c.benchmark_group("average_lattice");
        group.sampling_mode(SamplingMode::Flat);
        group.measurement_time(Duration::from_secs(5));
        group.bench_function("gauss_w0.5_parallel", |b| b.iter(|| average(&scene, &gauss, true)));
        group.measurement_time(Duration::from_secs(10));
        group.bench_function("gauss_w0.5_serial", |b| b.iter(|| average(&scene, &gauss, false)));
        group.bench_function("gauss_w0.5_serial_probe_major", |b| {
            b.iter(|| average_by(&scene, &gauss, false, Traversal::ProbeMajor))
        });
        group.measurement_time(Duration::from_secs(3));
        group.bench_function("read_only", |b| {
            b.iter(|| {
                let rows = read_only(&scene);
                assert_eq!(rows, (FRAMES * scene.frames[0].pos.len(), FRAMES * scene.pairs.len()));
                rows
            })
        });
        group.finish();
    }

    if sb_wanted {
        let runs = if test_mode {
            1
        } else {
            std::env::var("GRAINFIELD_BENCH_SB_RUNS")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(3usize)
                .max(1)
        };
        let mut times = Vec::with_capacity(runs);
        for k in 0..runs {
            let t = Instant::now();
            let table = average(&scene, &sb, true);
            times.push(t.elapsed().as_secs_f64());
            eprintln!("average_lattice/sb_L4_parallel run {}/{runs}: {:.2} s", k + 1, times[k]);
            if k == 0 {
                check(&table, &scene, sb.support_radius() + 0.5, 0.05, "S_B L=4");
            }
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        eprintln!(
            "average_lattice/sb_L4_parallel: median {median:.2} s of {runs} (min {:.2}, max {:.2}); \
             {:.3e} kernel evaluations/s ({:.3e} counting both particle passes)",
            times[0],
            times[times.len() - 1],
            sb_evals as f64 / median,
            (2 * sr.particles + gl * sr.contacts) as f64 / median
        );
    }
    c.final_summary();
}
