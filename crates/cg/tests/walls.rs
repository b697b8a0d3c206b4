//! Walls in the averaging (docs/method.md §5, §6, §9; §12 cases 4, 8, 9, 10, 11): mirror-image
//! weights, boundary rays and Weinhart's branches in the static momentum identity, the dynamic
//! balance residual, the particle on a floor and the periodic static bed.
//! S_B L = 4, σ = 1, d = m = g = 1 unless stated.

// Index loops mirror the component formulas of docs/method.md (T_ab, particle i) in these tests.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use grainfield_cg::boundary::{BoundaryOptions, MirrorMode, Treatment};
use grainfield_cg::field::Field;
use grainfield_cg::kernel::TimeKernel;
use grainfield_cg::probe::ProbeSet;
use grainfield_cg::{Averager, AveragerOptions, FieldTable, Fluctuation};
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::WallShape;
use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};

fn floor() -> WallShape {
    WallShape::Plane(Plane::new(Vec3::ZERO, Vec3::Z).unwrap())
}

fn run(
    frames: Vec<Frame>,
    probes: ProbeSet,
    fields: &[Field],
    t: f64,
    time: TimeKernel,
    boundary: BoundaryOptions,
    g: Vec3,
) -> FieldTable {
    let options = AveragerOptions {
        fields: fields.to_vec(),
        fluctuation: Fluctuation::AtProbe,
        particle_density: Some(6.0 / std::f64::consts::PI),
        parallel: true,
        boundary,
        gravity: g,
        traversal: Default::default(),
        contact_weight: Default::default(),
        ..Default::default()
    };
    Averager::new(sb(), time, probes, options)
        .unwrap()
        .run(frames.into_iter().map(Ok::<_, String>), &[t], &|_| {})
        .unwrap()
}

/// ρ of one frame at `probes`, single frame, no gravity.
fn density(frame: Frame, probes: ProbeSet, boundary: BoundaryOptions) -> FieldTable {
    run(
        vec![frame],
        probes,
        &[Field::Rho],
        0.0,
        TimeKernel::None,
        boundary,
        Vec3::ZERO,
    )
}

fn mirror(walls: Vec<WallShape>, mode: MirrorMode) -> BoundaryOptions {
    BoundaryOptions {
        mirror: mode,
        walls,
        ..Default::default()
    }
}

/// Point masses at the centres of the cells of a grid of spacing `a` (per axis) over the box
/// [lo, hi], each of mass a_x a_y a_z (so the density is 1): a midpoint rule for ∫φ over the
/// box, whose error at a face of the box is the Euler–Maclaurin term (a²/24)·∂φ there.
fn uniform_medium(lo: Vec3, hi: Vec3, a: Vec3) -> Frame {
    let n = ((hi - lo) / a).round();
    let mut p = Particles::default();
    for i in 0..n.x as usize {
        for j in 0..n.y as usize {
            for k in 0..n.z as usize {
                let x = lo + Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a;
                p.push_sphere(p.len() as u64 + 1, x, Vec3::ZERO, Vec3::ZERO, 0.1, a.x * a.y * a.z);
            }
        }
    }
    frame(p)
}

/// The same in cylindrical cells (ρ, θ, z) inside radius `r` (mass = cell volume ρ dρ dθ dz),
/// so that the cells fit the curved wall (a Cartesian staircase would err at first order).
fn uniform_cylinder_medium(r: f64, rho_min: f64, theta: f64, z: (f64, f64), d: (f64, f64, f64)) -> Frame {
    let (nr, nt, nz) = (
        ((r - rho_min) / d.0).round() as usize,
        (2.0 * theta / d.1).round() as usize,
        ((z.1 - z.0) / d.2).round() as usize,
    );
    let (dr, dt, dz) = (
        (r - rho_min) / nr as f64,
        2.0 * theta / nt as f64,
        (z.1 - z.0) / nz as f64,
    );
    let mut p = Particles::default();
    for i in 0..nr {
        let rho = rho_min + (i as f64 + 0.5) * dr;
        for j in 0..nt {
            let th = -theta + (j as f64 + 0.5) * dt;
            for k in 0..nz {
                let x = Vec3::new(rho * th.cos(), rho * th.sin(), z.0 + (k as f64 + 0.5) * dz);
                p.push_sphere(p.len() as u64 + 1, x, Vec3::ZERO, Vec3::ZERO, 0.1, rho * dr * dt * dz);
            }
        }
    }
    frame(p)
}

/// §12 case 4, flat wall: the plain weight of a uniform half-space at distance ζ from its wall
/// is 0.5, 0.624476, 0.740184, 0.915536, 0.991792, 1 for ζ = 0, 0.5, 1, 2, 3, 4; with mirror
/// images it is 1. The medium is a cell-centred grid, 0.25 laterally (interior midpoint sums of
/// a C^∞ kernel: spectrally small error) and 0.04 normal to the wall (boundary term
/// a²/24·|∂_zΦ| ≈ 1e-5 at most), so the tolerance is 3e-5 on the six-digit values.
#[test]
fn flat_wall_weights_with_and_without_images() {
    let zetas = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0];
    let plain = [0.5, 0.624476, 0.740184, 0.915536, 0.991792, 1.0];
    let f = uniform_medium(
        Vec3::new(-4.25, -4.25, 0.0),
        Vec3::new(4.25, 4.25, 8.2),
        Vec3::new(0.25, 0.25, 0.04),
    );
    let probes = ProbeSet::points(&zetas.map(|z| [0.0, 0.0, z])).unwrap();
    let none = density(f.clone(), probes.clone(), BoundaryOptions::default());
    let img = density(f, probes, mirror(vec![floor()], MirrorMode::VolumePreserving));
    for (row, w) in plain.iter().enumerate() {
        assert!(
            (none.get(row, "rho") - w).abs() < 3e-5,
            "ζ = {}: {}",
            zetas[row],
            none.get(row, "rho")
        );
        assert!(
            (img.get(row, "rho") - 1.0).abs() < 3e-5,
            "ζ = {} with images: {}",
            zetas[row],
            img.get(row, "rho")
        );
    }
}

/// §12 case 4, cylinder R = 15: plain weight 0.4806 on the wall; the naive image 2R − ρ
/// under-counts (0.9264 at ρ = R, 0.9728 at ρ = 14); the volume-preserving image √(2R² − ρ²)
/// is exact (0.4806 checked independently by quadrature over spherical shells). Cylindrical
/// cells dρ = 0.04, dθ = 0.02, dz = 0.25 (boundary term ~1e-5): tolerance 1e-4 on four digits.
#[test]
fn cylinder_wall_weights_naive_and_volume_preserving() {
    let r = 15.0;
    let cyl = WallShape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, r, None).unwrap());
    let f = uniform_cylinder_medium(r, 9.4, 0.3, (-4.25, 4.25), (0.04, 0.02, 0.25));
    let probes = ProbeSet::points(&[[15.0, 0.0, 0.0], [14.0, 0.0, 0.0]]).unwrap();
    let plain = density(f.clone(), probes.clone(), BoundaryOptions::default());
    let naive = density(f.clone(), probes.clone(), mirror(vec![cyl.clone()], MirrorMode::Naive));
    let vp = density(f, probes, mirror(vec![cyl], MirrorMode::VolumePreserving));
    assert!((plain.get(0, "rho") - 0.4806).abs() < 1e-4, "{}", plain.get(0, "rho"));
    assert!((naive.get(0, "rho") - 0.9264).abs() < 1e-4, "{}", naive.get(0, "rho"));
    assert!((naive.get(1, "rho") - 0.9728).abs() < 1e-4, "{}", naive.get(1, "rho"));
    for row in 0..2 {
        assert!((vp.get(row, "rho") - 1.0).abs() < 1e-4, "{}", vp.get(row, "rho"));
    }
}

/// §12 case 4, corner where the cylinder (R = 15) meets the floor: one image per wall gives
/// 0.7403 at the corner; with the single images of both walls and the double image behind the
/// corner the weight is 1.0000 (cells 0.05 in ρ and
/// z: boundary terms ~2e-5, tolerance 1e-4). The medium starts at ρ = 9.4 because the
/// volume-preserving images of points down to ρ = 9.43 land within the kernel's reach.
#[test]
fn corner_weight_with_double_image() {
    let r = 15.0;
    let cyl = WallShape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, r, None).unwrap());
    let f = uniform_cylinder_medium(r, 9.4, 0.3, (0.0, 5.5), (0.05, 0.02, 0.05));
    let probes = ProbeSet::points(&[[15.0, 0.0, 0.0], [14.0, 0.0, 1.0]]).unwrap();
    let vp = density(
        f.clone(),
        probes.clone(),
        mirror(vec![cyl.clone(), floor()], MirrorMode::VolumePreserving),
    );
    let plain = density(f.clone(), probes.clone(), BoundaryOptions::default());
    for row in 0..2 {
        assert!((vp.get(row, "rho") - 1.0).abs() < 1e-4, "{}", vp.get(row, "rho"));
    }
    assert!(plain.get(0, "rho") < 0.3, "plain corner weight {}", plain.get(0, "rho"));
    // One image per wall, no double image: the plain weight plus each wall's image part,
    // ρ(cylinder images) + ρ(floor images) − ρ(plain) = 0.7403 on the corner line (four
    // digits: half a unit of the fourth plus the cells' 2e-5).
    let cyl_only = density(
        f.clone(),
        probes.clone(),
        mirror(vec![cyl], MirrorMode::VolumePreserving),
    );
    let floor_only = density(f, probes, mirror(vec![floor()], MirrorMode::VolumePreserving));
    let single = cyl_only.get(0, "rho") + floor_only.get(0, "rho") - plain.get(0, "rho");
    assert!((single - 0.7403).abs() < 7e-5, "single-image corner weight {single}");
}

/// Random particles above a floor, random pair forces and torques, and wall contacts on the
/// floor for the particles that touch it (n = −z into the wall, contact point below the centre).
fn static_bed_with_floor(seed: u64) -> Frame {
    let mut rng = Rng::new(seed);
    let n = 70;
    let pts: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.uniform() * 5.0, rng.uniform() * 5.0, 0.3 + rng.uniform() * 4.0))
        .collect();
    let mut f = frame(particles_at(&pts));
    let pairs = random_pairs(&mut rng, &pts);
    let walls = floor_contacts(&mut rng, &pts);
    f.pairs = pairs;
    f.walls = walls;
    f
}

/// §12 case 8: static momentum identity, pointwise: Σ_i φ(r_i − r)(Σ_j f_ij + f_i^b) =
/// ∇·(T_c + T_b). At rest and without gravity the momentum residual is −∇·T, so it must equal
/// −Σ_i φ_i F_i (brute force here) to 1e-10 relative with the Zhu–Yu rays and with Weinhart's
/// branches plus t; without the wall term it misses the wall forces by O(|f|) within L of the
/// floor. Angular likewise: Σ_i φ_i(Σ_j m_ij + m_i^b) = ∇·(M_c + M_b) + M′.
#[test]
fn static_momentum_and_angular_identities() {
    let f = static_bed_with_floor(41);
    let (force, torque) = net_loads(&f);
    let k = sb();
    let probes: Vec<[f64; 3]> = (0..12)
        .map(|i| [0.5 + 0.35 * i as f64, 2.5 + 0.1 * i as f64, 0.2 + 0.3 * i as f64])
        .collect();
    let fields = [Field::ResMom, Field::ResAng];
    let wall_contacts_near = |p: Vec3| {
        f.walls
            .particle
            .iter()
            .any(|&i| (f.particles.position[i as usize] - p).length() < 4.0)
    };
    for treatment in [Treatment::ZhuYu, Treatment::Weinhart, Treatment::None] {
        let b = BoundaryOptions {
            treatment,
            ..Default::default()
        };
        let t = run(
            vec![f.clone()],
            ProbeSet::points(&probes).unwrap(),
            &fields,
            0.0,
            TimeKernel::None,
            b,
            Vec3::ZERO,
        );
        for (row, p) in probes.iter().enumerate() {
            let p = Vec3::from_array(*p);
            let (mut fsum, mut msum, mut scale) = (Vec3::ZERO, Vec3::ZERO, 0.0);
            for i in 0..f.particles.len() {
                let h = k.value(f.particles.position[i] - p);
                fsum += h * force[i];
                msum += h * torque[i];
                scale += h * force[i].length();
            }
            let res = Vec3::new(
                t.get(row, "res_mom_x"),
                t.get(row, "res_mom_y"),
                t.get(row, "res_mom_z"),
            );
            let ang = Vec3::new(
                t.get(row, "res_ang_x"),
                t.get(row, "res_ang_y"),
                t.get(row, "res_ang_z"),
            );
            match treatment {
                Treatment::None => {
                    if wall_contacts_near(p) {
                        assert!(
                            (res + fsum).length() > 1e-3 * scale,
                            "without the wall term the identity should fail"
                        );
                    }
                }
                _ => {
                    assert!(
                        (res + fsum).length() < 1e-10 * scale,
                        "{treatment:?} probe {row}: {res} vs {}",
                        -fsum
                    );
                    assert!(
                        (ang + msum).length() < 1e-10 * scale,
                        "{treatment:?} probe {row}: {ang} vs {}",
                        -msum
                    );
                }
            }
        }
    }
}

/// §12 case 10, the floor: a particle at (0, 0, 0.5) on the floor z = 0 with wall force +1 ẑ
/// gives on the axis T_zz = 0, −0.0123376380, −0.0286635691, −0.0343512519, −0.0532409607,
/// −0.0573271383 at z = 4.5, 2, 0.5, 0, −2, −3.5 (the last is the full chord; deeper it stays),
/// docs/method.md's values to 10 decimals (two of them checked by adaptive quadrature:
/// −0.02866356913, −0.05732713825). Tolerance 1e-10: the half unit of the 10th decimal (5e-11)
/// plus the ray quadrature's error, far below it.
#[test]
fn particle_on_floor_boundary_stress() {
    let mut f = frame(particles_at(&[Vec3::new(0.0, 0.0, 0.5)]));
    f.walls = WallContacts {
        particle: vec![0],
        wall: vec![0],
        force: vec![Vec3::Z],
        point: vec![Vec3::ZERO],
        normal: vec![-Vec3::Z],
        ..Default::default()
    };
    let z = [4.5, 2.0, 0.5, 0.0, -2.0, -3.5, -5.0];
    let expect = [
        0.0,
        -0.0123376380,
        -0.0286635691,
        -0.0343512519,
        -0.0532409607,
        -0.0573271383,
        -0.0573271383,
    ];
    let t = run(
        vec![f],
        ProbeSet::points(&z.map(|z| [0.0, 0.0, z])).unwrap(),
        &[Field::TB],
        0.0,
        TimeKernel::None,
        BoundaryOptions::default(),
        Vec3::ZERO,
    );
    for (row, e) in expect.iter().enumerate() {
        assert!(
            (t.get(row, "T_b_zz") - e).abs() < 1e-10,
            "z = {}: {}",
            z[row],
            t.get(row, "T_b_zz")
        );
    }
}

/// CDF of the z-marginal of φ: Φ_z(ζ) = ∫_{−L}^{ζ} φ_z, φ_z(z) = 2π ∫_{|z|}^{L} φ(r) r dr, by
/// composite Simpson rules fine enough for 1e-11 (independent of the engine's quadratures).
fn marginal_cdf(zeta: f64) -> f64 {
    let k = sb();
    let l = 4.0;
    let simpson = |a: f64, b: f64, n: usize, g: &dyn Fn(f64) -> f64| {
        let h = (b - a) / n as f64;
        (0..=n)
            .map(|i| {
                g(a + i as f64 * h)
                    * if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    }
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    let marginal = |z: f64| {
        let z = z.abs();
        if z >= l {
            return 0.0;
        }
        2.0 * std::f64::consts::PI * simpson(z, l, 2000, &|r| k.value_r2(r * r) * r)
    };
    let zeta = zeta.clamp(-l, l);
    simpson(-l, zeta, 2000, &marginal)
}

/// §12 case 11: a laterally periodic static bed (area A) on a floor: the laterally averaged
/// T_zz(z) = −(g/A) Σ_i m_i Φ_z(z_i − z). The bed is built by hand: 4×4 columns of 6 spheres
/// in a periodic 4×4 box, each contact carrying the weight above it and the floor carrying each
/// column. The probes integrate x and y out over the periodic box (footprint quadrature with
/// periodic ghosts); Φ_z comes from the independent quadrature above, whose values at 0.5, 1,
/// 2, 3 are checked against docs/method.md's. Tolerance 3e-7 relative: the footprint's nested
/// tanh–sinh rules (h = 1/8) reach 1.5e-7 here (9.6e-7 at h = 1/6, below 1e-7 at h = 1/12).
#[test]
fn periodic_static_bed_stress() {
    for (zeta, phi) in [
        (0.5, 0.6244760008),
        (1.0, 0.7401835796),
        (2.0, 0.9155356468),
        (3.0, 0.9917921041),
    ] {
        assert!(
            (marginal_cdf(zeta) - phi).abs() < 1e-9,
            "Φ_z({zeta}) = {}",
            marginal_cdf(zeta)
        );
    }
    let (side, height) = (4usize, 6usize);
    let mut p = Particles::default();
    let mut pairs = PairContacts {
        torque_i: Some(Vec::new()),
        torque_j: Some(Vec::new()),
        ..Default::default()
    };
    let mut walls = WallContacts {
        torque: Some(Vec::new()),
        ..Default::default()
    };
    for cx in 0..side {
        for cy in 0..side {
            let base = p.len();
            for k in 0..height {
                let x = Vec3::new(cx as f64 + 0.5, cy as f64 + 0.5, 0.5 + k as f64);
                p.push_sphere(p.len() as u64 + 1, x, Vec3::ZERO, Vec3::ZERO, 0.5, 1.0);
                if k + 1 < height {
                    pairs.i.push((base + k) as u32);
                    pairs.j.push((base + k + 1) as u32);
                    pairs.force.push(-Vec3::Z * (height - 1 - k) as f64);
                    pairs.torque_i.as_mut().unwrap().push(Vec3::ZERO);
                    pairs.torque_j.as_mut().unwrap().push(Vec3::ZERO);
                }
            }
            walls.particle.push(base as u32);
            walls.wall.push(0);
            walls.force.push(Vec3::Z * height as f64);
            walls.point.push(Vec3::new(cx as f64 + 0.5, cy as f64 + 0.5, 0.0));
            walls.normal.push(-Vec3::Z);
            walls.torque.as_mut().unwrap().push(Vec3::ZERO);
        }
    }
    let mut f = frame(p);
    f.pairs = pairs;
    f.walls = walls;
    f.sim_box = Some(SimBox {
        lo: Vec3::ZERO,
        hi: Vec3::new(4.0, 4.0, 20.0),
        periodic: [true, true, false],
    });
    let zs: Vec<f64> = (0..9).map(|k| -0.5 + 0.75 * k as f64).collect();
    let probes = ProbeSet::grid([0.0, 0.0, -0.875], [4.0, 4.0, 5.875], [1, 1, 9]).unwrap();
    let t = run(
        vec![f.clone()],
        probes,
        &[Field::T],
        0.0,
        TimeKernel::None,
        BoundaryOptions::default(),
        Vec3::ZERO,
    );
    let area = 16.0;
    for (row, z) in zs.iter().enumerate() {
        assert!((t.get(row, "z") - z).abs() < 1e-12);
        let expect: f64 = -(1.0 / area) * f.particles.position.iter().map(|x| marginal_cdf(x.z - z)).sum::<f64>();
        let got = t.get(row, "T_zz");
        assert!((got - expect).abs() < 3e-7 * expect.abs(), "z = {z}: {got} vs {expect}");
    }
}

/// §12 case 9: the dynamic balance from frames. Particles on prescribed smooth trajectories
/// r(s) = r₀ + v₀s + ½as², spins ω(s) = ω₀ + αs, with constant pair and wall forces and
/// torques such that m a = Σ_j f_ij + f^b + m g and I α = Σ_j m_ij + m^b. The residuals of
/// mass, momentum and angular momentum computed from exact kernel derivatives then contain only
/// the error of the time quadrature; halving Δs must cut them by at least 4 (second order).
#[test]
fn dynamic_balance_converges_in_frame_spacing() {
    let base = static_bed_with_floor(77);
    let (force, torque) = net_loads(&base);
    let g = Vec3::new(0.0, 0.0, -1.0);
    let n = base.particles.len();
    let mut rng = Rng::new(5);
    let v0: Vec<Vec3> = (0..n).map(|_| rng.normal_vec(0.05)).collect();
    let w0: Vec<Vec3> = (0..n).map(|_| rng.normal_vec(0.05)).collect();
    let accel: Vec<Vec3> = (0..n).map(|i| force[i] / base.particles.mass[i] + g).collect();
    let alpha: Vec<Vec3> = (0..n).map(|i| torque[i] / base.particles.inertia[i]).collect();
    // Keep the accelerations small so the particles move little over the window.
    let scale = 0.01;
    let at = |s: f64| {
        let mut f = base.clone();
        for i in 0..n {
            let a = accel[i] * scale;
            f.particles.position[i] += v0[i] * s + 0.5 * a * s * s;
            f.particles.velocity[i] = v0[i] + a * s;
            f.particles.spin[i] = w0[i] + alpha[i] * scale * s;
        }
        for k in 0..f.pairs.len() {
            f.pairs.force[k] *= scale;
            f.pairs.torque_i.as_mut().unwrap()[k] *= scale;
            f.pairs.torque_j.as_mut().unwrap()[k] *= scale;
        }
        for k in 0..f.walls.len() {
            f.walls.force[k] *= scale;
            f.walls.torque.as_mut().unwrap()[k] *= scale;
            let i = f.walls.particle[k] as usize;
            f.walls.point[k] = f.particles.position[i] - Vec3::Z * 0.5;
        }
        f.time = s;
        f
    };
    let probes: Vec<[f64; 3]> = (0..8)
        .map(|i| [1.0 + 0.4 * i as f64, 2.0 + 0.2 * i as f64, 0.25 + 0.4 * i as f64])
        .collect();
    let fields = [Field::Rho, Field::ResMass, Field::ResMom, Field::ResAng];
    let residual = |ds: f64| {
        let frames: Vec<Frame> = (0..=(8.0 / ds).round() as usize)
            .map(|k| {
                let mut f = at(-4.0 + k as f64 * ds);
                f.step = k as i64;
                f
            })
            .collect();
        let t = run(
            frames,
            ProbeSet::points(&probes).unwrap(),
            &fields,
            0.0,
            TimeKernel::johnson_sb(4.0, 1.0).unwrap(),
            BoundaryOptions::default(),
            g * scale,
        );
        let mut worst = [0.0f64; 3];
        for row in 0..probes.len() {
            let rho_g = t.get(row, "rho") * scale;
            worst[0] = worst[0].max(t.get(row, "res_mass").abs() / t.get(row, "rho"));
            let m = Vec3::new(
                t.get(row, "res_mom_x"),
                t.get(row, "res_mom_y"),
                t.get(row, "res_mom_z"),
            );
            let a = Vec3::new(
                t.get(row, "res_ang_x"),
                t.get(row, "res_ang_y"),
                t.get(row, "res_ang_z"),
            );
            worst[1] = worst[1].max(m.length() / rho_g);
            worst[2] = worst[2].max(a.length() / rho_g);
        }
        worst
    };
    // Measured (relative to ρ and ρg): Δs = 1: 1.4e-3, 0.16, 2.3e-2; Δs = 0.5: 1.7e-4, 1.9e-2,
    // 2.8e-3; Δs = 0.25: 6.1e-6, 7.1e-4, 1.0e-4 (faster than second order: the S_B time kernel
    // is C^∞, so the renormalised frame sum converges super-algebraically).
    let coarse = residual(0.5);
    let fine = residual(0.25);
    for q in 0..3 {
        assert!(
            fine[q] < coarse[q] / 4.0,
            "residual {q}: Δs = 0.5: {:e}, Δs = 0.25: {:e}",
            coarse[q],
            fine[q]
        );
    }
    assert!(
        fine[1] < 2e-3,
        "momentum residual at Δs = 0.25 relative to ρg: {:e}",
        fine[1]
    );
}

/// Walls issue, item 2: a wall contact without contact point and normal (a dump that lacks
/// them) gets both from the configured walls — the floor particle of case 10 then gives the
/// same T_b as with explicit data — and a contact that touches no configured wall, or one that
/// cannot be completed because no walls are configured, is an error naming the particle and
/// the frame.
#[test]
fn wall_contacts_are_completed_from_configured_walls() {
    let floor_frame = |point: Vec3, normal: Vec3, z: f64| {
        let mut f = frame(particles_at(&[Vec3::new(0.3, -0.2, z)]));
        f.step = 7;
        f.walls = WallContacts {
            particle: vec![0],
            wall: vec![0],
            force: vec![Vec3::Z],
            point: vec![point],
            normal: vec![normal],
            ..Default::default()
        };
        f
    };
    let probes = ProbeSet::points(&[[0.0, 0.0, 2.0], [0.5, 0.0, 0.5]]).unwrap();
    let with_floor = BoundaryOptions {
        walls: vec![floor()],
        ..Default::default()
    };
    let explicit = run(
        vec![floor_frame(Vec3::new(0.3, -0.2, 0.0), -Vec3::Z, 0.5)],
        probes.clone(),
        &[Field::TB],
        0.0,
        TimeKernel::None,
        with_floor.clone(),
        Vec3::ZERO,
    );
    let derived = run(
        vec![floor_frame(Vec3::NAN, Vec3::NAN, 0.5)],
        probes.clone(),
        &[Field::TB],
        0.0,
        TimeKernel::None,
        with_floor.clone(),
        Vec3::ZERO,
    );
    assert_eq!(explicit.rows, derived.rows);
    let refuse = |f: Frame, b: BoundaryOptions| {
        let options = AveragerOptions {
            fields: vec![Field::TB],
            boundary: b,
            particle_density: Some(1.9),
            ..Default::default()
        };
        let avg = Averager::new(sb(), TimeKernel::None, probes.clone(), options).unwrap();
        avg.run(std::iter::once(Ok::<_, String>(f)), &[0.0], &|_| {})
            .unwrap_err()
            .to_string()
    };
    let far = refuse(floor_frame(Vec3::NAN, Vec3::NAN, 3.0), with_floor);
    assert!(
        far.contains("particle 1") && far.contains("step 7") && far.contains("touches none"),
        "{far}"
    );
    let unconfigured = refuse(floor_frame(Vec3::NAN, Vec3::NAN, 0.5), BoundaryOptions::default());
    assert!(
        unconfigured.contains("particle 1") && unconfigured.contains("[[walls]]"),
        "{unconfigured}"
    );
}

/// The item-major traversal (the default for point probes) gives the probe-major fields to
/// round-off, for every field family and boundary option: mirror images (densities, K′),
/// Zhu–Yu rays and Weinhart's branches with t and its torque density, contact torques and
/// powers (q_E, Γ, M′), the balance residuals (with non-zero weight rates from an S_B time
/// kernel), fluctuations at the probe and at the particle, time averaging over three frames,
/// Cartesian grid and azimuthal cylindrical probes (samples with rotations and weights).
/// Tolerance: 1e-12 of each column's largest magnitude, since only the order of the sums
/// differs (about 10² terms of O(1) per sum, each rounding at 1.1e-16). And the item-major
/// path run serially equals its parallel run bit for bit.
#[test]
fn traversals_agree() {
    use grainfield_cg::probe::CylindricalMode;
    use grainfield_cg::Traversal;
    let frames: Vec<Frame> = (0..3)
        .map(|k| {
            let mut f = static_bed_with_floor(60 + k);
            let mut rng = Rng::new(90 + k);
            for i in 0..f.particles.len() {
                f.particles.velocity[i] = rng.normal_vec(0.5);
                f.particles.spin[i] = rng.normal_vec(0.5);
            }
            f.step = k as i64;
            f.time = 0.5 * k as f64;
            f
        })
        .collect();
    let fields = [
        Field::Rho,
        Field::U,
        Field::Omega,
        Field::E,
        Field::Kf,
        Field::T,
        Field::TB,
        Field::M,
        Field::Mp,
        Field::QE,
        Field::Gamma,
        Field::ForceDensity,
        Field::TorqueDensity,
        Field::ResMass,
        Field::ResMom,
        Field::ResAng,
    ];
    let wall = WallShape::Cylinder(Cylinder::new(Vec3::new(2.5, 2.5, 0.0), Vec3::Z, 6.0, None).unwrap());
    let grid = ProbeSet::grid([-0.5, -0.5, -0.5], [5.5, 5.5, 4.5], [7, 6, 5]).unwrap();
    let rings = ProbeSet::cylindrical(
        [2.5, 2.5, 0.0],
        [0.0, 0.0, 1.0],
        &[0.0, 0.7, 1.9],
        &[0.4, 1.5, 3.0],
        CylindricalMode::Azimuthal,
        12,
    )
    .unwrap();
    let cases = [
        (
            Treatment::ZhuYu,
            MirrorMode::VolumePreserving,
            Fluctuation::AtProbe,
            grid.clone(),
        ),
        (Treatment::Weinhart, MirrorMode::Naive, Fluctuation::AtParticle, grid),
        (Treatment::ZhuYu, MirrorMode::Off, Fluctuation::AtProbe, rings.clone()),
        (
            Treatment::Weinhart,
            MirrorMode::VolumePreserving,
            Fluctuation::AtProbe,
            rings,
        ),
    ];
    for (case, (treatment, mirror, fluctuation, probes)) in cases.into_iter().enumerate() {
        let run_with = |traversal: Traversal, parallel: bool| {
            let options = AveragerOptions {
                fields: fields.to_vec(),
                fluctuation,
                particle_density: Some(6.0 / std::f64::consts::PI),
                parallel,
                boundary: BoundaryOptions {
                    treatment,
                    mirror,
                    walls: vec![floor(), wall.clone()],
                    derive_wall_torque: true,
                    ..Default::default()
                },
                traversal,
                ..Default::default()
            };
            Averager::new(sb(), TimeKernel::johnson_sb(0.6, 1.0).unwrap(), probes.clone(), options)
                .unwrap()
                .run(frames.clone().into_iter().map(Ok::<_, String>), &[0.5], &|_| {})
                .unwrap()
        };
        let reference = run_with(Traversal::ProbeMajor, true);
        let items = run_with(Traversal::ItemMajor, true);
        assert_eq!(
            items,
            run_with(Traversal::ItemMajor, false),
            "case {case}: serial vs parallel"
        );
        assert_eq!(items.columns, reference.columns);
        let (mut compared, mut nonzero) = (0, 0);
        for (c, name) in reference.columns.iter().enumerate() {
            let scale = reference.rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            for (a, b) in reference.rows.iter().zip(&items.rows) {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-12 * scale || (a[c].is_nan() && b[c].is_nan()),
                    "case {case}, column {name}: probe-major {} vs item-major {} (scale {scale})",
                    a[c],
                    b[c]
                );
                compared += 1;
            }
            nonzero += usize::from(scale > 0.0);
        }
        assert!(
            compared >= 400 && nonzero >= 40,
            "case {case}: {compared} values, {nonzero} non-zero columns"
        );
    }
}
