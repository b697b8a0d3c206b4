//! Bad `average` and `simulate` configs, as data files with the expected message beside them.
//!
//! What this proves: every config in `tests/bad/average/` and `tests/bad/simulate/` is
//! refused — no panic, no allocation of what it asks for, no run that cannot end — with a
//! message that contains each fragment of its `.expected` file (one fragment per non-empty
//! line; each names the file and the key). Each case is `tests/good/<kind>.toml` with one
//! change (the good configs are checked to load, so a case fails for its own change).
//!
//! An `average` case is loaded ([`LoadedConfig::load`]: every check the command makes
//! before it opens a frame). A `simulate` case is loaded, its step count checked as
//! `grainfield simulate` without `--force` does, and its particles inserted.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use grainfield_config::average::LoadedConfig;
use grainfield_config::simulate::LoadedSimulateConfig;

fn tests_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests")
}

fn average_case(path: &Path) -> Result<(), String> {
    LoadedConfig::load(path).map(|_| ()).map_err(|e| e.to_string())
}

fn simulate_case(path: &Path) -> Result<(), String> {
    let c = LoadedSimulateConfig::load(path).map_err(|e| e.to_string())?;
    c.checked_step_count(false).map_err(|e| e.to_string())?;
    c.initial_particles().map(|_| ()).map_err(|e| e.to_string())
}

/// Runs every `*.expected` case of `dir`; returns the failures (and the number of cases).
fn check_cases(dir: &Path, run: fn(&Path) -> Result<(), String>) -> (Vec<String>, usize) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "expected").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut failures = Vec::new();
    for name in &names {
        let expected = std::fs::read_to_string(dir.join(format!("{name}.expected"))).unwrap();
        let fragments: Vec<&str> = expected.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        if fragments.is_empty() {
            failures.push(format!("{name}.expected is empty"));
        }
        let config = dir.join(format!("{name}.toml"));
        match catch_unwind(AssertUnwindSafe(|| run(&config))) {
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
    (failures, names.len())
}

// Proves: the good configs the cases are made from load (and the simulate one inserts its
// particles), so that each bad case is refused for its own change.
#[test]
fn the_good_configs_load() {
    average_case(&tests_dir().join("good/average.toml")).unwrap();
    simulate_case(&tests_dir().join("good/simulate.toml")).unwrap();
}

// Proves: each bad average config fails with its expected message; none panics.
#[test]
fn every_bad_average_config_is_refused_with_its_message() {
    let (failures, n) = check_cases(&tests_dir().join("bad/average"), average_case);
    assert!(n >= 20, "only {n} cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Proves: each bad simulate config fails with its expected message; none panics, and the
// impossible ones (10⁹ particles, 6e300 steps) end at once.
#[test]
fn every_bad_simulate_config_is_refused_with_its_message() {
    let (failures, n) = check_cases(&tests_dir().join("bad/simulate"), simulate_case);
    assert!(n >= 12, "only {n} cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Proves: the periodic check refuses only axes a wall closes: a laterally periodic bed on a
// floor (periodic x and y, the floor's normal along z; docs/method.md §12 case 11) loads.
#[test]
fn a_periodic_axis_along_the_walls_is_accepted() {
    let text = std::fs::read_to_string(tests_dir().join("good/average.toml")).unwrap()
        + "[boundary]\nperiodic = [true, true, false]\nbox = [[0.0, 0.0, 0.0], [10.0, 10.0, 10.0]]\n\
           [[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n";
    LoadedConfig::from_str(&text, Path::new("bed.toml")).unwrap();
}
