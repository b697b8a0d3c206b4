//! `grainfield.average` and `grainfield.average_config`: the CLI's `grainfield average`, with
//! frames from numpy or from disk and the fields back as a [`PyFieldTable`].
//!
//! `average` writes its keyword arguments into one averaging config (TOML) and loads it with
//! `grainfield_config::average::LoadedConfig`, the CLI's loader: the same defaults, checks and
//! messages, with `average()` where the CLI names the config file. Its `[input]` table is a
//! placeholder (the frames come from the `frames` argument). After the run, the CLI's
//! post-processing in the CLI's order: unit conversion (`units`, `output.units`), then S = −Tᵀ
//! (`output.compression_positive`).

use crate::errors::{io_error, SourceError};
use crate::frame::PyFrame;
use crate::reader::{self, PyFrameReader};
use crate::run::{run_averaging, Reporter};
use crate::table::{Layout, PyFieldTable};
use crate::toml_value::{to_table, to_toml};
use grainfield_cg::probe::CylindricalMode;
use grainfield_cg::{Averager, CgError, FieldTable, FieldTableExt};
use grainfield_config::average::{LoadedConfig, ProbeConfig};
use grainfield_core::Frame;
use pyo3::prelude::*;
use pyo3::types::{PyIterator, PyList, PyTuple};
use std::path::{Path, PathBuf};

/// What `average()` errors name as their "file".
const AVERAGE: &str = "average()";

/// The averager of a loaded config, as the CLI builds it (`threads = 1`: serial).
fn averager(cfg: &LoadedConfig, threads: Option<usize>) -> PyResult<Averager> {
    let mut options = cfg.averager_options().map_err(io_error)?;
    if threads == Some(1) {
        options.parallel = false;
    }
    let space = cfg.space_kernel().map_err(io_error)?;
    let time = cfg.time_kernel().map_err(io_error)?;
    let probes = cfg.probe_set().map_err(io_error)?;
    // The CLI's two lines: its context, then the engine's error as the cause.
    Averager::new(space, time, probes, options).map_err(|e| {
        let message = format!("{}: building the averager\n  caused by: {e}", cfg.path.display());
        match e {
            CgError::UnknownField { .. } => crate::errors::ConfigError::new_err(message),
            _ => crate::errors::AveragingError::new_err(message),
        }
    })
}

/// The probe layout of the config's `[probes]`.
fn layout(cfg: &LoadedConfig) -> Layout {
    match &cfg.config.probes {
        ProbeConfig::Grid { n, .. } => Layout::Grid(*n),
        ProbeConfig::Points { points, .. } => Layout::Points(points.len()),
        ProbeConfig::Cylindrical {
            r, z, mode, n_theta, ..
        } => Layout::Rings {
            n_r: r[2] as usize,
            n_z: z[2] as usize,
            n_theta: (*mode == CylindricalMode::Sectors).then_some(*n_theta),
        },
    }
}

/// Runs `cfg` over `source` and wraps the table, with the CLI's post-processing.
fn run_config(
    py: Python<'_>,
    cfg: &LoadedConfig,
    source: impl Iterator<Item = Result<Frame, SourceError>> + Send,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyFieldTable> {
    let threads = threads.or(cfg.config.averaging.threads);
    if threads == Some(0) {
        return Err(crate::errors::argument_error(
            &cfg.path.display().to_string(),
            "threads",
            "must be at least 1",
        ));
    }
    let averager = averager(cfg, threads)?;
    let times = cfg.times();
    let reporter = Reporter::of(progress, averager.probes().len() * times.len())?;
    let mut table: FieldTable = run_averaging(py, &averager, source, times, threads, reporter)?;
    if let Some((scales, to_si)) = cfg.unit_conversion() {
        table.convert_units(&scales, to_si);
    }
    if cfg.config.output.compression_positive {
        table.add_compression_positive(averager.probes().components());
    }
    PyFieldTable::new(table, layout(cfg), averager.probes().components().names())
}

/// Frames handed over from Python, one at a time, taking the GIL only to fetch the next one.
struct PythonFrames {
    items: Py<PyIterator>,
    done: bool,
}

impl Iterator for PythonFrames {
    type Item = Result<Frame, SourceError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = Python::attach(|py| {
            let next = self.items.bind(py).clone().next()?;
            Some(next.and_then(|f| {
                let frame = f.cast::<PyFrame>().map_err(|_| {
                    crate::errors::array_error(
                        "frames",
                        format!(
                            "expected grainfield.Frame items, got {}",
                            f.get_type().name().map(|n| n.to_string()).unwrap_or_default()
                        ),
                    )
                })?;
                Ok(frame.get().frame.clone())
            }))
        });
        match item {
            None => {
                self.done = true;
                None
            }
            Some(Ok(f)) => Some(Ok(f)),
            Some(Err(e)) => {
                self.done = true;
                Some(Err(SourceError::Python(e)))
            }
        }
    }
}

/// The frames' times, when they are known before the run (a Frame, a list or tuple of them,
/// or a reader); None for other iterables.
fn known_times(py: Python<'_>, frames: &Bound<'_, PyAny>) -> PyResult<Option<Vec<f64>>> {
    if let Ok(f) = frames.cast::<PyFrame>() {
        return Ok(Some(vec![f.get().frame.time]));
    }
    if let Ok(r) = frames.cast::<PyFrameReader>() {
        return r.get().frame_times(py).map(Some);
    }
    if frames.is_instance_of::<PyList>() || frames.is_instance_of::<PyTuple>() {
        let mut t = Vec::new();
        for f in frames.try_iter()? {
            match f?.cast::<PyFrame>() {
                Ok(f) => t.push(f.get().frame.time),
                Err(_) => return Ok(None),
            }
        }
        return Ok(Some(t));
    }
    Ok(None)
}

/// Coarse-grains frames into fields, as `grainfield average` does.
///
/// Every option is the averaging config's, read by the CLI's loader: objects or dicts in the
/// TOML shape of the config's tables (full documentation: `grainfield.pyi`).
///
/// Parameters
/// ----------
/// frames : Frame, iterable of Frame, or FrameReader
/// kernel : Kernel or dict (a space kernel, or the whole `[kernel]` table)
/// probes : Probes or dict (the `[probes]` table)
/// fields : list of str, default ["rho", "phi", "u", "T"]
/// times : float or list of float, optional (default: the frames' own times)
/// time_kernel : TimeKernel or dict, optional
/// boundary, averaging, units, output : dict, optional (the config tables)
/// walls : list of dict, optional (the `[[walls]]` tables)
/// threads : int, optional (default: all cores; 1: serial)
/// progress : bool or callable(done, total), optional (True: a tqdm bar)
///
/// Returns
/// -------
/// FieldTable
///
/// Raises
/// ------
/// ConfigError, AveragingError, FormatError, ArrayError
///     With the CLI's messages (`average()` where the CLI names the config file).
/// KeyboardInterrupt
///     On Ctrl-C, which stops the run.
#[pyfunction]
#[pyo3(signature = (frames, kernel, probes, fields=None, times=None, time_kernel=None, boundary=None,
    walls=None, averaging=None, units=None, output=None, threads=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn average(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
    kernel: &Bound<'_, PyAny>,
    probes: &Bound<'_, PyAny>,
    fields: Option<Vec<String>>,
    times: Option<&Bound<'_, PyAny>>,
    time_kernel: Option<&Bound<'_, PyAny>>,
    boundary: Option<&Bound<'_, PyAny>>,
    walls: Option<&Bound<'_, PyAny>>,
    averaging: Option<&Bound<'_, PyAny>>,
    units: Option<&Bound<'_, PyAny>>,
    output: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyFieldTable> {
    let mut config = toml::Table::new();
    config.insert("version".into(), toml::Value::Integer(1));
    let mut input = toml::Table::new();
    input.insert("format".into(), toml::Value::String("binary".into()));
    input.insert(
        "particles".into(),
        toml::Value::String("(the frames given to average())".into()),
    );
    config.insert("input".into(), toml::Value::Table(input));

    // `kernel`: a Kernel, a space-kernel table, or the whole [kernel] table.
    let k = to_table(kernel, "kernel", AVERAGE)?
        .ok_or_else(|| crate::errors::argument_error(AVERAGE, "kernel", "is required"))?;
    let mut kernel_table = if k.contains_key("space") {
        k
    } else {
        toml::Table::from_iter([("space".to_string(), toml::Value::Table(k))])
    };
    if let Some(t) = time_kernel
        .map(|t| to_toml(t, "kernel.time", AVERAGE))
        .transpose()?
        .flatten()
    {
        kernel_table.insert("time".into(), t);
    }
    config.insert("kernel".into(), toml::Value::Table(kernel_table));

    let mut probe_table = to_table(probes, "probes", AVERAGE)?
        .ok_or_else(|| crate::errors::argument_error(AVERAGE, "probes", "is required"))?;
    match times
        .map(|t| to_toml(t, "probes.times", AVERAGE))
        .transpose()?
        .flatten()
    {
        Some(toml::Value::Float(t)) => {
            probe_table.insert("times".into(), toml::Value::Array(vec![toml::Value::Float(t)]));
        }
        Some(t) => {
            probe_table.insert("times".into(), t);
        }
        None if !probe_table.contains_key("times") => match known_times(py, frames)? {
            Some(t) => {
                let t = t.into_iter().map(toml::Value::Float).collect();
                probe_table.insert("times".into(), toml::Value::Array(t));
            }
            None => {
                return Err(crate::errors::argument_error(
                    AVERAGE,
                    "times",
                    "give the output times: the frames of an iterator are not known before the run",
                ))
            }
        },
        None => {}
    }
    config.insert("probes".into(), toml::Value::Table(probe_table));

    let mut output_table = output
        .map(|o| to_table(o, "output", AVERAGE))
        .transpose()?
        .flatten()
        .unwrap_or_default();
    let fields = fields.unwrap_or_else(|| ["rho", "phi", "u", "T"].map(String::from).to_vec());
    output_table.insert(
        "fields".into(),
        toml::Value::Array(fields.into_iter().map(toml::Value::String).collect()),
    );
    config.insert("output".into(), toml::Value::Table(output_table));
    for (key, value) in [("boundary", boundary), ("averaging", averaging), ("units", units)] {
        if let Some(t) = value.map(|v| to_table(v, key, AVERAGE)).transpose()?.flatten() {
            config.insert(key.into(), toml::Value::Table(t));
        }
    }
    if let Some(w) = walls.map(|w| to_toml(w, "walls", AVERAGE)).transpose()?.flatten() {
        config.insert("walls".into(), w);
    }
    let text = toml::to_string(&config).map_err(|e| crate::errors::argument_error(AVERAGE, "", e))?;
    let cfg = LoadedConfig::from_str(&text, Path::new(AVERAGE)).map_err(io_error)?;

    if let Ok(r) = frames.cast::<PyFrameReader>() {
        return run_config(py, &cfg, reader::source(r.get())?, threads, progress);
    }
    let items = if frames.cast::<PyFrame>().is_ok() {
        PyTuple::new(py, [frames])?.try_iter()?
    } else {
        frames.try_iter().map_err(|_| {
            crate::errors::array_error("frames", "expected a Frame, an iterable of Frames, or read_frames(...)")
        })?
    };
    let source = PythonFrames {
        items: items.unbind(),
        done: false,
    };
    run_config(py, &cfg, source, threads, progress)
}

/// Runs an averaging config file as `grainfield average` does.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     The config; its `[input]` gives the frames (paths relative to its folder).
/// threads : int, optional
///     Worker threads (default: the config's, else all cores).
/// progress : bool or callable(done, total), optional
///
/// Returns
/// -------
/// FieldTable
///     The fields, as `fields.csv` would hold them (the files are not written).
#[pyfunction]
#[pyo3(signature = (path, threads=None, progress=None))]
pub fn average_config(
    py: Python<'_>,
    path: PathBuf,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyFieldTable> {
    let cfg = py.detach(|| LoadedConfig::load(&path)).map_err(io_error)?;
    let frames = grainfield_formats::open_frames(&cfg.config.input, &cfg.base_dir).map_err(io_error)?;
    run_config(py, &cfg, frames.map(|f| f.map_err(SourceError::Io)), threads, progress)
}
