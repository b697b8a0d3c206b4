//! Python values as TOML values, so that keyword arguments and dicts in the TOML shape go
//! through the config crate's own loaders (and get its checks and messages).
//!
//! `None` means "not given" (TOML has no null: the key is left out); bools, ints, floats,
//! strings and `os.PathLike` map to their TOML kinds; dicts to tables (string keys), lists,
//! tuples and numpy arrays to arrays; numpy scalars through `.item()`; the option objects
//! (`Kernel`, `TimeKernel`, `Probes`) to the table they stand for.

use crate::errors::argument_error;
use crate::options::{PyKernel, PyProbes, PyTimeKernel};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `obj` as a TOML value; `key` (dotted) and `function` name it in errors.
pub fn to_toml(obj: &Bound<'_, PyAny>, key: &str, function: &str) -> PyResult<Option<toml::Value>> {
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(k) = obj.cast::<PyKernel>() {
        return Ok(Some(toml::Value::Table(k.get().table.clone())));
    }
    if let Ok(k) = obj.cast::<PyTimeKernel>() {
        return Ok(Some(toml::Value::Table(k.get().table.clone())));
    }
    if let Ok(p) = obj.cast::<PyProbes>() {
        return Ok(Some(toml::Value::Table(p.get().table.clone())));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(obj.extract()?)));
    }
    if obj.is_instance_of::<PyInt>() {
        let v: i64 = obj
            .extract()
            .map_err(|_| argument_error(function, key, format!("{obj} does not fit a 64-bit integer")))?;
        return Ok(Some(toml::Value::Integer(v)));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Some(toml::Value::Float(obj.extract()?)));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Some(toml::Value::String(obj.extract()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| argument_error(function, key, "dict keys must be strings"))?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            if let Some(v) = to_toml(&v, &sub, function)? {
                t.insert(k, v);
            }
        }
        return Ok(Some(toml::Value::Table(t)));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (k, v) in obj.try_iter()?.enumerate() {
            let v = v?;
            match to_toml(&v, &format!("{key}[{k}]"), function)? {
                Some(v) => a.push(v),
                None => {
                    return Err(argument_error(
                        function,
                        &format!("{key}[{k}]"),
                        "None is not a value here",
                    ))
                }
            }
        }
        return Ok(Some(toml::Value::Array(a)));
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    if obj.is_instance(&np.getattr("ndarray")?)? {
        return to_toml(&obj.call_method0("tolist")?, key, function);
    }
    if obj.is_instance(&np.getattr("generic")?)? {
        return to_toml(&obj.call_method0("item")?, key, function);
    }
    if obj.is_instance(&py.import("os")?.getattr("PathLike")?)? {
        let p: std::path::PathBuf = obj.extract()?;
        return Ok(Some(toml::Value::String(p.to_string_lossy().into_owned())));
    }
    Err(argument_error(
        function,
        key,
        format!("cannot be given as a Python {}", obj.get_type().name()?),
    ))
}

/// `obj` as a TOML table (a dict or an option object), refusing other kinds.
pub fn to_table(obj: &Bound<'_, PyAny>, key: &str, function: &str) -> PyResult<Option<toml::Table>> {
    match to_toml(obj, key, function)? {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(t)),
        Some(other) => Err(argument_error(
            function,
            key,
            format!("expected a dict in the TOML shape of [{key}], got {}", other.type_str()),
        )),
    }
}
