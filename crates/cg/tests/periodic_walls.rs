//! A periodic axis that a wall closes: why the averaging configs refuse it.
//!
//! A periodic box in x lets the kernel see, near x = lo, the ghost r_i − L_x e_x of every
//! particle near x = hi (docs/method.md §12 case 11 needs exactly this for a laterally
//! periodic bed). Inside a cylinder along z that closes x, there is no material beyond the
//! wall: the ghost of a particle at the +x wall lies outside the −x wall, and its Zhu–Yu
//! boundary ray (from the centre through the contact point along n, §5) runs from there
//! into the vessel. So a probe inside the vessel next to the −x wall gets mass and wall
//! stress from a particle at the other side, 7 diameters away: the fields change with the
//! periodic flag although the vessel is closed (the change the issue saw on the axis of a
//! hopper whose box matched its cylinder). Not right: `grainfield_config::average` refuses
//! a periodic axis closed by a wall, naming both.

use grainfield_cg::boundary::BoundaryOptions;
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::{Averager, AveragerOptions, ProbeSet};
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::WallShape;
use grainfield_core::{Frame, Particles, SimBox, Vec3, WallContacts};

/// ρ and T_xx at the probe (−3.8, 0, 0) next to the −x wall of a cylinder of radius 4 with
/// one particle at (3.5, 0, 0) touching the +x wall (force −x on it), with or without a
/// periodic x box [−4, 4].
fn rho_and_txx_near_the_far_wall(periodic: bool) -> (f64, f64) {
    let mut particles = Particles::default();
    particles.push_sphere(1, Vec3::new(3.5, 0.0, 0.0), Vec3::ZERO, Vec3::ZERO, 0.5, 1.0);
    let f = Frame {
        particles,
        walls: WallContacts {
            particle: vec![0],
            wall: vec![0],
            force: vec![Vec3::new(-1.0, 0.0, 0.0)],
            point: vec![Vec3::new(4.0, 0.0, 0.0)],
            // From the particle towards the wall (out of the material), as the DEM writes it.
            normal: vec![Vec3::X],
            torque: Some(vec![Vec3::ZERO]),
            ..Default::default()
        },
        ..Default::default()
    };
    let cylinder = Cylinder::new(Vec3::ZERO, Vec3::Z, 4.0, None).unwrap();
    let options = AveragerOptions {
        fields: vec![Field::Rho, Field::T],
        particle_density: Some(6.0 / std::f64::consts::PI),
        parallel: false,
        boundary: BoundaryOptions {
            walls: vec![WallShape::Cylinder(cylinder)],
            periodic_box: periodic.then_some(SimBox {
                lo: Vec3::new(-4.0, -4.0, -4.0),
                hi: Vec3::new(4.0, 4.0, 4.0),
                periodic: [true, false, false],
            }),
            periodic_flags: periodic.then_some([true, false, false]),
            ..Default::default()
        },
        ..Default::default()
    };
    // Gaussian w = 0.25, cut at 0.75: the particle itself is 7.3 from the probe.
    let kernel = SpaceKernel::gaussian(0.25).unwrap();
    let avg = Averager::new(
        kernel,
        TimeKernel::None,
        ProbeSet::points(&[[-3.8, 0.0, 0.0]]).unwrap(),
        options,
    )
    .unwrap();
    let t = avg.run(std::iter::once(Ok::<_, String>(f)), &[0.0], &|_| {}).unwrap();
    let col = |name: &str| t.rows[0][t.column(name).unwrap()];
    (col("rho"), col("T_xx"))
}

// Proves: without the periodic flag nothing reaches a probe 7.3 d from the only particle
// (ρ = T_xx = 0 exactly: the kernel is cut off); with it, the ghost across the wall gives
// that probe mass and the ghost's boundary ray gives it wall stress. A periodic axis closed
// by a wall counts material that is not there, so the configs refuse it.
#[test]
fn a_periodic_axis_closed_by_a_wall_sees_ghosts_across_the_wall() {
    assert_eq!(rho_and_txx_near_the_far_wall(false), (0.0, 0.0));
    let (rho, txx) = rho_and_txx_near_the_far_wall(true);
    // The ghost at (−4.5, 0, 0) is 0.7 from the probe, inside the 0.75 cut-off.
    assert!(rho > 0.0, "rho = {rho}");
    assert!(txx != 0.0, "T_xx = {txx}");
}
