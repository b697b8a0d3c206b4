//! `grainfield.read_frames`: any frame format of the formats registry, lazily.
//!
//! The keyword arguments are the keys of the averaging config's `[input]` table (`contacts`,
//! `walls`, `timestep`, `density`, `contact_layout`, `particle_columns`, ...), read by the same
//! serde loader, so a misspelt key or a bad value gets the config's message (with
//! `read_frames()` where the CLI names the config file). Each iteration opens the files anew
//! and reads one frame at a time with the GIL released. `len()`, `times` and `reader[k]`: a
//! `.gfb` file answers from its index (one seek per frame); the text formats have no index, so
//! they read the files once for the times (kept), and `reader[k]` reads up to frame k.

use crate::errors::{argument_error, io_error, SourceError};
use crate::frame::PyFrame;
use crate::toml_value::to_toml;
use grainfield_core::Frame;
use grainfield_formats::binary::BinaryFrames;
use grainfield_formats::{detect_format, open_frames, FrameFormat, FrameIter, InputConfig};
use pyo3::exceptions::{PyIndexError, PyKeyError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What `read_frames()` errors name as their "file".
pub const READ_FRAMES: &str = "read_frames()";

/// A set of frames on disk (see the module head).
#[pyclass(name = "FrameReader", module = "grainfield", frozen)]
pub struct PyFrameReader {
    pub(crate) input: InputConfig,
    times: Mutex<Option<Vec<f64>>>,
}

impl PyFrameReader {
    /// A fresh stream over the frames.
    pub fn open(&self) -> Result<FrameIter, grainfield_formats::IoError> {
        open_frames(&self.input, Path::new(""))
    }

    fn is_binary(&self) -> bool {
        self.input.format == FrameFormat::Binary
    }

    /// The frames' times, read once.
    pub fn frame_times(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        if let Some(t) = self.times.lock().expect("never poisoned: no panic while held").as_ref() {
            return Ok(t.clone());
        }
        let times = py
            .detach(|| -> Result<Vec<f64>, grainfield_formats::IoError> {
                self.open()?.map(|f| f.map(|f| f.time)).collect()
            })
            .map_err(io_error)?;
        *self.times.lock().expect("never poisoned") = Some(times.clone());
        Ok(times)
    }

    /// Frame `k`.
    fn frame(&self, py: Python<'_>, k: usize) -> PyResult<Frame> {
        let found = py.detach(|| -> Result<Option<Frame>, grainfield_formats::IoError> {
            if self.is_binary() {
                let mut b = BinaryFrames::open(Path::new(&self.input.particles))?;
                return if k < b.len() { b.frame(k).map(Some) } else { Ok(None) };
            }
            self.open()?.nth(k).transpose()
        });
        found
            .map_err(io_error)?
            .ok_or_else(|| PyIndexError::new_err(format!("frame {k} is past the last frame")))
    }
}

/// Builds the `[input]` table of `read_frames(path, format, **columns)`.
pub fn input_config(path: &Path, format: Option<&str>, columns: Option<&Bound<'_, PyDict>>) -> PyResult<InputConfig> {
    let mut t = toml::Table::new();
    let format = match format {
        Some(f) => FrameFormat::parse(f).map_err(|e| argument_error(READ_FRAMES, "format", config_message(e)))?,
        None => detect_format(path).unwrap_or_default(),
    };
    t.insert("format".into(), toml::Value::String(format.name().into()));
    t.insert(
        "particles".into(),
        toml::Value::String(path.to_string_lossy().into_owned()),
    );
    if let Some(columns) = columns {
        for (k, v) in columns.iter() {
            let k: String = k.extract()?;
            if matches!(k.as_str(), "format" | "particles") {
                return Err(argument_error(READ_FRAMES, &k, "is given by the positional arguments"));
            }
            if let Some(v) = to_toml(&v, &k, READ_FRAMES)? {
                t.insert(k, v);
            }
        }
    }
    let text = toml::to_string(&t).map_err(|e| argument_error(READ_FRAMES, "", e))?;
    let input: InputConfig = grainfield_config::from_toml(&text, Path::new(READ_FRAMES)).map_err(io_error)?;
    input.validate(Path::new(READ_FRAMES)).map_err(io_error)?;
    Ok(input)
}

fn config_message(e: grainfield_formats::IoError) -> String {
    match e {
        grainfield_formats::IoError::Config { message, .. } => message,
        other => other.to_string(),
    }
}

/// The frames of the reader as the averager's source.
pub fn source(reader: &PyFrameReader) -> PyResult<impl Iterator<Item = Result<Frame, SourceError>> + Send> {
    Ok(reader.open().map_err(io_error)?.map(|f| f.map_err(SourceError::Io)))
}

#[pymethods]
impl PyFrameReader {
    fn __iter__(&self) -> PyResult<PyFrameIterator> {
        Ok(PyFrameIterator {
            frames: Mutex::new(self.open().map_err(io_error)?),
        })
    }

    /// Number of frames.
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        if self.is_binary() {
            let b = py
                .detach(|| BinaryFrames::open(Path::new(&self.input.particles)))
                .map_err(io_error)?;
            return Ok(b.len());
        }
        Ok(self.frame_times(py)?.len())
    }

    /// The times of the frames, in file order.
    #[getter]
    fn times(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        self.frame_times(py)
    }

    /// Frame `k` (negative counts from the end).
    fn __getitem__(&self, py: Python<'_>, k: isize) -> PyResult<PyFrame> {
        let k = if k < 0 {
            let n = self.__len__(py)? as isize;
            usize::try_from(n + k).map_err(|_| PyIndexError::new_err(format!("frame {k} of {n}")))?
        } else {
            k as usize
        };
        Ok(PyFrame::from_frame(self.frame(py, k)?))
    }

    /// The frame at `time` (within 1e-9 relative, as times computed from step × timestep are).
    fn at(&self, py: Python<'_>, time: f64) -> PyResult<PyFrame> {
        let times = self.frame_times(py)?;
        let tol = 1e-9 * time.abs().max(1.0);
        let k = times.iter().position(|t| (t - time).abs() <= tol).ok_or_else(|| {
            let shown: Vec<String> = times.iter().take(8).map(|t| t.to_string()).collect();
            PyKeyError::new_err(format!(
                "no frame at time {time}; the frames are at {}{}",
                shown.join(", "),
                if times.len() > 8 { ", ..." } else { "" }
            ))
        })?;
        Ok(PyFrame::from_frame(self.frame(py, k)?))
    }

    /// The path or glob the frames are read from.
    #[getter]
    fn path(&self) -> PathBuf {
        PathBuf::from(&self.input.particles)
    }

    /// The format name.
    #[getter]
    fn format(&self) -> &'static str {
        self.input.format.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "grainfield.read_frames({:?}, format={:?})",
            self.input.particles,
            self.input.format.name()
        )
    }
}

/// One pass over a reader's frames.
#[pyclass(name = "FrameIterator", module = "grainfield")]
pub struct PyFrameIterator {
    frames: Mutex<FrameIter>,
}

#[pymethods]
impl PyFrameIterator {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__(&self, py: Python<'_>) -> PyResult<Option<PyFrame>> {
        let next = py.detach(|| self.frames.lock().expect("never poisoned").next());
        match next {
            None => Ok(None),
            Some(f) => Ok(Some(PyFrame::from_frame(f.map_err(io_error)?))),
        }
    }
}

/// Frames of any input format of the formats registry, read lazily.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     The particle file(s): a path or a glob, a LAMMPS dump folder, `RUN.data`,
///     `RUN.particles.csv`, `RUN.gfb`.
/// format : {"lammps", "liggghts", "mercury", "csv", "binary"}, optional
///     Default: from the file name.
/// **columns
///     The other keys of the config's `[input]` table (`contacts`, `walls`, `timestep`,
///     `density`, `contact_layout`, `contact_columns`, ...), with the same checks.
///
/// Returns
/// -------
/// FrameReader
///     Iterable (each pass reads the files anew), with `len()`, `times`, `reader[k]` and
///     `reader.at(t)`.
///
/// Raises
/// ------
/// ConfigError
///     An unknown key or a bad value, with the config's message.
#[pyfunction]
#[pyo3(signature = (path, format=None, **columns))]
pub fn read_frames(
    path: PathBuf,
    format: Option<&str>,
    columns: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyFrameReader> {
    Ok(PyFrameReader {
        input: input_config(&path, format, columns)?,
        times: Mutex::new(None),
    })
}
