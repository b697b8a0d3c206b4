//! MercuryCG-compatible `.stat` output of a [`FieldTable`] on a Cartesian grid, so that the
//! MATLAB and Python readers written for MercuryCG (`CG<…>` with `StandardFields`) read it.
//!
//! The layout is that of MercuryDPM's `CG::write`/`CG::writeAll` (Kernel/CG/CG.hcc,
//! BaseCG.cc, Fields/StandardFields.cc):
//!
//! ```text
//! CG<XYZ> min 0 0 0 max 1 1 1 n 4 4 4 width 0.5 <kernel description>
//! time x y z 5:VolumeFraction 6:Density 7-9:Momentum 10-15:MomentumFlux 16-24:ContactStress 25-27:InteractionForce 28-33:ParticleSize
//! <t> <x> <y> <z> <33 - 4 values ...>
//! ```
//!
//! Only the resolved coordinates are written (`CG<XZ>`: `x z`; nothing resolved: `CG<O>`),
//! the column numbers shift accordingly, and points are ordered as MercuryCG orders them:
//! z fastest, then y, then x, then time (grainfield's grid is x fastest; rows are reordered).
//!
//! Values, from the table's fields (grainfield's T is the tension-positive Cauchy stress,
//! first index the plane normal; MercuryCG's stresses are compression positive with the force
//! direction first, i.e. −Tᵀ):
//!
//! | MercuryCG | from |
//! |---|---|
//! | VolumeFraction | `phi` |
//! | Density | `rho` |
//! | Momentum (X Y Z) | `rho` · `u` |
//! | MomentumFlux (XX XY XZ YY YZ ZZ) | ρ u⊗u − `T_kin` (= Σ m v⊗v weighted) |
//! | ContactStress (XX XY … ZZ, row-major) | −(`T` − `T_kin`)ᵀ, else −`T_c`ᵀ |
//! | InteractionForce, ParticleSize | not computed by grainfield: `nan` |
//!
//! A block whose input fields are missing from the table is written as `nan`; `rho` is
//! required. The Python reader then derives KineticStress = MomentumFlux − Momentum·Velocity
//! (= −T_kin) and Stress = ContactStress + KineticStress (= −Tᵀ).

use std::fmt::Write as _;
use std::path::Path;

use grainfield_core::FieldTable;

use super::text::fmt_f64;
use crate::atomic::TextFile;
use crate::error::IoError;

/// The grid and kernel description written in the first header line.
#[derive(Clone, Debug, PartialEq)]
pub struct StatGrid {
    /// Lower corner of the grid (MercuryCG `min`).
    pub min: [f64; 3],
    /// Upper corner (MercuryCG `max`).
    pub max: [f64; 3],
    /// Cells per axis; an axis with n = 1 is averaged (not resolved), as in grainfield's grid.
    pub n: [usize; 3],
    /// Kernel width (per-component standard deviation), MercuryCG's `width`.
    pub width: f64,
    /// Free text appended to the header line (e.g. `JohnsonSB sigma 1 L 4`), without newlines.
    pub kernel: String,
}

/// Writes `table` (columns `t x y z …`, rows x fastest per time) as a `.stat` file.
pub fn write_stat(path: &Path, table: &FieldTable, grid: &StatGrid) -> Result<(), IoError> {
    let err = |key: &str, message: String| IoError::Config {
        file: path.to_path_buf(),
        key: key.to_string(),
        message,
    };
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        if table.columns.get(a + 1).map(String::as_str) != Some(name) {
            return Err(err(
                "columns",
                format!(
                    "a MercuryCG .stat file needs a Cartesian table with columns t x y z first; found {:?}",
                    table.columns.iter().take(4).collect::<Vec<_>>()
                ),
            ));
        }
    }
    if grid.n.contains(&0) || grid.kernel.contains('\n') {
        return Err(err(
            "grid",
            format!("need n >= 1 per axis and a one-line kernel text, found n {:?}", grid.n),
        ));
    }
    let per_time = grid.n[0] * grid.n[1] * grid.n[2];
    if !table.rows.len().is_multiple_of(per_time) {
        return Err(err(
            "grid",
            format!(
                "{} rows are not a whole number of times {} x {} x {} = {per_time} points",
                table.rows.len(),
                grid.n[0],
                grid.n[1],
                grid.n[2]
            ),
        ));
    }
    let col = |name: &str| table.column(name);
    let Some(rho) = col("rho") else {
        return Err(err("rho", "the table has no 'rho' column (Density is required)".into()));
    };
    let comps = ["x", "y", "z"];
    let vec_cols = |base: &str| -> Option<[usize; 3]> {
        let mut out = [0; 3];
        for a in 0..3 {
            out[a] = col(&format!("{base}_{}", comps[a]))?;
        }
        Some(out)
    };
    let ten_cols = |base: &str| -> Option<[[usize; 3]; 3]> {
        let mut out = [[0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                out[a][b] = col(&format!("{base}_{}{}", comps[a], comps[b]))?;
            }
        }
        Some(out)
    };
    let phi = col("phi");
    let u = vec_cols("u");
    let t_kin = ten_cols("T_kin");
    let t_all = ten_cols("T");
    let t_c = ten_cols("T_c");
    let resolved: Vec<usize> = (0..3).filter(|&a| grid.n[a] > 1).collect();
    let name: String = if resolved.is_empty() {
        "O".into()
    } else {
        resolved.iter().map(|&a| ["X", "Y", "Z"][a]).collect()
    };

    let mut out = TextFile::create(path)?;
    let mut s = String::new();
    let _ = write!(
        s,
        "CG<{name}> min {} {} {} max {} {} {} n {} {} {} width {}",
        fmt_f64(grid.min[0]),
        fmt_f64(grid.min[1]),
        fmt_f64(grid.min[2]),
        fmt_f64(grid.max[0]),
        fmt_f64(grid.max[1]),
        fmt_f64(grid.max[2]),
        grid.n[0],
        grid.n[1],
        grid.n[2],
        fmt_f64(grid.width)
    );
    if !grid.kernel.is_empty() {
        s.push(' ');
        s.push_str(&grid.kernel);
    }
    s.push_str("\ntime ");
    for &a in &resolved {
        s.push_str(comps[a]);
        s.push(' ');
    }
    let c = resolved.len() + 1; // MercuryCG's countVariables() + 1
    let _ = writeln!(
        s,
        "{}:VolumeFraction {}:Density {}-{}:Momentum {}-{}:MomentumFlux {}-{}:ContactStress {}-{}:InteractionForce {}-{}:ParticleSize ",
        c + 1,
        c + 2,
        c + 3,
        c + 5,
        c + 6,
        c + 11,
        c + 12,
        c + 20,
        c + 21,
        c + 23,
        c + 24,
        c + 29
    );
    out.write_str(&s)?;

    let [nx, ny, nz] = grid.n;
    let mut line = String::with_capacity(512);
    for block in table.rows.chunks(per_time) {
        for q in 0..per_time {
            let kz = q % nz;
            let ky = (q / nz) % ny;
            let kx = q / (nz * ny);
            let row = &block[kx + nx * (ky + ny * kz)];
            line.clear();
            let push = |l: &mut String, v: f64| {
                if v.is_nan() {
                    l.push_str("nan");
                } else {
                    l.push_str(&fmt_f64(v));
                }
                l.push(' ');
            };
            push(&mut line, row[0]);
            for &a in &resolved {
                push(&mut line, row[1 + a]);
            }
            push(&mut line, phi.map_or(f64::NAN, |k| row[k]));
            let r = row[rho];
            push(&mut line, r);
            let uu = u.map(|k| [row[k[0]], row[k[1]], row[k[2]]]);
            for a in 0..3 {
                push(&mut line, uu.map_or(f64::NAN, |v| r * v[a]));
            }
            for (a, b) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)] {
                let v = match (uu, t_kin) {
                    (Some(v), Some(tk)) => r * v[a] * v[b] - row[tk[a][b]],
                    _ => f64::NAN,
                };
                push(&mut line, v);
            }
            for a in 0..3 {
                for b in 0..3 {
                    // ContactStress_ab = −T_c[b][a]
                    let v = match (t_all, t_kin, t_c) {
                        (Some(t), Some(tk), _) => -(row[t[b][a]] - row[tk[b][a]]),
                        (_, _, Some(tc)) => -row[tc[b][a]],
                        _ => f64::NAN,
                    };
                    push(&mut line, v);
                }
            }
            for _ in 0..9 {
                push(&mut line, f64::NAN);
            }
            line.pop();
            line.push('\n');
            out.write_str(&line)?;
        }
    }
    out.commit()
}
