//! `[output] precision` chooses how `grainfield simulate` stores floats in `frames.gfb`: the
//! same run written with "double" (the default) and "single" gives the same frames, exact in
//! the first and rounded to the nearest f32 in the second (which is smaller); ids and steps
//! are exact in both.

mod common;

use common::simulate;
use grainfield_formats::binary::BinaryFrames;

fn config(precision: &str) -> String {
    format!(
        r#"version = 1

[particles]
count = 120
diameter = {{ min = 0.9, max = 1.0 }}

[contact]
youngs_modulus = 5e4
poisson_ratio = 0.3
friction = 0.5
wall_friction = 0.3
rolling_friction = 0.001
normal_damping = 0.1
tangential_damping = 0.3

[[walls]]
name = "bottom"
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
name = "side"
type = "cylinder"
origin = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 4.0

[insertion]
region = {{ type = "cylinder", center = [0.0, 0.0], radius = 3.5, z = [0.5, 6.0] }}
seed = 5
velocity = [0.0, 0.0, -5.0]

[time]
dt = 0.001
end = 0.3
output_interval = 0.1

[output]
dir = "out"
formats = ["binary"]
{precision}
"#
    )
}

/// Runs the config in a fresh folder: (the folder, its frames.gfb opened, the file's size).
fn run(precision: &str) -> (tempfile::TempDir, BinaryFrames, u64) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sim.toml"), config(precision)).unwrap();
    let (ok, stderr) = simulate(dir.path(), &[]);
    assert!(ok, "simulate failed: {stderr}");
    let path = dir.path().join("out/frames.gfb");
    let bytes = std::fs::metadata(&path).unwrap().len();
    let frames = BinaryFrames::open(&path).unwrap();
    (dir, frames, bytes)
}

#[test]
fn output_precision_chooses_the_binary_floats() {
    let (_d, mut double, double_bytes) = run("");
    let (_s, mut single, single_bytes) = run(r#"precision = "single""#);
    assert_eq!(double.len(), 4, "frames at t = 0, 0.1, 0.2, 0.3");
    assert_eq!(single.len(), double.len());
    assert!(
        single_bytes < double_bytes,
        "single {single_bytes} B is not smaller than double {double_bytes} B"
    );
    let (mut contacts, mut moving) = (0, 0);
    for k in 0..double.len() {
        let (d, s) = (double.frame(k).unwrap(), single.frame(k).unwrap());
        assert_eq!((d.step, d.particles.id.clone()), (s.step, s.particles.id.clone()));
        let round = |v: f64| v as f32 as f64;
        for (a, b) in d.particles.position.iter().zip(&s.particles.position) {
            assert_eq!(a.to_array().map(round), b.to_array(), "frame {k}: position");
        }
        for (a, b) in d.particles.velocity.iter().zip(&s.particles.velocity) {
            assert_eq!(a.to_array().map(round), b.to_array(), "frame {k}: velocity");
            moving += usize::from(a.length() > 0.0 && a.to_array().map(round) != a.to_array());
        }
        assert_eq!(
            (d.pairs.i.clone(), d.pairs.j.clone()),
            (s.pairs.i.clone(), s.pairs.j.clone())
        );
        for (a, b) in d.pairs.force.iter().zip(&s.pairs.force) {
            assert_eq!(a.to_array().map(round), b.to_array(), "frame {k}: force");
        }
        contacts += d.pairs.len();
    }
    // The double file really is exact where single rounds (not two single files).
    assert!(moving > 0 && contacts > 0, "moving {moving}, contacts {contacts}");
}
