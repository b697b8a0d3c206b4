//! Shared by `vtk_writers.rs` and `vtk_python.rs`: writes one file of every kind grainfield's
//! VTK writers produce, and lists what each must contain, taken from the source data (the
//! table or the frame), not from the files.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use grainfield_core::{FieldColumns, FieldTable};
use grainfield_core::{Frame, Vec3};
use grainfield_formats::mercury::{MercuryFrameStream, MercuryOptions};
use grainfield_formats::vtk::{
    write_contacts_vtu, write_field_series, write_fields, write_particles_vtu, CartesianGrid, CylindricalGrid,
    FieldGrid,
};

/// What one array of one file must hold.
#[derive(Clone, Debug)]
pub struct Expect {
    /// File name (relative to the output folder).
    pub file: String,
    /// `point`, `cell` or `field` data, or `points` (the coordinates array).
    pub location: &'static str,
    /// Array name (`Points` for the coordinates).
    pub array: String,
    pub components: usize,
    pub tuples: usize,
    /// (flat index tuple * components + component, value).
    pub samples: Vec<(usize, f64)>,
}

/// A table with rho, u, T (Cartesian components) over `coords` rows at each time.
pub fn table(coord_names: &[&str], coords: &[Vec<f64>], times: &[f64], cyl: bool) -> FieldTable {
    let c: Vec<&str> = if cyl {
        vec!["r", "theta", "z"]
    } else {
        vec!["x", "y", "z"]
    };
    let mut columns: Vec<String> = vec!["t".into()];
    columns.extend(coord_names.iter().map(|s| s.to_string()));
    let first = columns.len();
    columns.push("rho".into());
    for a in &c {
        columns.push(format!("u_{a}"));
    }
    for a in &c {
        for b in &c {
            columns.push(format!("T_{a}{b}"));
        }
    }
    let fields = [("rho", first, 1), ("u", first + 1, 3), ("T", first + 4, 9)]
        .map(field_columns)
        .to_vec();
    let mut rows = Vec::new();
    for (ti, &t) in times.iter().enumerate() {
        for (p, xc) in coords.iter().enumerate() {
            let mut r = vec![t];
            r.extend(xc);
            r.push(1.0 + p as f64 + 100.0 * ti as f64);
            r.extend([0.1 * p as f64, -0.2, 0.3 + ti as f64]);
            for k in 0..9 {
                r.push(-(k as f64) - 10.0 * p as f64);
            }
            rows.push(r);
        }
    }
    FieldTable { columns, rows, fields }
}

/// Where one field's columns are.
pub fn field_columns((name, start, width): (&str, usize, usize)) -> FieldColumns {
    FieldColumns {
        name: name.to_string(),
        start,
        width,
    }
}

/// Expectations for the rho/u/T arrays of `rows` (one time) in `file`.
fn field_expect(file: &str, rows: &[&Vec<f64>], first: usize) -> Vec<Expect> {
    let n = rows.len();
    let last = n - 1;
    vec![
        Expect {
            file: file.into(),
            location: "point",
            array: "rho".into(),
            components: 1,
            tuples: n,
            samples: vec![(0, rows[0][first]), (last, rows[last][first])],
        },
        Expect {
            file: file.into(),
            location: "point",
            array: "u".into(),
            components: 3,
            tuples: n,
            samples: vec![(3 * last, rows[last][first + 1]), (3 * last + 2, rows[last][first + 3])],
        },
        Expect {
            file: file.into(),
            location: "point",
            array: "T".into(),
            components: 9,
            tuples: n,
            // T_xy of the last point: component 1 (row-major).
            samples: vec![
                (9 * last + 1, rows[last][first + 5]),
                (9 * last + 5, rows[last][first + 9]),
            ],
        },
        Expect {
            file: file.into(),
            location: "field",
            array: "TimeValue".into(),
            components: 1,
            tuples: 1,
            samples: vec![(0, rows[0][0])],
        },
    ]
}

fn stack_frame() -> Frame {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mercury");
    let opts = MercuryOptions {
        density: Some(6.0 / std::f64::consts::PI),
        ..MercuryOptions::default()
    };
    MercuryFrameStream::open(&d.join("stack.data"), Some(&d.join("stack.fstat")), opts)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
}

/// Writes every kind of file into `dir`; returns the expectations.
pub fn write_all(dir: &Path) -> Vec<Expect> {
    let mut out = Vec::new();

    // Cartesian grid 3 × 2 × 1 over [0,3]×[0,1]×[0,1], two times: .vti series + .pvd.
    let grid = CartesianGrid {
        min: [0.0, 0.0, 0.0],
        max: [3.0, 1.0, 1.0],
        n: [3, 2, 1],
    };
    let mut coords = Vec::new();
    for ky in 0..2 {
        for kx in 0..3 {
            coords.push(vec![0.5 + kx as f64, 0.25 + 0.5 * ky as f64, 0.5]);
        }
    }
    let t = table(&["x", "y", "z"], &coords, &[0.0, 0.5], false);
    write_field_series(dir, "grid", &t, &FieldGrid::Cartesian(grid)).unwrap();
    for (k, time) in [0.0, 0.5].iter().enumerate() {
        let rows: Vec<&Vec<f64>> = t.rows.iter().filter(|r| r[0] == *time).collect();
        out.extend(field_expect(&format!("grid.{k:06}.vti"), &rows, 4));
    }

    // Cylindrical sectors: 2 radii × 2 heights × 4 θ, axis z through (1, 0, 0): .vts.
    let radii = [1.0, 2.0];
    let heights = [0.0, 3.0];
    let mut coords = Vec::new();
    let mut pts = Vec::new();
    for &z in &heights {
        for &r in &radii {
            for k in 0..4 {
                let th = std::f64::consts::FRAC_PI_2 * k as f64;
                coords.push(vec![r, th, z]);
                pts.push(Vec3::new(1.0 + r * th.cos(), r * th.sin(), z));
            }
        }
    }
    let t = table(&["r", "theta", "z"], &coords, &[2.0], true);
    let cyl = CylindricalGrid {
        origin: [1.0, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        radii: radii.to_vec(),
        heights: heights.to_vec(),
        n_theta: Some(4),
    };
    write_fields(&dir.join("cyl.vts"), &t, 2.0, &FieldGrid::Cylindrical(cyl)).unwrap();
    let rows: Vec<&Vec<f64>> = t.rows.iter().collect();
    out.extend(field_expect("cyl.vts", &rows, 4));
    // Point 5: r = 2, θ = π/2, z = 0 → (1, 2, 0); point 15: r = 2, θ = 3π/2, z = 3 → (1, −2, 3).
    out.push(Expect {
        file: "cyl.vts".into(),
        location: "points",
        array: "Points".into(),
        components: 3,
        tuples: 16,
        samples: vec![
            (15, pts[5].x),
            (16, pts[5].y),
            (17, pts[5].z),
            (45, pts[15].x),
            (46, pts[15].y),
            (47, pts[15].z),
        ],
    });

    // Rings (r, z), no θ: .vts in the half-plane θ = 0.
    let mut coords = Vec::new();
    for &z in &heights {
        for &r in &radii {
            coords.push(vec![r, z]);
        }
    }
    let t = table(&["r", "z"], &coords, &[1.0], true);
    let rings = CylindricalGrid {
        origin: [0.0, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        radii: radii.to_vec(),
        heights: heights.to_vec(),
        n_theta: None,
    };
    write_fields(&dir.join("rings.vts"), &t, 1.0, &FieldGrid::Cylindrical(rings)).unwrap();
    let rows: Vec<&Vec<f64>> = t.rows.iter().collect();
    out.extend(field_expect("rings.vts", &rows, 3));
    out.push(Expect {
        file: "rings.vts".into(),
        location: "points",
        array: "Points".into(),
        components: 3,
        tuples: 4,
        samples: vec![(9, 2.0), (10, 0.0), (11, 3.0)],
    });

    // Probe point list: .vtu.
    let coords = vec![vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0], vec![-1.0, 0.5, 7.25]];
    let t = table(&["x", "y", "z"], &coords, &[3.0], false);
    write_fields(&dir.join("probes.vtu"), &t, 3.0, &FieldGrid::Points).unwrap();
    let rows: Vec<&Vec<f64>> = t.rows.iter().collect();
    out.extend(field_expect("probes.vtu", &rows, 4));
    out.push(Expect {
        file: "probes.vtu".into(),
        location: "points",
        array: "Points".into(),
        components: 3,
        tuples: 3,
        samples: vec![(6, -1.0), (8, 7.25)],
    });

    // Particles and contact network of the MercuryDPM stack.
    let f = stack_frame();
    write_particles_vtu(&dir.join("particles.vtu"), &f).unwrap();
    let e =
        |array: &str, location: &'static str, components: usize, tuples: usize, samples: Vec<(usize, f64)>| Expect {
            file: String::new(),
            location,
            array: array.into(),
            components,
            tuples,
            samples,
        };
    for mut x in [
        e("Points", "points", 3, 3, vec![(5, 1.5), (8, 2.5)]),
        e("id", "point", 1, 3, vec![(0, 0.0), (2, 2.0)]),
        e("velocity", "point", 3, 3, vec![(3, 0.1), (8, -0.05)]),
        e("spin", "point", 3, 3, vec![(4, 0.2), (6, 0.1), (8, -0.3)]),
        e("radius", "point", 1, 3, vec![(1, 0.5)]),
        e("mass", "point", 1, 3, vec![(2, f.particles.mass[2])]),
    ] {
        x.file = "particles.vtu".into();
        out.push(x);
    }
    write_contacts_vtu(&dir.join("contacts.vtu"), &f).unwrap();
    for mut x in [
        // 3 particle centres + 2 wall contact points; the side-wall point is (−0.5, 0, 2.5).
        e("Points", "points", 3, 5, vec![(12, -0.5), (14, 2.5)]),
        e("id", "point", 1, 5, vec![(1, 1.0), (4, -1.0)]),
        // cells: pair 0–1, pair 1–2, floor on 0, side wall on 2.
        e(
            "force",
            "cell",
            3,
            4,
            vec![(0, 0.5), (2, -2.0), (6, -0.5), (8, 3.0), (9, 0.5)],
        ),
        e("force_magnitude", "cell", 1, 4, vec![(3, 0.5)]),
        e("kind", "cell", 1, 4, vec![(1, 0.0), (2, 1.0)]),
        e("wall", "cell", 1, 4, vec![(0, -1.0), (3, 1.0)]),
    ] {
        x.file = "contacts.vtu".into();
        out.push(x);
    }
    out
}

/// The files `write_all` writes (a `.pvd` included).
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    v.sort();
    v
}
