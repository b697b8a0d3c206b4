//! `grainfield simulate CONFIG.toml [--out DIR] [--threads N]`: insert the particles, run the
//! DEM to the end time and write, every output interval, the discharge curve and (inside the
//! output windows) LAMMPS-style dumps that `grainfield average` reads with its default columns.
//!
//! Output folder: `discharge.csv` (t, particles left, removed), `particles.<step>.dump`,
//! `contacts.<step>.dump`, `wall<k>.<step>.dump`, `average-input.toml` (the `[input]` table
//! that reads them), with `output.formats` containing `"binary"` also `frames.gfb` (every
//! frame in one binary file, `grainfield_io::binary`) and, with `time.checkpoint_interval`, `checkpoint.bin`.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use grainfield_dem::prelude::*;
use grainfield_io::binary::BinaryFrameWriter;
use grainfield_io::dem_config::{LoadedSimulateConfig, OutputFormat};
use grainfield_io::lammps_writer::{input_globs, write_frame, DumpSelection};
use indicatif::{ProgressBar, ProgressStyle};

pub fn run(config: &Path, out: Option<&Path>, threads: Option<usize>) -> Result<()> {
    let started = Instant::now();
    let cfg = LoadedSimulateConfig::load(config)?;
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
    let insertion = cfg.insertion();
    let specs = insertion
        .generate(&[])
        .with_context(|| format!("{}: inserting {} particles", config.display(), insertion.count))?;
    let mut sim = Simulation::new(specs, walls, cfg.contact_model(), cfg.params(parallel), cfg.sink())
        .with_context(|| format!("{}: setting up the simulation", config.display()))?;
    let time = &cfg.config.time;
    for w in sim.timestep_warnings(time.impact_speed.unwrap_or(1.0)) {
        tracing::warn!("{w}");
    }
    tracing::info!(
        "{} particles, {} walls, dt = {}, to t = {} on {} thread(s)",
        sim.particle_count(),
        n_walls,
        time.dt,
        time.end,
        rayon::current_num_threads()
    );

    let out_dir = cfg.output_dir(out);
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let lammps = cfg.config.output.formats.contains(&OutputFormat::Lammps);
    let mut binary = if cfg.config.output.formats.contains(&OutputFormat::Binary) {
        Some(BinaryFrameWriter::create(&out_dir.join("frames.gfb"))?)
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
    let mut discharge = std::io::BufWriter::new(
        std::fs::File::create(&discharge_path).with_context(|| format!("creating {}", discharge_path.display()))?,
    );
    writeln!(
        discharge,
        "# grainfield simulate {}: particles left in the domain (reduced units, t in sqrt(d/g))",
        config.display()
    )?;
    writeln!(discharge, "t,particles,removed")?;

    let dt = time.dt;
    let steps_per_output = (time.output_interval / dt).round().max(1.0) as u64;
    let total_steps = (time.end / dt).round() as u64;
    let checkpoint_steps = time.checkpoint_interval.map(|c| (c / dt).round().max(1.0) as u64);
    let bar = ProgressBar::new(total_steps);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {msg} (eta {eta})")
            .expect("valid template"),
    );
    let log_every = (total_steps / steps_per_output / 50).max(1);
    let mut outputs = 0u64;
    let mut frames_written = 0u64;
    let mut last = (Instant::now(), sim.counters().particle_steps);
    loop {
        let step = sim.step_count();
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
        if outputs.is_multiple_of(log_every) {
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
        bar.set_message(format!(
            "t = {t:.2}/{}, {} particles, {} contacts, {:.2}M particle-steps/s",
            time.end,
            sim.particle_count(),
            sim.counters().pair_contacts + sim.counters().wall_contacts,
            rate / 1e6
        ));
        outputs += 1;
        if step >= total_steps {
            break;
        }
        let next = (step + steps_per_output).min(total_steps);
        while sim.step_count() + 1 < next {
            sim.step();
            if let Some(c) = checkpoint_steps {
                if sim.step_count() % c == 0 {
                    let path = out_dir.join("checkpoint.bin");
                    sim.save_checkpoint(&path)
                        .with_context(|| format!("writing {}", path.display()))?;
                }
            }
        }
        let t_next = sim.params().start_time + next as f64 * dt;
        if (lammps || binary.is_some()) && cfg.frames_wanted(t_next) {
            sim.step_recorded();
        } else {
            sim.step();
        }
    }
    bar.finish_and_clear();
    if let Some(b) = binary {
        b.finish()?;
    }
    tracing::info!("{}", sim.counters());
    tracing::info!(
        "done in {:.1} s: t = {}, {} particles left, {} removed, {frames_written} frames written to {}",
        started.elapsed().as_secs_f64(),
        sim.time(),
        sim.particle_count(),
        sim.removed_count(),
        out_dir.display()
    );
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
    grainfield_io::csv::write_atomically(&path, |f| f.write_all(text.as_bytes()))?;
    Ok(())
}
