//! The one place that knows every frame format: names, detection from file names, opening
//! an `[input]` table as a stream of frames, and creating a writer. `grainfield average`,
//! `grainfield convert` and the library all go through here, so they read and write the same
//! set; adding a format touches this file and the format's own module.
//!
//! | format | reads | writes |
//! |---|---|---|
//! | `lammps` | [`crate::lammps`] dumps | [`crate::lammps_writer`] folder layout |
//! | `liggghts` | [`crate::liggghts`] particle + `pair/gran/local` + `wall/gran/local` dumps | — |
//! | `mercury` | [`crate::mercury`] `.data` + `.fstat` | `.data` + `.fstat` |
//! | `csv` | [`crate::csv_frames`] | [`crate::csv_frames`] |
//! | `binary` | [`crate::binary`] `.gfb` | `.gfb` |
//! | `vtu` | — | [`crate::vtk`] series + `.pvd` |

use std::path::{Path, PathBuf};

use grainfield_core::Frame;
use serde::Deserialize;

use crate::csv_frames::{CsvFrameWriter, CsvFrames, CsvOptions};
use crate::error::IoError;
use crate::input::InputConfig;
use crate::liggghts::{LiggghtsFrames, LocalGroups};
use crate::mercury::{DataDimension, MercuryFrameStream, MercuryOptions, MercuryWriter};
use crate::vtk::FrameVtkSeries;

/// A frame file format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrameFormat {
    /// LAMMPS text dumps.
    #[default]
    Lammps,
    /// LIGGGHTS: LAMMPS particle dumps plus `compute pair/gran/local` / `wall/gran/local`
    /// dumps (input only).
    Liggghts,
    /// MercuryDPM `.data` + `.fstat`.
    Mercury,
    /// CSV frames ([`crate::csv_frames`]).
    Csv,
    /// grainfield binary frames `.gfb` ([`crate::binary`]).
    Binary,
    /// VTK unstructured grids (output only).
    Vtu,
}

impl FrameFormat {
    /// Every format, in the order messages list them.
    pub const ALL: [FrameFormat; 6] = [
        FrameFormat::Lammps,
        FrameFormat::Liggghts,
        FrameFormat::Mercury,
        FrameFormat::Csv,
        FrameFormat::Binary,
        FrameFormat::Vtu,
    ];

    /// Parses a format name (`lammps`, `liggghts`, `mercury`, `csv`, `binary`, `vtu`; also
    /// `mercurydpm`, `gfb`, `vtk`).
    pub fn parse(name: &str) -> Result<Self, IoError> {
        match name.to_ascii_lowercase().as_str() {
            "lammps" => Ok(FrameFormat::Lammps),
            "liggghts" => Ok(FrameFormat::Liggghts),
            "mercury" | "mercurydpm" => Ok(FrameFormat::Mercury),
            "csv" => Ok(FrameFormat::Csv),
            "vtu" | "vtk" => Ok(FrameFormat::Vtu),
            "binary" | "gfb" => Ok(FrameFormat::Binary),
            _ => Err(IoError::Config {
                file: PathBuf::new(),
                key: "format".into(),
                message: format!("unknown frame format '{name}'; valid: lammps, liggghts, mercury, csv, binary, vtu"),
            }),
        }
    }

    /// The name used in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FrameFormat::Lammps => "lammps",
            FrameFormat::Liggghts => "liggghts",
            FrameFormat::Mercury => "mercury",
            FrameFormat::Csv => "csv",
            FrameFormat::Vtu => "vtu",
            FrameFormat::Binary => "binary",
        }
    }

    /// Whether frames can be read in this format.
    pub fn readable(self) -> bool {
        self != FrameFormat::Vtu
    }

    /// Whether frames can be written in this format.
    pub fn writable(self) -> bool {
        self != FrameFormat::Liggghts
    }
}

/// The format a path names: by extension (`.dump`, `.lammpstrj`: LAMMPS; `.data`, `.fstat`:
/// MercuryDPM; `.csv`; `.vtu`, `.pvd`; `.gfb`), or LAMMPS for a folder (existing, or written
/// with a trailing `/`). LIGGGHTS dumps look like LAMMPS dumps: name that format explicitly.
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

/// A stream of frames from any reader (ends after the first error).
pub type FrameIter = Box<dyn Iterator<Item = Result<Frame, IoError>> + Send>;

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

/// Which frames of a time range one reader reads when several share the range (docs/mpi.md):
/// frame j of the range, counted in order from 0, is reader `j % readers`'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RangeShare {
    /// This reader, 0 … readers − 1.
    pub reader: usize,
    /// The readers sharing the range (at least 1).
    pub readers: usize,
}

impl RangeShare {
    /// One reader reads every frame.
    pub const ALONE: RangeShare = RangeShare { reader: 0, readers: 1 };

    /// Whether frame `j` of the range is this reader's.
    pub fn takes(&self, j: usize) -> bool {
        j % self.readers.max(1) == self.reader
    }
}

/// The frames of a time range as one of the readers sharing it sees them: `Ok(Some(frame))`
/// for its own, `Ok(None)` for another reader's (passed over unparsed); it ends after the
/// first error.
pub type SharedFrameIter = Box<dyn Iterator<Item = Result<Option<Frame>, IoError>> + Send>;

/// The frames of the `[input]` table whose time lies in `lo..=hi`, read without parsing the
/// others, when the format allows it: the binary format (every frame's time from its header,
/// [`crate::binary::BinaryFrames::between`]) and LAMMPS dumps (one file per step: only the
/// files that can hold such a frame are opened, [`crate::lammps::by_time`]; otherwise the
/// frames before the range are passed over, headers read and rows unparsed, and the reading
/// ends at the first frame after it, [`crate::lammps::FrameStream::between`]). `None` when
/// the input must be read whole ([`open_frames`]). Defects in frames outside the range are
/// not seen.
pub fn open_frames_between(
    input: &InputConfig,
    base_dir: &Path,
    lo: f64,
    hi: f64,
) -> Result<Option<FrameIter>, IoError> {
    let shared = open_shared_frames_between(input, base_dir, lo, hi, RangeShare::ALONE)?;
    Ok(shared.map(|frames| Box::new(frames.filter_map(Result::transpose)) as FrameIter))
}

/// [`open_frames_between`] for one of the readers sharing the range: every reader sees every
/// frame of the range in order (the same frames, from their headers), and reads only its
/// own, those of `share`.
pub fn open_shared_frames_between(
    input: &InputConfig,
    base_dir: &Path,
    lo: f64,
    hi: f64,
    share: RangeShare,
) -> Result<Option<SharedFrameIter>, IoError> {
    input.validate(base_dir)?;
    match input.format {
        FrameFormat::Binary => {
            let frames = crate::binary::BinaryFrames::open(&base_dir.join(&input.particles))?;
            Ok(Some(Box::new(frames.between(lo, hi, share)?)))
        }
        FrameFormat::Lammps => {
            let builder = input.builder(base_dir)?;
            Ok(Some(match builder.files_between(lo, hi) {
                Some(range) if range.is_empty() => Box::new(std::iter::empty()),
                Some(range) => Box::new(builder.keep_files(range).open()?.between(lo, hi, share)),
                None => Box::new(builder.open()?.between(lo, hi, share)),
            }))
        }
        _ => Ok(None),
    }
}

/// Opens the frames that the `[input]` table describes; relative paths are relative to
/// `base_dir` (the config file's folder). The table is validated first; its errors name
/// `base_dir`: call [`InputConfig::validate`] with the config file's path beforehand for
/// messages that name the config file.
pub fn open_frames(input: &InputConfig, base_dir: &Path) -> Result<FrameIter, IoError> {
    input.validate(base_dir)?;
    let particles = base_dir.join(&input.particles);
    match input.format {
        FrameFormat::Lammps => Ok(Box::new(input.builder(base_dir)?.open()?)),
        FrameFormat::Liggghts => {
            let groups = |k: &Option<String>, key: &str| {
                LocalGroups::parse(k.as_deref().unwrap_or("")).map_err(|e| match e {
                    IoError::Config { message, .. } => IoError::Config {
                        file: base_dir.to_path_buf(),
                        key: format!("input.{key}"),
                        message,
                    },
                    e => e,
                })
            };
            let mut b = LiggghtsFrames::builder(&particles);
            if let Some(c) = &input.contacts {
                b = b.pairs(&base_dir.join(c), None, groups(&input.pair_keywords, "pair_keywords")?);
            }
            if let Some(w) = input.walls.first() {
                b = b.walls(&base_dir.join(w), None, groups(&input.wall_keywords, "wall_keywords")?);
            }
            if let Some(dt) = input.timestep {
                b = b.timestep(dt);
            }
            if let Some(rho) = input.density {
                b = b.density(rho);
            }
            Ok(Box::new(b.open()?))
        }
        FrameFormat::Mercury => {
            let s = stem(&particles, &[".data", ".fstat"]);
            let data = with_suffix(&s, ".data");
            let fstat = with_suffix(&s, ".fstat");
            let o = MercuryOptions {
                density: input.density,
                shape: input.shape,
                ..MercuryOptions::default()
            };
            let f = fstat.is_file().then_some(fstat.as_path());
            Ok(Box::new(MercuryFrameStream::open(&data, f, o)?))
        }
        FrameFormat::Csv => {
            let s = stem(&particles, &[".particles.csv"]);
            let is_set = particles.to_string_lossy().ends_with(".particles.csv");
            let c = with_suffix(&s, ".contacts.csv");
            let w = with_suffix(&s, ".walls.csv");
            let o = CsvOptions {
                timestep: input.timestep,
                density: input.density,
            };
            let contacts = (is_set && c.is_file()).then_some(c.as_path());
            let walls = (is_set && w.is_file()).then_some(w.as_path());
            Ok(Box::new(CsvFrames::open(&particles, contacts, walls, o)?))
        }
        FrameFormat::Binary => Ok(Box::new(crate::binary::BinaryFrames::open(&particles)?.into_iter())),
        FrameFormat::Vtu => Err(IoError::Config {
            file: base_dir.to_path_buf(),
            key: "input.format".into(),
            message: "vtu is an output format only".into(),
        }),
    }
}

/// How to read a frame set given by its path ([`open_path`], [`crate::convert::convert`]):
/// the `[input]` keys other than `format` and `particles`, as the command line gives them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// Time per step (LAMMPS dumps without `ITEM: TIME`; CSV without a `time` column).
    pub timestep: Option<f64>,
    /// Particle density (required for MercuryDPM; LAMMPS/CSV without a mass column).
    pub density: Option<f64>,
    /// MercuryDPM particles as discs instead of spheres.
    pub shape: crate::mercury::ParticleShape,
    /// LAMMPS pair-contact dump (LIGGGHTS: the `pair/gran/local` dump).
    pub contacts: Option<PathBuf>,
    /// LAMMPS wall dumps, one per wall (LIGGGHTS: the one `wall/gran/local` dump).
    pub walls: Vec<PathBuf>,
    /// Layout of the LAMMPS contact dump.
    pub contact_layout: crate::lammps::ContactLayout,
    /// Layout of the LAMMPS wall dumps.
    pub wall_layout: crate::lammps::WallLayout,
    /// LIGGGHTS: keywords of `compute pair/gran/local`.
    pub pair_keywords: Option<String>,
    /// LIGGGHTS: keywords of `compute wall/gran/local`.
    pub wall_keywords: Option<String>,
}

impl ReadOptions {
    /// The `[input]` table that reads `path` in `format` with these options.
    pub fn input_config(&self, path: &Path, format: FrameFormat) -> InputConfig {
        let text = |p: &PathBuf| p.to_string_lossy().into_owned();
        let mut input = InputConfig::new(format, path.to_string_lossy());
        input.timestep = self.timestep;
        input.density = self.density;
        input.shape = self.shape;
        input.contacts = self.contacts.as_ref().map(text);
        input.walls = self.walls.iter().map(text).collect();
        input.contact_layout = self.contact_layout;
        input.wall_layout = self.wall_layout;
        input.pair_keywords = self.pair_keywords.clone();
        input.wall_keywords = self.wall_keywords.clone();
        input
    }
}

/// Opens the frame set at `path` (a file, a glob, or a LAMMPS folder) in `format`: the
/// [`open_frames`] of [`ReadOptions::input_config`].
pub fn open_path(path: &Path, format: FrameFormat, opts: &ReadOptions) -> Result<FrameIter, IoError> {
    open_frames(&opts.input_config(path, format), Path::new(""))
}

/// How to write frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriteOptions {
    /// Write MercuryDPM `.data` in the 2-D format (x–y plane).
    pub mercury_2d: bool,
    /// Number of walls, for formats that lay out one file per wall before the first frame
    /// (the LAMMPS folder layout); other formats ignore it.
    pub walls: usize,
}

/// A writer of frames in one format: frames in time order, then [`FrameWriter::finish`],
/// which makes the output complete (until then it may be partial or temporary).
pub trait FrameWriter {
    /// Appends one frame.
    fn write_frame(&mut self, frame: &Frame) -> Result<(), IoError>;
    /// Completes the output.
    fn finish(self: Box<Self>) -> Result<(), IoError>;
}

/// The LAMMPS folder layout: one dump per step and table.
struct LammpsFolderWriter {
    dir: PathBuf,
    walls: usize,
    last_step: Option<i64>,
}

impl FrameWriter for LammpsFolderWriter {
    fn write_frame(&mut self, f: &Frame) -> Result<(), IoError> {
        if self.last_step == Some(f.step) {
            return Err(IoError::Config {
                file: self.dir.clone(),
                key: "step".into(),
                message: format!(
                    "two frames have step {}; the LAMMPS folder layout names files by step",
                    f.step
                ),
            });
        }
        self.last_step = Some(f.step);
        let sel = crate::lammps_writer::DumpSelection {
            contacts: true,
            walls: self.walls > 0,
        };
        crate::lammps_writer::write_frame(&self.dir, f, self.walls, None, sel).map(drop)
    }

    fn finish(self: Box<Self>) -> Result<(), IoError> {
        Ok(())
    }
}

/// The writers whose own `write_frame` / `finish` already have the trait's meaning.
macro_rules! frame_writer_by_inherent_methods {
    ($($t:ty),*) => {$(
        impl FrameWriter for $t {
            fn write_frame(&mut self, frame: &Frame) -> Result<(), IoError> {
                <$t>::write_frame(self, frame)
            }
            fn finish(self: Box<Self>) -> Result<(), IoError> {
                <$t>::finish(*self).map(drop)
            }
        }
    )*};
}

frame_writer_by_inherent_methods!(
    MercuryWriter,
    CsvFrameWriter,
    FrameVtkSeries,
    crate::binary::BinaryFrameWriter
);

/// Creates a writer of the frame set at `path` in `format`.
pub fn create_writer(path: &Path, format: FrameFormat, opts: &WriteOptions) -> Result<Box<dyn FrameWriter>, IoError> {
    Ok(match format {
        FrameFormat::Lammps => {
            std::fs::create_dir_all(path).map_err(|e| IoError::io(path, None, e))?;
            Box::new(LammpsFolderWriter {
                dir: path.to_path_buf(),
                walls: opts.walls,
                last_step: None,
            })
        }
        FrameFormat::Mercury => {
            let s = stem(path, &[".data", ".fstat"]);
            let dim = if opts.mercury_2d {
                DataDimension::Two
            } else {
                DataDimension::Three
            };
            let w = MercuryWriter::create(&with_suffix(&s, ".data"), Some(&with_suffix(&s, ".fstat")), dim)?;
            Box::new(w)
        }
        FrameFormat::Csv => {
            let s = stem(path, &[".particles.csv", ".csv"]);
            let w = CsvFrameWriter::create(
                &with_suffix(&s, ".particles.csv"),
                Some(&with_suffix(&s, ".contacts.csv")),
                Some(&with_suffix(&s, ".walls.csv")),
            )?;
            Box::new(w)
        }
        FrameFormat::Vtu => {
            let s = stem(path, &[".vtu", ".pvd"]);
            let dir = match s.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let name = s
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "frames".into());
            std::fs::create_dir_all(&dir).map_err(|e| IoError::io(&dir, None, e))?;
            Box::new(FrameVtkSeries::new(&dir, &name, true))
        }
        FrameFormat::Binary => Box::new(crate::binary::BinaryFrameWriter::create(path)?),
        FrameFormat::Liggghts => {
            return Err(IoError::Config {
                file: path.to_path_buf(),
                key: "to".into(),
                message: "LIGGGHTS is an input format only (write lammps for the same dumps)".into(),
            })
        }
    })
}

/// The files of the output frame set at `path` in `format` (for messages).
pub fn describe_output(path: &Path, format: FrameFormat) -> String {
    match format {
        FrameFormat::Lammps | FrameFormat::Liggghts => {
            format!("{}/particles.<step>.dump (+ contacts, walls)", path.display())
        }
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
