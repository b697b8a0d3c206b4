//! `grainfield simulate CONFIG.toml [--out DIR] [--threads N] [--restart CHECKPOINT]`: insert
//! the particles, run the DEM to the end time and write, every output interval, the discharge
//! curve and (inside the output windows) LAMMPS-style dumps that `grainfield average` reads
//! with its default columns.
//!
//! Output folder: `discharge.csv` (t, particles left, removed), `particles.<step>.dump`,
//! `contacts.<step>.dump`, `wall<k>.<step>.dump`, `average-input.toml` (the `[input]` table
//! that reads them), `average.toml` (a complete averaging config for the frames: see
//! [`write_average_config`]), with `output.formats` containing `"binary"` also `frames.gfb` (every
//! frame in one binary file, `grainfield_formats::binary`; lossless unless `output.precision =
//! "single"`) and, with `time.checkpoint_interval`, `checkpoint.bin`.
//!
//! Output times are the multiples of the output interval (and the end time); a checkpoint is
//! written at every multiple of the checkpoint interval, after the outputs of that step, so it
//! always stands for "everything up to and including its time is in the output folder". The
//! checkpoint carries the config's physics fingerprint
//! ([`LoadedSimulateConfig::physics_fingerprint`]: particles, insertion, contact, walls,
//! gravity, `time.dt`, skin, sink, the `[domain]` periodic box; not the end time, outputs,
//! checkpoint interval or threads).
//!
//! `--restart PATH` continues the run from the checkpoint at PATH (refused, naming the file,
//! when it was written for another physics fingerprint); the later frames are bit for bit
//! those of the uninterrupted run. What happens to each output file, for a checkpoint at
//! step s (time t_s):
//!
//! - `discharge.csv`: the rows up to t_s are kept (the file is rewritten atomically without
//!   any later rows an interrupted run left), the following rows are appended; a missing file
//!   is started afresh (its earlier rows are then lost, with a warning);
//! - `particles.<step>.dump`, `contacts.<step>.dump`, `wall<k>.<step>.dump`: files of steps
//!   up to s are left alone; those of later steps are written (overwriting, with the same
//!   content, any an interrupted run left);
//! - `frames.gfb`: the frames of steps up to s are copied from the existing `frames.gfb` (or,
//!   when an interrupted run left none, from its newest `.frames.gfb.*.tmp`) into the new
//!   file, later ones dropped, and the run's frames appended; the stale temporary file is
//!   removed when the new file is finished;
//! - `average-input.toml`, `average.toml`: rewritten (same content); `checkpoint.bin`: overwritten at the
//!   next checkpoint time, as in any run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use grainfield_config::simulate::{LoadedSimulateConfig, OutputFormat};
use grainfield_dem::prelude::*;
use grainfield_formats::binary::{BinaryFrameWriter, BinaryFrames};
use grainfield_formats::lammps_writer::{input_globs, write_frame, DumpSelection};

use crate::output_folder;
use crate::progress;

/// The command line's choices for one run.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions<'a> {
    /// `--threads`.
    pub threads: Option<usize>,
    /// `--restart`: continue from this checkpoint (in its own folder).
    pub restart: Option<&'a Path>,
    /// `--overwrite`: replace an earlier run in the output folder.
    pub overwrite: bool,
    /// `--force`: run more than [`grainfield_config::simulate::MAX_STEPS`] steps.
    pub force: bool,
}

/// A fresh run of `config` or, with `options.restart`, its continuation from that checkpoint.
pub fn run_from(config: &Path, out: Option<&Path>, options: RunOptions) -> Result<()> {
    let RunOptions {
        threads,
        restart,
        overwrite,
        force,
    } = options;
    let started = Instant::now();
    let cfg = LoadedSimulateConfig::load(config)?;
    let total_steps = cfg.checked_step_count(force)?;
    // Claimed before any work: an unusable or occupied folder is found at once.
    let out_dir = cfg.output_dir(out);
    let reuse = if restart.is_some() {
        output_folder::Reuse::Continue
    } else {
        output_folder::Reuse::from_flag(overwrite)
    };
    output_folder::claim(&out_dir, "simulate", output_folder::SIMULATE_FILES, Some(config), reuse)?;
    let threads = threads.or(cfg.config.threads);
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
            .context("setting up worker threads")?;
    }
    let parallel = rayon::current_num_threads() > 1;
    let walls = cfg.walls()?;
    let n_walls = walls.len();
    let fingerprint = cfg.physics_fingerprint()?;
    let mut sim = match restart {
        None => {
            let specs = cfg.initial_particles()?;
            let mut sim = Simulation::new(specs, walls, cfg.contact_model(), cfg.params(parallel), cfg.sink())
                .with_context(|| format!("{}: setting up the simulation", config.display()))?;
            sim.set_checkpoint_tag(fingerprint);
            sim
        }
        Some(path) => {
            let sim = Simulation::load_checkpoint(path, walls, cfg.contact_model(), cfg.params(parallel), cfg.sink())
                .with_context(|| format!("restarting from {} with {}", path.display(), config.display()))?;
            if sim.checkpoint_tag() != fingerprint {
                anyhow::bail!(
                    "{}: this checkpoint does not belong to {}: it was written for physics fingerprint {:016x}, the config has {:016x} (particles, insertion, contact, walls, gravity, time.dt, neighbor, sink and domain must be those of the run that wrote it; checkpoints of grainfield builds before the SHA-256 fingerprint are refused too)",
                    path.display(),
                    config.display(),
                    sim.checkpoint_tag(),
                    fingerprint
                );
            }
            sim
        }
    };
    let time = &cfg.config.time;
    for w in sim.timestep_warnings(time.impact_speed.unwrap_or(1.0)) {
        tracing::warn!("{w}");
    }
    let dt = time.dt;
    let steps_per_output = (time.output_interval / dt).round().max(1.0) as u64;
    let checkpoint_steps = time.checkpoint_interval.map(|c| (c / dt).round().max(1.0) as u64);
    let first_step = sim.step_count();
    if let Some(path) = restart {
        tracing::info!(
            "restarting from {} at t = {} (step {first_step}): {} particles, {} removed",
            path.display(),
            sim.time(),
            sim.particle_count(),
            sim.removed_count()
        );
    }
    tracing::info!(
        "{} particles, {} walls, dt = {}, to t = {} on {} thread(s)",
        sim.particle_count(),
        n_walls,
        time.dt,
        time.end,
        rayon::current_num_threads()
    );

    let lammps = cfg.config.output.formats.contains(&OutputFormat::Lammps);
    let binary_path = out_dir.join("frames.gfb");
    let mut stale_binary = None;
    let mut binary = if cfg.config.output.formats.contains(&OutputFormat::Binary) {
        let mut w = BinaryFrameWriter::create_with(&binary_path, cfg.config.output.binary_options())?;
        if restart.is_some() {
            stale_binary = carry_binary_frames(&binary_path, &mut w, first_step)?;
        }
        Some(w)
    } else {
        None
    };
    let what = DumpSelection {
        contacts: cfg.config.output.contacts,
        walls: cfg.config.output.walls,
    };
    if lammps {
        write_input_snippet(&out_dir, &sim, what)?;
    }
    let discharge_path = out_dir.join("discharge.csv");
    let mut discharge = if restart.is_some() && discharge_path.exists() {
        keep_discharge_rows(&discharge_path, sim.time() + 0.5 * dt)?;
        std::io::BufWriter::new(
            std::fs::OpenOptions::new()
                .append(true)
                .open(&discharge_path)
                .with_context(|| format!("opening {}", discharge_path.display()))?,
        )
    } else {
        if restart.is_some() {
            tracing::warn!(
                "{} is missing: starting it afresh at t = {} (the earlier rows are lost)",
                discharge_path.display(),
                sim.time()
            );
        }
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(&discharge_path).with_context(|| format!("creating {}", discharge_path.display()))?,
        );
        writeln!(
            f,
            "# grainfield simulate {}: particles left in the domain (reduced units, t in sqrt(d/g))",
            config.display()
        )?;
        writeln!(f, "t,particles,removed")?;
        f
    };

    let bar = progress::bar(total_steps);
    let log_every = (total_steps / steps_per_output / 50).max(1);
    let mut frames_written = 0u64;
    let mut last = (Instant::now(), sim.counters().particle_steps);
    let mut step = first_step;
    // A fresh run writes the outputs of step 0; a restart has them up to its checkpoint.
    let mut output_due = restart.is_none();
    if first_step >= total_steps && restart.is_some() {
        tracing::info!(
            "the checkpoint is at t = {}, not before time.end = {}: nothing to do",
            sim.time(),
            time.end
        );
    }
    loop {
        if output_due {
            let t = sim.time();
            writeln!(discharge, "{t},{},{}", sim.particle_count(), sim.removed_count())?;
            discharge.flush()?;
            if (lammps || binary.is_some()) && cfg.frames_wanted(t) {
                let mut frame = sim.frame();
                if lammps {
                    write_frame(&out_dir, &frame, n_walls, None, what)?;
                }
                if let Some(b) = binary.as_mut() {
                    if !what.contacts {
                        frame.pairs = Default::default();
                    }
                    if !what.walls {
                        frame.walls = Default::default();
                    }
                    b.write_frame(&frame)?;
                }
                frames_written += 1;
            }
            let e = sim.energies();
            if !e.total().is_finite() {
                anyhow::bail!(
                    "the simulation became unstable at t = {t} (non-finite energy): reduce time.dt ({dt}) or check the walls and the insertion region"
                );
            }
            if (step / steps_per_output).is_multiple_of(log_every) {
                tracing::info!(
                    "t = {t:.3}: {} particles, {} removed, {} contacts; energy: kinetic {:.6e}, rotational {:.6e}, elastic {:.6e}",
                    sim.particle_count(),
                    sim.removed_count(),
                    sim.counters().pair_contacts + sim.counters().wall_contacts,
                    e.translational,
                    e.rotational,
                    e.elastic
                );
            }
            let now = Instant::now();
            let done = sim.counters().particle_steps;
            let rate = (done - last.1) as f64 / now.duration_since(last.0).as_secs_f64().max(1e-9);
            last = (now, done);
            bar.set_position(step);
            // Short, to keep the bar within 80 columns; the -v log lines have the rest.
            bar.set_message(format!("t {t:.2}, {:.2}M p-steps/s", rate / 1e6));
        }
        if step > first_step && checkpoint_steps.is_some_and(|c| step.is_multiple_of(c)) {
            let path = out_dir.join("checkpoint.bin");
            sim.save_checkpoint(&path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if step >= total_steps {
            break;
        }
        // Advance to the next output or checkpoint step, whichever comes first.
        let next_output = ((step / steps_per_output + 1) * steps_per_output).min(total_steps);
        let next = checkpoint_steps.map_or(next_output, |c| next_output.min((step / c + 1) * c));
        while sim.step_count() + 1 < next {
            sim.step();
        }
        output_due = next == next_output;
        let t_next = sim.params().start_time + next as f64 * dt;
        if output_due && (lammps || binary.is_some()) && cfg.frames_wanted(t_next) {
            sim.step_recorded();
        } else {
            sim.step();
        }
        step = next;
    }
    progress::finish(&bar);
    if let Some(b) = binary {
        b.finish()?;
        if let Some(stale) = stale_binary {
            std::fs::remove_file(&stale).with_context(|| format!("removing {}", stale.display()))?;
        }
    }
    if lammps || cfg.config.output.formats.contains(&OutputFormat::Binary) {
        let times: Vec<f64> = (0..=total_steps / steps_per_output)
            .map(|k| k * steps_per_output)
            .chain((!total_steps.is_multiple_of(steps_per_output)).then_some(total_steps))
            .map(|step| sim.params().start_time + step as f64 * dt)
            .filter(|&t| cfg.frames_wanted(t))
            .collect();
        write_average_config(&cfg, &out_dir, &sim, what, &times)?;
    }
    tracing::info!("{}", sim.counters());
    tracing::info!(
        target: progress::SUMMARY,
        "done in {:.1} s: t = {}, {} left, {} removed, {} written to {}",
        started.elapsed().as_secs_f64(),
        sim.time(),
        progress::count(sim.particle_count(), "particle", "particles"),
        sim.removed_count(),
        progress::count(frames_written as usize, "frame", "frames"),
        out_dir.display()
    );
    Ok(())
}

/// Copies into `w` the frames of steps up to `last_step` from the existing `frames.gfb` at
/// `path`, or, when there is none, from the newest temporary `.frames.gfb.*.tmp` an
/// interrupted run left beside it (returned, to be removed once the new file is finished).
fn carry_binary_frames(path: &Path, w: &mut BinaryFrameWriter, last_step: u64) -> Result<Option<PathBuf>> {
    let (source, stale) = if path.exists() {
        (path.to_path_buf(), None)
    } else {
        let dir = path.parent().unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut temps: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(dir)
            .with_context(|| format!("listing {}", dir.display()))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| {
                p.file_name().is_some_and(|n| {
                    let n = n.to_string_lossy();
                    n.starts_with(&prefix) && n.ends_with(".tmp")
                }) && p.as_path() != w.temp_path()
            })
            .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
            .collect();
        temps.sort();
        match temps.pop() {
            Some((_, p)) => (p.clone(), Some(p)),
            None => {
                tracing::warn!(
                    "{} is missing: it will hold only the frames after the checkpoint",
                    path.display()
                );
                return Ok(None);
            }
        }
    };
    let mut frames = BinaryFrames::open(&source)?;
    let mut kept = 0usize;
    for k in 0..frames.len() {
        let frame = frames.frame(k)?;
        if frame.step < 0 || frame.step as u64 > last_step {
            break;
        }
        w.write_frame(&frame)?;
        kept += 1;
    }
    tracing::info!(
        "{}: kept {kept} frames up to step {last_step} from {}",
        path.display(),
        source.display()
    );
    Ok(stale)
}

/// Rewrites `discharge.csv` (atomically) without the rows after time `t_max` (comments and
/// the header are kept).
fn keep_discharge_rows(path: &Path, t_max: f64) -> Result<()> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut kept = String::with_capacity(text.len());
    for line in text.lines() {
        let t = line.split(',').next().and_then(|v| v.parse::<f64>().ok());
        if t.is_some_and(|t| t > t_max) {
            break;
        }
        kept += line;
        kept.push('\n');
    }
    grainfield_formats::atomic::write_atomically(path, |f| f.write_all(kept.as_bytes()))?;
    Ok(())
}

/// `average-input.toml`: the `[input]` table of an averaging config that reads the dumps.
fn write_input_snippet(out_dir: &Path, sim: &Simulation, what: DumpSelection) -> Result<()> {
    let (p, c, w) = input_globs(".", sim.walls().len());
    let mut text = String::from(
        "# The [input] table that reads these dumps (paths relative to this folder).\n[input]\nformat = \"lammps\"\n",
    );
    text += &format!("particles = \"{p}\"\n");
    if what.contacts {
        text += &format!("contacts = \"{c}\"\n");
    }
    if what.walls && !w.is_empty() {
        text += "walls = [\n";
        for (k, g) in w.iter().enumerate() {
            let name = sim.walls()[k].name.clone().unwrap_or_else(|| format!("wall {k}"));
            text += &format!("    \"{g}\",  # {name}\n");
        }
        text += "]\n";
    }
    let path = out_dir.join("average-input.toml");
    grainfield_formats::atomic::write_atomically(&path, |f| f.write_all(text.as_bytes()))?;
    Ok(())
}

/// `average.toml`: a complete averaging config for the frames of this run that `grainfield
/// average OUT/average.toml` runs as is: `[input]` reading the dumps (or `frames.gfb` when
/// only binary frames are written), the simulation's `[[walls]]` copied as they are (the
/// averaging ignores their switching times), a Gaussian kernel of w = d_max / 2, no time
/// averaging, a grid of cells about d_max wide over the insertion region grown by d_max / 2
/// (the periodic box along periodic axes), and the frames' times. It depends on the config
/// alone, so a restarted run writes the same file.
fn write_average_config(
    cfg: &LoadedSimulateConfig,
    out_dir: &Path,
    sim: &Simulation,
    what: DumpSelection,
    times: &[f64],
) -> Result<()> {
    use grainfield_config::simulate::DiameterConfig;
    let d = match cfg.config.particles.diameter {
        DiameterConfig::Fixed(d) => d,
        DiameterConfig::Range { max, .. } => max,
    };
    let mut text = format!(
        "# grainfield average config for the frames of `grainfield simulate {}` in this folder\n\
         # (written by the run; paths are relative to this file). Edit the probes, times and\n\
         # fields as needed; keys: README section \"Keys\", crates/config/src/average.rs.\n\
         # Run:  grainfield average {}\n\
         version = 1\n\n[input]\n",
        cfg.path.display(),
        out_dir.join("average.toml").display()
    );
    if cfg.config.output.formats.contains(&OutputFormat::Lammps) {
        // Globs relative to this folder, without input_globs's leading "./".
        let (p, c, w) = input_globs(".", sim.walls().len());
        let bare = |g: &str| g.trim_start_matches("./").to_string();
        let (p, c, w) = (bare(&p), bare(&c), w.iter().map(|g| bare(g)).collect::<Vec<_>>());
        text += &format!("format = \"lammps\"\nparticles = \"{p}\"\n");
        if what.contacts {
            text += &format!("contacts = \"{c}\"\n");
        }
        if what.walls && !w.is_empty() {
            text += "walls = [";
            text += &w.iter().map(|g| format!("\"{g}\"")).collect::<Vec<_>>().join(", ");
            text += "]  # one per [[walls]] table, in order\n";
        }
    } else {
        text += "format = \"binary\"\nparticles = \"frames.gfb\"  # holds every table\n";
    }
    text += &format!(
        "\n[kernel]\nspace = {{ type = \"gaussian\", w = {:?} }}  # w = d_max / 2, cut at 3w\n\
         time = {{ type = \"none\" }}  # each output time is one frame; or {{ type = \"uniform\", half_width = H }}\n",
        0.5 * d
    );
    use grainfield_config::simulate::RegionConfig;
    let (mut lo, mut hi) = match cfg.config.insertion.as_ref().map(|i| &i.region) {
        Some(RegionConfig::Box { lo, hi }) => (*lo, *hi),
        Some(RegionConfig::Cylinder { center, radius, z }) => (
            [center[0] - radius, center[1] - radius, z[0]],
            [center[0] + radius, center[1] + radius, z[1]],
        ),
        // A run started from an existing bed: the extent of its particles at the end.
        None => sim
            .particles()
            .position
            .iter()
            .fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(lo, hi), p| {
                let p = p.to_array();
                (
                    [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                    [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                )
            }),
    };
    let mut periodic = [false; 3];
    if let Some(b) = cfg.periodic_box() {
        for a in 0..3 {
            if b.periodic[a] {
                periodic[a] = true;
                lo[a] = b.lo[a];
                hi[a] = b.hi[a];
            }
        }
    }
    let mut n = [1usize; 3];
    for a in 0..3 {
        if !periodic[a] {
            lo[a] -= 0.5 * d;
            hi[a] += 0.5 * d;
        }
        n[a] = (((hi[a] - lo[a]) / d).round() as usize).clamp(1, 60);
    }
    let times: Vec<String> = times.iter().map(|t| format!("{t:?}")).collect();
    text += &format!(
        "\n[probes]\ntype = \"grid\"  # cells of about d_max over the insertion region\n\
         min = [{:?}, {:?}, {:?}]\nmax = [{:?}, {:?}, {:?}]\nn = [{}, {}, {}]\ntimes = [{}]  # the frames' times\n",
        lo[0],
        lo[1],
        lo[2],
        hi[0],
        hi[1],
        hi[2],
        n[0],
        n[1],
        n[2],
        times.join(", ")
    );
    text += &format!(
        "\n[boundary]\ntreatment = \"{}\"  # zhu-yu: boundary rays at the walls; weinhart | none\n",
        if what.walls { "zhu-yu" } else { "none" }
    );
    // The vessel exactly as the simulation config gives it.
    let raw: toml::Table = std::fs::read_to_string(&cfg.path)
        .with_context(|| format!("reading {}", cfg.path.display()))?
        .parse()
        .with_context(|| format!("parsing {}", cfg.path.display()))?;
    if let Some(walls) = raw.get("walls") {
        let mut t = toml::Table::new();
        t.insert("walls".into(), walls.clone());
        text += "\n# The vessel of the simulation (active_from / active_until are ignored here).\n";
        text += &toml::to_string(&t).context("writing the [[walls]] tables")?;
    }
    let fields = if what.contacts {
        r#"["rho", "phi", "u", "T", "T_kin", "T_c"]"#
    } else {
        r#"["rho", "phi", "u", "T_kin"]"#
    };
    text += &format!(
        "\n[output]\ndir = \"fields\"  # relative to this file\nfields = {fields}\nunits = \"reduced\"\nformats = [\"csv\"]  # csv | vtk | mercury-stat\n"
    );
    let path = out_dir.join("average.toml");
    grainfield_formats::csv::write_atomically(&path, |f| f.write_all(text.as_bytes()))?;
    Ok(())
}
