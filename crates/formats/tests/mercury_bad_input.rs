//! Bad MercuryDPM input, as data files with the expected message beside them.
//!
//! What this proves: every malformed `.data`/`.fstat` pair in `tests/data/mercury/bad/` is
//! refused — no panic, no silently wrong frame — with a message containing each fragment of
//! its `.expected` file (one per non-empty line; most name the file and line, `file:line:`).
//! A case `NAME` reads `NAME.data` with `NAME.fstat` when that exists (density 6/π).

mod bad_input;
use bad_input::check_cases;

use std::path::{Path, PathBuf};

use grainfield_formats::mercury::{MercuryFrameStream, MercuryOptions};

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
