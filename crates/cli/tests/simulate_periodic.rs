//! `grainfield simulate` with a `[domain]` periodic box: the dumps declare the periodic axes
//! (`ITEM: BOX BOUNDS pp pp ff`, with the box's bounds), the binary frames carry the same
//! box, and a checkpoint is refused by a config with another box (the checkpoint holds the
//! box and names both; the box is also part of the physics fingerprint, tested in
//! `grainfield_config::simulate`).
//!
//! The scene: 60 spheres dropped onto a floor in a 5 × 5 box periodic in x and y (no side
//! walls), Δt = 0.001, to t = 0.3, frames every 0.1, a checkpoint at 0.3.

mod common;

use common::simulate;

use grainfield_formats::binary::BinaryFrames;

fn config(hi_x: f64) -> String {
    format!(
        r#"version = 1

[particles]
count = 60
diameter = {{ min = 0.9, max = 1.0 }}

[contact]
youngs_modulus = 5e4
poisson_ratio = 0.3
friction = 0.6
wall_friction = 0.3
rolling_friction = 0.001
normal_damping = 0.1
tangential_damping = 0.3

[[walls]]
name = "floor"
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[insertion]
region = {{ type = "box", lo = [0.0, 0.0, 0.5], hi = [5.0, 5.0, 8.0] }}
seed = 3
velocity = [2.0, 1.0, -3.0]

[domain]
periodic = ["x", "y"]
lo = [0.0, 0.0, 0.0]
hi = [{hi_x}, 5.0, 0.0]

[time]
dt = 0.001
end = 0.3
output_interval = 0.1
checkpoint_interval = 0.3

[output]
dir = "out"
formats = ["lammps", "binary"]
"#
    )
}

#[test]
fn periodic_domain_reaches_the_dumps_and_the_fingerprint() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path();
    std::fs::write(dir.join("sim.toml"), config(5.0)).unwrap();
    let (ok, err) = simulate(dir, &[]);
    assert!(ok, "{err}");
    let dump = std::fs::read_to_string(dir.join("out/particles.300.dump")).unwrap();
    let lines: Vec<&str> = dump.lines().collect();
    let at = lines.iter().position(|l| l.starts_with("ITEM: BOX BOUNDS")).unwrap();
    assert_eq!(lines[at], "ITEM: BOX BOUNDS pp pp ff");
    assert_eq!(lines[at + 1], "0 5");
    assert_eq!(lines[at + 2], "0 5");
    let contacts = std::fs::read_to_string(dir.join("out/contacts.300.dump")).unwrap();
    assert!(contacts.contains("ITEM: BOX BOUNDS pp pp ff"));
    let mut frames = BinaryFrames::open(&dir.join("out/frames.gfb")).unwrap();
    assert_eq!(frames.len(), 4);
    let f = frames.frame(3).unwrap();
    let b = f.sim_box.unwrap();
    assert_eq!(b.periodic, [true, true, false]);
    assert_eq!((b.lo.x, b.hi.x, b.lo.y, b.hi.y), (0.0, 5.0, 0.0, 5.0));
    assert!(f
        .particles
        .position
        .iter()
        .all(|x| (0.0..5.0).contains(&x.x) && (0.0..5.0).contains(&x.y)));

    // Another box: the checkpoint is refused, naming the file and both boxes.
    std::fs::write(dir.join("sim.toml"), config(5.5)).unwrap();
    let (ok, err) = simulate(dir, &["--restart", "out/checkpoint.bin"]);
    assert!(!ok);
    assert!(
        err.contains("out/checkpoint.bin: written with periodic x, y in the box [0, 0, 0] to [5, 5, 0]; the config has periodic x, y in the box [0, 0, 0] to [5.5, 5, 0]"),
        "{err}"
    );
}
