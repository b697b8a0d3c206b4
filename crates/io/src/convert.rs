//! Frame conversion between LAMMPS text dumps, MercuryDPM `.data`/`.fstat`, CSV frames and
//! VTU (output only) and binary `.gfb`, with the format chosen from the file names or given explicitly.
//!
//! A *frame set* is the group of files that together hold the frames of one run:
//!
//! | format | given as | files |
//! |---|---|---|
//! | `lammps` | a particle dump `*.dump`/`*.lammpstrj` (companions by option), or a folder | folder layout of [`crate::lammps_writer`]: `particles.<step>.dump`, `contacts.<step>.dump`, `wall<k>.<step>.dump` |
//! | `mercury` | `S.data` or `S.fstat` | `S.data` and, when it exists (input) or always (output), `S.fstat` |
//! | `csv` | `S.particles.csv` (or any `*.csv`) | `S.particles.csv`, `S.contacts.csv`, `S.walls.csv` (the latter two when they exist, on input) |
//! | `binary` | `S.gfb` | `S.gfb` (one file, every frame and every optional array, bit for bit) |
//! | `vtu` (output) | `S.vtu` or `S.pvd` | `S.particles.000000.vtu`, `S.contacts.000000.vtu`, …, `S.particles.pvd`, `S.contacts.pvd` |
//!
//! What survives a conversion is what both formats can hold: MercuryDPM files have no ids
//! (particles become 0, 1, … in frame order), no masses (recomputed from the density), no
//! torques; the LAMMPS folder layout writes every optional contact column (missing ones as 0).
//! Round trips LAMMPS ↔ CSV keep every number bit for bit; through MercuryDPM the forces are
//! rebuilt from fn n + ft t (to ~1e-15 relative).

use std::path::{Path, PathBuf};

use grainfield_core::Frame;

use crate::csv_frames::{CsvFrameWriter, CsvFrames, CsvOptions};
use crate::error::IoError;
use crate::lammps::{expand_paths, ColumnMap, ContactLayout, FrameStream, WallLayout};
use crate::mercury::{DataDimension, MercuryFrameStream, MercuryOptions, MercuryWriter, ParticleShape};
use crate::vtk::FrameVtkSeries;

/// A frame file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFormat {
    /// LAMMPS text dumps.
    Lammps,
    /// MercuryDPM `.data` + `.fstat`.
    Mercury,
    /// CSV frames ([`crate::csv_frames`]).
    Csv,
    /// VTK unstructured grids (output only).
    Vtu,
    /// grainfield binary frames `.gfb` ([`crate::binary`]).
    Binary,
}

impl FrameFormat {
    /// Parses a format name (`lammps`, `mercury`, `csv`, `vtu`).
    pub fn parse(name: &str) -> Result<Self, IoError> {
        match name.to_ascii_lowercase().as_str() {
            "lammps" => Ok(FrameFormat::Lammps),
            "mercury" | "mercurydpm" => Ok(FrameFormat::Mercury),
            "csv" => Ok(FrameFormat::Csv),
            "vtu" | "vtk" => Ok(FrameFormat::Vtu),
            "binary" | "gfb" => Ok(FrameFormat::Binary),
            _ => Err(IoError::Config {
                file: PathBuf::new(),
                key: "format".into(),
                message: format!("unknown frame format '{name}'; valid: lammps, mercury, csv, vtu, binary"),
            }),
        }
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FrameFormat::Lammps => "lammps",
            FrameFormat::Mercury => "mercury",
            FrameFormat::Csv => "csv",
            FrameFormat::Vtu => "vtu",
            FrameFormat::Binary => "binary",
        }
    }
}

/// The format a path names: by extension (`.dump`, `.lammpstrj`: LAMMPS; `.data`, `.fstat`:
/// MercuryDPM; `.csv`; `.vtu`, `.pvd`), or LAMMPS for a folder (existing, or written with a
/// trailing `/`).
pub fn detect_format(path: &Path) -> Result<FrameFormat, IoError> {
    let s = path.to_string_lossy();
    if path.is_dir() || s.ends_with('/') {
        return Ok(FrameFormat::Lammps);
    }
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("dump" | "lammpstrj") => Ok(FrameFormat::Lammps),
        Some("data" | "fstat") => Ok(FrameFormat::Mercury),
        Some("csv") => Ok(FrameFormat::Csv),
        Some("vtu" | "pvd") => Ok(FrameFormat::Vtu),
        Some("gfb") => Ok(FrameFormat::Binary),
        _ => Err(IoError::Config {
            file: path.to_path_buf(),
            key: "format".into(),
            message: "cannot tell the format from the name (.dump/.lammpstrj, .data/.fstat, .csv, .vtu/.pvd, .gfb, or a folder for LAMMPS); give it with --from/--to".into(),
        }),
    }
}

/// How to read the inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Time per step (LAMMPS dumps without `ITEM: TIME`; CSV without a `time` column).
    pub timestep: Option<f64>,
    /// Particle density (required for MercuryDPM; LAMMPS/CSV without a mass column).
    pub density: Option<f64>,
    /// MercuryDPM particles as discs instead of spheres.
    pub shape: ParticleShape,
    /// LAMMPS pair-contact dump given as a file.
    pub contacts: Option<PathBuf>,
    /// LAMMPS wall dumps given as files, one per wall.
    pub walls: Vec<PathBuf>,
    /// Layout of the LAMMPS contact dump.
    pub contact_layout: ContactLayout,
    /// Layout of the LAMMPS wall dumps.
    pub wall_layout: WallLayout,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            timestep: None,
            density: None,
            shape: ParticleShape::Sphere,
            contacts: None,
            walls: Vec::new(),
            contact_layout: ContactLayout::Vector,
            wall_layout: WallLayout::Vector,
        }
    }
}

/// How to write the output.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriteOptions {
    /// Write MercuryDPM `.data` in the 2-D format (x–y plane).
    pub mercury_2d: bool,
}

/// A stream of frames from any reader.
pub type FrameIter = Box<dyn Iterator<Item = Result<Frame, IoError>>>;

/// `S` of `S.<suffix>` for the first matching suffix, else the path without its extension.
fn stem(path: &Path, suffixes: &[&str]) -> PathBuf {
    let s = path.to_string_lossy();
    for suf in suffixes {
        if let Some(st) = s.strip_suffix(suf) {
            return PathBuf::from(st);
        }
    }
    path.with_extension("")
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    PathBuf::from(format!("{}{suffix}", stem.to_string_lossy()))
}

/// Opens the frames of the frame set at `path` in `format`.
pub fn open_frames(path: &Path, format: FrameFormat, opts: &ReadOptions) -> Result<FrameIter, IoError> {
    match format {
        FrameFormat::Lammps => {
            let (particles, contacts, walls) = if path.is_dir() {
                let glob = |pat: &str| expand_paths(pat, path);
                let particles = glob("particles.*.dump")?;
                let contacts = glob("contacts.*.dump").ok();
                let mut walls = Vec::new();
                while let Ok(w) = glob(&format!("wall{}.*.dump", walls.len())) {
                    walls.push(w);
                }
                (particles, contacts, walls)
            } else {
                (
                    vec![path.to_path_buf()],
                    opts.contacts.clone().map(|c| vec![c]),
                    opts.walls.iter().map(|w| vec![w.clone()]).collect(),
                )
            };
            let mut b = FrameStream::builder(particles);
            if let Some(c) = contacts {
                b = b.contacts(c, ColumnMap::contacts(opts.contact_layout));
            }
            for w in walls {
                b = b.wall(w, ColumnMap::walls(opts.wall_layout));
            }
            if let Some(dt) = opts.timestep {
                b = b.timestep(dt);
            }
            if let Some(rho) = opts.density {
                b = b.density(rho);
            }
            Ok(Box::new(b.open()?))
        }
        FrameFormat::Mercury => {
            let s = stem(path, &[".data", ".fstat"]);
            let data = with_suffix(&s, ".data");
            let fstat = with_suffix(&s, ".fstat");
            let o = MercuryOptions {
                density: opts.density,
                shape: opts.shape,
                ..MercuryOptions::default()
            };
            let f = fstat.is_file().then_some(fstat.as_path());
            Ok(Box::new(MercuryFrameStream::open(&data, f, o)?))
        }
        FrameFormat::Csv => {
            let s = stem(path, &[".particles.csv"]);
            let is_set = path.to_string_lossy().ends_with(".particles.csv");
            let c = with_suffix(&s, ".contacts.csv");
            let w = with_suffix(&s, ".walls.csv");
            let o = CsvOptions {
                timestep: opts.timestep,
                density: opts.density,
            };
            let contacts = (is_set && c.is_file()).then_some(c.as_path());
            let walls = (is_set && w.is_file()).then_some(w.as_path());
            Ok(Box::new(CsvFrames::open(path, contacts, walls, o)?))
        }
        FrameFormat::Binary => Ok(Box::new(crate::binary::BinaryFrames::open(path)?.into_iter())),
        FrameFormat::Vtu => Err(IoError::Config {
            file: path.to_path_buf(),
            key: "from".into(),
            message: "VTU is an output format only".into(),
        }),
    }
}

/// The files of the output frame set at `path` in `format` (for messages).
fn describe_output(path: &Path, format: FrameFormat) -> String {
    match format {
        FrameFormat::Lammps => format!("{}/particles.<step>.dump (+ contacts, walls)", path.display()),
        FrameFormat::Mercury => {
            let s = stem(path, &[".data", ".fstat"]);
            format!("{}.data + .fstat", s.display())
        }
        FrameFormat::Csv => {
            let s = stem(path, &[".particles.csv", ".csv"]);
            format!("{}.{{particles,contacts,walls}}.csv", s.display())
        }
        FrameFormat::Vtu => {
            let s = stem(path, &[".vtu", ".pvd"]);
            format!("{}.{{particles,contacts}}.*.vtu + .pvd", s.display())
        }
        FrameFormat::Binary => path.display().to_string(),
    }
}

/// What [`convert`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertSummary {
    /// Frames converted.
    pub frames: usize,
    /// The output, described.
    pub output: String,
}

/// Converts every frame of `input` (in `from`) into `output` (in `to`).
pub fn convert(
    input: &Path,
    from: FrameFormat,
    output: &Path,
    to: FrameFormat,
    read: &ReadOptions,
    write: &WriteOptions,
) -> Result<ConvertSummary, IoError> {
    let frames = open_frames(input, from, read)?;
    let n = match to {
        FrameFormat::Lammps => {
            // The folder layout needs the number of walls before the first frame: one pass
            // to count them.
            let mut n_walls = 0usize;
            for f in open_frames(input, from, read)? {
                let f = f?;
                if let Some(m) = f.walls.wall.iter().max() {
                    n_walls = n_walls.max(*m as usize + 1);
                }
            }
            std::fs::create_dir_all(output).map_err(|e| IoError::io(output, None, e))?;
            let sel = crate::lammps_writer::DumpSelection {
                contacts: true,
                walls: n_walls > 0,
            };
            let mut n = 0;
            let mut last_step = None;
            for f in frames {
                let f = f?;
                if last_step == Some(f.step) {
                    return Err(IoError::Config {
                        file: output.to_path_buf(),
                        key: "step".into(),
                        message: format!(
                            "two frames have step {}; the LAMMPS folder layout names files by step",
                            f.step
                        ),
                    });
                }
                last_step = Some(f.step);
                crate::lammps_writer::write_frame(output, &f, n_walls, None, sel)?;
                n += 1;
            }
            n
        }
        FrameFormat::Mercury => {
            let s = stem(output, &[".data", ".fstat"]);
            let dim = if write.mercury_2d {
                DataDimension::Two
            } else {
                DataDimension::Three
            };
            let mut w = MercuryWriter::create(&with_suffix(&s, ".data"), Some(&with_suffix(&s, ".fstat")), dim)?;
            let mut n = 0;
            for f in frames {
                w.write_frame(&f?)?;
                n += 1;
            }
            w.finish()?;
            n
        }
        FrameFormat::Csv => {
            let s = stem(output, &[".particles.csv", ".csv"]);
            let mut w = CsvFrameWriter::create(
                &with_suffix(&s, ".particles.csv"),
                Some(&with_suffix(&s, ".contacts.csv")),
                Some(&with_suffix(&s, ".walls.csv")),
            )?;
            let mut n = 0;
            for f in frames {
                w.write_frame(&f?)?;
                n += 1;
            }
            w.finish()?;
            n
        }
        FrameFormat::Vtu => {
            let s = stem(output, &[".vtu", ".pvd"]);
            let dir = s.parent().map(Path::to_path_buf).unwrap_or_default();
            let name = s
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "frames".into());
            std::fs::create_dir_all(if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                &dir
            })
            .map_err(|e| IoError::io(&dir, None, e))?;
            let mut series = FrameVtkSeries::new(&dir, &name, true);
            let mut n = 0;
            for f in frames {
                series.write_frame(&f?)?;
                n += 1;
            }
            series.finish()?;
            n
        }
        FrameFormat::Binary => {
            let mut w = crate::binary::BinaryFrameWriter::create(output)?;
            for f in frames {
                w.write_frame(&f?)?;
            }
            let n = w.frames();
            w.finish()?;
            n
        }
    };
    Ok(ConvertSummary {
        frames: n,
        output: describe_output(output, to),
    })
}
