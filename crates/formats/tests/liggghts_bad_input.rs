//! Bad LIGGGHTS input, as data files with the expected message beside them.
//!
//! What this proves: every malformed LIGGGHTS pair/wall local dump in
//! `tests/data/liggghts/bad/` is refused — no panic, no silently wrong frame — with a message
//! containing each fragment of its `.expected` file (file and line, and the column). A case
//! `NAME` reads `NAME.particles.dump` with `NAME.pairs.dump` and `NAME.walls.dump` when they
//! exist (layout `pos vel id force torque`, timestep 1).

mod bad_input;
use bad_input::check_cases;

use std::path::{Path, PathBuf};

use grainfield_formats::liggghts::{LiggghtsFrames, LocalGroups};

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/liggghts/bad")
}

fn run_case(dir: &Path, name: &str) -> Result<(), String> {
    let p = dir.join(format!("{name}.pairs.dump"));
    let w = dir.join(format!("{name}.walls.dump"));
    let mut b = LiggghtsFrames::builder(&dir.join(format!("{name}.particles.dump"))).timestep(1.0);
    if p.is_file() {
        b = b.pairs(&p, None, LocalGroups::default());
    }
    if w.is_file() {
        b = b.walls(&w, None, LocalGroups::default());
    }
    for frame in b.open().map_err(|e| e.to_string())? {
        frame.map_err(|e| e.to_string())?;
    }
    Ok(())
}

// Proves: each case fails with its expected message, none panics, and the required kinds of
// bad input are all covered.
#[test]
fn every_bad_liggghts_input_is_refused_with_its_message() {
    let failures = check_cases(
        &bad_dir(),
        &[
            "step_mismatch",
            "unknown_particle",
            "column_missing",
            "non_numeric",
            "nan_value",
            "truncated_frame",
            "empty_file",
            "wrong_column_count",
        ],
        run_case,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
