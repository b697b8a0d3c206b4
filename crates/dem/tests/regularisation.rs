//! Two guards of docs/method.md §10:
//!
//! - the rolling-friction torque −μ_r |F_n| ω̂ is regularised near rest so that it never
//!   reverses the spin within a step: a slowly spinning sphere on a plane with a large μ_r
//!   spins down monotonically to rest instead of chattering around ω = 0;
//! - the time step is checked against 0.2 of the Rayleigh time and 1/20 of the Hertz contact
//!   time: the paper's Δt = 0.001 passes, Δt = 0.01 is reported.

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::integrate::timestep::TimestepWarning;
use grainfield_dem::prelude::*;

#[test]
fn rolling_torque_never_reverses_the_spin() {
    let model = model_with(interaction(0.3, 0.1, 0.1, 0.3), ContactOptions::default());
    let e = model.effective_modulus(0, 0);
    let delta = (1.0 / (4.0 / 3.0 * e * 0.5f64.sqrt())).powf(2.0 / 3.0);
    let mut s = sphere(1, Vec3::new(0.0, 0.0, 0.5 - delta), Vec3::ZERO);
    // Spin about the contact normal: no tangential slip, only the rolling torque acts. One
    // unregularised step would change ω by μ_r m g Δt / I = 1e-3, ten times ω itself.
    s.spin = Vec3::new(0.0, 0.0, 1e-4);
    let mut sim = Simulation::new(
        vec![s],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        model,
        params(1e-3, Vec3::new(0.0, 0.0, -1.0)),
        None,
    )
    .unwrap();
    let mut last = 1e-4;
    for _ in 0..2000 {
        sim.step();
        let w = sim.particles().spin[0].z;
        assert!(w >= 0.0, "the spin reversed: {w}");
        assert!(w <= last * (1.0 + 1e-12), "the spin grew: {w} after {last}");
        last = w;
    }
    assert!(last < 1e-9, "the spin did not die out: {last}");
}

#[test]
fn timestep_warnings() {
    let one = vec![sphere(1, Vec3::ZERO, Vec3::ZERO)];
    let sim = Simulation::new(one.clone(), vec![], paper_model(), params(1e-3, Vec3::ZERO), None).unwrap();
    assert!(sim.timestep_warnings(1.0).is_empty());
    let sim = Simulation::new(one, vec![], paper_model(), params(1e-2, Vec3::ZERO), None).unwrap();
    let w = sim.timestep_warnings(1.0);
    assert!(matches!(w[0], TimestepWarning::Rayleigh { .. }), "{w:?}");
    assert!(matches!(w[1], TimestepWarning::ContactTime { .. }), "{w:?}");
    assert!(w[1].to_string().contains("steps per collision"), "{}", w[1]);
}
