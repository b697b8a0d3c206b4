//! Averaged fields ([`FieldTable`]) as VTK files: `.vti` on Cartesian grids, `.vts` on
//! cylindrical grids (structured grid with the real point coordinates), `.vtu` for point lists.
//!
//! Columns become point arrays: a scalar column (`rho`) a 1-component array; `NAME_a` for the
//! three components a of the table's basis (x y z, or r theta z) a 3-component array `NAME`;
//! `NAME_ab` for the nine (a, b) a 9-component array `NAME` in **row-major** order
//! (T_xx T_xy T_xz T_yx … T_zz: first index = plane normal, docs/method.md §1), with the component
//! names as `ComponentName0…8`. Vector and tensor components stay in the table's basis: for a
//! cylindrical table they are (r, θ, z) components at each point. Each file carries its time as
//! `FieldData/TimeValue`. Every array is appended raw binary (`<AppendedData encoding="raw">`,
//! [`super::xml`]): the bytes go to the file as they are, no base64.

use std::path::{Path, PathBuf};

use grainfield_core::math::basis_from_axis;
use grainfield_core::FieldTable;
use grainfield_core::Vec3;

use super::write_pvd;
use super::xml::{open_file, triple, AppendedData, Values};
use crate::error::IoError;

/// A Cartesian probe grid (`grainfield_cg::ProbeSet::grid`): probes at the centres of n cells
/// per axis over [min, max], x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct CartesianGrid {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
    /// Cells per axis.
    pub n: [usize; 3],
}

/// A cylindrical probe set (`grainfield_cg::ProbeSet::cylindrical`): rings at every (r, z),
/// r fastest; with `n_theta` (sectors mode) every ring has n_θ probes at θ = 2πk/n_θ, θ fastest.
/// θ = 0 lies along the first vector of [`basis_from_axis`].
#[derive(Clone, Debug, PartialEq)]
pub struct CylindricalGrid {
    /// A point on the axis.
    pub origin: [f64; 3],
    /// Axis direction.
    pub axis: [f64; 3],
    /// Radii, in probe order.
    pub radii: Vec<f64>,
    /// Heights along the axis, in probe order.
    pub heights: Vec<f64>,
    /// `Some(n_θ)` for the sectors mode (columns `r theta z`); `None` for ring averages
    /// (columns `r z`), drawn in the half-plane θ = 0.
    pub n_theta: Option<usize>,
}

/// Where the probes of a table are.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldGrid {
    /// Cartesian grid: `.vti`.
    Cartesian(CartesianGrid),
    /// Cylindrical grid: `.vts`.
    Cylindrical(CylindricalGrid),
    /// Point list (coordinates from the table's `x y z` columns): `.vtu`.
    Points,
}

impl FieldGrid {
    /// File extension of this grid's VTK files.
    pub fn extension(&self) -> &'static str {
        match self {
            FieldGrid::Cartesian(_) => "vti",
            FieldGrid::Cylindrical(_) => "vts",
            FieldGrid::Points => "vtu",
        }
    }
}

/// One point array built from table columns.
pub(crate) struct ArraySpec {
    pub name: String,
    pub columns: Vec<usize>,
    pub components: Option<Vec<String>>,
}

/// Groups the field columns (after the coordinates) into scalar, vector and tensor arrays.
pub(crate) fn array_specs(table: &FieldTable) -> Vec<ArraySpec> {
    let first = table
        .fields
        .first()
        .map_or_else(|| first_field_guess(table), |f| f.start);
    let cols = &table.columns;
    let mut out = Vec::new();
    let mut k = first;
    'outer: while k < cols.len() {
        for comps in [["x", "y", "z"], ["r", "theta", "z"]] {
            if let Some(base) = cols[k].strip_suffix(&format!("_{}{}", comps[0], comps[0])) {
                let names: Vec<String> = comps
                    .iter()
                    .flat_map(|a| comps.iter().map(move |b| format!("{a}{b}")))
                    .collect();
                if k + 9 <= cols.len() && (0..9).all(|m| cols[k + m] == format!("{base}_{}", names[m])) {
                    out.push(ArraySpec {
                        name: base.to_string(),
                        columns: (k..k + 9).collect(),
                        components: Some(names),
                    });
                    k += 9;
                    continue 'outer;
                }
            }
            if let Some(base) = cols[k].strip_suffix(&format!("_{}", comps[0])) {
                if k + 3 <= cols.len() && (0..3).all(|m| cols[k + m] == format!("{base}_{}", comps[m])) {
                    out.push(ArraySpec {
                        name: base.to_string(),
                        columns: (k..k + 3).collect(),
                        components: Some(comps.iter().map(|c| c.to_string()).collect()),
                    });
                    k += 3;
                    continue 'outer;
                }
            }
        }
        out.push(ArraySpec {
            name: cols[k].clone(),
            columns: vec![k],
            components: None,
        });
        k += 1;
    }
    out
}

fn first_field_guess(table: &FieldTable) -> usize {
    let coords = ["t", "x", "y", "z", "r", "theta"];
    table
        .columns
        .iter()
        .position(|c| !coords.contains(&c.as_str()))
        .unwrap_or(table.columns.len())
}

/// The distinct times of the table, in row order.
pub fn table_times(table: &FieldTable) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for r in &table.rows {
        if out.last() != Some(&r[0]) {
            out.push(r[0]);
        }
    }
    out
}

fn point_data(out: &mut String, data: &mut AppendedData, table: &FieldTable, rows: &[&Vec<f64>]) {
    out.push_str("<PointData>\n");
    let mut v = Vec::new();
    for spec in array_specs(table) {
        v.clear();
        v.reserve(rows.len() * spec.columns.len());
        for r in rows {
            v.extend(spec.columns.iter().map(|&c| r[c]));
        }
        data.array(
            out,
            &spec.name,
            spec.columns.len(),
            Values::F64(&v),
            spec.components.as_deref(),
            None,
        );
    }
    out.push_str("</PointData>\n");
}

/// `<FieldData>` with the time as `TimeValue` (one tuple).
fn time_field(out: &mut String, data: &mut AppendedData, time: f64) {
    out.push_str("<FieldData>\n");
    data.array(out, "TimeValue", 1, Values::F64(&[time]), None, Some(1));
    out.push_str("</FieldData>\n");
}

/// Writes the rows of `table` at time `time` as one VTK file on `grid` (`.vti`, `.vts` or
/// `.vtu` by the grid). Errors name the expectation (row count, coordinate columns).
pub fn write_fields(path: &Path, table: &FieldTable, time: f64, grid: &FieldGrid) -> Result<(), IoError> {
    let err = |message: String| IoError::Config {
        file: path.to_path_buf(),
        key: "grid".into(),
        message,
    };
    let rows: Vec<&Vec<f64>> = table.rows.iter().filter(|r| r[0] == time).collect();
    let col = |name: &str| table.column(name);
    let mut s = String::new();
    let mut data = AppendedData::default();
    match grid {
        FieldGrid::Cartesian(g) => {
            let n = g.n;
            if n.contains(&0) || rows.len() != n[0] * n[1] * n[2] {
                return Err(err(format!(
                    "the table has {} rows at time {time}, the grid {:?} has {} points",
                    rows.len(),
                    n,
                    n[0] * n[1] * n[2]
                )));
            }
            let mut spacing = [1.0; 3];
            let mut origin = [0.0; 3];
            for a in 0..3 {
                let h = (g.max[a] - g.min[a]) / n[a] as f64;
                spacing[a] = if h > 0.0 { h } else { 1.0 };
                origin[a] = g.min[a] + 0.5 * (g.max[a] - g.min[a]) / n[a] as f64;
            }
            let extent = format!("0 {} 0 {} 0 {}", n[0] - 1, n[1] - 1, n[2] - 1);
            open_file(&mut s, "ImageData");
            s.push_str(&format!(
                "<ImageData WholeExtent=\"{extent}\" Origin=\"{}\" Spacing=\"{}\">\n",
                triple(origin),
                triple(spacing)
            ));
            time_field(&mut s, &mut data, time);
            s.push_str(&format!("<Piece Extent=\"{extent}\">\n"));
            point_data(&mut s, &mut data, table, &rows);
            s.push_str("<CellData>\n</CellData>\n</Piece>\n</ImageData>\n");
        }
        FieldGrid::Cylindrical(g) => {
            let (e1, e2, e3) = basis_from_axis(Vec3::from_array(g.axis))
                .ok_or_else(|| err("the cylindrical axis must be non-zero".into()))?;
            let nt = g.n_theta.unwrap_or(1);
            let (nr, nz) = (g.radii.len(), g.heights.len());
            if nt == 0 || rows.len() != nt * nr * nz {
                return Err(err(format!(
                    "the table has {} rows at time {time}, the cylindrical grid has {} points ({} θ × {nr} r × {nz} z)",
                    rows.len(),
                    nt * nr * nz,
                    nt
                )));
            }
            let o = Vec3::from_array(g.origin);
            let mut pts = Vec::with_capacity(3 * rows.len());
            for &z in &g.heights {
                for &r in &g.radii {
                    for k in 0..nt {
                        let th = match g.n_theta {
                            Some(n) => 2.0 * std::f64::consts::PI * k as f64 / n as f64,
                            None => 0.0,
                        };
                        let p = o + (e1 * th.cos() + e2 * th.sin()) * r + e3 * z;
                        pts.extend(p.to_array());
                    }
                }
            }
            // VTK order: i fastest. Sectors: i = θ, j = r, k = z; rings: i = r, j = z.
            let extent = match g.n_theta {
                Some(n) => format!("0 {} 0 {} 0 {}", n - 1, nr - 1, nz - 1),
                None => format!("0 {} 0 {} 0 0", nr - 1, nz - 1),
            };
            open_file(&mut s, "StructuredGrid");
            s.push_str(&format!("<StructuredGrid WholeExtent=\"{extent}\">\n"));
            time_field(&mut s, &mut data, time);
            s.push_str(&format!("<Piece Extent=\"{extent}\">\n"));
            point_data(&mut s, &mut data, table, &rows);
            s.push_str("<CellData>\n</CellData>\n<Points>\n");
            data.array(&mut s, "Points", 3, Values::F64(&pts), None, None);
            s.push_str("</Points>\n</Piece>\n</StructuredGrid>\n");
        }
        FieldGrid::Points => {
            let (Some(x), Some(y), Some(z)) = (col("x"), col("y"), col("z")) else {
                return Err(err("a point-list table needs the columns x, y, z".into()));
            };
            let pts: Vec<f64> = rows.iter().flat_map(|r| [r[x], r[y], r[z]]).collect();
            open_file(&mut s, "UnstructuredGrid");
            s.push_str("<UnstructuredGrid>\n");
            time_field(&mut s, &mut data, time);
            s.push_str(&format!(
                "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n",
                rows.len(),
                rows.len()
            ));
            point_data(&mut s, &mut data, table, &rows);
            s.push_str("<CellData>\n</CellData>\n");
            s.push_str("<Points>\n");
            data.array(&mut s, "Points", 3, Values::F64(&pts), None, None);
            s.push_str("</Points>\n<Cells>\n");
            // One vertex cell per probe.
            let conn: Vec<i64> = (0..rows.len() as i64).collect();
            let offsets: Vec<i64> = (1..=rows.len() as i64).collect();
            data.array(&mut s, "connectivity", 1, Values::I64(&conn), None, None);
            data.array(&mut s, "offsets", 1, Values::I64(&offsets), None, None);
            data.array(&mut s, "types", 1, Values::U8(&vec![1u8; rows.len()]), None, None);
            s.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n");
        }
    }
    data.write_file(path, &s)
}

/// Writes one VTK file per time of `table` into `dir` (`STEM.000000.vti`, …) and the
/// collection `STEM.pvd` over them; returns the files written, the `.pvd` last.
pub fn write_field_series(
    dir: &Path,
    stem: &str,
    table: &FieldTable,
    grid: &FieldGrid,
) -> Result<Vec<PathBuf>, IoError> {
    let mut files = Vec::new();
    let mut entries = Vec::new();
    for (k, t) in table_times(table).into_iter().enumerate() {
        let name = format!("{stem}.{k:06}.{}", grid.extension());
        let path = dir.join(&name);
        write_fields(&path, table, t, grid)?;
        files.push(path);
        entries.push((t, name));
    }
    let pvd = dir.join(format!("{stem}.pvd"));
    write_pvd(&pvd, &entries)?;
    files.push(pvd);
    Ok(files)
}
