//! Helpers shared by the CLI integration tests.

use std::path::Path;
use std::process::Command;

/// Runs `grainfield simulate sim.toml --threads 2 [extra]` in `dir`; returns (success, stderr).
pub fn simulate(dir: &Path, extra: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_grainfield"))
        .current_dir(dir)
        .args(["simulate", "sim.toml", "--threads", "2"])
        .args(extra)
        .output()
        .expect("running grainfield");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}
