//! `grainfield simulate --restart`: a run stopped at a checkpoint and restarted writes the
//! same output folder, byte for byte, as the uninterrupted run (every dump, `frames.gfb`,
//! `discharge.csv`, the final checkpoint); so does a run killed after its last checkpoint
//! (rows and dumps past the checkpoint, only the temporary `.frames.gfb.*.tmp`); and a
//! checkpoint of another config is refused with the file named.
//!
//! The scene: 200 spheres thrown down (at speed 8) onto a plug that is replaced at t = 0.25 by a plate with an
//! orifice, in a cylinder, with a sink; Δt = 0.001, frames every 0.1, checkpoints every 0.3.
//! The uninterrupted run goes to t = 0.7 (so its end is not a checkpoint time); the stopped
//! run ends at its checkpoint t = 0.3 and is restarted with the full config.

mod common;

use common::simulate;
use std::collections::BTreeMap;
use std::path::Path;

fn config(end: f64, friction: f64) -> String {
    format!(
        r#"version = 1

[particles]
count = 200
diameter = {{ min = 0.9, max = 1.0 }}

[contact]
youngs_modulus = 5e4
poisson_ratio = 0.3
friction = {friction}
wall_friction = 0.3
rolling_friction = 0.001
normal_damping = 0.1
tangential_damping = 0.3

[[walls]]
name = "plug"
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
active_until = 0.25

[[walls]]
name = "bottom"
type = "plate"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
hole_radius = 1.5
active_from = 0.25

[[walls]]
name = "side"
type = "cylinder"
origin = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 4.0

[insertion]
region = {{ type = "cylinder", center = [0.0, 0.0], radius = 3.5, z = [0.5, 10.0] }}
seed = 11
velocity = [0.0, 0.0, -8.0]

[time]
dt = 0.001
end = {end}
output_interval = 0.1
checkpoint_interval = 0.3

[sink]
z = -1.0

[output]
dir = "out"
formats = ["lammps", "binary"]
"#
    )
}

/// Every file of `dir` (not the hidden temporary ones) with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        // The run manifest holds each run's own id (a restart keeps the id it finds).
        .filter(|p| p.file_name().unwrap() != "grainfield-run.toml")
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

#[test]
fn restarted_run_writes_the_uninterrupted_runs_files() {
    let root = tempfile::tempdir().unwrap();
    let (full, stopped) = (root.path().join("full"), root.path().join("stopped"));
    for d in [&full, &stopped] {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(full.join("sim.toml"), config(0.7, 0.6)).unwrap();
    let (ok, err) = simulate(&full, &[]);
    assert!(ok, "{err}");

    std::fs::write(stopped.join("sim.toml"), config(0.3, 0.6)).unwrap();
    let (ok, err) = simulate(&stopped, &[]);
    assert!(ok, "{err}");
    let before = files(&stopped.join("out"));

    // A run killed after t = 0.6 whose last checkpoint is the one at t = 0.3: its folder has
    // rows and dumps past the checkpoint and only the temporary binary file.
    let crashed = root.path().join("crashed");
    std::fs::create_dir_all(crashed.join("out")).unwrap();
    std::fs::write(crashed.join("sim.toml"), config(0.7, 0.6)).unwrap();
    for (name, bytes) in files(&full.join("out")) {
        let name = match name.as_str() {
            "checkpoint.bin" => continue,
            "frames.gfb" => ".frames.gfb.4242.tmp".to_string(),
            "discharge.csv" => {
                let text = String::from_utf8(bytes.clone()).unwrap();
                let cut = text.find("0.7").unwrap();
                std::fs::write(crashed.join("out/discharge.csv"), &text[..cut]).unwrap();
                continue;
            }
            n if n.contains(".700.") => continue,
            n => n.to_string(),
        };
        std::fs::write(crashed.join("out").join(name), bytes).unwrap();
    }
    std::fs::copy(stopped.join("out/checkpoint.bin"), crashed.join("out/checkpoint.bin")).unwrap();
    let (ok, err) = simulate(&crashed, &["--restart", "out/checkpoint.bin"]);
    assert!(ok, "{err}");
    assert!(
        !crashed.join("out/.frames.gfb.4242.tmp").exists(),
        "the stale temporary file is removed"
    );
    assert!(
        files(&crashed.join("out")) == files(&full.join("out")),
        "the crashed run's folder differs"
    );
    assert!(before.contains_key("checkpoint.bin") && before.contains_key("particles.300.dump"));
    assert!(!before.contains_key("particles.400.dump"));

    // A checkpoint of another physics is refused, naming the file; nothing is touched.
    std::fs::write(stopped.join("sim.toml"), config(0.7, 0.5)).unwrap();
    let (ok, err) = simulate(&stopped, &["--restart", "out/checkpoint.bin"]);
    assert!(!ok);
    assert!(
        err.contains("out/checkpoint.bin: this checkpoint does not belong to sim.toml"),
        "{err}"
    );
    assert_eq!(files(&stopped.join("out")), before);

    // The restart with the full config: the same folder as the uninterrupted run.
    std::fs::write(stopped.join("sim.toml"), config(0.7, 0.6)).unwrap();
    let (ok, err) = simulate(&stopped, &["--restart", "out/checkpoint.bin"]);
    assert!(ok, "{err}");
    let (a, b) = (files(&full.join("out")), files(&stopped.join("out")));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert!(a.contains_key("particles.700.dump") && a.contains_key("contacts.700.dump"));
    let discharge = String::from_utf8(a["discharge.csv"].clone()).unwrap();
    let last = discharge.lines().last().unwrap();
    assert!(
        last.starts_with("0.7") && !last.ends_with(",0"),
        "the sink must have removed particles: {last}"
    );
    for (name, bytes) in &a {
        assert!(
            bytes == &b[name],
            "{name} differs between the uninterrupted and the restarted run"
        );
    }
}
