//! Every reader's frames pass [`grainfield_core::Frame::validate`] before they are returned;
//! this turns its [`FrameDefect`] into an [`IoError::InvalidFrame`] that names the file, the
//! line where the reader knows it, and the particle or contact by id.

use std::path::{Path, PathBuf};

use grainfield_core::frame::{DefectSite, FrameDefect};
use grainfield_core::Frame;

use crate::error::IoError;

/// Where a row of the frame was read: the file, and its line when the format has lines.
pub(crate) type RowOrigin = (PathBuf, Option<usize>);

/// Checks `frame`, read from `file` (its `frame_no`-th frame when the format counts them);
/// `origin` gives the file and line of a row where the reader knows them (`None`: `file`,
/// no line).
pub(crate) fn check_frame(
    frame: &Frame,
    file: &Path,
    frame_no: Option<usize>,
    origin: impl Fn(DefectSite) -> Option<RowOrigin>,
) -> Result<(), IoError> {
    let Err(d) = frame.validate() else { return Ok(()) };
    Err(defect_error(frame, file, frame_no, d, origin))
}

/// The checked `frame`, for readers that return frames by value.
pub(crate) fn checked(frame: Frame, file: &Path, frame_no: Option<usize>) -> Result<Frame, IoError> {
    check_frame(&frame, file, frame_no, |_| None)?;
    Ok(frame)
}

fn defect_error(
    frame: &Frame,
    file: &Path,
    frame_no: Option<usize>,
    d: FrameDefect,
    origin: impl Fn(DefectSite) -> Option<RowOrigin>,
) -> IoError {
    let (file, line) = origin(d.site).unwrap_or_else(|| (file.to_path_buf(), None));
    let mut message = d.message;
    if let Some(first) = d.first {
        match origin(first) {
            Some((f, Some(l))) if f == file => message.push_str(&format!(" (first on line {l})")),
            Some((f, Some(l))) => message.push_str(&format!(" (first at {}:{l})", f.display())),
            _ => message.push_str(&format!(" (first at {})", row(frame, first, false))),
        }
    }
    IoError::InvalidFrame {
        what: row(frame, d.site, line.is_some()),
        file,
        line,
        frame: frame_no,
        step: frame.step,
        message,
    }
}

/// `particle row 3 (id 7)`, or `particle id 7` when a line already says where.
fn row(frame: &Frame, site: DefectSite, have_line: bool) -> String {
    let p = &frame.particles;
    let id = |k: u32| p.id.get(k as usize).map_or_else(|| "?".into(), |id| id.to_string());
    let at = |table: &str, k: usize, ids: String| {
        if have_line {
            format!("{table} {ids}")
        } else {
            format!("{table} row {} ({ids})", k + 1)
        }
    };
    match site {
        DefectSite::Frame => "frame".into(),
        DefectSite::Box => "box".into(),
        DefectSite::Particle(k) => at("particle", k, format!("id {}", id(k as u32))),
        DefectSite::Pair(k) => {
            let c = &frame.pairs;
            let ids = format!("ids {} and {}", id(c.i[k]), id(c.j[k]));
            at("contact", k, ids)
        }
        DefectSite::Wall(k) => at(
            "wall contact",
            k,
            format!("particle id {}", id(frame.walls.particle[k])),
        ),
    }
}

/// For writers whose format has no way to say "unknown" for a wall contact point or normal
/// (CSV, MercuryDPM `.fstat`): `Err` at the first wall contact without them, rather than
/// writing NaN that no reader accepts back.
pub(crate) fn require_wall_points(frame: &Frame, file: &Path, format: &str) -> Result<(), IoError> {
    let unknown = |v: grainfield_core::Vec3| v.x.is_nan() && v.y.is_nan() && v.z.is_nan();
    let w = &frame.walls;
    match (0..w.len()).find(|&k| unknown(w.point[k]) || unknown(w.normal[k])) {
        None => Ok(()),
        Some(k) => Err(IoError::Config {
            file: file.to_path_buf(),
            key: "walls".into(),
            message: format!(
                "step {}: wall contact row {} (particle id {}) has no contact point or normal (the input did not give them); {format} files cannot mark them unknown: convert to lammps or binary, or give the walls to `average`",
                frame.step,
                k + 1,
                frame.particles.id.get(w.particle[k] as usize).copied().unwrap_or_default()
            ),
        }),
    }
}
