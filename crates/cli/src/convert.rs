//! `grainfield convert IN OUT [--from FMT] [--to FMT]`: convert DEM frames between the formats
//! of `grainfield_formats::registry` (LAMMPS, LIGGGHTS (input), MercuryDPM, CSV, binary `.gfb`,
//! VTU (output)). The formats come from the file names unless given; the flags fill the same
//! `[input]` table that `grainfield average` reads.

use std::path::PathBuf;

use anyhow::{bail, Result};
use grainfield_formats::convert::convert;
use grainfield_formats::lammps::{ContactLayout, WallLayout};
use grainfield_formats::mercury::ParticleShape;
use grainfield_formats::{detect_format, FrameFormat, ReadOptions, WriteOptions};

/// Arguments of `grainfield convert`.
#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// Input: a LAMMPS (or LIGGGHTS) particle dump or dump folder, `RUN.data` (MercuryDPM, with
    /// `RUN.fstat` when present), `RUN.particles.csv` (with `RUN.contacts.csv`,
    /// `RUN.walls.csv`), `RUN.gfb` (binary frames).
    pub input: PathBuf,
    /// Output: a folder (LAMMPS), `RUN.data` (writes `.data` + `.fstat`), `RUN.csv` (writes
    /// `RUN.{particles,contacts,walls}.csv`), `RUN.gfb` (binary frames), `RUN.vtu` (VTU series
    /// + `.pvd`).
    pub output: PathBuf,
    /// Input format: lammps, liggghts, mercury, csv, binary (`.gfb`); default: from the input
    /// name.
    #[arg(long)]
    pub from: Option<String>,
    /// Output format: lammps, mercury, csv, binary (`.gfb`), vtu (liggghts is input only);
    /// default: from the output name.
    #[arg(long)]
    pub to: Option<String>,
    /// Time per step, for inputs without times (LAMMPS dumps without ITEM: TIME, CSV without
    /// a time column).
    #[arg(long)]
    pub timestep: Option<f64>,
    /// Particle density (required for MercuryDPM input; for LAMMPS/CSV without masses).
    /// Reduced units: 6/pi = 1.9098593.
    #[arg(long)]
    pub density: Option<f64>,
    /// MercuryDPM input particles are discs (m = rho pi R^2), not spheres.
    #[arg(long)]
    pub disc: bool,
    /// LAMMPS pair-contact dump (with a single particle dump as input); for LIGGGHTS the
    /// `compute pair/gran/local` dump.
    #[arg(long)]
    pub contacts: Option<PathBuf>,
    /// LAMMPS wall dump, one per wall, in wall order (repeatable); for LIGGGHTS the one
    /// `compute wall/gran/local` dump.
    #[arg(long = "wall")]
    pub walls: Vec<PathBuf>,
    /// LIGGGHTS: the keywords of `compute pair/gran/local` (default "pos vel id force torque").
    #[arg(long)]
    pub pair_keywords: Option<String>,
    /// LIGGGHTS: the keywords of `compute wall/gran/local`.
    #[arg(long)]
    pub wall_keywords: Option<String>,
    /// Layout of the LAMMPS contact dump: vector or lammps-pair-local.
    #[arg(long, default_value = "vector")]
    pub contact_layout: String,
    /// Layout of the LAMMPS wall dumps: vector or lammps-wall-gran.
    #[arg(long, default_value = "vector")]
    pub wall_layout: String,
    /// Write the MercuryDPM 2-D `.data` format (x-y plane).
    #[arg(long)]
    pub mercury_2d: bool,
    /// Replace an earlier conversion or run in the output folder (LAMMPS output: only the
    /// dumps grainfield wrote are removed).
    #[arg(long)]
    pub overwrite: bool,
}

/// Runs the conversion.
pub fn run(args: &ConvertArgs) -> Result<()> {
    let from = match &args.from {
        Some(f) => parse_format("--from", f)?,
        None => detect_format(&args.input)?,
    };
    let to = match &args.to {
        Some(f) => parse_format("--to", f)?,
        None => detect_format(&args.output)?,
    };
    let contact_layout = match args.contact_layout.as_str() {
        "vector" => ContactLayout::Vector,
        "lammps-pair-local" => ContactLayout::LammpsPairLocal,
        other => bail!("--contact-layout: unknown layout '{other}'; valid: vector, lammps-pair-local"),
    };
    let wall_layout = match args.wall_layout.as_str() {
        "vector" => WallLayout::Vector,
        "lammps-wall-gran" => WallLayout::LammpsWallGran,
        other => bail!("--wall-layout: unknown layout '{other}'; valid: vector, lammps-wall-gran"),
    };
    let read = ReadOptions {
        timestep: args.timestep,
        density: args.density,
        shape: if args.disc {
            ParticleShape::Disc
        } else {
            ParticleShape::Sphere
        },
        contacts: args.contacts.clone(),
        walls: args.walls.clone(),
        contact_layout,
        wall_layout,
        pair_keywords: args.pair_keywords.clone(),
        wall_keywords: args.wall_keywords.clone(),
    };
    if to == FrameFormat::Lammps {
        // A dump folder: one run per folder (crate::output_folder).
        crate::output_folder::claim(
            &args.output,
            "convert",
            crate::output_folder::CONVERT_LAMMPS_FILES,
            None,
            crate::output_folder::Reuse::from_flag(args.overwrite),
        )?;
    }
    let write = WriteOptions {
        mercury_2d: args.mercury_2d,
        walls: 0,
    };
    let s = convert(&args.input, from, &args.output, to, &read, &write).map_err(name_the_flag)?;
    tracing::info!(
        target: crate::progress::SUMMARY,
        "converted {} from {} ({}) to {} ({})",
        crate::progress::count(s.frames, "frame", "frames"),
        args.input.display(),
        from.name(),
        s.output,
        to.name()
    );
    Ok(())
}

/// A config error without a file (the readers' option checks) names the flag that set the
/// option instead of an empty path (which printed as "error: : key: ...").
fn name_the_flag(e: grainfield_formats::IoError) -> anyhow::Error {
    match e {
        grainfield_formats::IoError::Config { file, key, message } if file.as_os_str().is_empty() => {
            let flag = match key.as_str() {
                "timestep" => "--timestep",
                "density" => "--density",
                "particles" => "input",
                "liggghts.pair/gran/local" => "--pair-keywords",
                "liggghts.wall/gran/local" => "--wall-keywords",
                "liggghts.groups" => "--pair-keywords / --wall-keywords",
                other => other,
            };
            anyhow::anyhow!("{flag}: {message}")
        }
        other => other.into(),
    }
}

/// `FrameFormat::parse` with the flag named instead of the (empty) file of its config error.
fn parse_format(flag: &str, name: &str) -> Result<FrameFormat> {
    FrameFormat::parse(name).map_err(|e| match e {
        grainfield_formats::IoError::Config { message, .. } => anyhow::anyhow!("{flag}: {message}"),
        other => other.into(),
    })
}
