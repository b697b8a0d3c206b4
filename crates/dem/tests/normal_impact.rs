//! Normal impact of two spheres and of a sphere on a wall with the paper's Hertz law and
//! damping (docs/method.md §10): since the damping is a fixed fraction c_n of the critical damping of
//! the local Hertz stiffness, the coefficient of restitution does not depend on the impact
//! speed: e_n = 0.725 for c_n = 0.1 with the normal force clamped at ≥ 0, 0.707 without the
//! clamp. The contact time at impact speed 1 is about 0.050 (Hertz: 2.868 (m*²/(R* E*² v))^{1/5}
//! = 0.048 undamped, lengthened by the damping) and the largest overlap of the pair about
//! 0.014 (Hertz: (15 m* v²/(16 E* √R*))^{2/5} = 0.0142 undamped).

mod common;

use common::*;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

struct Impact {
    restitution: f64,
    contact_time: f64,
    max_overlap: f64,
}

/// Two unit spheres approaching head-on at relative speed `v`, no gravity, no friction.
fn pair_impact(v: f64, clamp: bool) -> Impact {
    let options = ContactOptions {
        clamp_normal: clamp,
        ..Default::default()
    };
    let model = model_with(interaction(0.0, 0.0, 0.1, 0.0), options);
    let gap = 1e-3;
    let a = sphere(1, Vec3::new(-0.5 - gap, 0.0, 0.0), Vec3::new(0.5 * v, 0.0, 0.0));
    let b = sphere(2, Vec3::new(0.5 + gap, 0.0, 0.0), Vec3::new(-0.5 * v, 0.0, 0.0));
    let dt = 1e-5;
    let mut sim = Simulation::new(vec![a, b], vec![], model, params(dt, Vec3::ZERO), None).unwrap();
    run_impact(&mut sim, dt, v, |s| {
        let p = s.particles();
        let (x1, x2) = (p.position[0], p.position[1]);
        let rel = if p.id[0] == 1 {
            p.velocity[1] - p.velocity[0]
        } else {
            p.velocity[0] - p.velocity[1]
        };
        (1.0 - (x2 - x1).length(), rel.x)
    })
}

/// A unit sphere falling on a plane at speed `v`, no gravity, no friction.
fn wall_impact(v: f64, clamp: bool) -> Impact {
    let options = ContactOptions {
        clamp_normal: clamp,
        ..Default::default()
    };
    let model = model_with(interaction(0.0, 0.0, 0.1, 0.0), options);
    let a = sphere(1, Vec3::new(0.0, 0.0, 0.5 + 1e-3), Vec3::new(0.0, 0.0, -v));
    let dt = 1e-5;
    let mut sim = Simulation::new(
        vec![a],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        model,
        params(dt, Vec3::ZERO),
        None,
    )
    .unwrap();
    run_impact(&mut sim, dt, v, |s| {
        let p = s.particles();
        (0.5 - p.position[0].z, p.velocity[0].z)
    })
}

/// Steps until the bodies separate; `state` gives (overlap, separation speed).
fn run_impact(sim: &mut Simulation, dt: f64, v: f64, state: impl Fn(&Simulation) -> (f64, f64)) -> Impact {
    let mut steps_in_contact = 0u64;
    let mut max_overlap: f64 = 0.0;
    let mut touched = false;
    for _ in 0..2_000_000 {
        sim.step();
        let (overlap, _) = state(sim);
        if overlap > 0.0 {
            touched = true;
            steps_in_contact += 1;
            max_overlap = max_overlap.max(overlap);
        } else if touched {
            break;
        }
    }
    assert!(touched, "no contact happened");
    let (_, speed) = state(sim);
    Impact {
        restitution: speed / v,
        contact_time: steps_in_contact as f64 * dt,
        max_overlap,
    }
}

#[test]
fn restitution_is_0_725_clamped_at_every_speed() {
    for v in [0.1, 1.0, 3.0] {
        let p = pair_impact(v, true);
        let w = wall_impact(v, true);
        eprintln!("v = {v}: pair e = {:.5}, wall e = {:.5}", p.restitution, w.restitution);
        assert!(
            (p.restitution - 0.725).abs() < 0.003,
            "pair, v = {v}: e = {}",
            p.restitution
        );
        assert!(
            (w.restitution - 0.725).abs() < 0.003,
            "wall, v = {v}: e = {}",
            w.restitution
        );
    }
}

#[test]
fn restitution_is_0_707_unclamped() {
    for v in [0.1, 1.0, 3.0] {
        let p = pair_impact(v, false);
        let w = wall_impact(v, false);
        eprintln!(
            "v = {v}: pair e = {:.5}, wall e = {:.5} (unclamped)",
            p.restitution, w.restitution
        );
        assert!(
            (p.restitution - 0.707).abs() < 0.003,
            "pair, v = {v}: e = {}",
            p.restitution
        );
        assert!(
            (w.restitution - 0.707).abs() < 0.003,
            "wall, v = {v}: e = {}",
            w.restitution
        );
    }
}

#[test]
fn contact_time_and_overlap_at_speed_1() {
    let p = pair_impact(1.0, true);
    eprintln!(
        "pair at v = 1: contact time {:.5}, max overlap {:.5}",
        p.contact_time, p.max_overlap
    );
    assert!(
        (p.contact_time - 0.050).abs() < 0.0025,
        "contact time {}",
        p.contact_time
    );
    assert!((p.max_overlap - 0.014).abs() < 0.0007, "max overlap {}", p.max_overlap);
}
