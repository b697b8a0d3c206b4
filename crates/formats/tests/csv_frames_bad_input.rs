//! Bad CSV frames, as data files with the expected message beside them.
//!
//! What this proves: every malformed CSV frame set in `tests/data/csv/bad/` is refused — no
//! panic, no silently wrong frame — with a message containing each fragment of its
//! `.expected` file (most name the file and line, `file:line:`, and the column). A case `NAME`
//! reads `NAME.particles.csv` with `NAME.contacts.csv` and `NAME.walls.csv` when they exist.

mod bad_input;
use bad_input::check_cases;

use std::path::{Path, PathBuf};

use grainfield_formats::csv_frames::{CsvFrames, CsvOptions};

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/csv/bad")
}

fn run_case(dir: &Path, name: &str) -> Result<(), String> {
    let c = dir.join(format!("{name}.contacts.csv"));
    let w = dir.join(format!("{name}.walls.csv"));
    let stream = CsvFrames::open(
        &dir.join(format!("{name}.particles.csv")),
        c.is_file().then_some(c.as_path()),
        w.is_file().then_some(w.as_path()),
        CsvOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    for frame in stream {
        frame.map_err(|e| e.to_string())?;
    }
    Ok(())
}

// Proves: each case fails with its expected message, none panics, and the required kinds of
// bad input are all covered.
#[test]
fn every_bad_csv_input_is_refused_with_its_message() {
    let failures = check_cases(
        &bad_dir(),
        &[
            "empty_file",
            "column_missing",
            "wrong_column_count",
            "non_numeric",
            "nan_value",
            "infinite_value",
            "duplicate_id",
            "unknown_particle",
            "contact_frame_without_particles",
            "unknown_column",
        ],
        run_case,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
