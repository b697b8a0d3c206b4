//! Images for every field (docs/method.md §6, "images = all", and its balance in §9): the
//! image-extended frame behind a floor z = 0 and a side wall x = 0, with the double image
//! behind their corner. The reflections are written out here independently of the engine:
//! across z = 0, R_z = diag(1, 1, −1); across x = 0, R_x = diag(−1, 1, 1); the corner image is
//! R_x R_z. Polar vectors (positions, velocities, forces, gravity) map with R, axial vectors
//! (spins, torques) with det(R) R. S_B L = 4, σ = 1, d = m = 1 unless stated.

// Index loops follow the component formulas (particle i, image map q) in these tests.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use grainfield_cg::boundary::{BoundaryOptions, ImageScope, MirrorMode};
use grainfield_cg::field::Field;
use grainfield_cg::kernel::TimeKernel;
use grainfield_cg::probe::ProbeSet;
use grainfield_cg::{Averager, AveragerOptions, FieldTable, Fluctuation};
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::WallShape;
use grainfield_core::{Frame, Vec3, WallContacts};

/// The four maps of the floor–wall system: identity, R_z, R_x, R_x R_z, as (diagonal, det).
const MAPS: [(Vec3, f64); 4] = [
    (Vec3::new(1.0, 1.0, 1.0), 1.0),
    (Vec3::new(1.0, 1.0, -1.0), -1.0),
    (Vec3::new(-1.0, 1.0, 1.0), -1.0),
    (Vec3::new(-1.0, 1.0, -1.0), 1.0),
];

fn walls() -> Vec<WallShape> {
    vec![
        WallShape::Plane(Plane::new(Vec3::ZERO, Vec3::Z).unwrap()),
        WallShape::Plane(Plane::new(Vec3::ZERO, Vec3::X).unwrap()),
    ]
}

fn boundary(images: ImageScope) -> BoundaryOptions {
    BoundaryOptions {
        mirror: MirrorMode::VolumePreserving,
        images,
        walls: walls(),
        ..Default::default()
    }
}

fn run(
    frames: Vec<Frame>,
    probes: &[[f64; 3]],
    fields: &[Field],
    time: TimeKernel,
    b: BoundaryOptions,
    g: Vec3,
) -> FieldTable {
    let options = AveragerOptions {
        fields: fields.to_vec(),
        fluctuation: Fluctuation::AtProbe,
        particle_density: Some(6.0 / std::f64::consts::PI),
        parallel: true,
        boundary: b,
        gravity: g,
        traversal: Default::default(),
        contact_weight: Default::default(),
        ..Default::default()
    };
    Averager::new(sb(), time, ProbeSet::points(probes).unwrap(), options)
        .unwrap()
        .run(frames.into_iter().map(Ok::<_, String>), &[0.0], &|_| {})
        .unwrap()
}

fn vector(t: &FieldTable, row: usize, name: &str) -> Vec3 {
    Vec3::new(
        t.get(row, &format!("{name}_x")),
        t.get(row, &format!("{name}_y")),
        t.get(row, &format!("{name}_z")),
    )
}

/// Random particles in the corner x > 0.3, z > 0.3 with random pair forces and torques, and
/// wall contacts on the floor (z < 0.5: n = −ẑ, point (x, y, 0)) and on the side wall
/// (x < 0.5: n = −x̂, point (0, y, z)) with random forces (tangential parts included) and
/// torques.
fn corner_bed(seed: u64) -> Frame {
    let mut rng = Rng::new(seed);
    let n = 80;
    let pts: Vec<Vec3> = (0..n)
        .map(|_| {
            Vec3::new(
                0.3 + rng.uniform() * 4.5,
                rng.uniform() * 5.0,
                0.3 + rng.uniform() * 4.0,
            )
        })
        .collect();
    let mut f = frame(particles_at(&pts));
    let pairs = random_pairs(&mut rng, &pts);
    let mut wc = WallContacts {
        torque: Some(Vec::new()),
        ..Default::default()
    };
    for (i, x) in pts.iter().enumerate() {
        for (wall, on, normal, point) in [
            (0, x.z < 0.5, -Vec3::Z, Vec3::new(x.x, x.y, 0.0)),
            (1, x.x < 0.5, -Vec3::X, Vec3::new(0.0, x.y, x.z)),
        ] {
            if on {
                wc.particle.push(i as u32);
                wc.wall.push(wall);
                wc.force.push(-normal * (1.0 + rng.uniform()) + rng.normal_vec(0.3));
                wc.point.push(point);
                wc.normal.push(normal);
                wc.torque.as_mut().unwrap().push(rng.normal_vec(0.1));
            }
        }
    }
    f.pairs = pairs;
    f.walls = wc;
    f
}

/// Frames at s = −4, −4 + Δs, …, 4 of `base` on prescribed smooth trajectories
/// r(s) = r₀ + v₀s + ½as², ω(s) = ω₀ + αs (random v₀, ω₀), with the loads of `base` scaled by
/// `scale` and m a = F + m g·scale, I α = τ (as in walls.rs, case 9); wall contact points follow
/// their particle (`point(wall, centre)`).
fn moving_frames(
    base: &Frame,
    g: Vec3,
    scale: f64,
    ds: f64,
    seed: u64,
    point: impl Fn(u32, Vec3) -> Vec3,
) -> Vec<Frame> {
    let (force, torque) = net_loads(base);
    let n = base.particles.len();
    let mut rng = Rng::new(seed);
    let v0: Vec<Vec3> = (0..n).map(|_| rng.normal_vec(0.05)).collect();
    let w0: Vec<Vec3> = (0..n).map(|_| rng.normal_vec(0.05)).collect();
    let accel: Vec<Vec3> = (0..n)
        .map(|i| (force[i] / base.particles.mass[i] + g) * scale)
        .collect();
    let alpha: Vec<Vec3> = (0..n).map(|i| torque[i] / base.particles.inertia[i] * scale).collect();
    (0..=(8.0 / ds).round() as i64)
        .map(|k| {
            let s = -4.0 + k as f64 * ds;
            let mut f = base.clone();
            for i in 0..n {
                f.particles.position[i] += v0[i] * s + 0.5 * accel[i] * s * s;
                f.particles.velocity[i] = v0[i] + accel[i] * s;
                f.particles.spin[i] = w0[i] + alpha[i] * s;
            }
            for x in f.pairs.force.iter_mut().chain(f.walls.force.iter_mut()) {
                *x *= scale;
            }
            for t in [&mut f.pairs.torque_i, &mut f.pairs.torque_j, &mut f.walls.torque] {
                t.as_mut().unwrap().iter_mut().for_each(|x| *x *= scale);
            }
            for c in 0..f.walls.len() {
                f.walls.point[c] = point(f.walls.wall[c], f.particles.position[f.walls.particle[c] as usize]);
            }
            f.time = s;
            f.step = k;
            f
        })
        .collect()
}

/// Probes inside the corner, from the walls themselves (x = 0 or z = 0) to beyond the kernel's
/// reach of both.
fn corner_probes() -> Vec<[f64; 3]> {
    (0..14)
        .map(|i| [0.35 * i as f64, 2.5 + 0.05 * i as f64, 0.3 * (13 - i) as f64])
        .collect()
}

/// §12 case 8 with images for every field, gravity on: the static bed at rest has the momentum
/// residual −Σ_q Σ_i φ(R_q r_i − r) R_q(F_i + m_i g) over the real particles (q = identity) and
/// their three images, and the angular residual −Σ_q Σ_i φ(R_q r_i − r) det(R_q) R_q τ_i, brute
/// force here, both to 1e-10 relative to Σ φ|F|. The image body force b_image is
/// Σ_q Σ_i φ(R_q r_i − r) m_i (R_q g − g). The wall contacts become contacts between each
/// particle and its image; what the reflection does not carry is gravity (b_image; without it
/// the identity fails by 2ρ″g within L of the floor) and the tangential wall traction, which
/// the image does not oppose (t_image; without it the identity fails by the tangential parts of
/// the wall forces).
#[test]
fn static_identities_with_images_for_every_field() {
    let f = corner_bed(3);
    let (force, torque) = net_loads(&f);
    let k = sb();
    let g = Vec3::new(0.0, 0.0, -1.0);
    let probes = corner_probes();
    let fields = [Field::Rho, Field::ResMom, Field::ResAng, Field::ImageForce];
    let t = run(
        vec![f.clone()],
        &probes,
        &fields,
        TimeKernel::None,
        boundary(ImageScope::All),
        g,
    );
    for (row, p) in probes.iter().enumerate() {
        let p = Vec3::from_array(*p);
        let (mut mom, mut ang, mut body, mut scale, mut rho) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, 0.0, 0.0);
        for (diag, det) in MAPS {
            for i in 0..f.particles.len() {
                let h = k.value(diag * f.particles.position[i] - p);
                let m = f.particles.mass[i];
                mom -= h * diag * (force[i] + m * g);
                ang -= h * det * diag * torque[i];
                body += h * m * (diag * g - g);
                scale += h * (force[i].length() + m * g.length());
                rho += h * m;
            }
        }
        assert!(
            (t.get(row, "rho") - rho).abs() < 1e-12 * rho.max(1.0),
            "rho at probe {row}"
        );
        let res = vector(&t, row, "res_mom");
        let res_ang = vector(&t, row, "res_ang");
        let b = vector(&t, row, "b_image");
        assert!(
            (res - mom).length() < 1e-10 * scale,
            "probe {row}: res_mom {res} vs {mom}"
        );
        assert!(
            (res_ang - ang).length() < 1e-10 * scale,
            "probe {row}: res_ang {res_ang} vs {ang}"
        );
        assert!(
            (b - body).length() < 1e-10 * scale,
            "probe {row}: b_image {b} vs {body}"
        );
    }
    // The wall contacts are contacts with the images, not rays: nothing of them reaches a probe
    // farther than the kernel's reach from both walls (a ray of an image would cross it).
    let far = run(
        vec![f.clone()],
        &[[4.6, 2.5, 4.6]],
        &[Field::TB, Field::T],
        TimeKernel::None,
        boundary(ImageScope::All),
        g,
    );
    for c in ["xx", "xz", "zx", "zz"] {
        assert_eq!(far.get(0, &format!("T_b_{c}")), 0.0, "T_b_{c} far from the walls");
    }
    // Near the floor the images carry mass, so b_image is not zero there: the test sees it.
    assert!(vector(&t, probes.len() - 1, "b_image").length() > 0.1);
}

/// §12 case 9 with images for every field: on prescribed trajectories (as in walls.rs; the
/// image of a trajectory is its reflection) the residuals with images equal the plain-kernel
/// residuals of the real system summed over the image points, exactly: res_mom_all(r) =
/// Σ_q R_q res_mom_plain(R_q r), res_ang_all(r) = Σ_q det(R_q) R_q res_ang_plain(R_q r),
/// res_mass_all(r) = Σ_q res_mass_plain(R_q r), likewise res_energy (with the image body
/// force's power), whatever the time quadrature error the plain
/// residuals carry (they are ~1e-2 ρg at Δs = 0.5). Tolerance 1e-10 relative to ρ|g| at the
/// probe: the two sides are sums of the same terms in a different order.
#[test]
fn dynamic_residuals_with_images_are_the_reflected_plain_ones() {
    let g = Vec3::new(0.0, 0.0, -1.0);
    let scale = 0.01;
    let frames = moving_frames(&corner_bed(11), g, scale, 0.5, 7, |wall, x| {
        if wall == 0 {
            Vec3::new(x.x, x.y, 0.0)
        } else {
            Vec3::new(0.0, x.y, x.z)
        }
    });
    let probes = corner_probes();
    let fields = [
        Field::Rho,
        Field::ResMass,
        Field::ResMom,
        Field::ResAng,
        Field::ResEnergy,
    ];
    let time = TimeKernel::johnson_sb(4.0, 1.0).unwrap();
    let all = run(
        frames.clone(),
        &probes,
        &fields,
        time.clone(),
        boundary(ImageScope::All),
        g * scale,
    );
    // The plain residuals at every image point of every probe, in one run.
    let mapped: Vec<[f64; 3]> = MAPS
        .iter()
        .flat_map(|(diag, _)| probes.iter().map(move |p| (*diag * Vec3::from_array(*p)).to_array()))
        .collect();
    let plain = run(frames, &mapped, &fields, time, BoundaryOptions::default(), g * scale);
    let np = probes.len();
    let mut largest_plain = 0.0f64;
    for row in 0..np {
        let (mut mass, mut mom, mut ang, mut energy) = (0.0, Vec3::ZERO, Vec3::ZERO, 0.0);
        for (q, (diag, det)) in MAPS.iter().enumerate() {
            let r = q * np + row;
            mass += plain.get(r, "res_mass");
            energy += plain.get(r, "res_energy");
            mom += *diag * vector(&plain, r, "res_mom");
            ang += *det * *diag * vector(&plain, r, "res_ang");
        }
        let rho_g = all.get(row, "rho") * scale;
        largest_plain = largest_plain.max(vector(&plain, row, "res_mom").length() / rho_g);
        assert!(
            (all.get(row, "res_mass") - mass).abs() < 1e-10 * all.get(row, "rho"),
            "res_mass at {row}"
        );
        let res = vector(&all, row, "res_mom");
        assert!(
            (res - mom).length() < 1e-10 * rho_g,
            "probe {row}: res_mom {res} vs {mom}"
        );
        let res = vector(&all, row, "res_ang");
        assert!(
            (res - ang).length() < 1e-10 * rho_g,
            "probe {row}: res_ang {res} vs {ang}"
        );
        let res = all.get(row, "res_energy");
        assert!(
            (res - energy).abs() < 1e-10 * rho_g,
            "probe {row}: res_energy {res} vs {energy}"
        );
    }
    // The identity is not satisfied trivially: the plain residuals are not small at Δs = 0.5.
    assert!(largest_plain > 1e-4, "plain residual {largest_plain:e}");
}

/// The cylinder images are not an isometry: the image of a trajectory under ρ″ = 2R − ρ or
/// √(2R² − ρ²) is not a trajectory with the reflected velocity, force and gravity. On the
/// prescribed trajectories of case 9 inside a cylinder (R = 6, axis ẑ, Δs = 0.25) the plain
/// kernel with rays has only the time quadrature's residual; with images for every field the
/// residual grows where the images are seen. Asserted: in the bulk (farther than the kernel's
/// reach from every image) all three constructions give the same residual to 1e-12; at the
/// wall the image residual exceeds the plain one. The measured values go to docs/method.md §6.
#[test]
fn cylinder_images_leave_a_measured_residual() {
    let radius = 6.0;
    let cyl = WallShape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, radius, None).unwrap());
    let mut rng = Rng::new(19);
    let mut pts = Vec::new();
    while pts.len() < 300 {
        let x = Vec3::new(
            rng.uniform() * 12.0 - 6.0,
            rng.uniform() * 12.0 - 6.0,
            rng.uniform() * 6.0,
        );
        if x.truncate().length() < radius - 0.3 {
            pts.push(x);
        }
    }
    let n = pts.len();
    let mut f = frame(particles_at(&pts));
    f.pairs.torque_i = Some(Vec::new());
    f.pairs.torque_j = Some(Vec::new());
    for i in 0..n {
        for j in (i + 1)..n {
            if (pts[j] - pts[i]).length() < 1.0 {
                f.pairs.i.push(i as u32);
                f.pairs.j.push(j as u32);
                f.pairs.force.push(rng.normal_vec(1.0));
                f.pairs.torque_i.as_mut().unwrap().push(rng.normal_vec(0.2));
                f.pairs.torque_j.as_mut().unwrap().push(rng.normal_vec(0.2));
            }
        }
    }
    f.walls.torque = Some(Vec::new());
    for (i, x) in pts.iter().enumerate() {
        let rho = x.truncate().length();
        if rho > radius - 0.5 {
            let e = Vec3::new(x.x / rho, x.y / rho, 0.0);
            f.walls.particle.push(i as u32);
            f.walls.wall.push(0);
            f.walls.force.push(-e * (1.0 + rng.uniform()) + rng.normal_vec(0.3));
            f.walls.point.push(Vec3::new(e.x * radius, e.y * radius, x.z));
            f.walls.normal.push(e);
            f.walls.torque.as_mut().unwrap().push(rng.normal_vec(0.1));
        }
    }
    let g = Vec3::new(0.0, 0.0, -1.0);
    let scale = 0.01;
    let frames = moving_frames(&f, g, scale, 0.25, 23, |_, x| {
        let e = Vec3::new(x.x, x.y, 0.0).normalize();
        Vec3::new(e.x * radius, e.y * radius, x.z)
    });
    // At the wall, half a diameter inside, one kernel radius inside; the axis (farther than
    // 4 from the wall: no image weight reaches it).
    let probes = [
        [radius, 0.0, 3.0],
        [0.0, radius - 0.5, 3.0],
        [radius - 1.0, 0.0, 3.0],
        [0.0, 0.0, 3.0],
    ];
    let fields = [Field::Rho, Field::ResMass, Field::ResMom];
    let worst = |b: BoundaryOptions| -> Vec<(f64, f64)> {
        let t = run(
            frames.clone(),
            &probes,
            &fields,
            TimeKernel::johnson_sb(4.0, 1.0).unwrap(),
            b,
            g * scale,
        );
        (0..probes.len())
            .map(|row| {
                let rho = t.get(row, "rho");
                (
                    t.get(row, "res_mass").abs() / rho,
                    vector(&t, row, "res_mom").length() / (rho * scale),
                )
            })
            .collect()
    };
    let plain = worst(BoundaryOptions {
        walls: vec![cyl.clone()],
        ..Default::default()
    });
    eprintln!("cylinder R = {radius}, plain kernel + rays: (|res_mass|/rho, |res_mom|/(rho g)) per probe = {plain:?}");
    for mode in [MirrorMode::Naive, MirrorMode::VolumePreserving] {
        let imaged = worst(BoundaryOptions {
            mirror: mode,
            images: ImageScope::All,
            walls: vec![cyl.clone()],
            ..Default::default()
        });
        eprintln!("cylinder R = {radius}, {mode:?} images for every field: {imaged:?}");
        let axis = probes.len() - 1;
        assert!((imaged[axis].1 - plain[axis].1).abs() <= 1e-12 * plain[axis].1.max(1e-300) + 1e-15);
        assert!(imaged[0].1 > plain[0].1, "{mode:?}: {:?} vs {:?}", imaged[0], plain[0]);
    }
}
