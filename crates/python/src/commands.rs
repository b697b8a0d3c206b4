//! `grainfield.convert` and `grainfield.simulate`: thin wrappers of the two other commands.
//!
//! `convert` calls `grainfield_formats::convert::convert`, the function behind
//! `grainfield convert`, with the CLI's flags as keyword arguments. `simulate` runs the
//! `grainfield` executable (`grainfield simulate CONFIG --out DIR`): the DEM run's orchestration
//! (output windows, dumps, checkpoints, restart) lives in the CLI crate, which is a binary, and
//! a second copy of it here could drift from it. The executable is `executable=`, else
//! `$GRAINFIELD_BIN`, else `grainfield` on PATH; Ctrl-C ends the child and raises
//! `KeyboardInterrupt`.

use crate::errors::{argument_error, io_error, SimulationError};
use grainfield_formats::lammps::{ContactLayout, WallLayout};
use grainfield_formats::mercury::ParticleShape;
use grainfield_formats::{detect_format, FrameFormat, ReadOptions, WriteOptions};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

const CONVERT: &str = "convert()";

fn format(key: &str, name: Option<&str>, path: &std::path::Path) -> PyResult<FrameFormat> {
    match name {
        Some(n) => FrameFormat::parse(n).map_err(|e| match e {
            grainfield_formats::IoError::Config { message, .. } => argument_error(CONVERT, key, message),
            other => io_error(other),
        }),
        None => detect_format(path).map_err(io_error),
    }
}

/// `convert(input, output, ...)`: returns the number of frames converted.
#[pyfunction]
#[pyo3(signature = (input, output, from_format=None, to_format=None, timestep=None, density=None,
    disc=false, contacts=None, walls=None, contact_layout="vector", wall_layout="vector",
    pair_keywords=None, wall_keywords=None, mercury_2d=false))]
#[allow(clippy::too_many_arguments)]
pub fn convert(
    py: Python<'_>,
    input: PathBuf,
    output: PathBuf,
    from_format: Option<&str>,
    to_format: Option<&str>,
    timestep: Option<f64>,
    density: Option<f64>,
    disc: bool,
    contacts: Option<PathBuf>,
    walls: Option<Vec<PathBuf>>,
    contact_layout: &str,
    wall_layout: &str,
    pair_keywords: Option<String>,
    wall_keywords: Option<String>,
    mercury_2d: bool,
) -> PyResult<usize> {
    let from = format("from_format", from_format, &input)?;
    let to = format("to_format", to_format, &output)?;
    let contact_layout = match contact_layout {
        "vector" => ContactLayout::Vector,
        "lammps-pair-local" => ContactLayout::LammpsPairLocal,
        other => {
            return Err(argument_error(
                CONVERT,
                "contact_layout",
                format!("unknown layout '{other}'; valid: vector, lammps-pair-local"),
            ))
        }
    };
    let wall_layout = match wall_layout {
        "vector" => WallLayout::Vector,
        "lammps-wall-gran" => WallLayout::LammpsWallGran,
        other => {
            return Err(argument_error(
                CONVERT,
                "wall_layout",
                format!("unknown layout '{other}'; valid: vector, lammps-wall-gran"),
            ))
        }
    };
    let read = ReadOptions {
        timestep,
        density,
        shape: if disc {
            ParticleShape::Disc
        } else {
            ParticleShape::Sphere
        },
        contacts,
        walls: walls.unwrap_or_default(),
        contact_layout,
        wall_layout,
        pair_keywords,
        wall_keywords,
    };
    let write = WriteOptions { mercury_2d, walls: 0 };
    let summary = py
        .detach(|| grainfield_formats::convert::convert(&input, from, &output, to, &read, &write))
        .map_err(|e| match e {
            // The readers' option checks have no file; name the keyword instead.
            grainfield_formats::IoError::Config { file, key, message } if file.as_os_str().is_empty() => {
                argument_error(CONVERT, &key, message)
            }
            other => io_error(other),
        })?;
    Ok(summary.frames)
}

/// `simulate(config, out=None, threads=None, restart=None, executable=None)`: returns the
/// output folder.
#[pyfunction]
#[pyo3(signature = (config, out=None, threads=None, restart=None, executable=None))]
pub fn simulate(
    py: Python<'_>,
    config: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    restart: Option<PathBuf>,
    executable: Option<PathBuf>,
) -> PyResult<PathBuf> {
    let cfg = grainfield_config::simulate::LoadedSimulateConfig::load(&config).map_err(io_error)?;
    let out_dir = cfg.output_dir(out.as_deref());
    let exe = executable
        .or_else(|| std::env::var_os("GRAINFIELD_BIN").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("grainfield"));
    let mut cmd = Command::new(&exe);
    cmd.arg("simulate").arg(&config).arg("-q");
    if let Some(o) = &out {
        cmd.arg("--out").arg(o);
    }
    if let Some(n) = threads {
        cmd.arg("--threads").arg(n.to_string());
    }
    if let Some(r) = &restart {
        cmd.arg("--restart").arg(r);
    }
    let mut child = cmd.stdin(Stdio::null()).stderr(Stdio::piped()).spawn().map_err(|e| {
        SimulationError::new_err(format!(
            "simulate() runs the grainfield command, and {} could not be started ({e}); install it with `cargo install --path crates/cli`, or pass executable= or set GRAINFIELD_BIN",
            exe.display()
        ))
    })?;
    loop {
        let status = py
            .detach(|| {
                std::thread::sleep(Duration::from_millis(100));
                child.try_wait()
            })
            .map_err(|e| SimulationError::new_err(format!("waiting for {}: {e}", exe.display())))?;
        if let Some(status) = status {
            if status.success() {
                break;
            }
            let mut stderr = String::new();
            if let Some(mut s) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut s, &mut stderr);
            }
            let message = stderr
                .trim()
                .strip_prefix("error: ")
                .unwrap_or(stderr.trim())
                .to_string();
            return Err(SimulationError::new_err(message));
        }
        if let Err(e) = py.check_signals() {
            let _ = child.kill();
            let _ = child.wait();
            return Err(e);
        }
    }
    Ok(out_dir)
}
