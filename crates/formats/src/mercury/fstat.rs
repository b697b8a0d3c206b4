//! MercuryDPM `.fstat` files (contact forces), one snapshot at a time.
//!
//! Each snapshot starts with three header lines (`DPMBase::writeFstatHeader`):
//!
//! ```text
//! # <time> <marker>                               (marker 1: column 4-6 is the contact point)
//! # <xmin> <ymin> <zmin> <xmax> <ymax> <zmax>
//! # <rmin> <rmax> <moments...>
//! ```
//!
//! followed by one row per contact and side (`BaseInteraction::writeToFStat`):
//!
//! ```text
//! time i j cx cy cz delta deltat fn ft nx ny nz tx ty tz
//! ```
//!
//! `i` is the particle's 0-based index in the `.data` snapshot; `j ≥ 0` another particle, `j < 0`
//! wall −j−1. `fn` is the normal force magnitude (force·normal), `ft` the magnitude of the
//! tangential force, `n` and `t` unit vectors. For a particle pair both sides are written:
//! the row of i has `n` pointing from j to i, and the force on i is `fn n + ft t`; the row of j
//! repeats `fn`, `ft` with `n`, `t` negated. For a wall contact the row has `n` pointing from the
//! particle **into** the wall, and the force on the particle is `−(fn n + ft t)` (MercuryDPM
//! flips the wall normal on output; its source calls this "an old bug").
//!
//! Header lines 2 and 3 are checked to start with `#` but not interpreted (line 3 may hold `nan`
//! when there are no particles). The per-row `time` column is not interpreted either (the
//! snapshot's time is that of header line 1; MercuryDPM's own `readNextFStatFile` does the same).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use grainfield_core::Vec3;

use super::text::{parse_f64, parse_i64, parse_u64, shorten, split_exact, LineSource};
use crate::error::IoError;

/// Column names of an `.fstat` contact row.
pub const COLUMNS: [&str; 16] = [
    "time", "i", "j", "cx", "cy", "cz", "delta", "deltat", "fn", "ft", "nx", "ny", "nz", "tx", "ty", "tz",
];

/// The header of one snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct FstatHeader {
    /// Time of the snapshot (header line 1).
    pub time: f64,
    /// The second value of header line 1 (1 in current MercuryDPM: column 4-6 is the contact
    /// point), when present.
    pub marker: Option<f64>,
    /// Line of header line 1.
    pub line: usize,
}

/// One contact row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FstatRow {
    /// Line of the row.
    pub line: usize,
    /// Particle index i (0-based row in the `.data` snapshot).
    pub i: u64,
    /// Partner: particle index (≥ 0) or −(wall + 1) (< 0).
    pub j: i64,
    /// Contact point (columns 4-6).
    pub point: Vec3,
    /// Overlap δ.
    pub delta: f64,
    /// Tangential spring length.
    pub delta_t: f64,
    /// Normal force magnitude.
    pub f_n: f64,
    /// Tangential force magnitude.
    pub f_t: f64,
    /// Unit normal (pairs: from j to i; walls: from the particle into the wall).
    pub normal: Vec3,
    /// Unit tangential direction (or zero).
    pub tangential: Vec3,
}

impl FstatRow {
    /// f_n n + f_t t: the force on i for a pair row, minus the force on the particle for a wall
    /// row.
    pub fn signed_force(&self) -> Vec3 {
        self.f_n * self.normal + self.f_t * self.tangential
    }
}

/// One snapshot: header and rows.
#[derive(Clone, Debug, PartialEq)]
pub struct FstatSnapshot {
    /// The header.
    pub header: FstatHeader,
    /// The contact rows in file order.
    pub rows: Vec<FstatRow>,
}

/// Streams the snapshots of a `.fstat` file.
pub struct FstatReader<R> {
    src: LineSource<R>,
    snapshots: usize,
}

impl FstatReader<BufReader<File>> {
    /// Opens `path`.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let file = File::open(path).map_err(|e| IoError::io(path, None, e))?;
        Ok(FstatReader::new(path, BufReader::with_capacity(1 << 16, file)))
    }
}

impl<R: BufRead> FstatReader<R> {
    /// A reader of `input`; `path` is the name used in error messages.
    pub fn new(path: &Path, input: R) -> Self {
        FstatReader {
            src: LineSource::new(path, input),
            snapshots: 0,
        }
    }

    /// The file name used in error messages.
    pub fn path(&self) -> &Path {
        self.src.path()
    }

    /// The next snapshot; `Ok(None)` at the end. A file without any snapshot is
    /// [`IoError::EmptyFile`].
    pub fn next_snapshot(&mut self) -> Result<Option<FstatSnapshot>, IoError> {
        let Some(first) = self.src.next_nonblank()? else {
            if self.snapshots == 0 {
                return Err(IoError::EmptyFile {
                    file: self.src.path().to_path_buf(),
                });
            }
            return Ok(None);
        };
        let first = first.to_string();
        let header = self.parse_header_line1(&first)?;
        for k in 2..=3 {
            match self.src.next_line()? {
                Some(l) if l.trim_start().starts_with('#') => {}
                Some(l) => {
                    let found = shorten(l.trim());
                    return Err(self.src.malformed(format!(
                        "expected header line {k} of the snapshot at time {} (a line starting with '#'), found '{found}'",
                        header.time
                    )));
                }
                None => {
                    return Err(IoError::TruncatedFrame {
                        file: self.src.path().to_path_buf(),
                        line: self.src.line(),
                        step: None,
                        expected: format!(
                            "3 header lines for the snapshot at time {}, found {}",
                            header.time,
                            k - 1
                        ),
                    })
                }
            }
        }
        let mut rows = Vec::new();
        while let Some(l) = self.src.next_line()? {
            if l.trim().is_empty() {
                continue;
            }
            if l.trim_start().starts_with('#') {
                self.src.unread();
                break;
            }
            let l = l.to_string();
            rows.push(self.parse_row(&l, &header)?);
        }
        self.snapshots += 1;
        Ok(Some(FstatSnapshot { header, rows }))
    }

    fn parse_header_line1(&self, line: &str) -> Result<FstatHeader, IoError> {
        let file = self.src.path();
        let ln = self.src.line();
        let Some(rest) = line.trim_start().strip_prefix('#') else {
            return Err(self.src.malformed(format!(
                "expected a snapshot header '# <time> <marker>', found '{}'",
                shorten(line.trim())
            )));
        };
        let toks: Vec<&str> = rest.split_ascii_whitespace().collect();
        if toks.is_empty() || toks.len() > 2 {
            return Err(self.src.malformed(format!(
                "expected a snapshot header '# <time> <marker>' (1 or 2 values), found {} values",
                toks.len()
            )));
        }
        let time = parse_f64(toks[0], file, ln, "time (header)")?;
        let marker = match toks.get(1) {
            Some(t) => Some(parse_f64(t, file, ln, "marker (header)")?),
            None => None,
        };
        Ok(FstatHeader { time, marker, line: ln })
    }

    fn parse_row(&self, line: &str, header: &FstatHeader) -> Result<FstatRow, IoError> {
        let file = self.src.path();
        let ln = self.src.line();
        let t = split_exact::<16>(line, file, ln, header.line)?;
        let _time = parse_f64(t[0], file, ln, COLUMNS[0])?;
        let i = parse_u64(t[1], file, ln, COLUMNS[1])?;
        let j = parse_i64(t[2], file, ln, COLUMNS[2])?;
        let mut v = [0.0; 16];
        for k in 3..16 {
            v[k] = parse_f64(t[k], file, ln, COLUMNS[k])?;
        }
        let normal = Vec3::new(v[10], v[11], v[12]);
        let len = normal.length();
        if !(len > 0.5 && len < 1.5) {
            return Err(IoError::Malformed {
                file: file.to_path_buf(),
                line: ln,
                message: format!("columns 'nx ny nz': expected a unit normal, found length {len}"),
            });
        }
        Ok(FstatRow {
            line: ln,
            i,
            j,
            point: Vec3::new(v[3], v[4], v[5]),
            delta: v[6],
            delta_t: v[7],
            f_n: v[8],
            f_t: v[9],
            normal,
            tangential: Vec3::new(v[13], v[14], v[15]),
        })
    }
}
