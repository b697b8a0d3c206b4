//! `grainfield.FieldTable`: the averaged fields as numpy arrays shaped like the probe grid.
//!
//! Shapes (a leading time axis when there are several output times, times ascending):
//! grids `(nx, ny, nz)`, cylindrical probes `(n_r, n_z)` (`(n_r, n_z, n_theta)` in sectors
//! mode), point probes `(n,)`; a vector field adds one trailing axis of 3, a tensor field two,
//! `T[..., a, b]` being the column `T_ab` (a the plane normal, b the force direction, as in
//! docs/method.md §2). Components are those of the probes: x, y, z, or r, θ, z for cylindrical
//! probes. The engine's rows are (time, probe) with the probe index x fastest (grids) or r
//! fastest (rings); the arrays are new C arrays in the order above, the coordinates are taken
//! from the engine's own coordinate columns, so they are the values the probes were put at.

use crate::errors::ConfigError;
use grainfield_cg::FieldTable;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyAttributeError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// How the probes are laid out.
#[derive(Clone, Debug)]
pub enum Layout {
    /// `n` cells per axis, x fastest in the engine's order.
    Grid([usize; 3]),
    /// `n_r` radii, `n_z` heights (r fastest), and `n_theta` sectors (fastest) when each θ is
    /// its own probe.
    Rings {
        /// Radii.
        n_r: usize,
        /// Heights.
        n_z: usize,
        /// Sectors, when each is a probe.
        n_theta: Option<usize>,
    },
    /// A list of points.
    Points(usize),
}

impl Layout {
    fn shape(&self) -> Vec<usize> {
        match *self {
            Layout::Grid(n) => n.to_vec(),
            Layout::Rings {
                n_r,
                n_z,
                n_theta: None,
            } => vec![n_r, n_z],
            Layout::Rings {
                n_r,
                n_z,
                n_theta: Some(t),
            } => vec![n_r, n_z, t],
            Layout::Points(n) => vec![n],
        }
    }

    fn dims(&self) -> Vec<&'static str> {
        match self {
            Layout::Grid(_) => vec!["x", "y", "z"],
            Layout::Rings { n_theta: None, .. } => vec!["r", "z"],
            Layout::Rings { n_theta: Some(_), .. } => vec!["r", "z", "theta"],
            Layout::Points(_) => vec!["probe"],
        }
    }

    fn len(&self) -> usize {
        self.shape().iter().product()
    }

    /// Position in the C-ordered output grid of the engine's probe `p`.
    fn place(&self, p: usize) -> usize {
        match *self {
            Layout::Grid([nx, ny, nz]) => {
                let (kx, ky, kz) = (p % nx, (p / nx) % ny, p / (nx * ny));
                (kx * ny + ky) * nz + kz
            }
            Layout::Rings { n_r, n_z, n_theta } => {
                let t = n_theta.unwrap_or(1);
                let (it, ir, iz) = (p % t, (p / t) % n_r, p / (t * n_r));
                (ir * n_z + iz) * t + it
            }
            Layout::Points(_) => p,
        }
    }

    /// The engine's probe at each step along output axis `axis` (the others at 0).
    fn along(&self, axis: usize, k: usize) -> usize {
        match *self {
            Layout::Grid([nx, ny, _]) => [k, k * nx, k * nx * ny][axis],
            Layout::Rings { n_r, n_theta, .. } => {
                let t = n_theta.unwrap_or(1);
                [k * t, k * t * n_r, k][axis]
            }
            Layout::Points(_) => k,
        }
    }
}

/// The averaged fields.
///
/// `table["rho"]` is shaped like the probe grid: (nx, ny, nz) for grids, (n_r, n_z) for
/// cylindrical probes ((n_r, n_z, n_theta) in sectors mode), (n,) for points, with a leading
/// time axis when there are several output times; vectors add an axis of 3, tensors two
/// (`T[..., a, b]` is `T_ab`). Coordinates are attributes (`table.x`, `table.r`, ...);
/// `table.column(name)` gives a column in `fields.csv` order; `to_dataframe()` and
/// `to_xarray()` need pandas and xarray.
#[pyclass(name = "FieldTable", module = "grainfield", frozen)]
pub struct PyFieldTable {
    table: FieldTable,
    layout: Layout,
    times: Vec<f64>,
    components: [&'static str; 3],
}

impl PyFieldTable {
    /// Wraps the engine's table; `layout` must describe its probes.
    pub fn new(table: FieldTable, layout: Layout, components: [&'static str; 3]) -> PyResult<Self> {
        let n = layout.len();
        if n == 0 || table.rows.len() % n != 0 {
            return Err(ConfigError::new_err(format!(
                "internal: {} rows do not fill a probe layout of {n}",
                table.rows.len()
            )));
        }
        let times = table.rows.iter().step_by(n).map(|r| r[0]).collect();
        Ok(PyFieldTable {
            table,
            layout,
            times,
            components,
        })
    }

    /// The engine's table.
    pub fn table(&self) -> &FieldTable {
        &self.table
    }

    fn leading(&self) -> Vec<usize> {
        if self.times.len() > 1 {
            vec![self.times.len()]
        } else {
            vec![]
        }
    }

    /// Columns `start..start + width` as one array of shape leading + grid + `tail`.
    fn gather<'py>(&self, py: Python<'py>, start: usize, width: usize, tail: &[usize]) -> PyResult<Bound<'py, PyAny>> {
        let n = self.layout.len();
        let mut out = vec![0.0; self.table.rows.len() * width];
        for (k, row) in self.table.rows.iter().enumerate() {
            let (t, p) = (k / n, k % n);
            let at = (t * n + self.layout.place(p)) * width;
            out[at..at + width].copy_from_slice(&row[start..start + width]);
        }
        let mut shape = self.leading();
        shape.extend(self.layout.shape());
        shape.extend_from_slice(tail);
        Ok(PyArray1::from_vec(py, out).reshape(shape)?.into_any())
    }

    /// One coordinate column along its own axis (grids, rings), or per probe (points).
    fn axis_values(&self, name: &str) -> Option<Vec<f64>> {
        let col = self.table.column(name)?;
        let dims = self.layout.dims();
        let shape = self.layout.shape();
        let value = |p: usize| self.table.rows[p][col];
        match dims.iter().position(|d| *d == name) {
            Some(axis) => Some((0..shape[axis]).map(|k| value(self.layout.along(axis, k))).collect()),
            None => Some((0..self.layout.len()).map(value).collect()),
        }
    }

    fn coordinate_names(&self) -> Vec<String> {
        let first = self.table.first_field_column();
        self.table.columns[1..first].to_vec()
    }
}

#[pymethods]
impl PyFieldTable {
    /// A field (`"rho"`, `"u"`, `"T"`, ...) or a single column (`"T_xz"`, `"x"`) as an array.
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if let Some(f) = self.table.field(name) {
            let tail: &[usize] = match f.width {
                1 => &[],
                3 => &[3],
                _ => &[3, 3],
            };
            return self.gather(py, f.start, f.width, tail);
        }
        if let Some(k) = self.table.column(name) {
            return self.gather(py, k, 1, &[]);
        }
        Err(PyKeyError::new_err(format!(
            "no field or column '{name}'; fields: {}",
            self.fields().join(", ")
        )))
    }

    /// One column in the engine's row order, the order of `fields.csv` and `to_dataframe()`.
    fn column<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self.table.column(name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "no column '{name}'; columns: {}",
                self.table.columns.join(", ")
            ))
        })?;
        Ok(PyArray1::from_vec(py, self.table.rows.iter().map(|r| r[k]).collect()))
    }

    fn __contains__(&self, name: &str) -> bool {
        self.table.field(name).is_some() || self.table.column(name).is_some()
    }

    /// The field names, in column order.
    fn keys(&self) -> Vec<String> {
        self.fields()
    }

    /// The field names, in column order.
    #[getter]
    fn fields(&self) -> Vec<String> {
        self.table.fields.iter().map(|f| f.name.clone()).collect()
    }

    /// Every column name, as in `fields.csv`.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.table.columns.clone()
    }

    /// The output times, ascending.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.times.clone())
    }

    /// The probe grid's shape (without time and component axes).
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.layout.shape())
    }

    /// The names of the grid's axes (`x y z`, `r z [theta]`, or `probe`).
    #[getter]
    fn dims(&self) -> Vec<&'static str> {
        self.layout.dims()
    }

    /// Component names of vectors and tensors (`x y z`, or `r theta z`).
    #[getter]
    fn components(&self) -> Vec<&'static str> {
        self.components.to_vec()
    }

    /// The coordinates: per grid axis its values (grids, rings), per probe its x, y, z (points).
    #[getter]
    fn coords<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in self.coordinate_names() {
            if let Some(v) = self.axis_values(&name) {
                d.set_item(&name, PyArray1::from_vec(py, v))?;
            }
        }
        Ok(d)
    }

    /// Coordinates as attributes: `table.x`, `table.r`, `table.z`, ...
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        if self.coordinate_names().iter().any(|c| c == name) {
            if let Some(v) = self.axis_values(name) {
                return Ok(PyArray1::from_vec(py, v).into_any());
            }
        }
        Err(PyAttributeError::new_err(format!(
            "'FieldTable' has no attribute '{name}' (coordinates: {}; fields by table[\"name\"])",
            self.coordinate_names().join(", ")
        )))
    }

    /// Number of rows: output times × probes.
    fn __len__(&self) -> usize {
        self.table.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "grainfield.FieldTable(shape={:?}, times={}, fields=[{}])",
            self.layout.shape(),
            self.times.len(),
            self.fields().join(", ")
        )
    }

    /// Every column as a `pandas.DataFrame`, one row per (time, probe), as in `fields.csv`.
    fn to_dataframe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err("FieldTable.to_dataframe needs pandas (pip install pandas)")
        })?;
        let d = PyDict::new(py);
        for (k, name) in self.table.columns.iter().enumerate() {
            let v: Vec<f64> = self.table.rows.iter().map(|r| r[k]).collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
        pandas.getattr("DataFrame")?.call1((d,))
    }

    /// The fields as an `xarray.Dataset` on the probe grid's dimensions (plus `t` with several
    /// times and `i`, `j` for components).
    fn to_xarray<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let xr = py.import("xarray").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err("FieldTable.to_xarray needs xarray (pip install xarray)")
        })?;
        let mut dims: Vec<&str> = if self.times.len() > 1 { vec!["t"] } else { vec![] };
        dims.extend(self.layout.dims());
        let vars = PyDict::new(py);
        for f in &self.table.fields {
            let mut d = dims.clone();
            match f.width {
                1 => {}
                3 => d.push("i"),
                _ => d.extend(["i", "j"]),
            }
            vars.set_item(&f.name, (d, self.__getitem__(py, &f.name)?))?;
        }
        let coords = PyDict::new(py);
        if self.times.len() > 1 {
            coords.set_item("t", self.times(py))?;
        }
        let grid_dims = self.layout.dims();
        for name in self.coordinate_names() {
            let Some(v) = self.axis_values(&name) else { continue };
            let dim = if grid_dims.contains(&name.as_str()) {
                name.as_str()
            } else {
                grid_dims[0]
            };
            coords.set_item(&name, (vec![dim], PyArray1::from_vec(py, v)))?;
        }
        coords.set_item("i", self.components.to_vec())?;
        coords.set_item("j", self.components.to_vec())?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("coords", coords)?;
        xr.getattr("Dataset")?.call((vars,), Some(&kwargs))
    }
}
