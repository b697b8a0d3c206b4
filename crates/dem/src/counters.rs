//! Stage timers and counters of the time step (what [`crate::pipeline::Simulation::step`]
//! spends where).

use std::time::Duration;

/// Cumulative timings and counts since the simulation was created.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepCounters {
    /// Steps taken.
    pub steps: u64,
    /// Particle-steps (Σ over steps of the particles integrated).
    pub particle_steps: u64,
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
}

impl std::fmt::Display for StepCounters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = self.total().as_secs_f64().max(1e-12);
        let pct = |d: Duration| 100.0 * d.as_secs_f64() / t;
        write!(
            f,
            "{} steps, {} rebuilds, {:.3} s: integrate {:.1} %, sink {:.1} %, neighbour {:.1} %, pairs {:.1} %, walls {:.1} %; {:.3e} particle-steps/s",
            self.steps,
            self.rebuilds,
            t,
            pct(self.integrate),
            pct(self.sink),
            pct(self.neighbor),
            pct(self.pairs),
            pct(self.walls),
            self.particle_steps as f64 / t
        )
    }
}
