//! The command line a newcomer meets, through the binary: `init` presets that parse and run
//! as written, `--help` with an example, `-q` / `-v` / `-vv`, no progress bar on a pipe,
//! shell completions, the `average.toml` that `simulate` writes for its own frames, `.pvd`
//! times as the user meant them, and messages that name the flag and count in words.
//!
//! The average presets run on the LAMMPS output in `examples/lammps-small-hopper` and on the
//! frames of the simulate presets; each simulate preset takes well under a second here.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grainfield"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("running grainfield")
}

/// Runs `grainfield args` in `dir`, which must succeed; returns (stdout, stderr).
fn ok(dir: &Path, args: &[&str]) -> (String, String) {
    let out = run(dir, args);
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    assert!(
        out.status.success(),
        "grainfield {args:?} failed:\n{}",
        text(&out.stderr)
    );
    (text(&out.stdout), text(&out.stderr))
}

/// Runs `grainfield args` in `dir`, which must fail; returns stderr.
fn fails(dir: &Path, args: &[&str]) -> String {
    let out = run(dir, args);
    assert!(!out.status.success(), "grainfield {args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/lammps-small-hopper")
}

/// A temporary folder holding the example's LAMMPS dumps.
fn lammps_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in std::fs::read_dir(example()).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "dump") {
            std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// The preset names `init KIND` offers, from its refusal of an unknown one.
fn presets(kind: &str) -> Vec<String> {
    let err = fails(Path::new("."), &["init", kind, "--preset", "no-such-preset", "-o", "-"]);
    let list = err
        .split("valid: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no preset list in: {err}"));
    let names: Vec<String> = list.trim().split(", ").map(str::to_string).collect();
    assert!(names.len() >= 2, "{err}");
    names
}

fn row_count(csv: &Path) -> usize {
    fields(csv).rows.len()
}

/// A fields.csv, read with the library's reader.
fn fields(csv: &Path) -> grainfield_core::FieldTable {
    grainfield_formats::csv::read_fields_csv(csv)
        .unwrap_or_else(|e| panic!("{e}"))
        .table
}

#[test]
fn every_average_preset_parses_and_the_lammps_ones_run_on_the_example() {
    let names = presets("average");
    for want in ["lammps", "binary", "cylindrical-hopper"] {
        assert!(names.iter().any(|n| n == want), "{names:?}");
    }
    let dir = lammps_dir();
    for name in &names {
        let file = format!("{name}.toml");
        ok(dir.path(), &["init", "average", "--preset", name, "-o", &file]);
        let path = dir.path().join(&file);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with('#'), "{name}: no comment head");
        grainfield_config::average::LoadedConfig::from_str(&text, &path)
            .unwrap_or_else(|e| panic!("preset {name}: {e}"));
        if name != "binary" {
            // Runs as written on the example's dumps (binary runs on a simulation's frames below).
            ok(dir.path(), &["average", &file]);
            let out = grainfield_config::average::LoadedConfig::load(&path)
                .unwrap()
                .output_dir(None);
            assert!(row_count(&out.join("fields.csv")) > 0, "{name}");
        }
    }
}

#[test]
fn init_refuses_to_overwrite_without_force() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mine.toml"), "keep me").unwrap();
    let err = fails(dir.path(), &["init", "average", "-o", "mine.toml"]);
    assert!(err.contains("mine.toml: exists; pass --force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("mine.toml")).unwrap(),
        "keep me"
    );
    ok(dir.path(), &["init", "average", "-o", "mine.toml", "--force"]);
    assert!(std::fs::read_to_string(dir.path().join("mine.toml"))
        .unwrap()
        .contains("version = 1"));
}

/// Each simulate preset parses, runs, and the `average.toml` the run writes averages its
/// frames as is; the binary average preset runs on the settled bed's `frames.gfb`.
#[test]
fn every_simulate_preset_runs_and_its_average_config_runs_as_written() {
    let names = presets("simulate");
    for want in ["small-hopper", "settled-bed"] {
        assert!(names.iter().any(|n| n == want), "{names:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    for name in &names {
        let file = format!("{name}.toml");
        ok(dir.path(), &["init", "simulate", "--preset", name, "-o", &file]);
        let path = dir.path().join(&file);
        let text = std::fs::read_to_string(&path).unwrap();
        grainfield_config::simulate::LoadedSimulateConfig::from_str(&text, &path)
            .unwrap_or_else(|e| panic!("preset {name}: {e}"));
        ok(dir.path(), &["simulate", &file, "--out", name, "--threads", "2"]);
        let avg = dir.path().join(name).join("average.toml");
        let cfg = std::fs::read_to_string(&avg).unwrap();
        assert!(cfg.contains("version = 1") && cfg.contains("[[walls]]"), "{cfg}");
        ok(dir.path(), &["average", &format!("{name}/average.toml")]);
        let rows = row_count(&dir.path().join(name).join("fields/fields.csv"));
        assert!(rows > 0, "{name}: empty fields.csv");
        // Some probe holds grains at the last time: the grid covers the particles.
        let rho = fields(&dir.path().join(name).join("fields/fields.csv"))
            .values("rho")
            .unwrap();
        let max_rho = rho.into_iter().fold(0.0f64, f64::max);
        assert!(max_rho > 0.3, "{name}: max rho {max_rho}");
    }
    ok(
        dir.path(),
        &["init", "average", "--preset", "binary", "-o", "settled-bed/binary.toml"],
    );
    ok(dir.path(), &["average", "settled-bed/binary.toml"]);
    assert!(row_count(&dir.path().join("settled-bed/out-binary/fields.csv")) > 0);
}

/// A simulation writing only `frames.gfb` gets an `average.toml` reading it; the walls and
/// the periodic box come through (regression: `average-input.toml` alone was refused by
/// `grainfield average` for its missing `version`).
#[test]
fn simulate_binary_only_writes_a_runnable_average_config() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &["init", "simulate", "--preset", "settled-bed", "-o", "bed.toml"],
    );
    let text = std::fs::read_to_string(dir.path().join("bed.toml"))
        .unwrap()
        .replace(r#"formats = ["lammps", "binary"]"#, r#"formats = ["binary"]"#);
    std::fs::write(dir.path().join("bed.toml"), text).unwrap();
    ok(dir.path(), &["simulate", "bed.toml", "--out", "bed", "--threads", "2"]);
    let cfg = std::fs::read_to_string(dir.path().join("bed/average.toml")).unwrap();
    assert!(
        cfg.contains(r#"format = "binary""#) && cfg.contains("frames.gfb"),
        "{cfg}"
    );
    assert!(cfg.contains(r#"name = "floor""#), "{cfg}");
    ok(dir.path(), &["average", "bed/average.toml"]);
    assert!(row_count(&dir.path().join("bed/fields/fields.csv")) > 0);
}

#[test]
fn help_of_each_subcommand_has_an_example_and_points_to_the_keys() {
    for sub in ["average", "simulate", "convert", "init", "reproduce", "completions"] {
        let (out, _) = ok(Path::new("."), &[sub, "--help"]);
        assert!(out.contains("Example"), "{sub} --help:\n{out}");
    }
    let (out, _) = ok(Path::new("."), &["average", "--help"]);
    assert!(out.contains("grainfield init average") && out.contains("Keys"), "{out}");
    let (out, _) = ok(Path::new("."), &["convert", "--help"]);
    for format in ["lammps", "liggghts", "mercury", "csv", "binary", "vtu"] {
        assert!(out.contains(format), "convert --help lacks {format}:\n{out}");
    }
    assert!(out.contains("input only"), "{out}");
}

#[test]
fn quiet_prints_nothing_and_vv_prints_stage_timings() {
    let dir = lammps_dir();
    ok(
        dir.path(),
        &[
            "init",
            "average",
            "--preset",
            "cylindrical-hopper",
            "-o",
            "rz.toml",
            "-q",
        ],
    );
    // The preset asks for no balance summary; with balance on, -q still prints nothing.
    let text = std::fs::read_to_string(dir.path().join("rz.toml")).unwrap().replace(
        "compression_positive = true",
        "compression_positive = true\nbalance = true",
    );
    std::fs::write(dir.path().join("rz.toml"), text).unwrap();
    let (out, err) = ok(dir.path(), &["average", "rz.toml", "-q"]);
    assert_eq!((out.as_str(), err.as_str()), ("", ""));

    // Default: the one-line summary and nothing else on stderr (no stage lines, no bar).
    // The later runs replace the earlier one's fields (one run per output folder).
    let (_, err) = ok(dir.path(), &["average", "rz.toml", "--overwrite"]);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("wrote ") && err.contains("in out-rz"), "{err}");

    let (_, err) = ok(dir.path(), &["average", "rz.toml", "-v", "--overwrite"]);
    assert!(err.contains("averaging ") && !err.contains("stage "), "{err}");

    let (_, err) = ok(dir.path(), &["average", "rz.toml", "-vv", "--overwrite"]);
    for stage in [
        "stage config load: ",
        "stage open frames: ",
        "stage averaging",
        "stage unit conversion: ",
        "stage writing csv: ",
        "stage writing vtk: ",
    ] {
        assert!(err.contains(stage), "-vv lacks '{stage}':\n{err}");
    }
    // Stderr is a pipe here: no bar, so no bar characters or carriage returns in the log.
    assert!(
        !err.contains('\r') && !err.contains('█') && !err.contains("eta"),
        "{err}"
    );
}

#[test]
fn quiet_simulate_prints_nothing() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["init", "simulate", "-o", "hop.toml", "-q"]);
    let (out, err) = ok(dir.path(), &["simulate", "hop.toml", "--threads", "2", "-q"]);
    assert_eq!((out.as_str(), err.as_str()), ("", ""));
    // Again into the same folder, which takes --overwrite (one run per folder).
    let (_, err) = ok(dir.path(), &["simulate", "hop.toml", "--threads", "2", "--overwrite"]);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("5 frames written"), "{err}");
}

#[test]
fn completions_for_every_shell() {
    let (bash, _) = ok(Path::new("."), &["completions", "bash"]);
    assert!(bash.contains("average") && bash.contains("simulate") && bash.contains("init"));
    for shell in ["zsh", "fish", "powershell"] {
        let (out, _) = ok(Path::new("."), &["completions", shell]);
        assert!(out.contains("average"), "{shell}");
    }
}

/// Frame times are step · dt; 5100 · 0.001 is 5.1000000000000005 in f64, which the `.pvd`
/// shows as 5.1.
#[test]
fn pvd_times_are_the_times_as_meant() {
    let dir = lammps_dir();
    let (_, err) = ok(
        dir.path(),
        &["convert", "particles_torque.dump", "run.vtu", "--timestep", "0.001"],
    );
    let pvd = std::fs::read_to_string(dir.path().join("run.particles.pvd")).unwrap();
    assert!(
        pvd.contains(r#"timestep="5.0""#) && pvd.contains(r#"timestep="5.1""#),
        "{pvd}"
    );
    assert!(!pvd.contains("5.1000000000000005"), "{pvd}");
    assert!(err.contains("converted 2 frames"), "{err}");
}

#[test]
fn messages_name_the_flag_and_count_in_words() {
    let dir = lammps_dir();
    let err = fails(
        dir.path(),
        &["convert", "particles_torque.dump", "out.csv", "--from", "x"],
    );
    assert!(
        err.contains("error: --from: unknown frame format 'x'; valid: lammps, liggghts"),
        "{err}"
    );
    assert!(!err.contains(": :"), "{err}");
    let err = fails(
        dir.path(),
        &["convert", "particles_torque.dump", "out.csv", "--to", "y"],
    );
    assert!(err.contains("error: --to: unknown frame format 'y'"), "{err}");

    // A reader's option check names the flag, not an empty file.
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../formats/tests/data/liggghts");
    let p = |f: &str| data.join(f).display().to_string();
    let err = fails(
        dir.path(),
        &[
            "convert",
            &p("particles.dump"),
            "l.csv",
            "--from",
            "liggghts",
            "--timestep",
            "1",
            "--contacts",
            &p("pairs.dump"),
            "--pair-keywords",
            "pos vel",
        ],
    );
    assert!(
        err.contains("error: --pair-keywords: the pair/gran/local compute needs"),
        "{err}"
    );
    assert!(!err.contains("error: :"), "{err}");

    // One frame: "1 frame", not "1 frames".
    let one: String = std::fs::read_to_string(dir.path().join("particles_torque.dump"))
        .unwrap()
        .split_inclusive('\n')
        .scan(0, |items, line| {
            if line.starts_with("ITEM: TIMESTEP") {
                *items += 1;
            }
            (*items <= 1).then(|| line.to_string())
        })
        .collect();
    std::fs::write(dir.path().join("one.dump"), one).unwrap();
    let (_, err) = ok(dir.path(), &["convert", "one.dump", "one.csv", "--timestep", "0.001"]);
    assert!(err.contains("converted 1 frame "), "{err}");
}

/// On a terminal (a pseudo-terminal 200 columns wide, from util-linux `script`; skipped with a
/// message when it is missing) the bar is drawn, is at most 80 columns, and the -v log lines
/// are printed whole above it, never into it.
#[test]
fn bar_fits_80_columns_and_logs_stay_out_of_it() {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: `script` (util-linux) is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["init", "simulate", "-o", "hop.toml", "-q"]);
    let cmd = format!(
        "stty cols 200; {} simulate hop.toml --threads 2 -v",
        env!("CARGO_BIN_EXE_grainfield")
    );
    let out = Command::new("script")
        .current_dir(dir.path())
        .args(["-qec", &cmd, "/dev/null"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Drop the escape sequences (cursor moves, line clears, colours), split at \r and \n.
    let raw = String::from_utf8_lossy(&out.stdout);
    let mut text = String::new();
    let mut chars = raw.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            if chars.next() == Some('[') {
                for c in chars.by_ref() {
                    if c.is_ascii_alphabetic() {
                        break;
                    }
                }
            }
        } else {
            text.push(c);
        }
    }
    let lines: Vec<&str> = text.split(['\r', '\n']).map(str::trim_end).collect();
    let bars: Vec<&&str> = lines.iter().filter(|l| l.contains(" eta ")).collect();
    assert!(!bars.is_empty(), "no bar drawn:\n{text}");
    for bar in &bars {
        assert!(bar.chars().count() <= 80, "{} columns: {bar}", bar.chars().count());
    }
    let logs: Vec<&&str> = lines.iter().filter(|l| l.contains("INFO")).collect();
    assert!(logs.iter().any(|l| l.contains("done in")), "{text}");
    for log in logs {
        assert!(
            !log.contains('█') && !log.contains(" eta "),
            "a log line in the bar: {log}"
        );
    }
}
