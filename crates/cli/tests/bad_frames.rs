//! Bad frame files through the `grainfield` binary: counts that would reserve more memory
//! than the file can back, and converted data that must be refused like its original.
//!
//! What this proves:
//! - the worst input of each reader that takes counts from a header (LAMMPS
//!   `ITEM: NUMBER OF ATOMS 1000000000000`, the same for a LIGGGHTS `pair/gran/local` dump, a
//!   MercuryDPM `.data` header, a binary frame header claiming 2^40 particles) ends, under a
//!   1 GiB address-space limit (`ulimit -v`), in a clean error naming the file — exit code 1,
//!   no abort ("memory allocation of … failed" is SIGABRT, exit 134), in `convert` and, for
//!   LAMMPS, in `average`. CSV frames carry no counts (rows are read as they come).
//! - `convert` invents nothing: the reference LAMMPS run has no wall torques, so averaging
//!   `M_b` is refused; after conversion to the LAMMPS folder layout, CSV and binary it is
//!   refused with the same message (before, the folder layout wrote the torques as zeros and
//!   the converted run was accepted).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn formats_data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../formats/tests/data")
}

/// Runs `grainfield args` in `dir` under a 1 GiB address-space limit.
fn grainfield_limited(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .current_dir(dir)
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_grainfield"))
        .args(args)
        .output()
        .expect("running grainfield under sh")
}

/// Asserts a clean refusal: exit code 1 (not a signal or abort), `fragments` in stderr.
fn assert_refused(out: &Output, what: &str, fragments: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{what}: expected a clean error (exit 1), got {:?}\n{err}",
        out.status
    );
    assert!(!err.contains("memory allocation"), "{what}: {err}");
    for f in fragments {
        assert!(err.contains(f), "{what}: stderr\n{err}\nlacks\n{f}");
    }
}

// Proves: each reader's worst header count ends in a clean error under a 1 GiB limit, in
// convert (every reader) and average (LAMMPS).
#[test]
fn header_counts_beyond_the_file_end_in_clean_errors_under_1_gib() {
    let data = formats_data();
    let tmp = tempfile::tempdir().unwrap();
    let out = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let d = |rel: &str| data.join(rel).to_string_lossy().into_owned();
    let cases: Vec<(&str, Vec<String>, &str)> = vec![
        (
            "lammps",
            vec![
                "convert".into(),
                d("bad/huge_atom_count.dump"),
                out("a.csv"),
                "--timestep".into(),
                "0.001".into(),
            ],
            "expected 1000000000000 rows, found 3",
        ),
        (
            "liggghts",
            vec![
                "convert".into(),
                d("liggghts/bad/huge_entry_count.particles.dump"),
                out("b.csv"),
                "--from".into(),
                "liggghts".into(),
                "--contacts".into(),
                d("liggghts/bad/huge_entry_count.pairs.dump"),
                "--timestep".into(),
                "1".into(),
            ],
            "huge_entry_count.pairs.dump:",
        ),
        (
            "mercury",
            vec![
                "convert".into(),
                d("mercury/bad/huge_particle_count.data"),
                out("c.csv"),
                "--density".into(),
                "1".into(),
            ],
            "expected 1000000000000 particle rows",
        ),
        (
            "binary",
            vec!["convert".into(), d("binary/bad/huge_particle_count.gfb"), out("d.csv")],
            "huge_particle_count.gfb: frame 0, byte 16:",
        ),
    ];
    for (what, args, fragment) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_refused(&grainfield_limited(tmp.path(), &args), what, &[fragment]);
    }
    // average: the same LAMMPS dump through an averaging config.
    let config = format!(
        r#"version = 1
[input]
particles = "{}"
timestep = 0.001
[kernel]
space = {{ type = "gaussian", w = 0.5 }}
time = {{ type = "none" }}
[probes]
type = "grid"
min = [0.0, 0.0, 0.0]
max = [10.0, 10.0, 10.0]
n = [2, 2, 2]
times = [0.0]
[output]
dir = "out"
fields = ["rho"]
"#,
        d("bad/huge_atom_count.dump")
    );
    std::fs::write(tmp.path().join("average.toml"), config).unwrap();
    let o = grainfield_limited(tmp.path(), &["average", "average.toml"]);
    assert_refused(
        &o,
        "lammps average",
        &["huge_atom_count.dump:12:", "expected 1000000000000 rows, found 3"],
    );
}

/// `grainfield average` of M_b on frames read by `input` (an `[input]` table body).
fn average_m_b(dir: &Path, input: &str) -> Output {
    let config = format!(
        r#"version = 1
[input]
{input}
[kernel]
space = {{ type = "gaussian", w = 0.5 }}
time = {{ type = "none" }}
[probes]
type = "grid"
min = [-2.5, -2.5, 0.0]
max = [2.5, 2.5, 5.0]
n = [2, 2, 2]
times = [5.0]
[output]
dir = "out"
fields = ["M_b"]
"#
    );
    std::fs::write(dir.join("average.toml"), config).unwrap();
    grainfield_limited(dir, &["average", "average.toml"])
}

// Proves: converted data is refused where the original was (no wall torques in the original
// → M_b refused; the same after conversion to the LAMMPS folder layout, CSV and binary).
#[test]
fn converted_data_is_refused_where_the_original_was() {
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/lammps-small-hopper");
    let tmp = tempfile::tempdir().unwrap();
    let e = |name: &str| ex.join(name).to_string_lossy().into_owned();
    let original = format!(
        r#"particles = "{}"
contacts = "{}"
walls = ["{}", "{}"]
contact_layout = "lammps-pair-local"
wall_layout = "lammps-wall-gran"
timestep = 0.001"#,
        e("particles.dump"),
        e("contacts.dump"),
        e("wall_side.dump"),
        e("wall_bottom.dump")
    );
    let o = average_m_b(tmp.path(), &original);
    let refusal = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "the original must be refused:\n{refusal}");
    assert!(refusal.contains("torque"), "{refusal}");
    let message = refusal
        .lines()
        .find(|l| l.contains("torque"))
        .unwrap()
        .trim()
        .to_string();

    let convert = |to: &str| {
        let args = [
            "convert",
            &e("particles.dump"),
            to,
            "--contacts",
            &e("contacts.dump"),
            "--wall",
            &e("wall_side.dump"),
            "--wall",
            &e("wall_bottom.dump"),
            "--contact-layout",
            "lammps-pair-local",
            "--wall-layout",
            "lammps-wall-gran",
            "--timestep",
            "0.001",
        ];
        let o = grainfield_limited(tmp.path(), &args);
        assert!(
            o.status.success(),
            "convert to {to}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    convert("folder/");
    convert("run.csv");
    convert("run.gfb");
    for input in [
        "particles = \"folder/particles.*.dump\"\ncontacts = \"folder/contacts.*.dump\"\nwalls = [\"folder/wall0.*.dump\", \"folder/wall1.*.dump\"]",
        "format = \"csv\"\nparticles = \"run.particles.csv\"",
        "format = \"binary\"\nparticles = \"run.gfb\"",
    ] {
        let o = average_m_b(tmp.path(), input);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "converted data accepted ({input}):\n{err}");
        assert!(err.contains(&message), "{input}: stderr\n{err}\nlacks the original's refusal\n{message}");
    }
}
