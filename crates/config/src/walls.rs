//! `[[walls]]` tables: one description of a vessel for the DEM and the averaging configs.
//!
//! ```toml
//! [[walls]]
//! type = "plane"                    # material on the side the normal points to
//! point = [0.0, 0.0, 0.0]
//! normal = [0.0, 0.0, 1.0]
//! [[walls]]
//! type = "plate"                    # a plane with a circular hole (the hopper bottom)
//! point = [0.0, 0.0, 0.0]
//! normal = [0.0, 0.0, 1.0]
//! hole_radius = 4.0
//! [[walls]]
//! type = "cylinder"                 # material inside
//! origin = [0.0, 0.0, 0.0]
//! axis = [0.0, 0.0, 1.0]
//! radius = 15.0
//! # extent = [0.0, 60.0]            # optional axial range
//! [[walls]]
//! type = "cone"                     # material inside; radius grows along the axis
//! origin = [0.0, 0.0, 0.0]
//! axis = [0.0, 0.0, 1.0]
//! radius = 4.0                      # at the origin
//! half_angle = 30.0                 # degrees
//! ```
//!
//! Every table may also carry `name` (for messages and outputs) and the DEM's switching
//! times `active_from` / `active_until` (simulated time; the averaging ignores them).

use grainfield_core::wall::cone::Cone;
use grainfield_core::wall::cylinder::Cylinder;
use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::plate::Plate;
use grainfield_core::wall::WallShape;
use grainfield_core::Vec3;
use serde::{Deserialize, Serialize};

/// One `[[walls]]` table. Unknown keys are rejected (the common keys are taken out first, the
/// rest must match the shape's keys exactly).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(try_from = "toml::Table")]
pub struct WallConfig {
    /// Optional name.
    #[serde(default)]
    pub name: Option<String>,
    /// The wall exists from this time on (DEM only; default: always).
    #[serde(default)]
    pub active_from: Option<f64>,
    /// The wall is removed at this time (DEM only; e.g. the plug under an orifice).
    #[serde(default)]
    pub active_until: Option<f64>,
    /// The shape.
    pub shape: WallShapeConfig,
}

impl TryFrom<toml::Table> for WallConfig {
    type Error = String;

    fn try_from(mut table: toml::Table) -> Result<Self, String> {
        let mut number = |key: &str| -> Result<Option<f64>, String> {
            match table.remove(key) {
                None => Ok(None),
                Some(toml::Value::Float(x)) => Ok(Some(x)),
                Some(toml::Value::Integer(i)) => Ok(Some(i as f64)),
                Some(other) => Err(format!(
                    "wall key `{key}`: expected a number, found {}",
                    other.type_str()
                )),
            }
        };
        let active_from = number("active_from")?;
        let active_until = number("active_until")?;
        let name = match table.remove("name") {
            None => None,
            Some(toml::Value::String(s)) => Some(s),
            Some(other) => {
                return Err(format!(
                    "wall key `name`: expected a string, found {}",
                    other.type_str()
                ))
            }
        };
        let shape =
            WallShapeConfig::deserialize(toml::Value::Table(table)).map_err(|e| format!("wall: {}", e.message()))?;
        Ok(WallConfig {
            name,
            active_from,
            active_until,
            shape,
        })
    }
}

/// The shape of a wall, tagged by `type`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum WallShapeConfig {
    /// Infinite plane; `normal` points into the material.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Normal into the material (normalised on use).
        normal: [f64; 3],
    },
    /// Plane with a circular hole centred at `point`.
    Plate {
        /// Hole centre, on the plane.
        point: [f64; 3],
        /// Normal into the material.
        normal: [f64; 3],
        /// Hole radius (0 for a closed plate).
        hole_radius: f64,
    },
    /// Inner surface of a cylinder, material inside.
    Cylinder {
        /// A point on the axis.
        origin: [f64; 3],
        /// Axis direction.
        axis: [f64; 3],
        /// Radius.
        radius: f64,
        /// Optional axial range [from, to] along the axis from `origin`.
        #[serde(default)]
        extent: Option<[f64; 2]>,
    },
    /// Inner surface of a cone, material inside.
    Cone {
        /// A point on the axis where the radius is `radius`.
        origin: [f64; 3],
        /// Axis direction (the radius grows along it).
        axis: [f64; 3],
        /// Radius at `origin`.
        radius: f64,
        /// Half-angle in degrees.
        half_angle: f64,
        /// Optional axial range.
        #[serde(default)]
        extent: Option<[f64; 2]>,
    },
}

impl WallConfig {
    /// The geometric shape, or a message saying which value is wrong.
    pub fn shape(&self) -> Result<WallShape, String> {
        let v = Vec3::from_array;
        let ext = |e: &Option<[f64; 2]>| e.map(|[a, b]| (a, b));
        match &self.shape {
            WallShapeConfig::Plane { point, normal } => Plane::new(v(*point), v(*normal))
                .map(WallShape::Plane)
                .ok_or("plane: normal must be non-zero".into()),
            WallShapeConfig::Plate {
                point,
                normal,
                hole_radius,
            } => Plate::new(v(*point), v(*normal), *hole_radius)
                .map(WallShape::Plate)
                .ok_or("plate: normal must be non-zero and hole_radius >= 0".into()),
            WallShapeConfig::Cylinder {
                origin,
                axis,
                radius,
                extent,
            } => Cylinder::new(v(*origin), v(*axis), *radius, ext(extent))
                .map(WallShape::Cylinder)
                .ok_or("cylinder: axis must be non-zero and radius > 0".into()),
            WallShapeConfig::Cone {
                origin,
                axis,
                radius,
                half_angle,
                extent,
            } => Cone::new(v(*origin), v(*axis), *radius, half_angle.to_radians(), ext(extent))
                .map(WallShape::Cone)
                .ok_or("cone: axis must be non-zero, radius >= 0 and |half_angle| < 90 degrees".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        walls: Vec<WallConfig>,
    }

    /// The `[[walls]]` example of the walls issue parses as written and builds every shape.
    #[test]
    fn walls_tables_parse_as_documented() {
        let doc: Doc = toml::from_str(
            r#"
            [[walls]]
            type = "plane"
            point = [0.0, 0.0, 0.0]
            normal = [0.0, 0.0, 1.0]
            [[walls]]
            type = "plate"
            point = [0.0, 0.0, 0.0]
            normal = [0.0, 0.0, 1.0]
            hole_radius = 4.0
            active_until = 80.0
            [[walls]]
            type = "cylinder"
            origin = [0.0, 0.0, 0.0]
            axis = [0.0, 0.0, 1.0]
            radius = 15.0
            [[walls]]
            type = "cone"
            origin = [0.0, 0.0, 0.0]
            axis = [0.0, 0.0, 1.0]
            radius = 4.0
            half_angle = 30.0
            "#,
        )
        .unwrap();
        assert_eq!(doc.walls.len(), 4);
        assert_eq!(doc.walls[1].active_until, Some(80.0));
        for w in &doc.walls {
            w.shape().unwrap();
        }
        let bad: Result<Doc, _> =
            toml::from_str("[[walls]]\ntype = \"plane\"\npoint = [0,0,0]\nnormal = [0,0,1]\nradius = 3.0\n");
        let message = bad.unwrap_err().to_string();
        assert!(message.contains("radius"), "{message}");
    }
}
