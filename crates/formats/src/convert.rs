//! Frame conversion between any readable and any writable format of the
//! [`crate::registry`]. A *frame set* is the group of files that together hold the frames of
//! one run:
//!
//! | format | given as | files |
//! |---|---|---|
//! | `lammps` | a particle dump `*.dump`/`*.lammpstrj` (companions by option), or a folder | folder layout of [`crate::lammps_writer`]: `particles.<step>.dump`, `contacts.<step>.dump`, `wall<k>.<step>.dump` |
//! | `liggghts` (input) | a particle dump (pair and wall `dump local` files by option) | see [`crate::liggghts`] |
//! | `mercury` | `S.data` or `S.fstat` | `S.data` and, when it exists (input) or always (output), `S.fstat` |
//! | `csv` | `S.particles.csv` (or any `*.csv`) | `S.particles.csv`, `S.contacts.csv`, `S.walls.csv` (the latter two when they exist, on input) |
//! | `binary` | `S.gfb` | `S.gfb` (one file, every frame and every optional array, bit for bit) |
//! | `vtu` (output) | `S.vtu` or `S.pvd` | `S.particles.000000.vtu`, `S.contacts.000000.vtu`, …, `S.particles.pvd`, `S.contacts.pvd` |
//!
//! What survives a conversion is what both formats can hold: MercuryDPM files have no ids
//! (particles become 0, 1, … in frame order), no masses (recomputed from the density), no
//! torques. Nothing missing is invented: an optional quantity the input lacks (pair or wall
//! torques, powers, heat flows, contact points) is left out of the output, so the converted
//! data is refused wherever the original was; where a format cannot say "unknown" (wall
//! contact points in CSV and MercuryDPM, inertias other than 2/5 m R² in LAMMPS dumps) the
//! conversion refuses with a message naming the row.
//! Round trips LAMMPS ↔ CSV keep every number bit for bit; through MercuryDPM the forces are
//! rebuilt from fn n + ft t (to ~1e-15 relative).

use std::path::Path;

use crate::error::IoError;
use crate::registry::{create_writer, describe_output, open_frames, FrameFormat, ReadOptions, WriteOptions};

/// What [`convert`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertSummary {
    /// Frames converted.
    pub frames: usize,
    /// The output, described.
    pub output: String,
}

/// Converts every frame of the frame set `input` (in `from`, read with `read`) into `output`
/// (in `to`).
pub fn convert(
    input: &Path,
    from: FrameFormat,
    output: &Path,
    to: FrameFormat,
    read: &ReadOptions,
    write: &WriteOptions,
) -> Result<ConvertSummary, IoError> {
    let (input, base_dir) = (read.input_config(input, from), Path::new(""));
    let mut write = write.clone();
    if to == FrameFormat::Lammps {
        // The folder layout names one file per wall before the first frame: one pass to count
        // the walls.
        for f in open_frames(&input, base_dir)? {
            if let Some(m) = f?.walls.wall.iter().max() {
                write.walls = write.walls.max(*m as usize + 1);
            }
        }
    }
    let mut writer = create_writer(output, to, &write)?;
    let mut frames = 0;
    for f in open_frames(&input, base_dir)? {
        writer.write_frame(&f?)?;
        frames += 1;
    }
    writer.finish()?;
    Ok(ConvertSummary {
        frames,
        output: describe_output(output, to),
    })
}
