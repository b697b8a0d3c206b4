//! numpy arguments in, numpy views out.
//!
//! In: each array argument goes through `numpy.asarray`, then its dtype kind and shape are
//! checked against what the argument means, and every refusal names the argument
//! (`positions: expected shape (n, 3), got (5, 2)`). Real arguments take any float or integer
//! dtype (converted to float64; a C-contiguous float64 array is read in place, nothing else is
//! copied twice); ids take integers only, never floats that would round. Values are checked
//! here too (finite, positive where the physics needs it), naming the argument and the index.
//!
//! Out: the engine stores vectors as `glam::DVec3` (`#[repr(C)]`, three f64), so a `Vec<DVec3>`
//! is an (n, 3) float64 C array; [`vec3_view`] and [`scalar_view`] hand it to numpy without a
//! copy, read-only, with the owning Python object as the array's base (so the memory lives as
//! long as any view of it).

use crate::errors::array_error;
use grainfield_core::Vec3;
use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

const _: () = assert!(std::mem::size_of::<Vec3>() == 3 * std::mem::size_of::<f64>());

/// `numpy.asarray(obj)` and its dtype kind (`'f'`, `'i'`, `'u'`, `'b'`, …) and shape.
fn as_numpy<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<(Bound<'py, PyAny>, char, Vec<usize>)> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|e| array_error(name, format!("not convertible to an array ({e})")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    Ok((arr, kind.chars().next().unwrap_or('?'), shape))
}

fn dtype_name(arr: &Bound<'_, PyAny>) -> String {
    arr.getattr("dtype")
        .and_then(|d| d.str().map(|s| s.to_string()))
        .unwrap_or_else(|_| "?".into())
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// The array as C-contiguous float64 (no copy when it already is one), refusing dtypes that
/// are not real numbers.
fn float64<'py>(arr: Bound<'py, PyAny>, kind: char, name: &str) -> PyResult<Bound<'py, PyAny>> {
    if !matches!(kind, 'f' | 'i' | 'u') {
        return Err(array_error(
            name,
            format!("expected real numbers (float64), got dtype {}", dtype_name(&arr)),
        ));
    }
    let np = arr.py().import("numpy")?;
    let kwargs = PyDict::new(arr.py());
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    np.call_method("ascontiguousarray", (arr,), Some(&kwargs))
}

/// An (n, 3) real array as vectors; `n` is checked when given.
pub fn vec3s(obj: &Bound<'_, PyAny>, name: &str, n: Option<usize>) -> PyResult<Vec<Vec3>> {
    let (arr, kind, shape) = as_numpy(obj, name)?;
    let ok = shape.len() == 2 && shape[1] == 3 && n.is_none_or(|n| shape[0] == n);
    if !ok {
        let want = n.map_or("(n, 3)".to_string(), |n| format!("({n}, 3)"));
        return Err(array_error(
            name,
            format!("expected shape {want}, got {}", shape_text(&shape)),
        ));
    }
    let arr = float64(arr, kind, name)?;
    let arr: PyReadonlyArray2<f64> = arr.extract()?;
    let flat = arr.as_slice().map_err(|e| array_error(name, e))?;
    let out: Vec<Vec3> = flat.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    if let Some(k) = out.iter().position(|v| !v.is_finite()) {
        return Err(array_error(
            name,
            format!("row {k} is not finite: {:?}", out[k].to_array()),
        ));
    }
    Ok(out)
}

/// Which values a scalar argument accepts.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Values {
    /// Any finite number.
    Finite,
    /// Finite and > 0 (radii, masses, inertia).
    Positive,
}

/// An (n,) real array.
pub fn scalars(obj: &Bound<'_, PyAny>, name: &str, n: Option<usize>, values: Values) -> PyResult<Vec<f64>> {
    let (arr, kind, shape) = as_numpy(obj, name)?;
    if shape.len() != 1 || n.is_some_and(|n| shape[0] != n) {
        let want = n.map_or("(n,)".to_string(), |n| format!("({n},)"));
        return Err(array_error(
            name,
            format!("expected shape {want}, got {}", shape_text(&shape)),
        ));
    }
    let arr = float64(arr, kind, name)?;
    let arr: PyReadonlyArray1<f64> = arr.extract()?;
    let out = arr.as_slice().map_err(|e| array_error(name, e))?.to_vec();
    let bad = |v: f64| !v.is_finite() || (values == Values::Positive && v <= 0.0);
    if let Some(k) = out.iter().position(|&v| bad(v)) {
        let need = if values == Values::Positive {
            "positive and finite"
        } else {
            "finite"
        };
        return Err(array_error(name, format!("value {k} is {}, expected {need}", out[k])));
    }
    Ok(out)
}

/// An (n,) integer array of non-negative values (ids, wall indices).
pub fn indices(obj: &Bound<'_, PyAny>, name: &str, n: Option<usize>) -> PyResult<Vec<u64>> {
    let (arr, kind, shape) = as_numpy(obj, name)?;
    if shape.len() != 1 || n.is_some_and(|n| shape[0] != n) {
        let want = n.map_or("(n,)".to_string(), |n| format!("({n},)"));
        return Err(array_error(
            name,
            format!("expected shape {want}, got {}", shape_text(&shape)),
        ));
    }
    if !matches!(kind, 'i' | 'u') {
        return Err(array_error(
            name,
            format!("expected integers, got dtype {}", dtype_name(&arr)),
        ));
    }
    let np = arr.py().import("numpy")?;
    let signed = np.call_method1("ascontiguousarray", (arr.call_method1("astype", ("int64",))?,))?;
    if kind == 'i' {
        let a: PyReadonlyArray1<i64> = signed.extract()?;
        let s = a.as_slice().map_err(|e| array_error(name, e))?;
        if let Some(k) = s.iter().position(|&v| v < 0) {
            return Err(array_error(name, format!("value {k} is {}, expected >= 0", s[k])));
        }
        return Ok(s.iter().map(|&v| v as u64).collect());
    }
    let u = np.call_method1("ascontiguousarray", (arr.call_method1("astype", ("uint64",))?,))?;
    let a: PyReadonlyArray1<u64> = u.extract()?;
    Ok(a.as_slice().map_err(|e| array_error(name, e))?.to_vec())
}

/// Three finite numbers (a box corner, a point).
pub fn triple(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let v = scalars(obj, name, Some(3), Values::Finite)?;
    Ok([v[0], v[1], v[2]])
}

/// A read-only (n, 3) float64 view of `data`, kept alive by `owner`.
///
/// # Safety
/// `data` must be owned (directly or not) by `owner` and never be mutated or reallocated while
/// `owner` lives: the classes that call this are frozen and never touch their vectors again.
pub unsafe fn vec3_view<'py>(data: &[Vec3], owner: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    // SAFETY: Vec3 is #[repr(C)] of three f64 (asserted above), so the slice is n*3 f64.
    let view = unsafe { ArrayView2::from_shape_ptr((data.len(), 3), data.as_ptr().cast::<f64>()) };
    let arr = unsafe { PyArray2::borrow_from_array(&view, owner.clone()) };
    read_only(arr.into_any())
}

/// A read-only (n,) view of `data`, kept alive by `owner` (see [`vec3_view`]).
///
/// # Safety
/// As for [`vec3_view`].
pub unsafe fn scalar_view<'py, T: numpy::Element>(
    data: &[T],
    owner: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let view = unsafe { ArrayView1::from_shape_ptr(data.len(), data.as_ptr()) };
    let arr = unsafe { PyArray1::borrow_from_array(&view, owner.clone()) };
    read_only(arr.into_any())
}

fn read_only(arr: Bound<'_, PyAny>) -> PyResult<Bound<'_, PyAny>> {
    let kwargs = PyDict::new(arr.py());
    kwargs.set_item("write", false)?;
    arr.call_method("setflags", PyTuple::empty(arr.py()), Some(&kwargs))?;
    Ok(arr)
}
