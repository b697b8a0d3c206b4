//! Bad LAMMPS input, as data files with the expected message beside them.
//!
//! What this proves: every malformed input in `tests/data/bad/` is refused — no panic, no
//! silently wrong frame — with a message that contains each fragment of its `.expected` file
//! (one fragment per non-empty line; most name the file and the 1-based line, `file:line:`).
//!
//! A case `NAME.expected` is run as follows:
//! - if `NAME.toml` exists it holds an `[input]` table; it is parsed (TOML errors count as the
//!   case's error), validated with the .toml as the config file, and opened with the data
//!   folder as base directory;
//! - otherwise `NAME.dump` is read as the particle dump with the default columns.
//!
//! All frames are then read until the first error.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use grainfield_formats::lammps::FrameStream;
use grainfield_formats::{open_frames, InputConfig};

#[derive(serde::Deserialize)]
struct Doc {
    input: InputConfig,
}

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// Runs one case; `Ok(())` when every frame was read without error.
fn run_case(dir: &Path, name: &str) -> Result<(), String> {
    let config = dir.join(format!("{name}.toml"));
    let mut stream = if config.is_file() {
        let text = std::fs::read_to_string(&config).map_err(|e| e.to_string())?;
        let doc: Doc = toml::from_str(&text).map_err(|e| e.to_string())?;
        doc.input.validate(&config).map_err(|e| e.to_string())?;
        open_frames(&doc.input, dir).map_err(|e| e.to_string())?
    } else {
        FrameStream::builder(vec![dir.join(format!("{name}.dump"))])
            .timestep(1.0)
            .open()
            .map_err(|e| e.to_string())
            .map(|s| Box::new(s) as grainfield_formats::FrameIter)?
    };
    for frame in &mut stream {
        frame.map_err(|e| e.to_string())?;
    }
    Ok(())
}

// Proves: each bad-input case fails with its expected message, none panics, and the cases
// cover every error kind the reader promises.
#[test]
fn every_bad_input_is_refused_with_its_message() {
    let dir = bad_dir();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? != "expected" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    for required in [
        "truncated_frame",
        "missing_item",
        "wrong_column_count",
        "non_numeric",
        "nan_value",
        "infinite_value",
        "duplicate_id",
        "unknown_particle",
        "step_mismatch",
        "empty_file",
        "column_missing",
        "glob_no_match",
    ] {
        assert!(names.iter().any(|n| n == required), "missing bad-input case {required}");
    }
    let mut failures = Vec::new();
    for name in &names {
        let expected = std::fs::read_to_string(dir.join(format!("{name}.expected"))).unwrap();
        let fragments: Vec<&str> = expected.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        assert!(!fragments.is_empty(), "{name}.expected is empty");
        match catch_unwind(AssertUnwindSafe(|| run_case(&dir, name))) {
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
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        names.len(),
        failures.join("\n")
    );
}
