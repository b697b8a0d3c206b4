//! VTK XML output that ParaView opens: averaged fields on Cartesian grids (`.vti`), on
//! cylindrical grids (`.vts`, structured grid with the real point coordinates) and on point
//! lists (`.vtu`); DEM particle frames and contact networks (`.vtu`); `.pvd` collections over
//! time.
//!
//! Every data array is binary: base64 inline, uncompressed, `header_type="UInt64"`,
//! little-endian, `Float64` values (`Int64` ids, `UInt8` cell types). Tensors are 9-component
//! arrays in **row-major** order, component k = T_ab with a = k / 3, b = k % 3 (a = plane normal,
//! b = force direction, docs/method.md §1), named by `ComponentName0…8` (`xx`, `xy`, …).
//!
//! - [`fields`]: [`write_fields`], [`write_field_series`] with [`FieldGrid`].
//! - [`frames`]: [`write_particles_vtu`], [`write_contacts_vtu`], [`FrameVtkSeries`].
//! - [`write_pvd`]: a `.pvd` collection.

pub mod fields;
pub mod frames;
pub mod xml;

use std::fmt::Write as _;
use std::path::Path;

pub use fields::{table_times, write_field_series, write_fields, CartesianGrid, CylindricalGrid, FieldGrid};
pub use frames::{write_contacts_vtu, write_particles_vtu, FrameVtkSeries};

use crate::atomic::TextFile;
use crate::error::IoError;
use crate::mercury::text::fmt_f64;
use xml::{data_array, escape, Values};

/// Writes a `.pvd` collection: one `DataSet` per (time, file name relative to the `.pvd`).
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<(), IoError> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, file) in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            fmt_f64(intended_time(*t)),
            escape(file)
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    let mut f = TextFile::create(path)?;
    f.write_str(&s)?;
    f.commit()
}

/// The time as the user meant it: the shortest decimal of at most 15 significant digits whose
/// f64 is within one ulp of `t`, else `t` itself. Frame times are made as step · dt, whose
/// rounding leaves e.g. 5100 · 0.001 = 5.1000000000000005, one ulp above 5.1; 15 digits is
/// what every f64 keeps through a decimal round trip, so a time that is a one-ulp neighbour
/// of a ≤ 15-digit decimal is taken to be that decimal (ParaView shows it as typed).
fn intended_time(t: f64) -> f64 {
    if !t.is_finite() || t == 0.0 {
        return t;
    }
    for digits in 1..=15 {
        let Ok(y) = format!("{:.*e}", digits - 1, t).parse::<f64>() else {
            continue;
        };
        if y.signum() == t.signum() && y.to_bits().abs_diff(t.to_bits()) <= 1 {
            return y;
        }
    }
    t
}

/// `<Points>` of an unstructured grid.
pub(crate) fn unstructured_points(s: &mut String, xyz: &[f64]) {
    s.push_str("<Points>\n");
    data_array(s, "Points", 3, Values::F64(xyz), None, None);
    s.push_str("</Points>\n");
}

/// `<Cells>` of an unstructured grid: connectivity, end offsets, VTK cell types.
pub(crate) fn cells(s: &mut String, connectivity: &[i64], offsets: &[i64], types: &[u8]) {
    s.push_str("<Cells>\n");
    data_array(s, "connectivity", 1, Values::I64(connectivity), None, None);
    data_array(s, "offsets", 1, Values::I64(offsets), None, None);
    data_array(s, "types", 1, Values::U8(types), None, None);
    s.push_str("</Cells>\n");
}

#[cfg(test)]
mod pvd_tests {
    use super::intended_time;

    #[test]
    fn step_times_print_as_meant() {
        // 5100 · 0.001 is one ulp above 5.1 in f64.
        let t = 5100.0 * 0.001;
        assert_eq!(format!("{t:?}"), "5.1000000000000005");
        assert_eq!(format!("{:?}", intended_time(t)), "5.1");
        assert_eq!(format!("{:?}", intended_time(3.0 * 0.1)), "0.3");
        assert_eq!(format!("{:?}", intended_time(-5100.0 * 0.001)), "-5.1");
        // Times that are not a neighbour of a short decimal are kept to the bit.
        for t in [std::f64::consts::PI, 1.0 / 3.0, 5.1, 0.0, 1e-300, 123456.789] {
            assert_eq!(intended_time(t).to_bits(), t.to_bits(), "{t:?}");
        }
    }
}
