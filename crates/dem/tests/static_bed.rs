//! A bed settled on the floor of a laterally periodic box is in static equilibrium: the floor
//! carries exactly its weight (the requirement: "the floor force equals the weight to 1e-6
//! once settled").
//!
//! Claim: summing Newton's law over the particles, the pair forces cancel (the engine adds
//! f_ij to i and −f_ij to j, so exactly), and the box is periodic in x and y with no side
//! walls, so F_floor − W = Σ m_i a_i,z = dP_z/dt. Once settled that residual is the bed's
//! leftover vibration: a mode of velocity amplitude v at angular frequency ω contributes
//! about M ω v to dP_z/dt, i.e. a relative error ω v / g. The stiffest modes are the contact
//! oscillations, ω ≲ π/t_c ≈ 60 (t_c ≈ 0.05, docs/method.md §10 at these moduli); for 1e-6 the
//! bed's rms speed must then be below 1e-6/60 ≈ 1.7e-8, a kinetic energy per unit mass
//! below ½(1.7e-8)² ≈ 1.4e-16 (rotation does not enter Σ m a_z). The test settles for 80
//! time units (about 1600 contact times; c_n = 0.1 and c_t = 0.3 damp every contact mode)
//! and checks that bound on the translational kinetic energy before it checks the force, so
//! a failure says which of the two it is.
//!
//! The paper's coefficients are used (μ_s 0.6 between particles, 0.3 on the floor, μ_r =
//! 0.001, c_n 0.1, c_t 0.3), polydisperse radii 0.45–0.5 so that the bed is disordered, and
//! the test checks that contacts across the periodic seams carry load (otherwise the bed
//! would not be testing the periodic boundaries at all).

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

#[test]
fn settled_bed_in_a_periodic_box_floor_force_equals_weight() {
    let w = 6.0;
    let floor = plane(Vec3::ZERO, Vec3::Z);
    let region = InsertionRegion::Box {
        lo: Vec3::ZERO,
        hi: Vec3::new(w, w, 12.0),
    };
    let specs = Insertion::new(
        region,
        150,
        RadiusDistribution::Uniform { min: 0.45, max: 0.5 },
        6.0 / std::f64::consts::PI,
        5,
    )
    .generate(&[])
    .unwrap();
    let mass: f64 = specs.iter().map(|s| s.mass).sum();
    let weight = mass; // g = 1
    let mut p = params(1e-3, Vec3::new(0.0, 0.0, -1.0));
    p.periodic = Some(PeriodicBox::new(Vec3::ZERO, Vec3::new(w, w, 0.0), [true, true, false]));
    let mut sim = Simulation::new(specs, vec![floor], paper_model(), p, None).unwrap();
    sim.run_until(80.0);
    sim.step_recorded();
    let f = sim.frame();
    assert_eq!(f.sim_box.unwrap().periodic, [true, true, false]);
    let floor_force: f64 = f.walls.force.iter().map(|f| f.z).sum();
    // Pair contacts across a seam: the raw centre distance is more than half the box.
    let seam = (0..f.pairs.len())
        .filter(|&k| {
            let raw = f.particles.position[f.pairs.j[k] as usize] - f.particles.position[f.pairs.i[k] as usize];
            raw.x.abs() > 0.5 * w || raw.y.abs() > 0.5 * w
        })
        .count();
    let seam_load: f64 = (0..f.pairs.len())
        .filter(|&k| {
            let raw = f.particles.position[f.pairs.j[k] as usize] - f.particles.position[f.pairs.i[k] as usize];
            raw.x.abs() > 0.5 * w || raw.y.abs() > 0.5 * w
        })
        .map(|k| f.pairs.force[k].length())
        .sum();
    let e = sim.energies();
    let kinetic = e.translational;
    eprintln!(
        "floor force {floor_force:.12}, weight {weight:.12}, relative error {:.3e}; translational kinetic energy per mass {:.3e} (rotational {:.3e}); {} pair contacts, {seam} across a seam (|f| sum {seam_load:.3}), {} on the floor",
        floor_force / weight - 1.0,
        kinetic / mass,
        e.rotational / mass,
        f.pairs.len(),
        f.walls.len()
    );
    assert!(seam >= 10 && seam_load > 1.0, "{seam} contacts across the seams");
    assert!(
        kinetic / mass < 1.4e-16,
        "not settled: kinetic energy per mass {}",
        kinetic / mass
    );
    assert!(
        (floor_force / weight - 1.0).abs() < 1e-6,
        "floor {floor_force}, weight {weight}"
    );
}
