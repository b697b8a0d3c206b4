//! The Python package's pytest suite (`crates/python/tests`), run from `cargo test` so that the
//! README's one test command covers it.
//!
//! It runs with the first `python3` / `python` on PATH that imports both `grainfield` (the
//! package built from `crates/python`: `pip install ./crates/python`) and `pytest`, and hands
//! the suite this build's `grainfield` binary (`GRAINFIELD_BIN`) for its comparisons with the
//! CLI. Skipped, with a message, when there is no such Python, unless
//! `GRAINFIELD_REQUIRE_PYTHON` is set, as CI does: then a missing package fails the test. The
//! installed package is whatever was last installed: reinstall it after changing the crates.

use std::path::Path;
use std::process::Command;

fn python_with_package() -> Option<String> {
    for py in ["python3", "python"] {
        if let Ok(out) = Command::new(py).args(["-c", "import grainfield, pytest"]).output() {
            if out.status.success() {
                return Some(py.to_string());
            }
        }
    }
    None
}

// Proves: see the module head; skipped (passing, with a printed message) without the package.
#[test]
fn python_package_pytest_suite() {
    let Some(py) = python_with_package() else {
        assert!(
            std::env::var_os("GRAINFIELD_REQUIRE_PYTHON").is_none(),
            "GRAINFIELD_REQUIRE_PYTHON is set (as in CI) but no python on PATH imports grainfield and pytest \
             (pip install pytest ./crates/python)"
        );
        eprintln!(
            "SKIPPED python_package_pytest_suite: no python on PATH imports grainfield and pytest \
             (pip install pytest ./crates/python)"
        );
        return;
    };
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/tests");
    let out = Command::new(py)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(&tests)
        .env("GRAINFIELD_BIN", env!("CARGO_BIN_EXE_grainfield"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(out.status.success(), "pytest failed:\n{stdout}\n{stderr}");
}
