//! MercuryCG's contact weight through the averager (docs/method.md §4, "Contact weights:
//! grainfield and MercuryCG"): the contact stress at every probe is MercuryCG's weight times
//! the contact's dyad, including the probes in the cylinder's corners, which lie outside the
//! capsule that grainfield's own weight searches; and the option refuses what it cannot do.

mod common;

use common::*;
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{MercuryCgWeight, SpaceKernel, TimeKernel};
use grainfield_cg::{Averager, AveragerOptions, ContactWeight, FieldTable, Traversal};
use grainfield_core::{Frame, PairContacts, Vec3};

const W: f64 = 0.5;

/// Two touching spheres along a diagonal, the force on i along another direction, so every
/// component of the dyad is nonzero.
fn diagonal_contact() -> Frame {
    let rj = Vec3::new(0.6, 0.64, 0.48);
    let mut f = frame(particles_at(&[Vec3::ZERO, rj]));
    f.pairs = PairContacts {
        i: vec![0],
        j: vec![1],
        force: vec![Vec3::new(-0.7, 0.2, -0.45)],
        ..Default::default()
    };
    f
}

fn run(
    frame: Frame,
    probes: &[[f64; 3]],
    weight: ContactWeight,
    space: SpaceKernel,
    fields: &[Field],
) -> Result<FieldTable, String> {
    let options = AveragerOptions {
        fields: fields.to_vec(),
        particle_density: Some(6.0 / std::f64::consts::PI),
        contact_weight: weight,
        ..Default::default()
    };
    let avg = Averager::new(space, TimeKernel::None, points(probes), options).map_err(|e| e.to_string())?;
    Ok(avg
        .run(std::iter::once(Ok::<_, String>(frame)), &[0.0], &|_| {})
        .unwrap())
}

const COMPONENTS: [&str; 9] = ["xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"];

/// Proves: T_c with contact_weight = "mercury-cg" is ψ_MCG(r) G at every probe, G the dyad
/// that grainfield's own weight multiplies (T_c / ψ at the midpoint, with grainfield's
/// ψ from `SpaceKernel::segment_weight`). Probes: the midpoint, points on the axis beyond
/// either end, and points in the cylinder's corners (within c of the axis, beyond the ends,
/// more than c from the segment) — with the traversal's search radius left at c, those get
/// 0 and the test fails — and points outside the cylinder or the grown box, which must be 0.
/// Tolerance 1e-14 relative to |G|ψ: both sides are the same few operations in a different
/// order.
#[test]
fn contact_stress_is_the_mercury_cg_weight_times_the_dyad() {
    let f = diagonal_contact();
    let (ri, rj) = (f.particles.position[0], f.particles.position[1]);
    let b = rj - ri;
    let n = b / b.length();
    let mcg = MercuryCgWeight::new(W);
    let c = mcg.cutoff();
    // Two unit vectors across the axis.
    let u = n.cross(Vec3::Z).normalize();
    let v = n.cross(u);
    let mut probes: Vec<Vec3> = vec![
        0.5 * (ri + rj),
        ri - 0.8 * c * n,
        rj + 0.8 * c * n,
        rj + 0.9 * c * n + 0.6 * c * u,
        ri - 0.85 * c * n + 0.6 * c * v,
        rj + 0.65 * c * n - 0.8 * c * u,
        ri + 0.3 * b + 0.99 * c * u,
        ri + 0.3 * b + 1.01 * c * u,
        rj + 1.02 * c * n,
    ];
    probes.push(Vec3::new(rj.x + c + 0.01, rj.y, rj.z));
    let corners = probes[3..6]
        .iter()
        .filter(|&&r| {
            let t = (r - ri).dot(n).clamp(0.0, b.length());
            (r - (ri + t * n)).length() > c
        })
        .count();
    assert_eq!(corners, 3, "the corner probes lie beyond the capsule of radius c");
    let pts: Vec<[f64; 3]> = probes.iter().map(|p| p.to_array()).collect();
    let gauss = || SpaceKernel::gaussian(W).unwrap();

    let own = run(f.clone(), &pts[..1], ContactWeight::Kernel, gauss(), &[Field::TC]).unwrap();
    let psi0 = gauss().segment_weight(ri - probes[0], b);
    let g: Vec<f64> = COMPONENTS
        .iter()
        .map(|c| own.get(0, &format!("T_c_{c}")) / psi0)
        .collect();
    assert!(
        g.iter().all(|x| x.abs() > 1e-3),
        "every component of the dyad is nonzero: {g:?}"
    );

    let mercury = run(f, &pts, ContactWeight::MercuryCg, gauss(), &[Field::TC]).unwrap();
    let mut nonzero = 0;
    for (p, &r) in probes.iter().enumerate() {
        let psi = mcg.weight(ri - r, b);
        nonzero += usize::from(psi != 0.0);
        for (q, comp) in COMPONENTS.iter().enumerate() {
            let got = mercury.get(p, &format!("T_c_{comp}"));
            let want = psi * g[q];
            assert!(
                (got - want).abs() <= 1e-14 * (psi * g[q].abs()).max(1e-300) + 1e-300,
                "probe {p} at {r}, T_c_{comp}: {got} vs ψ_MCG G = {want}"
            );
        }
    }
    assert_eq!(
        nonzero, 7,
        "midpoint, two axis points, three corners, one rim point have weight"
    );
}

/// Proves: the option refuses what it cannot do, naming the option: another kernel, balance
/// residuals (they hold for the kernel's own weight), and the probe-major traversal.
#[test]
fn mercury_cg_weight_refuses_what_it_cannot_do() {
    let f = diagonal_contact;
    let p = [[0.3, 0.3, 0.3]];
    let e = run(
        f(),
        &p,
        ContactWeight::MercuryCg,
        SpaceKernel::lucy(2.0).unwrap(),
        &[Field::TC],
    )
    .unwrap_err();
    assert!(e.contains("mercury-cg") && e.contains("Gaussian"), "{e}");
    let e = run(
        f(),
        &p,
        ContactWeight::MercuryCg,
        SpaceKernel::gaussian(W).unwrap(),
        &[Field::TC, Field::ResMom],
    )
    .unwrap_err();
    assert!(e.contains("balance residuals") && e.contains("mercury-cg"), "{e}");
    let options = AveragerOptions {
        fields: vec![Field::TC],
        contact_weight: ContactWeight::MercuryCg,
        traversal: Traversal::ProbeMajor,
        ..Default::default()
    };
    let e = Averager::new(SpaceKernel::gaussian(W).unwrap(), TimeKernel::None, points(&p), options).unwrap_err();
    assert!(e.to_string().contains("item-major"), "{e}");
}
