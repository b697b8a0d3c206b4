//! Periodic boundaries (`grainfield_dem::periodic`): a pair across a seam feels what the same
//! pair feels in the middle of the box; a contact that drifts across a seam keeps its
//! tangential history (its identity); checkpoints carry the box; a box too small for the
//! neighbour cutoff is refused, naming the axis.
//!
//! Tolerances: the periodic and the reference runs differ only in where the centres sit
//! (shifted by whole box lengths, or by a translation), which changes the branch vector
//! d = r_j − r_i by the rounding of the coordinates, |Δd| ≲ 4 ulp(10) ≈ 7e-15. The force law
//! is smooth in d at the overlaps used here (δ_n ≈ 0.01–0.02, so the relative change of
//! the Hertz force is about 1.5 |Δd|/δ_n ≈ 1e-12 per step) and the runs are a few hundred
//! steps of a single contact, not chaotic; 1e-9 relative to the largest force leaves three
//! orders of margin and still catches any lost history (a reset δ_t changes the tangential
//! force by order one) or a wrong image (changes everything).

mod common;

use common::*;
use grainfield_core::{Frame, Vec3};
use grainfield_dem::prelude::*;

fn spun(id: u64, x: Vec3, v: Vec3, w: Vec3) -> ParticleSpec {
    ParticleSpec {
        spin: w,
        ..sphere(id, x, v)
    }
}

fn periodic_params(lo: Vec3, hi: Vec3, axes: [bool; 3]) -> SimulationParams {
    let mut p = params(1e-4, Vec3::ZERO);
    p.periodic = Some(PeriodicBox::new(lo, hi, axes));
    p
}

/// The recorded pair of a two-sphere frame, oriented from the first particle to the second
/// (the engine lists a pair in either order): force on the first, torques on the first and
/// the second, branch, contact point relative to the first centre.
fn pair_of(f: &Frame) -> [Vec3; 5] {
    assert_eq!(f.pairs.len(), 1, "expected one pair contact");
    let i = f.pairs.i[0] as usize;
    let (force, ti, tj, branch) = (
        f.pairs.force[0],
        f.pairs.torque_i.as_ref().unwrap()[0],
        f.pairs.torque_j.as_ref().unwrap()[0],
        f.branch(0),
    );
    let point = f.pairs.point.as_ref().unwrap()[0] - f.particles.position[i];
    if i == 0 {
        [force, ti, tj, branch, point]
    } else {
        [-force, tj, ti, -branch, point - branch]
    }
}

/// Checks a against b to 1e-9 × scale; returns the largest difference relative to scale.
fn close(a: &[Vec3; 5], b: &[Vec3; 5], scale: f64, what: &str) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 0..5 {
        let e = (a[k] - b[k]).length();
        assert!(
            e <= 1e-9 * scale,
            "{what}: quantity {k} differs by {e:e}: {} vs {}",
            a[k],
            b[k]
        );
        worst = worst.max(e / scale);
    }
    worst
}

/// Proves: a touching pair whose centres sit on either side of the corner seam (x and y),
/// sliding, spinning and loading for 200 steps, gets the same force, torques, branch vector
/// and contact point (relative to r_i) as the same pair translated to the middle of the box.
#[test]
fn pair_across_the_seam_feels_what_it_feels_in_the_middle() {
    let (lo, hi) = (Vec3::new(-2.0, 1.0, 0.0), Vec3::new(3.0, 5.0, 10.0));
    let b = PeriodicBox::new(lo, hi, [true, true, false]);
    // r_j − r_i = (0.55, 0.7, 0.4): |d| = 0.976, an overlap of 0.024, closing.
    let d = Vec3::new(0.55, 0.7, 0.4);
    let v = (Vec3::new(0.3, -0.2, 0.1), Vec3::new(-0.4, 0.25, -0.3));
    let w = (Vec3::new(1.0, 2.0, -0.5), Vec3::new(-1.5, 0.5, 2.0));
    let run = |xi: Vec3| {
        let xj = b.wrap(xi + d);
        let specs = vec![spun(1, b.wrap(xi), v.0, w.0), spun(2, xj, v.1, w.1)];
        let mut sim = Simulation::new(
            specs,
            vec![],
            paper_model(),
            periodic_params(lo, hi, [true, true, false]),
            None,
        )
        .unwrap();
        let mut out = Vec::new();
        for _ in 0..200 {
            sim.step_recorded();
            out.push(pair_of(&sim.frame()));
        }
        out
    };
    // i just inside the upper corner, j beyond it (wrapped to the lower corner).
    let seam = run(Vec3::new(2.8, 4.7, 5.0));
    let middle = run(Vec3::new(0.2, 2.6, 5.0));
    let scale = seam.iter().map(|q| q[0].length()).fold(0.0, f64::max);
    assert!(scale > 1.0, "the pair must be loaded ({scale})");
    // The tangential force is really there (history built up).
    let last = seam.last().unwrap();
    let n = last[3].normalize();
    let ft = last[0] - last[0].dot(n) * n;
    assert!(ft.length() > 1e-3 * scale, "tangential force {}", ft.length());
    let mut worst: f64 = 0.0;
    for (k, (a, b)) in seam.iter().zip(&middle).enumerate() {
        worst = worst.max(close(a, b, scale, &format!("step {k}")));
    }
    eprintln!("seam vs middle: largest difference {worst:.2e} of the largest force {scale:.3}");
}

/// Proves: two spheres colliding while they drift across the x seam at speed 10 (the
/// contact lives about 0.08 time units, the pair crosses the seam and the list is rebuilt
/// several times during it) follow the trajectory of the same pair without periodic axes,
/// step by step: the tangential history survives the wrap and the rebuilds.
#[test]
fn contact_drifting_across_the_seam_keeps_its_history() {
    let (lo, hi) = (Vec3::ZERO, Vec3::new(4.0, 4.0, 4.0));
    // Touching (overlap 0.008) and closing at 0.14; both cross x = 4 within 0.04.
    let x0 = Vec3::new(3.6, 2.0, 2.0);
    let specs = || {
        vec![
            spun(1, x0, Vec3::new(10.0, 0.2, 0.05), Vec3::new(0.0, 0.0, 1.0)),
            spun(
                2,
                x0 + Vec3::new(0.3, 0.1, 0.94),
                Vec3::new(10.0, -0.2, -0.05),
                Vec3::ZERO,
            ),
        ]
    };
    let mut a = Simulation::new(
        specs(),
        vec![],
        paper_model(),
        periodic_params(lo, hi, [true, false, false]),
        None,
    )
    .unwrap();
    let mut b = Simulation::new(specs(), vec![], paper_model(), params(1e-4, Vec3::ZERO), None).unwrap();
    let (mut wrapped, mut touching_after_wrap, mut max_ft) = (false, 0, 0.0f64);
    let (mut scale, mut worst) = (0.0f64, 0.0f64);
    for step in 0..2500 {
        a.step_recorded();
        b.step_recorded();
        let (fa, fb) = (a.frame(), b.frame());
        assert_eq!(fa.pairs.len(), fb.pairs.len(), "step {step}: contact in one run only");
        for k in 0..2 {
            let (pa, pb) = (fa.particles.position[k], fb.particles.position[k]);
            assert!(pa.x >= 0.0 && pa.x < 4.0, "step {step}: not wrapped: {pa}");
            let shift = ((pb.x - pa.x) / 4.0).round() * 4.0;
            wrapped |= shift != 0.0;
            assert!(
                (pa + Vec3::new(shift, 0.0, 0.0) - pb).length() < 1e-12,
                "step {step}: {pa} vs {pb}"
            );
            assert!(
                (fa.particles.velocity[k] - fb.particles.velocity[k]).length() < 1e-9,
                "step {step}"
            );
            assert!(
                (fa.particles.spin[k] - fb.particles.spin[k]).length() < 1e-9,
                "step {step}"
            );
        }
        if fa.pairs.len() == 1 {
            let (qa, qb) = (pair_of(&fa), pair_of(&fb));
            scale = scale.max(qb[0].length());
            let n = qb[3].normalize();
            max_ft = max_ft.max((qb[0] - qb[0].dot(n) * n).length());
            if wrapped {
                touching_after_wrap += 1;
            }
            worst = worst.max(close(&qa, &qb, scale.max(1.0), &format!("step {step}")));
        }
    }
    eprintln!(
        "drift across the seam: largest difference {worst:.2e} of the largest force {scale:.3}; {touching_after_wrap} contact steps after the first wrap, tangential force up to {max_ft:.3}, {} rebuilds",
        a.counters().rebuilds
    );
    assert!(wrapped, "the pair never crossed the seam");
    assert!(
        touching_after_wrap > 50,
        "{touching_after_wrap} contact steps after the wrap"
    );
    assert!(max_ft > 0.01, "no tangential force to keep ({max_ft})");
    assert!(a.counters().rebuilds > 10, "{} rebuilds", a.counters().rebuilds);
}

/// Proves: a checkpoint carries the periodic box: a periodic run restarted from it continues
/// bit for bit, and restoring it with another box (or none) is refused with both named.
#[test]
fn checkpoint_round_trips_the_box() {
    let (lo, hi) = (Vec3::ZERO, Vec3::new(4.0, 4.0, 4.0));
    let p = periodic_params(lo, hi, [true, true, false]);
    let specs = vec![
        spun(1, Vec3::new(3.8, 3.8, 2.0), Vec3::new(3.0, 2.0, 0.0), Vec3::Z),
        spun(2, Vec3::new(0.5, 0.45, 2.1), Vec3::ZERO, Vec3::ZERO),
    ];
    let mut a = Simulation::new(specs, vec![], paper_model(), p, None).unwrap();
    for _ in 0..300 {
        a.step();
    }
    let bytes = a.checkpoint_bytes();
    let mut b = Simulation::restore(&bytes, vec![], paper_model(), p, None).unwrap();
    assert_eq!(b.checkpoint_bytes(), bytes);
    for _ in 0..300 {
        a.step();
        b.step();
    }
    assert!(a.checkpoint_bytes() == b.checkpoint_bytes());
    let e = Simulation::restore(&bytes, vec![], paper_model(), params(1e-4, Vec3::ZERO), None)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "checkpoint: written with periodic x, y in the box [0, 0, 0] to [4, 4, 4]; the config has no periodic axis"
    );
    let other = periodic_params(lo, Vec3::new(5.0, 4.0, 4.0), [true, true, false]);
    assert!(Simulation::restore(&bytes, vec![], paper_model(), other, None).is_err());
}

/// Proves: a periodic length below 2 (2 R_max + skin) is refused, naming the axis; a sink
/// with a periodic z is refused.
#[test]
fn too_small_a_box_is_refused_naming_the_axis() {
    let specs = vec![sphere(1, Vec3::new(0.5, 0.5, 0.5), Vec3::ZERO)];
    let p = periodic_params(Vec3::ZERO, Vec3::new(10.0, 2.3, 10.0), [true, true, false]);
    let e = Simulation::new(specs.clone(), vec![], paper_model(), p, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("periodic box, axis y: the periodic length 2.3 is below 2.4 = 2 (2 R_max + skin)"),
        "{e}"
    );
    let p = periodic_params(Vec3::ZERO, Vec3::new(10.0, 10.0, 10.0), [false, false, true]);
    let e = Simulation::new(specs, vec![], paper_model(), p, Some(Sink { z: -1.0 }))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("periodic box, axis z: a sink"), "{e}");
}
