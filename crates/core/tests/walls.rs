//! Wall geometry: distances, closest points, contact normals (particle → wall) and images for
//! every shape, including the rim edge of a plate's orifice.

use grainfield_core::wall::cone::Cone;
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::plate::Plate;
use grainfield_core::wall::{MirrorMode, WallShape};
use grainfield_core::Vec3;

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-12
}

#[test]
fn plane_distance_contact_and_mirror() {
    let w = WallShape::Plane(Plane::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 2.0)).unwrap());
    let x = Vec3::new(0.3, -0.2, 1.4);
    assert!((w.signed_distance(x) - 0.4).abs() < 1e-15);
    let c = w.contact(x, 0.5).unwrap();
    assert!(close(c.point, Vec3::new(0.3, -0.2, 1.0)) && close(c.normal, -Vec3::Z));
    assert!((c.overlap - 0.1).abs() < 1e-15);
    assert!(w.contact(x, 0.39).is_none());
    assert!(close(
        w.mirror(x, MirrorMode::default()).unwrap(),
        Vec3::new(0.3, -0.2, 0.6)
    ));
    assert!(close(
        w.mirror_velocity(x, Vec3::new(1.0, 2.0, 3.0)),
        Vec3::new(1.0, 2.0, -3.0)
    ));
}

/// The hopper bottom: a sphere over the plate touches its face, one over the hole touches
/// nothing unless it reaches the rim, and a rim contact's normal points from the centre to the
/// rim point. No image across the hole.
#[test]
fn plate_face_rim_and_hole() {
    let p = Plate::new(Vec3::ZERO, Vec3::Z, 4.0).unwrap();
    let w = WallShape::Plate(p);
    let face = w.contact(Vec3::new(6.0, 0.0, 0.45), 0.5).unwrap();
    assert!(close(face.normal, -Vec3::Z) && (face.overlap - 0.05).abs() < 1e-15);
    assert!(
        w.contact(Vec3::new(1.0, 0.0, 0.1), 0.5).is_none(),
        "over the hole, away from the rim"
    );
    let x = Vec3::new(3.8, 0.0, 0.3);
    let rim = w.contact(x, 0.5).unwrap();
    assert!(close(rim.point, Vec3::new(4.0, 0.0, 0.0)));
    let expect = (Vec3::new(4.0, 0.0, 0.0) - x).normalize();
    assert!(close(rim.normal, expect));
    assert!((rim.overlap - (0.5 - (0.2f64 * 0.2 + 0.09).sqrt())).abs() < 1e-15);
    assert!(w.mirror(Vec3::new(1.0, 1.0, 0.5), MirrorMode::default()).is_none());
    assert!(close(
        w.mirror(Vec3::new(5.0, 0.0, 0.5), MirrorMode::default()).unwrap(),
        Vec3::new(5.0, 0.0, -0.5)
    ));
}

/// docs/method.md §6: the cylinder's images: volume-preserving √(2R² − ρ²), naive 2R − ρ, same θ, z.
#[test]
fn cylinder_inside_and_images() {
    let w = WallShape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, 15.0, None).unwrap());
    let x = Vec3::new(0.0, 14.7, 3.0);
    assert!((w.signed_distance(x) - 0.3).abs() < 1e-12);
    let c = w.contact(x, 0.5).unwrap();
    assert!(close(c.normal, Vec3::Y) && close(c.point, Vec3::new(0.0, 15.0, 3.0)));
    let vp = w.mirror(x, MirrorMode::VolumePreserving).unwrap();
    assert!(close(vp, Vec3::new(0.0, (450.0f64 - 14.7 * 14.7).sqrt(), 3.0)));
    let naive = w.mirror(x, MirrorMode::Naive).unwrap();
    assert!(close(naive, Vec3::new(0.0, 15.3, 3.0)));
    let finite = WallShape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, 15.0, Some((0.0, 10.0))).unwrap());
    assert!(finite.contact(Vec3::new(0.0, 14.7, 11.0), 0.5).is_none());
}

/// A cone of half-angle 45° with radius 1 at the origin: the wall at z = 1 has radius 2; a
/// point on the axis side of the wall is inside, its contact normal points outward-down.
#[test]
fn cone_distance_and_normal() {
    let a = std::f64::consts::FRAC_PI_4;
    let w = WallShape::Cone(Cone::new(Vec3::ZERO, Vec3::Z, 1.0, a, None).unwrap());
    let x = Vec3::new(1.8, 0.0, 1.0);
    let d = w.signed_distance(x);
    assert!((d - 0.2 * a.cos()).abs() < 1e-12, "{d}");
    let c = w.contact(x, 0.5).unwrap();
    assert!(close(c.normal, Vec3::new(a.cos(), 0.0, -a.sin())));
    assert!((w.signed_distance(c.point)).abs() < 1e-12);
    let m = w.mirror(x, MirrorMode::default()).unwrap();
    assert!((w.signed_distance(m) + d).abs() < 1e-12);
}
