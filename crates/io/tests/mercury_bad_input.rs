//! Bad MercuryDPM input, as data files with the expected message beside them.
//!
//! What this proves: every malformed `.data`/`.fstat` pair in `tests/data/mercury/bad/` is
//! refused — no panic, no silently wrong frame — with a message containing each fragment of
//! its `.expected` file (one per non-empty line; most name the file and line, `file:line:`).
//! A case `NAME` reads `NAME.data` with `NAME.fstat` when that exists (density 6/π).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use grainfield_io::mercury::{MercuryFrameStream, MercuryOptions};

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mercury/bad")
}

fn run_case(dir: &Path, name: &str) -> Result<(), String> {
    let fstat = dir.join(format!("{name}.fstat"));
    let opts = MercuryOptions {
        density: Some(6.0 / std::f64::consts::PI),
        ..MercuryOptions::default()
    };
    let f = fstat.is_file().then_some(fstat.as_path());
    let stream = MercuryFrameStream::open(&dir.join(format!("{name}.data")), f, opts).map_err(|e| e.to_string())?;
    for frame in stream {
        frame.map_err(|e| e.to_string())?;
    }
    Ok(())
}

// Proves: each case fails with its expected message, none panics, and the required kinds of
// bad input are all covered.
#[test]
fn every_bad_mercury_input_is_refused_with_its_message() {
    let dir = bad_dir();
    let failures = check_cases(
        &dir,
        &[
            "truncated_data",
            "truncated_fstat",
            "wrong_column_count",
            "non_numeric",
            "nan_value",
            "infinite_value",
            "pair_written_again",
            "unknown_particle",
            "time_mismatch",
            "empty_file",
            "bad_header",
        ],
        run_case,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Runs every `*.expected` case of `dir` with `run`; returns the failures.
fn check_cases(dir: &Path, required: &[&str], run: fn(&Path, &str) -> Result<(), String>) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "expected").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut failures = Vec::new();
    for r in required {
        if !names.iter().any(|n| n == r) {
            failures.push(format!("missing case {r}"));
        }
    }
    for name in &names {
        let expected = std::fs::read_to_string(dir.join(format!("{name}.expected"))).unwrap();
        let fragments: Vec<&str> = expected.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        if fragments.is_empty() {
            failures.push(format!("{name}.expected is empty"));
        }
        match catch_unwind(AssertUnwindSafe(|| run(dir, name))) {
            Err(_) => failures.push(format!("{name}: PANICKED")),
            Ok(Ok(())) => failures.push(format!("{name}: accepted, expected an error")),
            Ok(Err(msg)) => {
                for f in &fragments {
                    if !msg.contains(f) {
                        failures.push(format!("{name}: message\n    {msg}\n  lacks\n    {f}"));
                    }
                }
            }
        }
    }
    failures
}
