//! End to end (read, average, write) on one real frame: the case measured against MercuryCG
//! (docs/benchmarks.md, "`real_frame`").
//!
//! The scene: the settled bed of `benches/settled-bed.toml` (Zhu & Yu's Table II hopper run
//! with grainfield's own DEM up to the opening, t = 80: 24 000 spheres in the cylinder of
//! radius 15, about 60 700 pair contacts), read from its LAMMPS text dumps. It is made once by
//! `grainfield simulate` into `target/bench-data/settled-bed` (3 to 11 minutes on 2 cores)
//! and reused; `GRAINFIELD_BENCH_BED=DIR` points at another folder with `particles.80000.dump`
//! and `contacts.80000.dump`.
//!
//! The averaging, as MercuryCG was run on the same case: a 40 × 40 × 40 grid of cell centres
//! over [−15, 15]² × [0, 31], contacts only (no wall contacts, no boundary treatment), fields
//! `rho phi u T_kin T_c` with `compression_positive = true` (so `S_kin`, `S_c` too), one frame,
//! `fields.csv` at full precision. Kernels: Gaussian w = 0.5, Lucy c = 2.0, Johnson S_B L = 4,
//! σ = 1.
//!
//! Timed: one `grainfield average CONFIG --out DIR --threads N -q` process each (the binary
//! of this build), wall clock, including process start (a few ms). Cases
//! `{gauss,lucy,sb}_{1,2}t` and `gauss_1t_digits6` (`[output] precision = 6`, MercuryCG's
//! digits); `GRAINFIELD_BENCH_CASES=gauss_1t,lucy_2t` picks some. For paired ratios against
//! another binary (e.g. a build of an earlier commit), `GRAINFIELD_BENCH_OTHER=PATH` times that
//! binary on the same case right after each run of this one (printed as `other/…`).
//!
//! Before timing, every case's output is checked: the field table has 64 000 rows, the mass
//! ∫ρ dV over the grid is within 4 % of the bed's mass N·m (the kernels reach at most 1.5 past
//! the grid's sides, where the bed's outermost shell loses a little), the packing fraction
//! stays below 0.74 and above 0.5 at the bed's centre, and |u_z| < 0.1 where φ > 0.3 (a bed at rest but for a few rattlers at
//! 0.05). So a
//! broken build cannot give a fast but wrong number.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode};

const BIN: &str = env!("CARGO_BIN_EXE_grainfield");
const FRAME_STEP: u64 = 80_000;
const PARTICLES: usize = 24_000;
/// Probes per axis.
const N: usize = 40;

struct Case {
    name: &'static str,
    kernel: &'static str,
    threads: usize,
    precision: &'static str,
}

const CASES: &[Case] = &[
    Case {
        name: "gauss_1t",
        kernel: "{ type = \"gaussian\", w = 0.5 }",
        threads: 1,
        precision: "\"double\"",
    },
    Case {
        name: "gauss_2t",
        kernel: "{ type = \"gaussian\", w = 0.5 }",
        threads: 2,
        precision: "\"double\"",
    },
    Case {
        name: "gauss_1t_digits6",
        kernel: "{ type = \"gaussian\", w = 0.5 }",
        threads: 1,
        precision: "6",
    },
    Case {
        name: "lucy_1t",
        kernel: "{ type = \"lucy\", c = 2.0 }",
        threads: 1,
        precision: "\"double\"",
    },
    Case {
        name: "lucy_2t",
        kernel: "{ type = \"lucy\", c = 2.0 }",
        threads: 2,
        precision: "\"double\"",
    },
    Case {
        name: "sb_1t",
        kernel: "{ type = \"johnson-sb\", L = 4.0, sigma = 1.0 }",
        threads: 1,
        precision: "\"double\"",
    },
    Case {
        name: "sb_2t",
        kernel: "{ type = \"johnson-sb\", L = 4.0, sigma = 1.0 }",
        threads: 2,
        precision: "\"double\"",
    },
];

/// The workspace's `target/`: where the bed is cached.
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"))
}

/// The folder with the bed's dumps, settling it first when it is missing.
fn bed() -> PathBuf {
    if let Some(dir) = std::env::var_os("GRAINFIELD_BENCH_BED") {
        return PathBuf::from(dir);
    }
    let dir = target_dir().join("bench-data/settled-bed");
    if !dir.join(format!("contacts.{FRAME_STEP}.dump")).is_file() {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/settled-bed.toml");
        eprintln!(
            "settling the bed once: grainfield simulate {} --out {}",
            config.display(),
            dir.display()
        );
        let status = Command::new(BIN)
            .arg("simulate")
            .arg(&config)
            .arg("--out")
            .arg(&dir)
            .arg("-q")
            .status()
            .expect("running grainfield simulate");
        assert!(status.success(), "settling the bed failed");
    }
    dir
}

/// Writes the averaging config of `case` beside the dumps of `bed`.
fn config(bed: &Path, case: &Case) -> PathBuf {
    let text = format!(
        r#"# real-frame benchmark case {name} (crates/cli/benches/real_frame.rs)
version = 1
[input]
format = "lammps"
particles = "particles.{FRAME_STEP}.dump"
contacts = "contacts.{FRAME_STEP}.dump"
[kernel]
space = {kernel}
time = {{ type = "none" }}
[probes]
type = "grid"
min = [-15.0, -15.0, 0.0]
max = [15.0, 15.0, 31.0]
n = [{N}, {N}, {N}]
times = [80.0]
[boundary]
treatment = "none"
[output]
fields = ["rho", "phi", "u", "T_kin", "T_c"]
compression_positive = true
formats = ["csv"]
{precision}"#,
        name = case.name,
        kernel = case.kernel,
        // Absent for the default, so that a binary from before the key can run the case.
        precision = if case.precision == "\"double\"" {
            String::new()
        } else {
            format!("precision = {}\n", case.precision)
        },
    );
    let path = bed.join(format!("bench-{}.toml", case.name));
    std::fs::write(&path, text).unwrap();
    path
}

/// One end-to-end run of `bin` on `config`, output into `out`: its wall time.
fn run(bin: &str, config: &Path, out: &Path, threads: usize) -> Duration {
    let start = Instant::now();
    let result = Command::new(bin)
        .arg("average")
        .arg(config)
        .arg("--out")
        .arg(out)
        .arg("--threads")
        .arg(threads.to_string())
        .arg("-q")
        .output()
        .expect("running grainfield average");
    let elapsed = start.elapsed();
    assert!(
        result.status.success(),
        "{bin} average {} failed: {}",
        config.display(),
        String::from_utf8_lossy(&result.stderr)
    );
    elapsed
}

/// The checks of the module head on `out/fields.csv`.
fn check(case: &Case, out: &Path) {
    let table = grainfield_formats::csv::read_fields_csv(&out.join("fields.csv"))
        .unwrap_or_else(|e| panic!("{}: {e}", case.name))
        .table;
    assert_eq!(table.rows.len(), N * N * N, "{}", case.name);
    let cell = (30.0 / N as f64) * (30.0 / N as f64) * (31.0 / N as f64);
    let rho = table.values("rho").unwrap();
    let mass: f64 = rho.iter().sum::<f64>() * cell;
    assert!(
        (mass / PARTICLES as f64 - 1.0).abs() < 0.04,
        "{}: mass over the grid {mass}, the bed has {PARTICLES}",
        case.name
    );
    let phi = table.values("phi").unwrap();
    let max_phi = phi.iter().cloned().fold(0.0, f64::max);
    assert!(max_phi < 0.74, "{}: phi up to {max_phi}", case.name);
    let (x, y, z) = (
        table.column("x").unwrap(),
        table.column("y").unwrap(),
        table.column("z").unwrap(),
    );
    let phi_k = table.column("phi").unwrap();
    let centre = table
        .rows
        .iter()
        .find(|r| r[x].abs() < 0.5 && r[y].abs() < 0.5 && (r[z] - 10.0).abs() < 0.5)
        .unwrap();
    assert!(
        centre[phi_k] > 0.5,
        "{}: phi at the bed's centre {}",
        case.name,
        centre[phi_k]
    );
    // u = ρu/ρ is noise where ρ → 0 at the bed's surface: look inside the bed only.
    let u = table.values("u_z").unwrap();
    let max_u = u
        .iter()
        .zip(&phi)
        .filter(|(_, &p)| p > 0.3)
        .map(|(v, _)| v.abs())
        .fold(0.0, f64::max);
    assert!(max_u < 0.1, "{}: |u_z| up to {max_u} inside a bed at rest", case.name);
}

fn main() {
    let bed = bed();
    let wanted: Option<Vec<String>> = std::env::var("GRAINFIELD_BENCH_CASES")
        .ok()
        .map(|s| s.split(',').map(str::to_string).collect());
    let other = std::env::var("GRAINFIELD_BENCH_OTHER").ok();
    let scratch = tempfile::tempdir().unwrap();
    let mut c = Criterion::default().configure_from_args().sample_size(10);
    let mut g = c.benchmark_group("real_frame");
    g.sampling_mode(SamplingMode::Flat);
    for case in CASES {
        if wanted.as_ref().is_some_and(|w| !w.iter().any(|n| n == case.name)) {
            continue;
        }
        let config = config(&bed, case);
        let out = scratch.path().join(case.name);
        run(BIN, &config, &out, case.threads);
        check(case, &out);
        g.bench_function(case.name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += run(BIN, &config, &out, case.threads);
                    if let Some(bin) = &other {
                        let t = run(bin, &config, &out, case.threads);
                        eprintln!("other/{}: {:.3} s", case.name, t.as_secs_f64());
                    }
                }
                total
            })
        });
    }
    g.finish();
    c.final_summary();
}
