//! The real LAMMPS output in `examples/lammps-small-hopper`, loaded the same way by every test
//! that uses it.
#![allow(dead_code)]

use grainfield_core::Frame;
use grainfield_formats::lammps::{ColumnMap, ContactLayout, FrameStream, WallLayout};
use std::path::{Path, PathBuf};

/// The folder of the reference files; fails with a clear message when it is missing.
pub fn ref_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/lammps-small-hopper");
    assert!(
        dir.join("particles.dump").is_file(),
        "reference LAMMPS output not found at {} (the repository's examples/lammps-small-hopper)",
        dir.display()
    );
    dir
}

/// All frames of the reference run: particles from `particle_file`, pair contacts in the
/// `lammps-pair-local` layout, the side and bottom walls in the `lammps-wall-gran` layout.
pub fn reference_frames(particle_file: &str) -> Vec<Frame> {
    let d = ref_dir();
    FrameStream::builder(vec![d.join(particle_file)])
        .contacts(
            vec![d.join("contacts.dump")],
            ColumnMap::contacts(ContactLayout::LammpsPairLocal),
        )
        .wall(
            vec![d.join("wall_side.dump")],
            ColumnMap::walls(WallLayout::LammpsWallGran),
        )
        .wall(
            vec![d.join("wall_bottom.dump")],
            ColumnMap::walls(WallLayout::LammpsWallGran).with_fix("bot"),
        )
        .timestep(0.001)
        .open()
        .expect("open reference dumps")
        .collect::<Result<Vec<_>, _>>()
        .expect("read reference dumps")
}
