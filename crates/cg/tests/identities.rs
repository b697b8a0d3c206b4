//! Exact identities and published numbers of the averaging engine (docs/method.md §12, cases 2, 3,
//! 5, 6, 7, 10, 12, 13, 14), plus hand-checked single-particle and single-contact cases and
//! the serial/parallel parity. S_B kernel L = 4, σ = 1 and d = m = 1 unless stated.

// Index loops mirror the component formulas of docs/method.md (T_ab, particle i) in these tests.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::probe::{CylindricalMode, ProbeSet};
use grainfield_cg::Fluctuation;
use grainfield_core::math::{basis_from_axis, outer, rotate_tensor, rotate_vector};
use grainfield_core::{Frame, PairContacts, Vec3};

fn tensor(table: &grainfield_cg::FieldTable, row: usize, name: &str) -> [[f64; 3]; 3] {
    let c = ["x", "y", "z"];
    let mut t = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            t[a][b] = table.get(row, &format!("{name}_{}{}", c[a], c[b]));
        }
    }
    t
}

fn vector(table: &grainfield_cg::FieldTable, row: usize, name: &str) -> Vec3 {
    Vec3::new(
        table.get(row, &format!("{name}_x")),
        table.get(row, &format!("{name}_y")),
        table.get(row, &format!("{name}_z")),
    )
}

fn max_abs_diff(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    (0..9)
        .map(|k| (a[k / 3][k % 3] - b[k / 3][k % 3]).abs())
        .fold(0.0, f64::max)
}

fn two_sphere_contact(force_on_i: Vec3) -> Frame {
    let mut f = frame(particles_at(&[Vec3::ZERO, Vec3::X]));
    f.pairs = PairContacts {
        i: vec![0],
        j: vec![1],
        force: vec![force_on_i],
        torque_i: Some(vec![Vec3::new(0.0, 0.0, 0.3)]),
        torque_j: Some(vec![Vec3::new(0.0, 0.1, 0.2)]),
        ..Default::default()
    };
    f
}

/// docs/method.md §1 and §12 case 10: spheres at (0,0,0) and (1,0,0) pushing apart with force 1 give
/// T_xx(0.5, 0, 0) = −0.0113753655 and T_xx(0.5, 1, 0) = −0.0106432399 (S_B L = 4, σ = 1).
/// The reference values have 9–10 significant digits; 16-point Gauss–Legendre is good to 5e-11
/// relative to φ(0), so 1e-10 absolute is the right tolerance.
#[test]
fn pair_contact_stress_reference_values() {
    let f = two_sphere_contact(-Vec3::X);
    let t = average(
        vec![f],
        points(&[[0.5, 0.0, 0.0], [0.5, 1.0, 0.0]]),
        &[Field::TC],
        0.0,
        TimeKernel::None,
    );
    assert!(
        (t.get(0, "T_c_xx") + 0.0113753655).abs() < 1e-10,
        "{}",
        t.get(0, "T_c_xx")
    );
    assert!(
        (t.get(1, "T_c_xx") + 0.0106432399).abs() < 1e-10,
        "{}",
        t.get(1, "T_c_xx")
    );
    // Only the xx component: d and f are both along x.
    assert_eq!(t.get(0, "T_c_xy"), 0.0);
}

/// Single contact by hand: T_c = ψ d⊗f, M_c = ½ψ d⊗(m_ij − m_ji), M′ = ½(m_ij + m_ji)(h_i + h_j),
/// with ψ from a 2000-point composite Simpson rule on the segment (error ~1e-16 for this
/// smooth integrand), at an off-axis probe.
#[test]
fn single_contact_by_hand() {
    let force = Vec3::new(-1.0, 0.25, 0.1);
    let f = two_sphere_contact(force);
    let probe = Vec3::new(0.3, 0.7, -0.4);
    let k = sb();
    let n = 2000;
    let simpson: f64 = (0..=n)
        .map(|s| {
            let rho = s as f64 / n as f64;
            let w = if s == 0 || s == n {
                1.0
            } else if s % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * k.value(Vec3::X * rho - probe)
        })
        .sum::<f64>()
        / (3.0 * n as f64);
    let t = average(
        vec![f.clone()],
        points(&[probe.to_array()]),
        &[Field::TC, Field::MC, Field::Mp],
        0.0,
        TimeKernel::None,
    );
    let expect_t = outer(Vec3::X * simpson, force);
    assert!(max_abs_diff(&tensor(&t, 0, "T_c"), &expect_t) < 1e-13);
    let (mi, mj) = (
        f.pairs.torque_i.as_ref().unwrap()[0],
        f.pairs.torque_j.as_ref().unwrap()[0],
    );
    let expect_m = outer(Vec3::X * (0.5 * simpson), mi - mj);
    assert!(max_abs_diff(&tensor(&t, 0, "M_c"), &expect_m) < 1e-13);
    let h = k.value(-probe) + k.value(Vec3::X - probe);
    let mp = vector(&t, 0, "Mp");
    assert!((mp - 0.5 * h * (mi + mj)).length() < 1e-15);
}

/// Single particle by hand: ρ = m φ(|r_i − r|), u = v_i, ω = ω_i, ι = I/m, K′ = 0, T_kin = 0,
/// M_kin = 0 (v′ = 0), and E = K = ½(v² + ι ω²). φ is written out here from docs/method.md §4 with
/// c(1) = 9.1966608411 (10 digits, so 1e-10 relative).
#[test]
fn single_particle_by_hand() {
    let mut p = particles_at(&[Vec3::new(0.3, -0.2, 0.1)]);
    p.velocity[0] = Vec3::new(0.5, -1.0, 2.0);
    p.spin[0] = Vec3::new(3.0, 0.0, -1.0);
    let fields = [
        Field::Rho,
        Field::U,
        Field::Omega,
        Field::Iota,
        Field::Kf,
        Field::K,
        Field::E,
        Field::TKin,
        Field::MKin,
    ];
    let t = average(
        vec![frame(p.clone())],
        points(&[[0.0, 0.0, 0.0]]),
        &fields,
        0.0,
        TimeKernel::None,
    );
    let r = Vec3::new(0.3, -0.2, 0.1).length();
    let l = 4.0;
    let phi = 9.1966608411 / (4.0 * std::f64::consts::PI * l * (l * l - r * r))
        * (-0.5 * ((l + r) / (l - r)).ln().powi(2)).exp();
    assert!((t.get(0, "rho") / phi - 1.0).abs() < 1e-10);
    assert!((vector(&t, 0, "u") - p.velocity[0]).length() < 1e-15);
    assert!((vector(&t, 0, "omega") - p.spin[0]).length() < 1e-15);
    assert!((t.get(0, "iota") - 0.1).abs() < 1e-15);
    assert!(t.get(0, "Kf").abs() < 1e-15);
    let k = 0.5 * (p.velocity[0].length_squared() + 0.1 * p.spin[0].length_squared());
    assert!((t.get(0, "K") - k).abs() < 1e-14 && (t.get(0, "E") - k).abs() < 1e-14);
    assert!(max_abs_diff(&tensor(&t, 0, "T_kin"), &[[0.0; 3]; 3]) < 1e-15);
    assert!(max_abs_diff(&tensor(&t, 0, "M_kin"), &[[0.0; 3]; 3]) < 1e-15);
}

/// A random gas frame with contacts between near neighbours (forces and torques random).
fn random_frame(seed: u64, n: usize, box_len: f64) -> Frame {
    let mut rng = Rng::new(seed);
    let pts: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * box_len)
        .collect();
    let mut p = particles_at(&pts);
    for i in 0..n {
        p.velocity[i] = rng.normal_vec(1.0);
        p.spin[i] = rng.normal_vec(2.0);
    }
    let pairs = random_pairs(&mut rng, &pts);
    let mut f = frame(p);
    f.pairs = pairs;
    f
}

/// §12 case 2: ∫ρ d³r = Σ m_i. The grid probe with n = 1 on every axis averages ρ over the box
/// (footprint quadrature, nested Gauss–Legendre), so ρ̄ · V = Σ m when every kernel support lies
/// inside the box; a fine point grid (a = 0.25) gives it to the lattice-sum error 3e-7 of
/// §12 case 1.
#[test]
fn mass_is_conserved_by_the_average() {
    let f = random_frame(7, 60, 4.0);
    let total: f64 = f.particles.mass.iter().sum();
    // Box [−5, 9]³ contains every support (particles in [0, 4]³, L = 4).
    let avg = ProbeSet::grid([-5.0; 3], [9.0; 3], [1, 1, 1]).unwrap();
    let t = average(vec![f.clone()], avg, &[Field::Rho], 0.0, TimeKernel::None);
    let integral = t.get(0, "rho") * 14f64.powi(3);
    assert!(
        (integral / total - 1.0).abs() < 1e-6,
        "box average: {integral} vs {total}"
    );
    let a = 0.25;
    let grid = ProbeSet::grid([-5.0; 3], [9.0; 3], [56; 3]).unwrap();
    let t = average(vec![f], grid, &[Field::Rho], 0.0, TimeKernel::None);
    let sum: f64 = t.values("rho").unwrap().iter().sum::<f64>() * a * a * a;
    assert!((sum / total - 1.0).abs() < 1e-6, "grid sum: {sum} vs {total}");
}

/// §12 case 2, pointwise, with exact derivatives: ∂_tρ + ∇·(ρu) = 0 at 1e-12. ∇·(ρu) is the
/// engine's `res_mass` of one frame with time kernel `none` (the ∂_t term left out), computed
/// from the kernel's analytic gradient; it must equal −Σ m v_i·∇φ(r_i − r) (brute force) and
/// cancel ∂_tρ of the engine's own ρ along the motion r_i + v_i s. ∂_tρ is the eighth-order
/// central difference (3ρ₋₄ − 32ρ₋₃ + 168ρ₋₂ − 672ρ₋₁ + 672ρ₁ − …)/(840δ) with δ = 6e-4: its
/// truncation error is below its round-off, ≈ 2·1e-16 ρ/δ ≈ 3e-13 ρ (measured gaps 3e-14 to
/// 3e-13), under the tolerance of 1e-12 ρ; ∇·(ρu) against the brute force at 1e-12 of 10 φ(0).
/// (The frame-weighted ∂_t of a time
/// kernel converges only algebraically here, 2.2e-3 at Δs = 0.25 and 2.4e-5 at 0.0625 relative
/// to ρ: the S_B kernel is C^∞ but steep near its support edge; case 9 measures that.)
#[test]
fn mass_balance_holds_pointwise() {
    let f = random_frame(11, 80, 5.0);
    let delta = 6e-4;
    let probes: Vec<[f64; 3]> = (0..10)
        .map(|k| [1.0 + 0.3 * k as f64, 2.5, 2.0 + 0.1 * k as f64])
        .collect();
    let rho_at = |s: f64| {
        let mut g = f.clone();
        for i in 0..g.particles.len() {
            g.particles.position[i] += s * delta * g.particles.velocity[i];
        }
        average(vec![g], points(&probes), &[Field::Rho], 0.0, TimeKernel::None)
    };
    let stencil = [
        (-4.0, 3.0),
        (-3.0, -32.0),
        (-2.0, 168.0),
        (-1.0, -672.0),
        (1.0, 672.0),
        (2.0, -168.0),
        (3.0, 32.0),
        (4.0, -3.0),
    ];
    let shifted: Vec<(f64, grainfield_cg::FieldTable)> = stencil.iter().map(|&(s, c)| (c, rho_at(s))).collect();
    let single = average(
        vec![f.clone()],
        points(&probes),
        &[Field::ResMass],
        0.0,
        TimeKernel::None,
    );
    let k = sb();
    let scale = k.value_r2(0.0) * 10.0;
    for (row, p) in probes.iter().enumerate() {
        let p = Vec3::from_array(*p);
        let drho_dt: f64 = shifted.iter().map(|(c, t)| c * t.get(row, "rho")).sum::<f64>() / (840.0 * delta);
        let div = single.get(row, "res_mass");
        let brute: f64 = (0..f.particles.len())
            .map(|i| -f.particles.mass[i] * f.particles.velocity[i].dot(k.gradient(f.particles.position[i] - p)))
            .sum();
        assert!(
            (div - brute).abs() < 1e-12 * scale,
            "probe {row}: ∇·(ρu) {div} vs {brute}"
        );
        let rho = rho_at(0.0).get(row, "rho");
        assert!(
            (drho_dt + div).abs() < 1e-12 * rho,
            "probe {row}: {drho_dt} + {div} (rho {rho})"
        );
    }
}

/// docs/method.md §12 case 3: lattices. The bounds there come from a direct lattice sum of the
/// §4 kernel (c(1) = 9.1966608411, 11³ sites, independent of this code): simple cubic of spacing
/// 1, 1.0026149018 at a site and 0.9941928686 at the cube centre; FCC of nearest-neighbour
/// distance 1, 1.0011342606 at the tetrahedral hole (a/4)(1,1,1) and 0.9978959159 at the
/// octahedral hole (a/2)(1,1,1). This test asserts those values (1e-9) and that every probe of
/// a dense sampling of the cell lies between the extremes.
#[test]
fn lattice_densities_match_direct_lattice_sums() {
    let a = 2f64.sqrt();
    // (points, number density, probe origin (a site deep inside), cell edge, [(offset, value)], range)
    let cases = [
        (
            simple_cubic(16, 1.0),
            1.0,
            Vec3::splat(7.0),
            1.0,
            vec![(Vec3::ZERO, 1.0026149017603994), (Vec3::splat(0.5), 0.9941928685776227)],
            (0.9941928685776227, 1.0026149017603994),
        ),
        (
            fcc(9),
            4.0 / a.powi(3),
            Vec3::splat(4.0 * a),
            a,
            vec![
                (Vec3::splat(a / 4.0), 1.0011342605589062),
                (Vec3::splat(a / 2.0), 0.9978959158529338),
            ],
            (0.9978959158529338, 1.0011342605589062),
        ),
    ];
    for (pts, n_density, origin, cell, special, (lo, hi)) in cases {
        let f = frame(particles_at(&pts));
        let probes: Vec<[f64; 3]> = special.iter().map(|(o, _)| (origin + *o).to_array()).collect();
        let t = average(vec![f.clone()], points(&probes), &[Field::Rho], 0.0, TimeKernel::None);
        for (row, (_, value)) in special.iter().enumerate() {
            let got = t.get(row, "rho") / n_density;
            assert!((got - value).abs() < 1e-9, "{got} vs {value}");
        }
        let m = 6;
        let probes: Vec<[f64; 3]> = (0..m * m * m)
            .map(|k| {
                (origin + Vec3::new((k % m) as f64, ((k / m) % m) as f64, (k / (m * m)) as f64) * (cell / m as f64))
                    .to_array()
            })
            .collect();
        let t = average(vec![f], points(&probes), &[Field::Rho], 0.0, TimeKernel::None);
        for v in t.values("rho").unwrap() {
            let v = v / n_density;
            assert!(v >= lo - 1e-9 && v <= hi + 1e-9, "{v} outside [{lo}, {hi}]");
        }
    }
}

/// §12 case 5: adding V to every velocity shifts u by V and leaves T and M unchanged (1e-12);
/// a pure translation has T_kin = 0.
#[test]
fn galilean_invariance() {
    let f = random_frame(3, 60, 4.0);
    let probes = points(&[[2.0, 2.0, 2.0], [1.0, 3.0, 2.5], [0.0, 0.0, 0.0]]);
    let fields = [Field::U, Field::T, Field::M, Field::TKin];
    let a = average(vec![f.clone()], probes.clone(), &fields, 0.0, TimeKernel::None);
    let v = Vec3::new(3.0, -2.0, 0.5);
    let mut g = f.clone();
    g.particles.velocity.iter_mut().for_each(|x| *x += v);
    let b = average(vec![g], probes.clone(), &fields, 0.0, TimeKernel::None);
    for row in 0..3 {
        assert!((vector(&b, row, "u") - vector(&a, row, "u") - v).length() < 1e-12);
        let scale = 1.0 + max_abs_diff(&tensor(&a, row, "T"), &[[0.0; 3]; 3]);
        assert!(max_abs_diff(&tensor(&a, row, "T"), &tensor(&b, row, "T")) < 1e-12 * scale);
        assert!(max_abs_diff(&tensor(&a, row, "M"), &tensor(&b, row, "M")) < 1e-12 * scale);
    }
    let mut h = f;
    h.particles.velocity.iter_mut().for_each(|x| *x = v);
    let c = average(vec![h], probes, &fields, 0.0, TimeKernel::None);
    for row in 0..3 {
        assert!(max_abs_diff(&tensor(&c, row, "T_kin"), &[[0.0; 3]; 3]) < 1e-13);
    }
}

/// §12 case 6: rigid rotation v_i = Ω × r_i, ω_i = Ω. The spin field is Ω exactly; on an FCC
/// lattice u ≈ Ω × r (exactly Ω × r̄, r̄ the kernel-weighted centroid) and
/// T_kin = −ρ·1.97982419·(|Ω|²1 − Ω⊗Ω) with probe-point fluctuations (1.97982419 = ⟨r²⟩/3 of
/// φ), both approximate to the lattice error of case 3 (~5e-3). With the Artoni–Richard option
/// T_kin nearly vanishes (below 1 % of the probe-point value).
#[test]
fn rigid_rotation() {
    let pts = fcc(9);
    let omega = Vec3::new(0.2, -0.1, 0.4);
    let centre = Vec3::splat(6.3);
    let mut p = particles_at(&pts);
    for i in 0..p.len() {
        p.velocity[i] = omega.cross(pts[i] - centre);
        p.spin[i] = omega;
    }
    let f = frame(p);
    let probes = [[6.3, 6.3, 6.3], [6.0, 7.1, 5.6], [5.5, 5.9, 6.8]];
    let fields = [Field::Rho, Field::U, Field::Omega, Field::TKin];
    let t = average(vec![f.clone()], points(&probes), &fields, 0.0, TimeKernel::None);
    for (row, pr) in probes.iter().enumerate() {
        assert!((vector(&t, row, "omega") - omega).length() < 1e-14);
        let r = Vec3::from_array(*pr) - centre;
        // Exactly, u = Ω × (r̄ − centre) with r̄ = Σφ_i r_i / Σφ_i the kernel-weighted centroid
        // (brute-force sum here); r̄ ≈ r to the lattice error (measured up to 3.2e-3 d).
        let k = sb();
        let (sw, swr) = pts.iter().fold((0.0, Vec3::ZERO), |(a, b), x| {
            let h = k.value(*x - Vec3::from_array(*pr));
            (a + h, b + h * *x)
        });
        let centroid = swr / sw;
        assert!((vector(&t, row, "u") - omega.cross(centroid - centre)).length() < 1e-12);
        assert!(
            (centroid - centre - r).length() < 5e-3,
            "probe {row}: centroid off by {}",
            (centroid - centre - r).length()
        );
        let rho = t.get(row, "rho");
        let o2 = omega.length_squared();
        let mut expect = outer(omega, omega);
        for a in 0..3 {
            for b in 0..3 {
                expect[a][b] = -rho * 1.97982419 * (if a == b { o2 } else { 0.0 } - expect[a][b]);
            }
        }
        let got = tensor(&t, row, "T_kin");
        assert!(
            max_abs_diff(&got, &expect) < 5e-3 * rho * 1.97982419 * o2,
            "{got:?} vs {expect:?}"
        );
    }
    let ar = average_with(
        vec![f],
        points(&probes),
        &fields,
        0.0,
        TimeKernel::None,
        sb(),
        Fluctuation::AtParticle,
        true,
    );
    for row in 0..probes.len() {
        let scale = t.get(row, "rho") * 1.97982419 * omega.length_squared();
        assert!(max_abs_diff(&tensor(&ar, row, "T_kin"), &[[0.0; 3]; 3]) < 1e-2 * scale);
    }
}

/// §12 case 7: the virial ∫T_c d³r = Σ_pairs d_ij⊗f_ij (box-averaged probe covering every
/// support, quadrature error < 1e-6), and central (frictionless) forces give a symmetric T_c.
#[test]
fn virial_theorem_and_symmetry() {
    let mut f = random_frame(5, 60, 4.0);
    let avg = ProbeSet::grid([-5.0; 3], [9.0; 3], [1, 1, 1]).unwrap();
    let t = average(vec![f.clone()], avg.clone(), &[Field::TC], 0.0, TimeKernel::None);
    let mut virial = [[0.0; 3]; 3];
    for k in 0..f.pairs.len() {
        let d = f.branch(k);
        let o = outer(d, f.pairs.force[k]);
        for a in 0..3 {
            for b in 0..3 {
                virial[a][b] += o[a][b];
            }
        }
    }
    let got = tensor(&t, 0, "T_c").map(|r| r.map(|x| x * 14f64.powi(3)));
    let scale = virial.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(max_abs_diff(&got, &virial) < 1e-6 * scale, "{got:?} vs {virial:?}");
    for k in 0..f.pairs.len() {
        f.pairs.force[k] = -f.branch(k).normalize() * (1.0 + k as f64 * 0.01);
    }
    let t = average(
        vec![f],
        points(&[[2.0, 2.1, 1.9], [0.5, 3.0, 2.0]]),
        &[Field::TC],
        0.0,
        TimeKernel::None,
    );
    for row in 0..2 {
        let s = tensor(&t, row, "T_c");
        for a in 0..3 {
            for b in 0..3 {
                assert!((s[a][b] - s[b][a]).abs() < 1e-15);
            }
        }
    }
}

/// §12 case 12: a static configuration averaged over time gives fields independent of t and
/// of the frame spacing Δs (renormalised weights sum to 1, to round-off: 1e-12).
#[test]
fn static_fields_do_not_depend_on_time_sampling() {
    let f = random_frame(9, 50, 4.0);
    let probes = points(&[[2.0, 2.0, 2.0], [1.0, 1.5, 3.0]]);
    let fields = [Field::Rho, Field::TC];
    let single = average(vec![f.clone()], probes.clone(), &fields, 0.0, TimeKernel::None);
    let kernel = TimeKernel::johnson_sb(4.0, 1.0).unwrap();
    for (ds, t) in [(0.1, 10.0), (0.5, 10.3), (0.25, 12.0)] {
        let frames: Vec<Frame> = (0..=(24.0 / ds) as usize)
            .map(|k| {
                let mut g = f.clone();
                g.step = k as i64;
                g.time = k as f64 * ds;
                g
            })
            .collect();
        let avg = average(frames, probes.clone(), &fields, t, kernel.clone());
        for row in 0..2 {
            for col in 4..single.columns.len() {
                let (a, b) = (single.rows[row][col], avg.rows[row][col]);
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(1e-3),
                    "Δs {ds} col {}: {a} vs {b}",
                    single.columns[col]
                );
            }
        }
    }
}

/// §12 case 13: rotating the whole system by Q gives ρ(Qr) unchanged, u → Qu, T → QTQᵀ,
/// M → QMQᵀ (1e-12).
#[test]
fn objectivity_under_rotation() {
    let f = random_frame(13, 60, 4.0);
    let (e1, e2, e3) = basis_from_axis(Vec3::new(0.3, -0.5, 0.8)).unwrap();
    let q = [e1.to_array(), e2.to_array(), e3.to_array()];
    let mut g = f.clone();
    for i in 0..g.particles.len() {
        g.particles.position[i] = rotate_vector(&q, g.particles.position[i]);
        g.particles.velocity[i] = rotate_vector(&q, g.particles.velocity[i]);
        g.particles.spin[i] = rotate_vector(&q, g.particles.spin[i]);
    }
    for k in 0..g.pairs.len() {
        g.pairs.force[k] = rotate_vector(&q, g.pairs.force[k]);
        for t in [g.pairs.torque_i.as_mut().unwrap(), g.pairs.torque_j.as_mut().unwrap()] {
            t[k] = rotate_vector(&q, t[k]);
        }
    }
    let probes = [Vec3::new(2.0, 2.0, 2.0), Vec3::new(1.0, 3.0, 1.5)];
    let fields = [Field::Rho, Field::U, Field::T, Field::M];
    let a = average(
        vec![f],
        points(&probes.map(|p| p.to_array())),
        &fields,
        0.0,
        TimeKernel::None,
    );
    let b = average(
        vec![g],
        points(&probes.map(|p| rotate_vector(&q, p).to_array())),
        &fields,
        0.0,
        TimeKernel::None,
    );
    for row in 0..2 {
        assert!((a.get(row, "rho") - b.get(row, "rho")).abs() < 1e-12 * a.get(row, "rho"));
        assert!((rotate_vector(&q, vector(&a, row, "u")) - vector(&b, row, "u")).length() < 1e-12);
        for name in ["T", "M"] {
            let ta = tensor(&a, row, name);
            let scale = ta.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(max_abs_diff(&rotate_tensor(&q, &ta), &tensor(&b, row, name)) < 1e-12 * scale);
        }
    }
}

/// §12 case 14: ideal gas, random centres, Maxwellian velocities of variance θ. For fixed
/// positions E[T_kin,aa] = −θ(ρ − Σh²m²/ρ) for each diagonal component and E[T_kin,ab] = 0
/// off the diagonal, exactly (the probe-point mean u absorbs one degree of freedom per N_eff);
/// Σh²/ρ² ≈ 1/N_eff with N_eff = n·151.108 (= n/∫φ²). A dilute gas (n = 1/4, N_eff ≈ 38) makes
/// the finite-N_eff effect 2.6 %; 8 probes 8 apart (kernel supports that do not overlap, so the
/// samples are independent) and 500 velocity draws give 4000 samples per component, a standard
/// error near 0.23/√4000 ≈ 3.6e-3 of the ratio −T_aa/(θρ): each diagonal component is then
/// asserted within 4σ of the exact conditional mean 1 − Σh²/ρ² and at least 5σ away from 1
/// (the effect is resolved component by component), each off-diagonal one within 4σ of 0,
/// with σ the measured standard error.
#[test]
fn ideal_gas_kinetic_stress() {
    let box_len = 16.0;
    let n = 1024;
    let mut rng = Rng::new(21);
    let pts: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * box_len)
        .collect();
    let probes: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            [
                4.0 + 8.0 * (k % 2) as f64,
                4.0 + 8.0 * ((k / 2) % 2) as f64,
                4.0 + 8.0 * (k / 4) as f64,
            ]
        })
        .collect();
    let k = sb();
    let theta: f64 = 0.7;
    let draws = 500;
    // Per component (xx, yy, zz, xy, xz, yz): sums of the sample and of its square, where the
    // diagonal sample is the ratio minus its exact conditional mean, the off-diagonal one the
    // ratio itself.
    let comps = ["xx", "yy", "zz", "xy", "xz", "yz"];
    let mut sum = [0.0f64; 6];
    let mut sum2 = [0.0f64; 6];
    let mut gap_from_one = 0.0;
    let expect: Vec<f64> = probes
        .iter()
        .map(|p| {
            let p = Vec3::from_array(*p);
            let (s1, s2) = pts.iter().fold((0.0, 0.0), |(a, b), x| {
                let h = k.value(*x - p);
                (a + h, b + h * h)
            });
            1.0 - s2 / (s1 * s1)
        })
        .collect();
    let mut base = frame(particles_at(&pts));
    for _ in 0..draws {
        for i in 0..n {
            base.particles.velocity[i] = rng.normal_vec(theta.sqrt());
        }
        let t = average(
            vec![base.clone()],
            points(&probes),
            &[Field::Rho, Field::TKin],
            0.0,
            TimeKernel::None,
        );
        for row in 0..probes.len() {
            let rho = t.get(row, "rho");
            for (c, name) in comps.iter().enumerate() {
                let ratio = -t.get(row, &format!("T_kin_{name}")) / (theta * rho);
                let x = if c < 3 { ratio - expect[row] } else { ratio };
                sum[c] += x;
                sum2[c] += x * x;
            }
        }
    }
    let count = (draws * probes.len()) as f64;
    for p in &expect {
        gap_from_one += (1.0 - p) / probes.len() as f64;
    }
    for (c, name) in comps.iter().enumerate() {
        let mean = sum[c] / count;
        let sigma = ((sum2[c] / count - mean * mean) / count).sqrt();
        assert!(
            mean.abs() < 4.0 * sigma,
            "T_kin_{name}: mean off by {mean:e}, σ {sigma:e}"
        );
        if c < 3 {
            assert!(
                gap_from_one > 5.0 * sigma,
                "T_kin_{name}: effect {gap_from_one:e} vs σ {sigma:e}"
            );
        }
    }
    // Σh²/ρ² · N_eff ≈ 1 (the prediction of the effect's size, not exact: random centres).
    let neff_gap: f64 = gap_from_one * (n as f64 / box_len.powi(3)) * 151.108;
    assert!((neff_gap - 1.0).abs() < 0.25, "Σh²/ρ² · N_eff = {neff_gap}");
}

/// E = K + K′ + U exactly (§3), also under time averaging; and the parallel path matches the
/// serial one bit for bit (every probe runs the same arithmetic in the same order).
#[test]
fn energy_split_and_parallel_parity() {
    let frames: Vec<Frame> = (0..9)
        .map(|k| {
            let mut f = random_frame(30 + k, 50, 4.0);
            f.step = k as i64;
            f.time = k as f64 * 0.5;
            f
        })
        .collect();
    let grid = ProbeSet::grid([0.0; 3], [4.0; 3], [4, 4, 4]).unwrap();
    let fields = [
        Field::Rho,
        Field::K,
        Field::Kf,
        Field::E,
        Field::UInt,
        Field::T,
        Field::M,
        Field::Mp,
    ];
    let time = TimeKernel::johnson_sb(2.0, 1.0).unwrap();
    let par = average_with(
        frames.clone(),
        grid.clone(),
        &fields,
        2.0,
        time.clone(),
        sb(),
        Fluctuation::AtProbe,
        true,
    );
    let ser = average_with(frames, grid, &fields, 2.0, time, sb(), Fluctuation::AtProbe, false);
    assert_eq!(par, ser);
    for row in 0..par.rows.len() {
        let (e, k, kf, u) = (
            par.get(row, "E"),
            par.get(row, "K"),
            par.get(row, "Kf"),
            par.get(row, "U"),
        );
        assert!(
            (e - k - kf - u).abs() < 1e-12 * e.abs(),
            "row {row}: {e} vs {k} + {kf} + {u}"
        );
    }
}

/// Cylindrical probes report (r, θ, z) components: a ring of particles in rigid rotation about
/// z has u_θ = Ω r̄ and u_r = u_z = 0 in both the paper's two-point mode and the azimuthal
/// mode, and a single Cartesian sample rotated by hand matches a sector probe.
#[test]
fn cylindrical_components() {
    let omega = 0.3;
    let mut pts = Vec::new();
    for ring in 0..6 {
        let r = 1.0 + ring as f64;
        let m = (2.0 * std::f64::consts::PI * r).round() as usize;
        for k in 0..m {
            let th = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            for z in 0..5 {
                pts.push(Vec3::new(r * th.cos(), r * th.sin(), z as f64));
            }
        }
    }
    let mut p = particles_at(&pts);
    for i in 0..p.len() {
        p.velocity[i] = Vec3::Z.cross(pts[i]) * omega;
    }
    let f = frame(p);
    for mode in [CylindricalMode::Paper, CylindricalMode::Azimuthal] {
        let probes = ProbeSet::cylindrical([0.0; 3], [0.0, 0.0, 1.0], &[2.0, 3.5], &[2.0], mode, 16).unwrap();
        let t = average(vec![f.clone()], probes, &[Field::U], 0.0, TimeKernel::None);
        for row in 0..2 {
            assert!(
                t.get(row, "u_r").abs() < 1e-12 && t.get(row, "u_z").abs() < 1e-12,
                "{mode:?}"
            );
            assert!(t.get(row, "u_theta") > 0.0);
        }
    }
    let sectors =
        ProbeSet::cylindrical([0.0; 3], [0.0, 0.0, 1.0], &[2.5], &[2.0], CylindricalMode::Sectors, 4).unwrap();
    let cyl = average(
        vec![f.clone()],
        sectors,
        &[Field::U, Field::TKin],
        0.0,
        TimeKernel::None,
    );
    let cart = average(
        vec![f],
        points(&[[0.0, 2.5, 2.0]]),
        &[Field::U, Field::TKin],
        0.0,
        TimeKernel::None,
    );
    // Sector 1 is θ = π/2: e_r = y, e_θ = −x.
    assert!((cyl.get(1, "u_r") - cart.get(0, "u_y")).abs() < 1e-14);
    assert!((cyl.get(1, "u_theta") + cart.get(0, "u_x")).abs() < 1e-14);
    assert!((cyl.get(1, "T_kin_rtheta") + cart.get(0, "T_kin_yx")).abs() < 1e-14);
}

/// A Gaussian kernel and a point list: the probe-averaged (n = 1) footprint along z equals the
/// mean of point probes along z when the points are many (midpoint rule, error O(a²)).
#[test]
fn integrated_out_direction_matches_dense_sampling() {
    let f = random_frame(17, 40, 3.0);
    let g = SpaceKernel::gaussian(0.5).unwrap();
    let line = ProbeSet::grid([1.5, 1.5, -2.0], [1.5, 1.5, 5.0], [1, 1, 1]).unwrap();
    let a = average_with(
        vec![f.clone()],
        line,
        &[Field::Rho, Field::TC],
        0.0,
        TimeKernel::None,
        g.clone(),
        Fluctuation::AtProbe,
        true,
    );
    let m = 1400;
    let pts: Vec<[f64; 3]> = (0..m)
        .map(|k| [1.5, 1.5, -2.0 + 7.0 * (k as f64 + 0.5) / m as f64])
        .collect();
    let b = average_with(
        vec![f],
        points(&pts),
        &[Field::Rho, Field::TC],
        0.0,
        TimeKernel::None,
        g,
        Fluctuation::AtProbe,
        true,
    );
    let mean = |name: &str| b.values(name).unwrap().iter().sum::<f64>() / m as f64;
    assert!((a.get(0, "rho") / mean("rho") - 1.0).abs() < 1e-4);
    assert!((a.get(0, "T_c_xx") - mean("T_c_xx")).abs() < 1e-4 * mean("T_c_xx").abs().max(1e-3));
}
