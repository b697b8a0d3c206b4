//! Classical rigid-body results for a sphere on a plane (e.g. Goldstein; any mechanics text):
//!
//! - a sphere launched sliding at v₀ with no spin, under Coulomb friction μ_s, decelerates at
//!   μ_s g while its spin grows at (5/2) μ_s g/R; it starts rolling when v = R ω, at
//!   t = 2v₀/(7 μ_s g), with v = (5/7) v₀ (angular momentum about the contact point is
//!   conserved);
//! - a sphere rolling without slip against a rolling-friction torque μ_r |F_n| (μ_r a length)
//!   decelerates at (5/7) μ_r g/R: m a = F, I α = μ_r m g − F R with a = R α.

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

/// A unit sphere resting on the plane z = 0 at its static Hertz overlap, moving at `v` with
/// spin `w`.
fn on_floor(model: &ContactModel, v: Vec3, w: Vec3, dt: f64) -> Simulation {
    let e = model.effective_modulus(0, 0);
    // m g = (4/3) E* √R δ^{3/2}.
    let delta = (1.0 / (4.0 / 3.0 * e * 0.5f64.sqrt())).powf(2.0 / 3.0);
    let mut s = sphere(1, Vec3::new(0.0, 0.0, 0.5 - delta), v);
    s.spin = w;
    Simulation::new(
        vec![s],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        model.clone(),
        params(dt, Vec3::new(0.0, 0.0, -1.0)),
        None,
    )
    .unwrap()
}

#[test]
fn sliding_sphere_starts_rolling_at_five_sevenths() {
    let mu = 0.3;
    let model = model_with(interaction(mu, 0.0, 0.1, 0.3), ContactOptions::default());
    let v0 = 1.0;
    let dt = 1e-4;
    let mut sim = on_floor(&model, Vec3::new(v0, 0.0, 0.0), Vec3::ZERO, dt);
    let expected_t = 2.0 * v0 / (7.0 * mu);
    let mut onset = None;
    while sim.time() < 2.0 * expected_t {
        sim.step();
        let p = sim.particles();
        let slip = p.velocity[0].x - 0.5 * p.spin[0].y;
        if onset.is_none() && slip < 1e-3 * v0 {
            onset = Some((sim.time(), p.velocity[0].x));
        }
    }
    let (t, v) = onset.expect("the sphere never started rolling");
    let v_later = sim.particles().velocity[0].x;
    eprintln!(
        "rolling onset at t = {t:.5} (expected {expected_t:.5}), v = {v:.5}, later {v_later:.5} (expected {:.5})",
        5.0 / 7.0 * v0
    );
    assert!(
        (t / expected_t - 1.0).abs() < 0.01,
        "onset t = {t}, expected {expected_t}"
    );
    assert!((v / (5.0 / 7.0 * v0) - 1.0).abs() < 0.01, "v = {v}");
    assert!((v_later / (5.0 / 7.0 * v0) - 1.0).abs() < 0.01, "v later = {v_later}");
}

#[test]
fn rolling_friction_decelerates_at_five_sevenths_mu_r_g_over_r() {
    let mu_r = 0.001;
    let model = model_with(interaction(0.3, mu_r, 0.1, 0.3), ContactOptions::default());
    let v0 = 1.0;
    let dt = 1e-4;
    let mut sim = on_floor(&model, Vec3::new(v0, 0.0, 0.0), Vec3::new(0.0, v0 / 0.5, 0.0), dt);
    // Let the tangential spring take up its small stick displacement, then fit v(t).
    sim.run_until(1.0);
    let (mut st, mut sv, mut stt, mut stv, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    while sim.time() < 21.0 {
        for _ in 0..100 {
            sim.step();
        }
        let (t, v) = (sim.time(), sim.particles().velocity[0].x);
        st += t;
        sv += v;
        stt += t * t;
        stv += t * v;
        n += 1.0;
    }
    let slope = (n * stv - st * sv) / (n * stt - st * st);
    let expected = -5.0 / 7.0 * mu_r * 1.0 / 0.5;
    eprintln!("rolling deceleration {:.6e}, expected {:.6e}", -slope, -expected);
    assert!(
        (slope / expected - 1.0).abs() < 0.02,
        "slope {slope}, expected {expected}"
    );
}
