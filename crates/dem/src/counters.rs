//! Stage timers and counters of the time step (what [`crate::pipeline::Simulation::step`]
//! spends where).

use std::time::Duration;

/// Cumulative timings and counts since the simulation was created. A simulation restored
/// from a checkpoint carries the checkpoint's counts on but starts its timings at zero, so
/// rates divide this run's counts (total − `*_at_start`) by this run's time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepCounters {
    /// Steps taken (including those before a restart).
    pub steps: u64,
    /// Particle-steps (Σ over steps of the particles integrated; including those before a
    /// restart).
    pub particle_steps: u64,
    /// `steps` when this run started (the checkpoint's count after a restart, else 0).
    pub steps_at_start: u64,
    /// `particle_steps` when this run started.
    pub particle_steps_at_start: u64,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Pair contacts in the last force evaluation.
    pub pair_contacts: usize,
    /// Wall contacts in the last force evaluation.
    pub wall_contacts: usize,
    /// Time in the integrator (both half kicks and the drift).
    pub integrate: Duration,
    /// Time in the sink and wall switching.
    pub sink: Duration,
    /// Time rebuilding neighbour lists (sort, lists, history transfer).
    pub neighbor: Duration,
    /// Time in the pair contact loop.
    pub pairs: Duration,
    /// Time in the wall contact loop.
    pub walls: Duration,
}

impl StepCounters {
    /// Total time in the stages.
    pub fn total(&self) -> Duration {
        self.integrate + self.sink + self.neighbor + self.pairs + self.walls
    }

    /// Particle-steps of this run (since the restart, if any): the ones the timings measure.
    pub fn run_particle_steps(&self) -> u64 {
        self.particle_steps - self.particle_steps_at_start
    }

    /// Steps of this run.
    pub fn run_steps(&self) -> u64 {
        self.steps - self.steps_at_start
    }
}

impl std::fmt::Display for StepCounters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = self.total().as_secs_f64().max(1e-12);
        let pct = |d: Duration| 100.0 * d.as_secs_f64() / t;
        write!(
            f,
            "{} steps{}, {} rebuilds, {:.3} s: integrate {:.1} %, sink {:.1} %, neighbour {:.1} %, pairs {:.1} %, walls {:.1} %; {:.3e} particle-steps/s",
            self.steps,
            if self.steps_at_start > 0 {
                format!(" ({} since the restart)", self.run_steps())
            } else {
                String::new()
            },
            self.rebuilds,
            t,
            pct(self.integrate),
            pct(self.sink),
            pct(self.neighbor),
            pct(self.pairs),
            pct(self.walls),
            self.run_particle_steps() as f64 / t
        )
    }
}
