//! `grainfield init average|simulate [--preset NAME] [-o FILE] [--force]`: writes a commented
//! config that runs as written. The presets are the `.toml` files beside this module.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};

/// Arguments of `grainfield init`.
#[derive(clap::Args, Debug)]
pub struct InitArgs {
    /// Which config.
    #[arg(value_enum)]
    pub kind: Kind,
    /// The preset (average: lammps, binary, cylindrical-hopper; simulate: small-hopper,
    /// settled-bed). Default: lammps, small-hopper.
    #[arg(long)]
    pub preset: Option<String>,
    /// Where to write it (default `average.toml` or `simulate.toml`; `-` for stdout).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// The configs `init` writes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A `grainfield average` config.
    Average,
    /// A `grainfield simulate` config.
    Simulate,
}

/// The presets of each kind, the first the default: (kind, name, text).
pub const PRESETS: &[(Kind, &str, &str)] = &[
    (Kind::Average, "lammps", include_str!("average-lammps.toml")),
    (Kind::Average, "binary", include_str!("average-binary.toml")),
    (
        Kind::Average,
        "cylindrical-hopper",
        include_str!("average-cylindrical-hopper.toml"),
    ),
    (
        Kind::Simulate,
        "small-hopper",
        include_str!("simulate-small-hopper.toml"),
    ),
    (Kind::Simulate, "settled-bed", include_str!("simulate-settled-bed.toml")),
];

/// Writes the preset.
pub fn run(args: &InitArgs) -> Result<()> {
    let mut of_kind = PRESETS.iter().filter(|p| p.0 == args.kind);
    let names: Vec<&str> = of_kind.clone().map(|p| p.1).collect();
    let preset = match &args.preset {
        None => of_kind.next(),
        Some(name) => of_kind.find(|p| p.1 == name),
    };
    let Some((_, name, text)) = preset else {
        bail!(
            "--preset: unknown preset '{}'; valid: {}",
            args.preset.as_deref().unwrap_or_default(),
            names.join(", ")
        );
    };
    let path = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(match args.kind {
            Kind::Average => "average.toml",
            Kind::Simulate => "simulate.toml",
        })
    });
    if path.as_os_str() == "-" {
        print!("{text}");
        return Ok(());
    }
    if path.exists() && !args.force {
        bail!("{}: exists; pass --force to overwrite it", path.display());
    }
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    let run = match args.kind {
        Kind::Average => "average",
        Kind::Simulate => "simulate",
    };
    tracing::info!(
        target: crate::progress::SUMMARY,
        "wrote the {name} preset to {}; run it with: grainfield {run} {}",
        path.display(),
        path.display()
    );
    Ok(())
}
