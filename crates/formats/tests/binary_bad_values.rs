//! Bad values in binary frames (`.gfb`), as data files with the expected message beside them.
//!
//! What this proves: the binary reader applies the value check every reader applies
//! (`Frame::validate`): a NaN position, a repeated particle id, a contact of a particle with
//! itself and a pair listed twice are refused naming the file, the frame and the row, and a
//! frame header whose counts exceed the file is refused before anything is allocated. The
//! files are `tests/data/binary/v1-three-frames.gfb` with the bytes of one value changed
//! (self-contacts of that fixture replaced where a case needs none). And `convert` of such a
//! file fails with the same message and leaves no output: it never writes the NaN.

mod bad_input;
use bad_input::check_cases;

use std::path::{Path, PathBuf};

use grainfield_formats::binary::BinaryFrames;
use grainfield_formats::convert::convert;
use grainfield_formats::{FrameFormat, ReadOptions, WriteOptions};

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/binary/bad")
}

fn run_case(dir: &Path, name: &str) -> Result<(), String> {
    let mut frames = BinaryFrames::open(&dir.join(format!("{name}.gfb"))).map_err(|e| e.to_string())?;
    for f in frames.iter() {
        f.map_err(|e| e.to_string())?;
    }
    Ok(())
}

// Proves: each case fails with its expected message, none panics.
#[test]
fn every_bad_binary_value_is_refused_with_its_message() {
    let failures = check_cases(
        &bad_dir(),
        &[
            "nan_position",
            "duplicate_id",
            "self_contact",
            "duplicate_pair",
            "huge_particle_count",
        ],
        run_case,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Proves: converting the NaN case fails with the reader's message and writes nothing.
#[test]
fn convert_never_writes_a_nan_it_was_given() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let e = convert(
        &bad_dir().join("nan_position.gfb"),
        FrameFormat::Binary,
        &out,
        FrameFormat::Csv,
        &ReadOptions::default(),
        &WriteOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("particle row 3 (id 3): position y is NaN"), "{e}");
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert!(left.is_empty(), "convert left {left:?}");
}
