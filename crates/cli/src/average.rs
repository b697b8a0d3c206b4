//! `grainfield average CONFIG.toml [--out DIR]`: stream frames through the averager and
//! write `fields.csv`.

use anyhow::{Context, Result};
use grainfield_cg::averager::Progress;
use grainfield_cg::Averager;
use grainfield_io::config::{InputUnits, LoadedConfig, OutputUnits};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::time::Instant;

pub fn run(config_path: &Path, out: Option<&Path>, threads: Option<usize>) -> Result<()> {
    let started = Instant::now();
    let cfg = LoadedConfig::load(config_path)?;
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
    let frames = grainfield_io::lammps::open_frames(&cfg.config.input, &cfg.base_dir)?;

    let times = cfg.times();
    let n_probes = averager.probes().len();
    let total = (times.len() * n_probes) as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} probe-times {msg} (eta {eta})",
        )
        .expect("valid template"),
    );
    let current = std::sync::atomic::AtomicUsize::new(0);
    let progress = |p: Progress| match p {
        Progress::Time { index, total, frames } => {
            current.store(index, std::sync::atomic::Ordering::Relaxed);
            bar.set_message(format!("time {}/{total}, {frames} frames in window", index + 1));
        }
        Progress::Probes { done, .. } => {
            let base = current.load(std::sync::atomic::Ordering::Relaxed) * n_probes;
            bar.set_position((base + done) as u64);
        }
    };
    let mut table = averager
        .run(frames, times, &progress)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    bar.finish_and_clear();
    let balance = cfg.config.output.balance.then(|| balance_summary(&table, &averager));

    // Units: the averaging is unit-agnostic (fields come out in the input's units); convert here.
    let units = &cfg.config.units;
    let scales = units.scales();
    let to_si = match (units.input, cfg.config.output.units) {
        (InputUnits::Reduced, OutputUnits::Si) => Some(true),
        (InputUnits::Si, OutputUnits::Reduced | OutputUnits::Paper) => Some(false),
        _ => None,
    };
    if let (Some(to_si), Some(s)) = (to_si, scales) {
        let f = |d| if to_si { s.si_factor(d) } else { 1.0 / s.si_factor(d) };
        table.scale_units(
            |field| f(field.dimension()),
            f(grainfield_core::units::Dimension::TIME),
            f(grainfield_core::units::Dimension::LENGTH),
        );
    }
    if cfg.config.output.compression_positive {
        table.add_compression_positive(averager.probes().components());
    }

    let out_dir = cfg.output_dir(out);
    let path = out_dir.join("fields.csv");
    let mut comments = header_comments(&cfg, &averager);
    if let Some(lines) = &balance {
        comments.extend(lines.iter().map(|l| format!("balance: {l}")));
        for l in lines {
            println!("{l}");
        }
    }
    grainfield_io::csv::write_fields_csv(&path, &table, &comments)?;
    tracing::info!(
        "wrote {} rows x {} columns to {} in {:.2} s",
        table.rows.len(),
        table.columns.len(),
        path.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Maximum and RMS of the momentum residual relative to |ρg|, and of the mass residual relative
/// to ρ (per reduced time unit), in the bulk and within one kernel radius of a configured wall.
fn balance_summary(table: &grainfield_cg::FieldTable, averager: &Averager) -> Vec<String> {
    let col = |name: &str| table.column(name);
    let (Some(rho), Some(mass), Some(mx)) = (
        col("rho"),
        col("res_mass"),
        table
            .fields
            .iter()
            .find(|f| f.0 == grainfield_cg::Field::ResMom)
            .map(|f| f.1),
    ) else {
        return vec!["balance residuals need the field rho in output.fields".into()];
    };
    let g = averager.options().gravity.length();
    let c = averager.space_kernel().support_radius();
    let probes = averager.probes();
    let n = probes.len().max(1);
    // [bulk, near wall] × (sum of squares, max, count) for momentum and mass.
    let mut stats = [[(0.0f64, 0.0f64, 0usize); 2]; 2];
    for (r, row) in table.rows.iter().enumerate() {
        let p = probes.samples(r % n)[0].point;
        let near = usize::from(averager.options().boundary.wall_distance(p) < c);
        if row[rho].is_nan() || row[rho] <= 0.0 {
            continue;
        }
        let mom = (row[mx].powi(2) + row[mx + 1].powi(2) + row[mx + 2].powi(2)).sqrt() / (row[rho] * g);
        let ms = row[mass].abs() / row[rho];
        for (k, v) in [mom, ms].into_iter().enumerate() {
            let s = &mut stats[k][near];
            s.0 += v * v;
            s.1 = s.1.max(v);
            s.2 += 1;
        }
    }
    let mut out = Vec::new();
    for (k, what) in ["momentum residual / |rho g|", "mass residual / rho"]
        .iter()
        .enumerate()
    {
        for (w, region) in ["bulk", "within one kernel radius of a wall"].iter().enumerate() {
            let (ss, max, count) = stats[k][w];
            if count > 0 {
                out.push(format!(
                    "{what}, {region} ({count} probe-times): max {max:.3e}, rms {:.3e}",
                    (ss / count as f64).sqrt()
                ));
            }
        }
    }
    if matches!(averager.time_kernel(), grainfield_cg::TimeKernel::None) {
        out.push("time kernel 'none': the d/dt terms are omitted (static balance)".into());
    }
    out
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
            "boundary: treatment {:?}, mirror images {:?} ({:?} velocity; densities only, stresses use the plain kernel), {} walls",
            averager.options().boundary.treatment,
            averager.options().boundary.mirror,
            averager.options().boundary.image_velocity,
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

fn probe_description(p: &grainfield_io::config::ProbeConfig) -> String {
    use grainfield_io::config::ProbeConfig;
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
