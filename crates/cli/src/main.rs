//! `grainfield`: from DEM grains to continuum fields.
//!
//! The binary is thin: it parses the command line, sets up logging and threads, and calls the
//! library crates. Each subcommand lives in its own module.

mod average;
mod convert;
mod reproduce;
mod simulate;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// grainfield: Zhu–Yu (2002) averaging of DEM data into continuum fields.
#[derive(Parser, Debug)]
#[command(name = "grainfield", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// More log output (-v info, -vv debug); RUST_LOG overrides it.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce a paper end to end: simulation, averaging, figures and a report.
    Reproduce {
        /// Which paper.
        #[arg(value_enum)]
        paper: Paper,
        /// A scaled hopper that finishes in a few minutes instead of the paper's case.
        #[arg(long)]
        quick: bool,
        /// Output folder (default: `reproduce-zhu-yu-2002-full` or `-quick` in the current folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Average DEM frames into continuum fields as a config file describes.
    Average {
        /// The TOML config (`version = 1`).
        config: PathBuf,
        /// Output folder (default: `output.dir` of the config, relative to the config file).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: `averaging.threads` of the config, else all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a DEM simulation (particles, walls, contact model) as a config file describes.
    Simulate {
        /// The TOML config (`version = 1`).
        config: PathBuf,
        /// Output folder (default: `output.dir` of the config, relative to the config file).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: `threads` of the config, else all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Continue from this checkpoint (a `checkpoint.bin` written by a run of the same
        /// config; the end time, outputs and threads may differ). Outputs up to the
        /// checkpoint time are kept, later ones appended (see the README).
        #[arg(long, value_name = "CHECKPOINT")]
        restart: Option<PathBuf>,
    },
    /// Convert DEM frames between LAMMPS, MercuryDPM, CSV and VTU (formats from the names or flags).
    Convert(convert::ConvertArgs),
}

/// Papers `grainfield reproduce` knows.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Paper {
    /// Zhu & Yu, Averaging method of granular materials, Phys. Rev. E 66, 021302 (2002), §III.
    #[value(name = "zhu-yu-2002")]
    ZhuYu2002,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let default_level = match cli.verbose {
        0 => "warn,grainfield=info",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level));
    use std::io::IsTerminal;
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .init();
    let result = match cli.command {
        Command::Reproduce {
            paper: Paper::ZhuYu2002,
            quick,
            out,
            threads,
        } => reproduce::run(quick, out.as_deref(), threads),
        Command::Average { config, out, threads } => average::run(&config, out.as_deref(), threads),
        Command::Simulate {
            config,
            out,
            threads,
            restart,
        } => simulate::run_from(&config, out.as_deref(), threads, restart.as_deref()),
        Command::Convert(args) => convert::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
