//! `[particles] from`: a `simulate` run starts from the bed of an earlier run instead of
//! inserting. A tiny simulation settles a few particles on a floor, its last frame is written
//! as `.gfb` and as a LAMMPS folder, and a second config reads it back: the same particles
//! (bit for bit from `.gfb`), a run that continues from them (count kept, nothing escapes the
//! floor, finite energy), a chosen `step`, and the refusals (missing file, `from` with
//! `[insertion]` or `count`, a step that is not there).

use std::path::Path;

use grainfield_config::simulate::LoadedSimulateConfig;
use grainfield_config::IoError;
use grainfield_dem::pipeline::Simulation;
use grainfield_formats::{create_writer, FrameFormat, WriteOptions};

const COMMON: &str = r#"
version = 1
[contact]
youngs_modulus = 5e4
poisson_ratio = 0.3
friction = 0.6
normal_damping = 0.5
tangential_damping = 0.3
[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
[time]
dt = 0.001
end = 1.0
output_interval = 0.1
"#;

fn load(dir: &Path, text: &str) -> Result<LoadedSimulateConfig, IoError> {
    LoadedSimulateConfig::from_str(text, &dir.join("sim.toml"))
}

fn run(cfg: &LoadedSimulateConfig, steps: usize) -> Simulation {
    let specs = cfg.initial_particles().unwrap();
    let mut sim = Simulation::new(
        specs,
        cfg.walls().unwrap(),
        cfg.contact_model(),
        cfg.params(false),
        cfg.sink(),
    )
    .unwrap();
    for _ in 0..steps {
        sim.step();
    }
    sim
}

fn config_error(e: IoError) -> (String, String) {
    match e {
        IoError::Config { key, message, .. } => (key, message),
        e => panic!("expected a config error, got {e}"),
    }
}

#[test]
fn a_bed_read_from_a_frame_file_continues() {
    let dir = tempfile::tempdir().unwrap();
    let first = format!(
        "{COMMON}[particles]\ncount = 20\n[insertion]\nregion = {{ type = \"box\", lo = [0.0, 0.0, 0.6], hi = [4.0, 4.0, 4.0] }}\nseed = 7\n"
    );
    let sim = run(&load(dir.path(), &first).unwrap(), 500);
    let frame = sim.frame();
    assert_eq!(frame.particles.len(), 20);
    let mut gfb = create_writer(
        &dir.path().join("bed.gfb"),
        FrameFormat::Binary,
        &WriteOptions::default(),
    )
    .unwrap();
    gfb.write_frame(&frame).unwrap();
    gfb.finish().unwrap();
    let opts = WriteOptions {
        walls: 1,
        ..Default::default()
    };
    let mut lammps = create_writer(&dir.path().join("bed/"), FrameFormat::Lammps, &opts).unwrap();
    lammps.write_frame(&frame).unwrap();
    lammps.finish().unwrap();

    let from = |source: &str| format!("{COMMON}[particles]\nfrom = \"{source}\"\n");
    let cfg = load(dir.path(), &from("bed.gfb")).unwrap();
    assert!(cfg.insertion().is_none());
    let specs = cfg.initial_particles().unwrap();
    let by_id = |id: u64| {
        let i = frame.particles.id.iter().position(|&j| j == id).unwrap();
        let p = &frame.particles;
        (p.position[i], p.velocity[i], p.spin[i], p.radius[i], p.mass[i])
    };
    for s in &specs {
        assert_eq!((s.position, s.velocity, s.spin, s.radius, s.mass), by_id(s.id));
    }
    for source in ["bed.gfb", "bed/"] {
        let cfg = load(dir.path(), &from(source)).unwrap();
        let specs = cfg.initial_particles().unwrap();
        assert_eq!(specs.len(), 20, "{source}");
        for s in &specs {
            let (x, v, w, r, m) = by_id(s.id);
            assert!(
                (s.position - x).length() < 1e-9 && (s.velocity - v).length() < 1e-9,
                "{source}"
            );
            assert!((s.spin - w).length() < 1e-9 && (s.radius - r).abs() < 1e-12 && (s.mass - m).abs() < 1e-12);
        }
        let next = run(&cfg, 500);
        assert_eq!(next.particle_count(), 20, "{source}");
        let e = next.energies();
        assert!(e.total().is_finite(), "{source}: {e:?}");
        let f = next.frame();
        assert!(f.particles.position.iter().all(|x| x.z > 0.0 && x.z < 5.0), "{source}");
    }
    // A step that is in the file, and one that is not.
    let step = frame.step;
    let at = |s: i64| format!("{}step = {s}\n", from("bed.gfb"));
    assert_eq!(
        load(dir.path(), &at(step)).unwrap().initial_particles().unwrap().len(),
        20
    );
    let (key, message) = config_error(
        load(dir.path(), &at(step + 1))
            .unwrap()
            .initial_particles()
            .unwrap_err(),
    );
    assert_eq!(key, "particles.step");
    assert!(
        message.contains(&format!("no frame has step {}", step + 1)),
        "{message}"
    );
}

#[test]
fn from_is_refused_without_a_file_or_with_insertion_or_count() {
    let dir = tempfile::tempdir().unwrap();
    let missing = format!("{COMMON}[particles]\nfrom = \"nowhere.gfb\"\n");
    let (key, message) = config_error(load(dir.path(), &missing).unwrap().initial_particles().unwrap_err());
    assert_eq!(key, "particles.from");
    assert!(message.contains("nowhere.gfb"), "{message}");
    let insertion = "[insertion]\nregion = { type = \"box\", lo = [0.0, 0.0, 0.6], hi = [4.0, 4.0, 4.0] }\n";
    let cases = [
        (
            format!("{COMMON}[particles]\nfrom = \"bed.gfb\"\n{insertion}"),
            "sim.toml: insertion: [insertion] cannot be combined with particles.from (the particles come from the file)",
        ),
        (
            format!("{COMMON}[particles]\nfrom = \"bed.gfb\"\ncount = 3\n"),
            "sim.toml: particles.count: `count` and `from` exclude each other: insert `count` particles, or start from the file",
        ),
        (
            format!("{COMMON}[particles]\ncount = 3\n"),
            "sim.toml: insertion: particles.count needs an [insertion] table",
        ),
        (
            format!("{COMMON}[particles]\ndensity = 2.0\n"),
            "sim.toml: particles.count: expected `count` (particles to insert, with [insertion]) or `from` (a frame file)",
        ),
    ];
    for (text, expected) in cases {
        let e = load(dir.path(), &text).unwrap_err().to_string();
        assert!(e.ends_with(expected), "{e}\nexpected: {expected}");
    }
}
