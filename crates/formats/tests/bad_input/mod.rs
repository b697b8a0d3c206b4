//! The harness shared by the bad-input tests: data files with the expected message beside them.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Runs every `*.expected` case of `dir` with `run`; returns the failures.
pub fn check_cases(dir: &Path, required: &[&str], run: fn(&Path, &str) -> Result<(), String>) -> Vec<String> {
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
