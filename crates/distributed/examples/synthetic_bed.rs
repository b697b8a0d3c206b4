//! Writes a synthetic periodic lattice bed (`grainfield_testkit::bed`) as a binary `.gfb`
//! frame file, for the MPI scaling and memory measurements of docs/benchmarks.md:
//!
//! ```text
//! cargo run --release -p grainfield-distributed --example synthetic_bed -- 100 1 bed.gfb
//! ```
//! writes one frame of 100³ = 10⁶ particles (arguments: sites per axis, frames, output).

use grainfield_formats::registry::{create_writer, FrameFormat, WriteOptions};
use grainfield_testkit::bed::{BedSpec, BedWalls};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [n, frames, out] = args.as_slice() else {
        return Err("usage: synthetic_bed SITES_PER_AXIS FRAMES OUT.gfb".into());
    };
    let (n, frames): (usize, usize) = (n.parse()?, frames.parse()?);
    let bed = BedSpec {
        sites: [n; 3],
        periodic: [true; 3],
        walls: BedWalls::None,
        seed: 1,
    };
    let mut w = create_writer(&PathBuf::from(out), FrameFormat::Binary, &WriteOptions::default())?;
    for k in 0..frames {
        w.write_frame(&bed.frame(k as i64, 0.1 * k as f64))?;
    }
    w.finish()?;
    Ok(())
}
