//! A field's values do not depend on which other fields are asked for. The averager keeps only
//! the sums the requested fields need (for the item-major traversal, one array of slots per
//! pass-2 sum, laid out from the field list), so a sum read from the wrong array, or one left
//! out, shows as a column that changes with the field list. Each field alone, and a few
//! groups, against all fields at once: every shared column equal bit for bit, for both
//! traversals, with Zhu–Yu rays, Weinhart's branches, mirror images for the densities and
//! images for every field, fluctuations at the probe and at the particle, three frames under
//! an S_B time kernel (non-zero weight rates), and grid and cylindrical probes.
//!
//! Bit for bit, not to round-off, because the same sums are added in the same order whatever
//! the field list, with one exception the test states: when T_c is the only contact term, the
//! item-major traversal adds ψ (d ⊗ f) with d ⊗ f formed once per contact, instead of
//! (ψ d) ⊗ f, which rounds differently. A list without any other contact term (M, M_c, M′,
//! q_E, Γ, res_ang, res_energy, the fabric, Z, the parts of T_c) is therefore compared bit for
//! bit with all the fields but those, and that run with all the fields to 1e-13 of each
//! column's largest magnitude (so that the T_c-alone path is checked against the other too).

mod common;

use common::*;
use grainfield_cg::boundary::{BoundaryOptions, ImageScope, MirrorMode, Treatment};
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::probe::{CylindricalMode, ProbeSet};
use grainfield_cg::{Averager, AveragerOptions, FieldTable, Fluctuation, Traversal};
use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::WallShape;
use grainfield_core::{Frame, Vec3};

/// The fields with contact terms besides T_c (see the module head).
const CONTACT_TERMS_BEYOND_TC: [Field; 11] = [
    Field::M,
    Field::MC,
    Field::Mp,
    Field::QE,
    Field::Gamma,
    Field::ResAng,
    Field::ResEnergy,
    Field::Fabric,
    Field::Coordination,
    Field::TCNormal,
    Field::TCTangential,
];

fn floor() -> WallShape {
    WallShape::Plane(Plane::new(Vec3::ZERO, Vec3::Z).unwrap())
}

/// Moving particles above a floor with random pair forces and torques, and wall contacts with
/// torques for those that touch the floor.
fn bed(seed: u64) -> Frame {
    let mut rng = Rng::new(seed);
    let n = 60;
    let pts: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.uniform() * 4.0, rng.uniform() * 4.0, 0.3 + rng.uniform() * 3.0))
        .collect();
    let mut f = frame(particles_at(&pts));
    for i in 0..n {
        f.particles.velocity[i] = rng.normal_vec(0.5);
        f.particles.spin[i] = rng.normal_vec(0.5);
    }
    let pairs = random_pairs(&mut rng, &pts);
    let walls = floor_contacts(&mut rng, &pts);
    f.pairs = pairs;
    f.walls = walls;
    f
}

/// One configuration of the averager, all but the field list.
struct Case {
    name: &'static str,
    treatment: Treatment,
    mirror: MirrorMode,
    images: ImageScope,
    fluctuation: Fluctuation,
    probes: ProbeSet,
}

fn run(case: &Case, traversal: Traversal, fields: &[Field], frames: &[Frame]) -> FieldTable {
    let options = AveragerOptions {
        fields: fields.to_vec(),
        fluctuation: case.fluctuation,
        particle_density: Some(6.0 / std::f64::consts::PI),
        parallel: true,
        boundary: BoundaryOptions {
            treatment: case.treatment,
            mirror: case.mirror,
            images: case.images,
            walls: vec![floor()],
            derive_wall_torque: true,
            ..Default::default()
        },
        gravity: Vec3::new(0.0, 0.0, -1.0),
        traversal,
        ..Default::default()
    };
    Averager::new(
        SpaceKernel::gaussian(0.4).unwrap(),
        TimeKernel::johnson_sb(0.6, 1.0).unwrap(),
        case.probes.clone(),
        options,
    )
    .unwrap_or_else(|e| panic!("{}: {fields:?}: {e}", case.name))
    .run(frames.iter().cloned().map(Ok::<_, String>), &[0.5], &|_| {})
    .unwrap()
}

/// Every column of `part` equals the column of that name in `whole` bit for bit (NaN where
/// ρ = 0 equals NaN); returns how many values were non-zero.
fn assert_same_columns(part: &FieldTable, whole: &FieldTable, what: &str) -> usize {
    assert_eq!(part.rows.len(), whole.rows.len(), "{what}: rows");
    let mut nonzero = 0;
    for (c, name) in part.columns.iter().enumerate() {
        let k = whole
            .column(name)
            .unwrap_or_else(|| panic!("{what}: no column {name} with all fields"));
        for (r, (a, b)) in part.rows.iter().zip(&whole.rows).enumerate() {
            let (a, b) = (a[c], b[k]);
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{what}: column {name}, row {r}: {a:e} alone, {b:e} with all fields"
            );
            nonzero += usize::from(a != 0.0 && a.is_finite());
        }
    }
    nonzero
}

/// Every column of `part` equals the column of that name in `whole` to 1e-13 of the column's
/// largest magnitude: the two differ only by the rounding of ψ (d ⊗ f) against (ψ d) ⊗ f, one
/// rounding of 1.1e-16 relative per term, summed over at most a few hundred terms per sample.
fn assert_close_columns(part: &FieldTable, whole: &FieldTable, what: &str) {
    for (c, name) in part.columns.iter().enumerate() {
        let k = whole.column(name).unwrap();
        let scale = whole
            .rows
            .iter()
            .map(|r| r[k].abs())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        for (r, (a, b)) in part.rows.iter().zip(&whole.rows).enumerate() {
            let (a, b) = (a[c], b[k]);
            assert!(
                (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-13 * scale,
                "{what}: column {name}, row {r}: {a:e}, {b:e} with all fields (scale {scale:e})"
            );
        }
    }
}

#[test]
fn each_field_has_the_same_bits_whatever_else_is_asked() {
    let frames: Vec<Frame> = (0..3)
        .map(|k| {
            let mut f = bed(70 + k);
            f.step = k as i64;
            f.time = 0.5 * k as f64;
            f
        })
        .collect();
    let grid = ProbeSet::grid([0.0, 0.0, 0.1], [4.0, 4.0, 3.3], [5, 4, 5]).unwrap();
    let rings = ProbeSet::cylindrical(
        [2.0, 2.0, 0.0],
        [0.0, 0.0, 1.0],
        &[0.0, 0.7, 1.9],
        &[0.4, 1.5, 3.0],
        CylindricalMode::Azimuthal,
        8,
    )
    .unwrap();
    let cases = [
        Case {
            name: "Zhu–Yu rays, density images",
            treatment: Treatment::ZhuYu,
            mirror: MirrorMode::VolumePreserving,
            images: ImageScope::Densities,
            fluctuation: Fluctuation::AtProbe,
            probes: grid.clone(),
        },
        Case {
            name: "Weinhart, naive images, fluctuations at the particle",
            treatment: Treatment::Weinhart,
            mirror: MirrorMode::Naive,
            images: ImageScope::Densities,
            fluctuation: Fluctuation::AtParticle,
            probes: grid.clone(),
        },
        Case {
            name: "images for every field",
            treatment: Treatment::ZhuYu,
            mirror: MirrorMode::VolumePreserving,
            images: ImageScope::All,
            fluctuation: Fluctuation::AtProbe,
            probes: grid,
        },
        Case {
            name: "cylindrical rings, no images",
            treatment: Treatment::ZhuYu,
            mirror: MirrorMode::Off,
            images: ImageScope::Densities,
            fluctuation: Fluctuation::AtProbe,
            probes: rings,
        },
    ];
    let tc_alone: Vec<Field> = Field::ALL
        .into_iter()
        .filter(|f| !CONTACT_TERMS_BEYOND_TC.contains(f))
        .collect();
    let mut lists: Vec<Vec<Field>> = Field::ALL.iter().map(|f| vec![*f]).collect();
    lists.extend([
        // The real-frame benchmark's fields.
        vec![Field::Rho, Field::Phi, Field::U, Field::TKin, Field::TC],
        vec![Field::TC, Field::MC, Field::QE],
        vec![Field::TB, Field::MB, Field::ForceDensity, Field::ResMom],
        vec![Field::Kf, Field::GranularTemperature, Field::RotationalTemperature],
    ]);
    for case in &cases {
        for traversal in [Traversal::ItemMajor, Traversal::ProbeMajor] {
            let all = run(case, traversal, &Field::ALL, &frames);
            let without = run(case, traversal, &tc_alone, &frames);
            assert_close_columns(&without, &all, &format!("{}, {traversal:?}, T_c alone", case.name));
            let mut nonzero = 0;
            for fields in &lists {
                let reference = if fields.iter().any(|f| CONTACT_TERMS_BEYOND_TC.contains(f)) {
                    &all
                } else {
                    &without
                };
                let what = format!("{}, {traversal:?}, {fields:?}", case.name);
                nonzero += assert_same_columns(&run(case, traversal, fields, &frames), reference, &what);
            }
            // The comparison saw values, not a table of zeros.
            assert!(
                nonzero > 1_000,
                "{}, {traversal:?}: {nonzero} non-zero values",
                case.name
            );
        }
    }
}
