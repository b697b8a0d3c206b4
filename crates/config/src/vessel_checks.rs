//! Geometry of a `simulate` config that cannot be meant: the insertion region, the walls and
//! the sink checked against each other before a particle is inserted.
//!
//! The insertion region holds whole spheres (centres are drawn in the region shrunk by the
//! radius, `grainfield_dem::insert`), so a region inside the vessel puts every particle
//! inside it. Refused, each naming the key to change:
//! - a region reaching outside a cylinder wall (particles start outside the vessel and are
//!   shot back in: 25× the kinetic energy of a settled bed);
//! - a region on the wrong side of a plane or plate (below the floor);
//! - a plate whose hole is as wide as the cylinder it closes (the floor holds nothing);
//! - a region reaching below the `[sink]` (those particles are removed at t = 0; all of them
//!   when the sink is above the region).
//!
//! Only walls in place at t = 0 (`active_from` absent or ≤ 0) bound the region, and only
//! cylinders along z and planes and plates across z are compared with each other (the
//! vessels grainfield's presets build); other orientations are not checked.

use crate::simulate::{RegionConfig, SimulateConfig};
use crate::walls::WallShapeConfig;

/// A refusal: the key to change and what is wrong.
pub type Finding = (String, String);

/// The region's lowest and highest z.
fn z_range(region: &RegionConfig) -> [f64; 2] {
    match region {
        RegionConfig::Box { lo, hi } => [lo[2], hi[2]],
        RegionConfig::Cylinder { z, .. } => *z,
    }
}

/// The farthest distance of any point of the region from the vertical line through `axis`.
fn farthest_from(region: &RegionConfig, [x, y]: [f64; 2]) -> f64 {
    match region {
        RegionConfig::Box { lo, hi } => {
            let dx = (x - lo[0]).abs().max((x - hi[0]).abs());
            let dy = (y - lo[1]).abs().max((y - hi[1]).abs());
            dx.hypot(dy)
        }
        RegionConfig::Cylinder { center, radius, .. } => (center[0] - x).hypot(center[1] - y) + radius,
    }
}

/// Unit vector along `v`, when it is one of ±z (to 1e-12).
fn along_z(v: [f64; 3]) -> Option<f64> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 0.0 && v[0].abs() <= 1e-12 * n && v[1].abs() <= 1e-12 * n).then(|| v[2].signum())
}

/// The first refusal for `c`, in the order of the module head (`None` when the geometry is
/// sound or there is no insertion).
pub fn check(c: &SimulateConfig) -> Option<Finding> {
    let region = &c.insertion.as_ref()?.region;
    let z = z_range(region);
    let at_start = |k: usize| c.walls[k].active_from.is_none_or(|t| t <= 0.0);
    let cylinders: Vec<(usize, [f64; 2], f64)> = (0..c.walls.len())
        .filter_map(|k| match &c.walls[k].shape {
            WallShapeConfig::Cylinder {
                origin, axis, radius, ..
            } if along_z(*axis).is_some() => Some((k, [origin[0], origin[1]], *radius)),
            _ => None,
        })
        .collect();
    for &(k, axis, radius) in cylinders.iter().filter(|(k, ..)| at_start(*k)) {
        let far = farthest_from(region, axis);
        if far > radius * (1.0 + 1e-12) {
            return Some((
                "insertion.region".into(),
                format!(
                    "reaches {far} from the axis of the cylinder walls[{k}] (radius {radius}): particles would start outside the vessel; keep the region within the cylinder"
                ),
            ));
        }
    }
    for (k, w) in c.walls.iter().enumerate() {
        let (point, normal, hole) = match &w.shape {
            WallShapeConfig::Plane { point, normal } => (point, normal, None),
            WallShapeConfig::Plate {
                point,
                normal,
                hole_radius,
            } => (point, normal, Some(*hole_radius)),
            _ => continue,
        };
        let Some(up) = along_z(*normal) else { continue };
        if let Some(h) = hole {
            for &(j, axis, radius) in &cylinders {
                let off = (point[0] - axis[0]).hypot(point[1] - axis[1]);
                if h >= radius + off {
                    return Some((
                        format!("walls[{k}].hole_radius"),
                        format!(
                            "the hole (radius {h}) covers the whole cross-section of the cylinder walls[{j}] (radius {radius}): the plate holds nothing; make the hole smaller than the cylinder"
                        ),
                    ));
                }
            }
        }
        // The material side is where the normal points: z above the plane for up = +1.
        let depth = if up > 0.0 { z[0] - point[2] } else { point[2] - z[1] };
        if at_start(k) && depth < 0.0 {
            let side = if up > 0.0 { "below" } else { "above" };
            return Some((
                "insertion.region".into(),
                format!(
                    "the region (z from {} to {}) reaches {} {side} the {} walls[{k}] at z = {}: particles would start outside the vessel",
                    z[0],
                    z[1],
                    -depth,
                    if hole.is_some() { "plate" } else { "plane" },
                    point[2]
                ),
            ));
        }
    }
    if let Some(sink) = &c.sink {
        if sink.z >= z[1] {
            return Some((
                "sink.z".into(),
                format!(
                    "the sink at z = {} is above the whole insertion region (z from {} to {}): every particle would be removed at t = 0; put the sink below the vessel",
                    sink.z, z[0], z[1]
                ),
            ));
        }
        if sink.z > z[0] {
            return Some((
                "insertion.region".into(),
                format!(
                    "the region reaches z = {}, below the sink at z = {}: the particles inserted there would be removed at t = 0; start the region above the sink",
                    z[0], sink.z
                ),
            ));
        }
    }
    None
}
