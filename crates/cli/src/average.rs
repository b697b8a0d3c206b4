//! `grainfield average CONFIG.toml [--out DIR]`: stream frames (any input format of the
//! formats registry) through the averager and write the field files `[output] formats` names
//! (`fields.csv` by default, VTK, MercuryCG `.stat`).

use crate::output_folder;
use crate::progress::{self, Stage};
use anyhow::{Context, Result};
use grainfield_cg::averager::Progress;
use grainfield_cg::Averager;
use grainfield_cg::FieldTableExt;
use grainfield_config::average::{LoadedConfig, OutputUnits};
use grainfield_formats::field_output::write_field_outputs;
use std::path::Path;
use std::time::Instant;

pub fn run(config_path: &Path, out: Option<&Path>, threads: Option<usize>, overwrite: bool) -> Result<()> {
    let started = Instant::now();
    let (cfg, averager) = load(config_path, threads, Some((out, overwrite)))?;
    let stage = Stage::start("open frames");
    let frames = grainfield_formats::open_frames(&cfg.config.input, &cfg.base_dir)?;
    drop(stage);

    let times = cfg.times();
    let n_probes = averager.probes().len();
    let total = (times.len() * n_probes) as u64;
    tracing::info!(
        "averaging {} at {} over {}",
        progress::count(n_probes, "probe", "probes"),
        progress::count(times.len(), "time", "times"),
        cfg.config.input.particles
    );
    let stage = Stage::start("averaging (the run: reading frames, both passes)");
    let bar = progress::bar(total);
    let current = std::sync::atomic::AtomicUsize::new(0);
    let progress = |p: Progress| match p {
        Progress::Time { index, total, frames } => {
            current.store(index, std::sync::atomic::Ordering::Relaxed);
            bar.set_message(format!("time {}/{total}, {frames} fr", index + 1));
        }
        Progress::Probes { done, .. } => {
            let base = current.load(std::sync::atomic::Ordering::Relaxed) * n_probes;
            bar.set_position((base + done) as u64);
        }
    };
    let table = averager
        .run(frames, times, &progress)
        .map_err(|e| anyhow::anyhow!("{e}"));
    progress::finish(&bar);
    let table = table?;
    drop(stage);
    write(&cfg, &averager, table, out, started)
}

/// The config and the averager it describes, with the worker threads set up; with `claim`
/// (`--out` and `--overwrite`), the output folder is claimed first (README "Output folders").
pub(crate) fn load(
    config_path: &Path,
    threads: Option<usize>,
    claim: Option<(Option<&Path>, bool)>,
) -> Result<(LoadedConfig, Averager)> {
    let stage = Stage::start("config load");
    let cfg = LoadedConfig::load(config_path)?;
    if let Some((out, overwrite)) = claim {
        // Claimed before any work: an unusable or occupied folder is found at once.
        output_folder::claim(
            &cfg.output_dir(out),
            "average",
            output_folder::AVERAGE_FILES,
            Some(config_path),
            output_folder::Reuse::from_flag(overwrite),
        )?;
    }
    let threads = threads.or(cfg.config.averaging.threads);
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
            .context("setting up worker threads")?;
    }
    let mut options = cfg.averager_options()?;
    if threads == Some(1) {
        options.parallel = false;
    }
    let averager = Averager::new(cfg.space_kernel()?, cfg.time_kernel()?, cfg.probe_set()?, options)
        .with_context(|| format!("{}: building the averager", config_path.display()))?;
    drop(stage);
    Ok((cfg, averager))
}

/// The averaged table's balance summary, unit conversion and field files, as the config asks.
pub(crate) fn write(
    cfg: &LoadedConfig,
    averager: &Averager,
    table: grainfield_cg::FieldTable,
    out: Option<&Path>,
    started: Instant,
) -> Result<()> {
    let mut table = table;
    let balance = cfg
        .config
        .output
        .balance
        .then(|| grainfield_cg::balance::balance_summary(&table, averager));

    // The averaging is unit-agnostic (fields come out in the input's units); convert here.
    let stage = Stage::start("unit conversion");
    if let Some((scales, to_si)) = cfg.unit_conversion() {
        table.convert_units(&scales, to_si);
    }
    if cfg.config.output.compression_positive {
        table.add_compression_positive(averager.probes().components());
    }
    drop(stage);

    let out_dir = cfg.output_dir(out);
    let mut comments = header_comments(cfg, averager);
    if let Some(lines) = &balance {
        comments.extend(lines.iter().map(|l| format!("balance: {l}")));
        if !progress::quiet() {
            for l in lines {
                println!("{l}");
            }
        }
    }
    let layout = cfg.field_layout(averager.space_kernel())?;
    // One call per format, so that each writer is timed on its own.
    let mut files = Vec::new();
    for format in &cfg.config.output.formats {
        let _stage = Stage::start(format!("writing {}", format.name()));
        files.extend(write_field_outputs(
            &out_dir,
            std::slice::from_ref(format),
            &table,
            &comments,
            &layout,
            cfg.config.output.precision,
        )?);
    }
    tracing::info!(
        target: progress::SUMMARY,
        "wrote {} x {} to {} in {} in {:.2} s",
        progress::count(table.rows.len(), "row", "rows"),
        progress::count(table.columns.len(), "column", "columns"),
        progress::count(files.len(), "file", "files"),
        out_dir.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn header_comments(cfg: &LoadedConfig, averager: &Averager) -> Vec<String> {
    let space = averager.space_kernel();
    let time = averager.time_kernel();
    let units = match cfg.config.output.units {
        OutputUnits::Reduced => "reduced (d = m = g = 1 as in the input)".to_string(),
        OutputUnits::Si => match cfg.config.units.scales() {
            Some(s) => format!(
                "SI (kg, m, s); d = {} m, m = {:e} kg, g = {} m/s^2",
                s.length, s.mass, s.gravity
            ),
            None => "SI".into(),
        },
        OutputUnits::Paper => {
            "paper's non-dimensional: rho/(pi rho_p/6), u/sqrt(g d), T/(pi rho_p d g/6), M/(pi rho_p d^2 g/6)".into()
        }
    };
    let mut c = vec![
        format!("grainfield {} average {}", env!("CARGO_PKG_VERSION"), cfg.path.display()),
        format!("kernel space: {} (per-component std {:.8})", space.describe(), space.std_dev()),
        format!("kernel time: {} (std {:.8})", time.describe(), time.std_dev()),
        format!(
            "probes: {} ({} probes, {} samples), components {:?}",
            probe_description(&cfg.config.probes),
            averager.probes().len(),
            averager.probes().sample_count(),
            averager.probes().components()
        ),
        format!("fluctuation: {:?}", averager.options().fluctuation),
        format!(
            "boundary: treatment {:?}, mirror images {:?} ({:?} velocity; {}), {} walls",
            averager.options().boundary.treatment,
            averager.options().boundary.mirror,
            averager.options().boundary.image_velocity,
            match averager.options().boundary.images {
                grainfield_cg::boundary::ImageScope::Densities => "densities only, stresses use the plain kernel",
                grainfield_cg::boundary::ImageScope::All => "images for every field",
            },
            averager.options().boundary.walls.len()
        ),
        format!("units: {units}"),
        "stress convention: T_ab is the Cauchy stress, tension positive; a = plane normal (branch direction), b = force direction; traction t_b = n_a T_ab".into(),
    ];
    if cfg.config.output.compression_positive {
        c.push("S_ab = -T_ba: compression positive (geomechanics / MercuryDPM convention)".into());
    }
    c.push("couple stress M_ab likewise: a = plane normal, b = torque direction".into());
    c.push("ratios by rho (u, iota, omega, K, Kf, E, U, eta) are nan where rho = 0".into());
    c
}

fn probe_description(p: &grainfield_config::average::ProbeConfig) -> String {
    use grainfield_config::average::ProbeConfig;
    match p {
        ProbeConfig::Grid { min, max, n, .. } => {
            format!("grid min {min:?} max {max:?} n {n:?} (n = 1: averaged over the extent)")
        }
        ProbeConfig::Points { points, .. } => format!("{} points", points.len()),
        ProbeConfig::Cylindrical {
            origin,
            axis,
            mode,
            n_theta,
            ..
        } => {
            format!("cylindrical about {axis:?} through {origin:?}, mode {mode:?}, n_theta {n_theta}")
        }
    }
}
