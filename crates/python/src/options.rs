//! The option objects of `grainfield.average`: `Kernel`, `TimeKernel`, `Probes`.
//!
//! Each holds the TOML table it stands for (`Kernel.gaussian(0.5)` is
//! `{ type = "gaussian", w = 0.5 }`), so that `average` builds one config text from objects and
//! dicts alike and the config crate reads it: the options and their checks are the CLI's. The
//! kernels are also built here once, so that a bad parameter is refused where it is written.

use crate::errors::ConfigError;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use pyo3::prelude::*;

fn table(kind: &str, params: &[(&str, toml::Value)]) -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("type".into(), toml::Value::String(kind.into()));
    for (k, v) in params {
        t.insert((*k).into(), v.clone());
    }
    t
}

fn refused(call: String, e: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(format!("{call}: {e}"))
}

/// A spatial kernel (docs/method.md §3).
#[pyclass(name = "Kernel", module = "grainfield", frozen)]
pub struct PyKernel {
    pub(crate) table: toml::Table,
    description: String,
}

impl PyKernel {
    fn of(kernel: Result<SpaceKernel, impl std::fmt::Display>, call: String, t: toml::Table) -> PyResult<Self> {
        let k = kernel.map_err(|e| refused(call, e))?;
        Ok(PyKernel {
            table: t,
            description: k.describe(),
        })
    }
}

#[pymethods]
impl PyKernel {
    /// Johnson S_B kernel of support `L` and inverse width `sigma`.
    #[staticmethod]
    #[pyo3(signature = (L, sigma, quadrature_points=None))]
    #[allow(non_snake_case)]
    fn johnson_sb(L: f64, sigma: f64, quadrature_points: Option<usize>) -> PyResult<Self> {
        let mut params = vec![("L", toml::Value::Float(L)), ("sigma", toml::Value::Float(sigma))];
        let mut k = SpaceKernel::johnson_sb(L, sigma);
        if let Some(n) = quadrature_points {
            params.push(("quadrature_points", toml::Value::Integer(n as i64)));
            k = k.and_then(|k| k.with_quadrature_points(n));
        }
        Self::of(
            k,
            format!("Kernel.johnson_sb(L={L}, sigma={sigma})"),
            table("johnson-sb", &params),
        )
    }

    /// Gaussian kernel of standard deviation `w`, cut off at 3w.
    #[staticmethod]
    fn gaussian(w: f64) -> PyResult<Self> {
        Self::of(
            SpaceKernel::gaussian(w),
            format!("Kernel.gaussian(w={w})"),
            table("gaussian", &[("w", toml::Value::Float(w))]),
        )
    }

    /// Lucy kernel of support radius `c`.
    #[staticmethod]
    fn lucy(c: f64) -> PyResult<Self> {
        Self::of(
            SpaceKernel::lucy(c),
            format!("Kernel.lucy(c={c})"),
            table("lucy", &[("c", toml::Value::Float(c))]),
        )
    }

    /// Heaviside (uniform ball) kernel of radius `c`.
    #[staticmethod]
    fn heaviside(c: f64) -> PyResult<Self> {
        Self::of(
            SpaceKernel::heaviside(c),
            format!("Kernel.heaviside(c={c})"),
            table("heaviside", &[("c", toml::Value::Float(c))]),
        )
    }

    fn __repr__(&self) -> String {
        format!("grainfield.Kernel({})", self.description)
    }
}

/// A time kernel (docs/method.md §7).
#[pyclass(name = "TimeKernel", module = "grainfield", frozen)]
pub struct PyTimeKernel {
    pub(crate) table: toml::Table,
    description: String,
}

impl PyTimeKernel {
    fn of(kernel: Result<TimeKernel, impl std::fmt::Display>, call: String, t: toml::Table) -> PyResult<Self> {
        let k = kernel.map_err(|e| refused(call, e))?;
        Ok(PyTimeKernel {
            table: t,
            description: k.describe(),
        })
    }
}

#[pymethods]
impl PyTimeKernel {
    /// No time averaging: the one frame at each output time.
    #[staticmethod]
    fn none() -> PyResult<Self> {
        Self::of(
            Ok::<_, String>(TimeKernel::None),
            "TimeKernel.none()".into(),
            table("none", &[]),
        )
    }

    /// Johnson S_B in time: half-width `L`, inverse width `sigma`.
    #[staticmethod]
    #[allow(non_snake_case)]
    fn johnson_sb(L: f64, sigma: f64) -> PyResult<Self> {
        Self::of(
            TimeKernel::johnson_sb(L, sigma),
            format!("TimeKernel.johnson_sb(L={L}, sigma={sigma})"),
            table(
                "johnson-sb",
                &[("L", toml::Value::Float(L)), ("sigma", toml::Value::Float(sigma))],
            ),
        )
    }

    /// Gaussian in time, standard deviation `w`, cut off at 3w.
    #[staticmethod]
    fn gaussian(w: f64) -> PyResult<Self> {
        Self::of(
            TimeKernel::gaussian(w),
            format!("TimeKernel.gaussian(w={w})"),
            table("gaussian", &[("w", toml::Value::Float(w))]),
        )
    }

    /// Equal weights within `half_width` of the output time.
    #[staticmethod]
    fn uniform(half_width: f64) -> PyResult<Self> {
        Self::of(
            TimeKernel::uniform(half_width),
            format!("TimeKernel.uniform(half_width={half_width})"),
            table("uniform", &[("half_width", toml::Value::Float(half_width))]),
        )
    }

    fn __repr__(&self) -> String {
        format!("grainfield.TimeKernel({})", self.description)
    }
}

/// Where the fields are evaluated: the `[probes]` table without its `times`.
#[pyclass(name = "Probes", module = "grainfield", frozen)]
pub struct PyProbes {
    pub(crate) table: toml::Table,
}

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
}

#[pymethods]
impl PyProbes {
    /// A Cartesian grid: probes at the centres of `n` equal cells per axis over [min, max].
    #[staticmethod]
    fn grid(min: [f64; 3], max: [f64; 3], n: [usize; 3]) -> Self {
        let n = toml::Value::Array(n.iter().map(|&k| toml::Value::Integer(k as i64)).collect());
        PyProbes {
            table: table("grid", &[("min", floats(&min)), ("max", floats(&max)), ("n", n)]),
        }
    }

    /// Probes at explicit points, an (n, 3) array or a list of triples.
    #[staticmethod]
    fn points(points: Vec<[f64; 3]>) -> Self {
        let p = toml::Value::Array(points.iter().map(|p| floats(p)).collect());
        PyProbes {
            table: table("points", &[("points", p)]),
        }
    }

    /// Cylindrical (r, z) probes: `r` and `z` are `(first, last, count)`, inclusive.
    #[staticmethod]
    #[pyo3(signature = (r, z, origin=[0.0, 0.0, 0.0], axis=[0.0, 0.0, 1.0], mode="azimuthal", n_theta=32))]
    fn cylindrical(r: [f64; 3], z: [f64; 3], origin: [f64; 3], axis: [f64; 3], mode: &str, n_theta: usize) -> Self {
        PyProbes {
            table: table(
                "cylindrical",
                &[
                    ("r", floats(&r)),
                    ("z", floats(&z)),
                    ("origin", floats(&origin)),
                    ("axis", floats(&axis)),
                    ("mode", toml::Value::String(mode.into())),
                    ("n_theta", toml::Value::Integer(n_theta as i64)),
                ],
            ),
        }
    }

    fn __repr__(&self) -> String {
        format!("grainfield.Probes({})", toml::Value::Table(self.table.clone()))
    }
}
