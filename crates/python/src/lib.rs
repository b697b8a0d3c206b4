//! The Python package `grainfield`: the averaging engine with numpy arrays in and out.
//!
//! One file per job: `frame.rs` (`Frame` from numpy arrays, views back), `arrays.rs` (the
//! argument checks and the zero-copy views), `reader.rs` (`read_frames` over the formats
//! registry), `options.rs` (`Kernel`, `TimeKernel`, `Probes`), `toml_value.rs` (Python values
//! as the config's TOML), `average.rs` (`average`, `average_config`), `run.rs` (the run with
//! the GIL released, progress, Ctrl-C), `table.rs` (`FieldTable`), `commands.rs` (`convert`,
//! `simulate`), `errors.rs` (the `Error` hierarchy). The Python-facing documentation is
//! `grainfield.pyi` beside this crate's `Cargo.toml`.

mod arrays;
mod average;
mod commands;
mod errors;
mod frame;
mod options;
mod reader;
mod run;
mod table;
mod toml_value;

use pyo3::prelude::*;

#[pymodule]
fn grainfield(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<frame::PyFrame>()?;
    m.add_class::<reader::PyFrameReader>()?;
    m.add_class::<reader::PyFrameIterator>()?;
    m.add_class::<options::PyKernel>()?;
    m.add_class::<options::PyTimeKernel>()?;
    m.add_class::<options::PyProbes>()?;
    m.add_class::<table::PyFieldTable>()?;
    m.add_function(wrap_pyfunction!(reader::read_frames, m)?)?;
    m.add_function(wrap_pyfunction!(average::average, m)?)?;
    m.add_function(wrap_pyfunction!(average::average_config, m)?)?;
    m.add_function(wrap_pyfunction!(commands::convert, m)?)?;
    m.add_function(wrap_pyfunction!(commands::simulate, m)?)?;
    m.add("Error", py.get_type::<errors::Error>())?;
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("FormatError", py.get_type::<errors::FormatError>())?;
    m.add("AveragingError", py.get_type::<errors::AveragingError>())?;
    m.add("ArrayError", py.get_type::<errors::ArrayError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    Ok(())
}
