//! The run-level checks of the binary: worker-thread counts, the step limit, and the
//! output-folder policy (one run per folder: the run manifest, `--overwrite`, stale
//! temporary files), each with the message it must give.

use std::path::Path;
use std::process::Command;

/// Runs `grainfield args` in `dir`; returns (success, stderr).
fn grainfield(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_grainfield"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("running grainfield");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn fails_with(dir: &Path, args: &[&str], parts: &[&str]) {
    let (ok, err) = grainfield(dir, args);
    assert!(!ok, "{args:?} succeeded");
    for p in parts {
        assert!(err.contains(p), "{args:?}: expected '{p}' in:\n{err}");
    }
}

fn succeeds(dir: &Path, args: &[&str]) {
    let (ok, err) = grainfield(dir, args);
    assert!(ok, "{args:?} failed:\n{err}");
}

/// The config tests' good simulate config (the small hopper), made short: 30 particles to
/// `end`, a frame every 0.1, no output windows.
fn small_run(end: f64) -> String {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/tests/good/simulate.toml"))
            .unwrap();
    let text = text
        .replace("count = 200", "count = 30")
        .replace("end = 6.0", &format!("end = {end:?}"))
        .replace("output_interval = 0.25", "output_interval = 0.1")
        .replace("output_windows = [[5.0, 6.0]]\n", "");
    assert!(text.contains("count = 30") && !text.contains("output_windows"));
    text
}

// Proves: --threads 0 and --threads 100000 are refused by every command that takes the
// flag, before any file is read (the configs do not exist), with the range in the message.
#[test]
fn thread_counts_out_of_range_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["0", "100000"] {
        for cmd in [
            vec!["average", "missing.toml"],
            vec!["simulate", "missing.toml"],
            vec!["reproduce", "zhu-yu-2002"],
        ] {
            let mut args = cmd.clone();
            args.extend(["--threads", n]);
            fails_with(
                dir.path(),
                &args,
                &[&format!(
                    "invalid value '{n}' for '--threads <THREADS>': expected 1 to 1024 worker threads, found {n}"
                )],
            );
        }
    }
}

// Proves: a run of more than 10^9 steps is refused without --force, naming the key and
// the flag, before the output folder is made; --force passes the check (the run is then
// stopped by the next check, the unusable folder, so the test ends at once).
#[test]
fn step_counts_beyond_the_limit_need_force() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("sim.toml"),
        small_run(0.5).replace("dt = 0.001", "dt = 1e-10"),
    )
    .unwrap();
    fails_with(
        dir.path(),
        &["simulate", "sim.toml", "--out", "run"],
        &[
            "sim.toml: time.dt: time.end / time.dt = 0.5 / 1e-10 = 5000000000 steps, more than 1000000000",
            "or --force to run it anyway",
        ],
    );
    assert!(
        !dir.path().join("run").exists(),
        "the folder is made only after the checks"
    );
    std::fs::write(dir.path().join("taken"), "a file").unwrap();
    fails_with(
        dir.path(),
        &["simulate", "sim.toml", "--out", "taken", "--force"],
        &["taken: the output folder is a file, not a folder"],
    );
}

// Proves: a folder holds one run. A second simulate into it is refused (it used to keep
// the longer run's later frames beside the new ones); --overwrite removes exactly what the
// first run wrote (its later frames go, other files stay) and the stale temporary files of
// a killed run; average, convert and the manifest of another command likewise.
#[test]
fn an_output_folder_never_mixes_runs() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path();
    std::fs::write(dir.join("long.toml"), small_run(0.5)).unwrap();
    std::fs::write(dir.join("short.toml"), small_run(0.3)).unwrap();
    succeeds(dir, &["simulate", "long.toml", "--out", "run", "--threads", "1"]);
    assert!(dir.join("run/particles.500.dump").is_file());
    assert!(dir.join("run/grainfield-run.toml").is_file());
    fails_with(
        dir,
        &["simulate", "short.toml", "--out", "run", "--threads", "1"],
        &[
            "run: the folder holds the output of an earlier `grainfield simulate` run (run ",
            "give --overwrite to replace it (only the files that run wrote are removed) or choose another output folder",
        ],
    );
    std::fs::write(dir.join("run/notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("run/.discharge.csv.k1LL3d.tmp"), "half a file").unwrap();
    succeeds(
        dir,
        &[
            "simulate",
            "short.toml",
            "--out",
            "run",
            "--threads",
            "1",
            "--overwrite",
        ],
    );
    assert!(dir.join("run/particles.300.dump").is_file());
    assert!(
        !dir.join("run/particles.500.dump").exists(),
        "a frame of the earlier run stayed"
    );
    assert!(
        !dir.join("run/particles.400.dump").exists(),
        "a frame of the earlier run stayed"
    );
    assert!(
        dir.join("run/notes.txt").is_file(),
        "--overwrite removed a file grainfield did not write"
    );
    assert!(
        !dir.join("run/.discharge.csv.k1LL3d.tmp").exists(),
        "the stale temporary file stayed"
    );

    // average: its own folder once; again only with --overwrite (which also clears a killed
    // run's temporary file); never into the simulation's folder.
    succeeds(dir, &["average", "run/average.toml"]);
    assert!(dir.join("run/fields/fields.csv").is_file());
    std::fs::write(dir.join("run/fields/.fields.csv.Zz9.tmp"), "half").unwrap();
    fails_with(
        dir,
        &["average", "run/average.toml"],
        &["run/fields: the folder holds the output of an earlier `grainfield average` run"],
    );
    succeeds(dir, &["average", "run/average.toml", "--overwrite"]);
    assert!(!dir.join("run/fields/.fields.csv.Zz9.tmp").exists());
    fails_with(
        dir,
        &["average", "run/average.toml", "--out", "run", "--overwrite"],
        &[
            "run: the folder holds the output of `grainfield simulate` (run ",
            "`grainfield average` will not write into it, not even with --overwrite",
        ],
    );
    assert!(dir.join("run/particles.300.dump").is_file());
    // A folder with field files but no manifest (an older grainfield's output).
    std::fs::create_dir_all(dir.join("old")).unwrap();
    std::fs::write(dir.join("old/fields.csv"), "t\n").unwrap();
    fails_with(
        dir,
        &["average", "run/average.toml", "--out", "old"],
        &["old: the folder already holds 1 file that `grainfield average` writes (fields.csv); give --overwrite to replace them"],
    );

    // convert into a dump folder: the same policy.
    let convert = [
        "convert",
        "run/particles.300.dump",
        "dumps",
        "--to",
        "lammps",
        "--timestep",
        "0.001",
    ];
    succeeds(dir, &convert);
    fails_with(
        dir,
        &convert,
        &["dumps: the folder holds the output of an earlier `grainfield convert` run"],
    );
    let mut again = convert.to_vec();
    again.push("--overwrite");
    succeeds(dir, &again);
}

// Proves: average finds an unusable output folder before it reads a frame (the input here
// does not even exist: the folder's error comes first).
#[test]
fn an_unusable_output_folder_is_found_before_the_work() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path();
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/tests/good/average.toml"))
        .unwrap();
    std::fs::write(dir.join("avg.toml"), text).unwrap();
    std::fs::write(dir.join("out"), "a file where the folder should be").unwrap();
    fails_with(
        dir,
        &["average", "avg.toml"],
        &["out: the output folder is a file, not a folder"],
    );
}
