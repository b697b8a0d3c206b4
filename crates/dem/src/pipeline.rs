//! The simulation and its time step.
//!
//! [`Simulation::step`] runs one velocity-Verlet step as the folders follow it, each stage
//! timed in [`StepCounters`]:
//!
//! 1. [`crate::integrate`], first half: kick by ½Δt with the last forces, drift by Δt (and wrap
//!    the centres into the periodic box, when there is one);
//! 2. [`crate::wall`], at the new time: the sink removes (parks) and counts the particles below
//!    its height; walls switch on or off;
//! 3. [`crate::neighbor`]: rebuild (re-sort, lists, history transfer) only when a particle
//!    moved more than half the skin, a wall switched, or particles must be compacted;
//! 4. [`crate::contact`]: pair contact forces, then wall contact forces;
//! 5. [`crate::integrate`], second half: kick by ½Δt with the new forces.
//!
//! With [`SimulationParams::periodic`] the axes flagged there are periodic
//! ([`crate::periodic`]): centres stay wrapped in the box, the neighbour search and every
//! pair quantity use the minimum image; walls are unchanged. Without it (or with no axis
//! flagged) no stage does any periodic work.
//!
//! Units are reduced (d = m = g = 1, docs/method.md §1). With `parallel = true` the stages run
//! on the current rayon pool; results are bit-identical to the serial path for any thread
//! count.

use std::time::Instant;

use grainfield_core::{Real, Vec3};

use crate::contact::rolling::RollingState;
use crate::contact::sphere_sphere::pair_forces;
use crate::contact::sphere_wall::wall_forces;
use crate::contact::{ContactModel, PairRecord, StepConstants, WallRecord};
use crate::counters::StepCounters;
use crate::error::DemError;
use crate::integrate::timestep::{
    hertz_contact_time, rayleigh_time, TimestepWarning, CONTACT_FRACTION, RAYLEIGH_FRACTION,
};
use crate::integrate::{kick, kick_drift};
use crate::neighbor::NeighborList;
use crate::particles::{ParticleSet, ParticleSpec};
use crate::periodic::{MinimumImage, PeriodicBox, AXES};
use crate::wall::switching::switch_walls;
use crate::wall::{Sink, Wall};

/// Integration parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationParams {
    /// Time step Δt (reduced time √(d/g); the paper: 0.001; keep Δt ≤ 0.2 T_R and ≤ t_c/20).
    pub dt: Real,
    /// Gravitational acceleration (reduced: (0, 0, −1)).
    pub gravity: Vec3,
    /// Verlet skin (length; default 0.2 d; larger: fewer rebuilds, longer lists).
    pub skin: Real,
    /// Run the stages in parallel on the current rayon pool (default true).
    pub parallel: bool,
    /// Simulated time at step 0 (default 0). The time after k steps is t₀ + k Δt.
    pub start_time: Real,
    /// The periodic box (default `None`: no periodic axis). Each periodic length must be at
    /// least 2 (2 R_max + skin); see [`crate::periodic`].
    pub periodic: Option<PeriodicBox>,
}

impl SimulationParams {
    /// Checks Δt > 0, skin > 0 and finite gravity (the error names `dt`, `skin` or
    /// `gravity`); the periodic box is checked against the particles by
    /// [`Simulation::new`].
    pub fn validate(&self) -> Result<(), DemError> {
        DemError::check_positive("dt", self.dt)?;
        DemError::check_positive("skin", self.skin)?;
        if !self.gravity.is_finite() {
            return Err(DemError::parameter("gravity", "expected finite components"));
        }
        Ok(())
    }
}

impl Default for SimulationParams {
    fn default() -> Self {
        SimulationParams {
            dt: 1e-3,
            gravity: Vec3::new(0.0, 0.0, -1.0),
            skin: 0.2,
            parallel: true,
            start_time: 0.0,
            periodic: None,
        }
    }
}

/// A DEM simulation of spheres with walls.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub(crate) particles: ParticleSet,
    pub(crate) walls: Vec<Wall>,
    pub(crate) model: ContactModel,
    pub(crate) params: SimulationParams,
    pub(crate) sink: Option<Sink>,
    pub(crate) step: u64,
    pub(crate) neighbors: NeighborList,
    pub(crate) wall_active: Vec<bool>,
    pub(crate) removed_total: u64,
    pub(crate) pending_removal: bool,
    pub(crate) needs_rebuild: bool,
    pub(crate) counters: StepCounters,
    pub(crate) pair_record: PairRecord,
    pub(crate) wall_record: WallRecord,
    pub(crate) recorded_step: Option<u64>,
    pub(crate) record_next: bool,
    pub(crate) checkpoint_tag: u64,
    rolling: RollingState,
}

/// Kinetic, potential and elastic energies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Σ ½ m v².
    pub translational: Real,
    /// Σ ½ I ω².
    pub rotational: Real,
    /// −Σ m g·r (zero at the origin).
    pub gravitational: Real,
    /// Elastic energy stored in the contacts (Hertz + Mindlin springs).
    pub elastic: Real,
}

impl Energies {
    /// The sum of all four.
    pub fn total(&self) -> Real {
        self.translational + self.rotational + self.gravitational + self.elastic
    }
}

impl Simulation {
    /// A simulation of `particles` with `walls`; checks the inputs, builds the neighbour list
    /// and evaluates the forces at the start time (without advancing the histories).
    pub fn new(
        particles: Vec<ParticleSpec>,
        walls: Vec<Wall>,
        model: ContactModel,
        params: SimulationParams,
        sink: Option<Sink>,
    ) -> Result<Self, DemError> {
        let mut set = ParticleSet::default();
        for p in particles {
            set.push(p);
        }
        Self::from_set(set, walls, model, params, sink)
    }

    pub(crate) fn validate(
        set: &ParticleSet,
        walls: &[Wall],
        model: &ContactModel,
        params: &SimulationParams,
        sink: Option<&Sink>,
    ) -> Result<(), DemError> {
        params.validate()?;
        if let Some(b) = params.periodic.filter(PeriodicBox::any_periodic) {
            crate::periodic::check(&b, 2.0 * (2.0 * set.max_radius() + params.skin))?;
            if b.periodic[2] && sink.is_some() {
                return Err(DemError::parameter(
                    format!("periodic box, axis {}", AXES[2]),
                    "a sink (removal below a height) cannot be combined with a periodic z axis",
                ));
            }
        }
        model.validate()?;
        let nm = model.materials.len();
        for (k, w) in walls.iter().enumerate() {
            if w.material as usize >= nm {
                return Err(DemError::parameter(
                    format!("walls[{k}].material"),
                    format!("material {} does not exist ({nm} materials)", w.material),
                ));
            }
        }
        let mut ids = set.id.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(DemError::parameter(
                "particles",
                format!("duplicate particle id {}", w[0]),
            ));
        }
        for i in 0..set.len() {
            let id = set.id[i];
            DemError::check_positive(format!("particle {id}: radius"), set.radius[i])?;
            DemError::check_positive(format!("particle {id}: mass"), set.mass[i])?;
            if set.material[i] as usize >= nm {
                return Err(DemError::parameter(
                    format!("particle {id}: material"),
                    format!("material {} does not exist ({nm} materials)", set.material[i]),
                ));
            }
            if !(set.position[i].is_finite() && set.velocity[i].is_finite() && set.spin[i].is_finite()) {
                return Err(DemError::parameter(
                    format!("particle {id}"),
                    "position, velocity and spin must be finite",
                ));
            }
        }
        Ok(())
    }

    pub(crate) fn from_set(
        set: ParticleSet,
        walls: Vec<Wall>,
        model: ContactModel,
        params: SimulationParams,
        sink: Option<Sink>,
    ) -> Result<Self, DemError> {
        Self::validate(&set, &walls, &model, &params, sink.as_ref())?;
        let wall_active = walls.iter().map(|w| w.is_active(params.start_time)).collect();
        let nl = NeighborList::new(params.skin);
        let mut sim = Self::assemble(set, walls, model, params, sink, nl, wall_active);
        sim.apply_sink();
        sim.rebuild();
        sim.evaluate_forces(0.0);
        Ok(sim)
    }

    pub(crate) fn assemble(
        particles: ParticleSet,
        walls: Vec<Wall>,
        model: ContactModel,
        params: SimulationParams,
        sink: Option<Sink>,
        neighbors: NeighborList,
        wall_active: Vec<bool>,
    ) -> Self {
        Simulation {
            particles,
            walls,
            model,
            params,
            sink,
            step: 0,
            neighbors,
            wall_active,
            removed_total: 0,
            pending_removal: false,
            needs_rebuild: true,
            counters: StepCounters::default(),
            pair_record: PairRecord::default(),
            wall_record: WallRecord::default(),
            recorded_step: None,
            record_next: true,
            checkpoint_tag: 0,
            rolling: RollingState::default(),
        }
    }

    /// One time step (see the module head).
    pub fn step(&mut self) {
        let moved2 = self.integrate_first_half();
        self.step += 1;
        self.update_walls();
        self.update_neighbors(moved2);
        self.evaluate_forces(self.params.dt);
        self.integrate_second_half();
        self.counters.steps += 1;
        self.counters.particle_steps += (self.particles.len() - self.pending_count()) as u64;
    }

    /// Stage 1: first half kick and drift; returns the largest squared displacement since the
    /// last rebuild.
    fn integrate_first_half(&mut self) -> Real {
        let t = Instant::now();
        let (gravity, dt, periodic) = (self.params.gravity, self.params.dt, self.params.periodic);
        let moved2 = kick_drift(
            &mut self.particles,
            gravity,
            dt,
            periodic.as_ref(),
            self.params.parallel,
        );
        self.counters.integrate += t.elapsed();
        moved2
    }

    /// Stage 2: the sink, then the walls switching at the new time.
    fn update_walls(&mut self) {
        let t = Instant::now();
        self.apply_sink();
        let now = self.time();
        if switch_walls(&self.walls, &mut self.wall_active, now) {
            self.needs_rebuild = true;
        }
        self.counters.sink += t.elapsed();
    }

    /// Stage 3: the neighbour update, only when needed (`moved2`: the largest squared
    /// displacement since the last rebuild).
    fn update_neighbors(&mut self, moved2: Real) {
        let half = 0.5 * self.params.skin;
        if self.needs_rebuild || moved2 > half * half {
            self.rebuild();
        }
    }

    /// Stage 5: second half kick.
    fn integrate_second_half(&mut self) {
        let t = Instant::now();
        kick(
            &mut self.particles,
            self.params.gravity,
            self.params.dt,
            self.params.parallel,
        );
        self.counters.integrate += t.elapsed();
    }

    /// [`Self::step`], recording the contacts of this step for [`Self::frame`].
    pub fn step_recorded(&mut self) {
        self.record_next = true;
        self.step();
    }

    /// Steps until the time reaches `t` (to within half a step); returns the steps taken.
    pub fn run_until(&mut self, t: Real) -> u64 {
        let mut n = 0;
        while self.time() + 0.5 * self.params.dt < t {
            self.step();
            n += 1;
        }
        n
    }

    fn pending_count(&self) -> usize {
        if self.pending_removal {
            self.particles.removed.iter().filter(|&&r| r).count()
        } else {
            0
        }
    }

    /// The periodic box when at least one axis is periodic.
    #[inline]
    pub fn periodic_box(&self) -> Option<&PeriodicBox> {
        self.params.periodic.as_ref().filter(|b| b.any_periodic())
    }

    fn rebuild(&mut self) {
        let t = Instant::now();
        let periodic = self.params.periodic.filter(PeriodicBox::any_periodic);
        if let Some(b) = periodic {
            // Centres moved by hand (`particles_mut`) or given outside the box; a no-op after
            // the drift's own wrapping. Removed (parked) particles are dropped below.
            let p = &mut self.particles;
            for i in 0..p.len() {
                if !p.removed[i] {
                    p.position[i] = b.wrap(p.position[i]);
                }
            }
        }
        self.neighbors.rebuild(
            &mut self.particles,
            &self.walls,
            &self.wall_active,
            periodic.as_ref(),
            self.params.parallel,
        );
        self.needs_rebuild = false;
        self.pending_removal = false;
        self.counters.rebuilds += 1;
        self.counters.neighbor += t.elapsed();
    }

    /// Removes (parks) the particles below the sink and counts them.
    fn apply_sink(&mut self) {
        if let Some(sink) = self.sink {
            let removed = sink.apply(&mut self.particles);
            self.removed_total += removed;
            self.pending_removal |= removed > 0;
        }
    }

    /// Stage 4: pair and wall forces at the current positions; `hist_dt` is the history
    /// increment step (Δt, or 0 for the initial evaluation).
    pub(crate) fn evaluate_forces(&mut self, hist_dt: Real) {
        let mut s = StepConstants::new(&self.model.options, self.params.dt);
        s.hist_dt = hist_dt;
        s.image = self.periodic_box().map(MinimumImage::new);
        let record = std::mem::take(&mut self.record_next);
        let parallel = self.params.parallel;
        let t = Instant::now();
        self.rolling
            .update(&self.particles, s.rolling_k, s.rolling_lin, parallel);
        let rec = if record {
            self.pair_record.clear();
            Some(&mut self.pair_record)
        } else {
            None
        };
        self.counters.pair_contacts = pair_forces(
            &mut self.neighbors,
            &mut self.particles,
            &mut self.rolling,
            &self.model,
            &s,
            parallel,
            rec,
        );
        self.counters.pairs += t.elapsed();
        let t = Instant::now();
        let rec = if record {
            self.wall_record.clear();
            Some(&mut self.wall_record)
        } else {
            None
        };
        self.counters.wall_contacts = wall_forces(
            &mut self.neighbors,
            &mut self.particles,
            &self.rolling,
            &self.walls,
            &self.model,
            &s,
            parallel,
            rec,
        );
        self.counters.walls += t.elapsed();
        if record {
            self.recorded_step = Some(self.step);
        }
    }

    /// Sets the tag saved in checkpoints (default 0): a number the caller chooses to recognise
    /// its own checkpoints, e.g. a fingerprint of the config that describes the run.
    pub fn set_checkpoint_tag(&mut self, tag: u64) {
        self.checkpoint_tag = tag;
    }

    /// The checkpoint tag (restored from the checkpoint by [`Self::restore`]).
    pub fn checkpoint_tag(&self) -> u64 {
        self.checkpoint_tag
    }

    /// Simulated time t₀ + k Δt.
    pub fn time(&self) -> Real {
        self.params.start_time + self.step as Real * self.params.dt
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// The particles (internal order; removed ones may still be parked, see
    /// [`ParticleSet::removed`]).
    pub fn particles(&self) -> &ParticleSet {
        &self.particles
    }

    /// Mutable access to the particles. The neighbour list is rebuilt at the next step; the
    /// forces of the last evaluation are kept for the next half kick (call
    /// [`Self::refresh_forces`] after moving particles).
    pub fn particles_mut(&mut self) -> &mut ParticleSet {
        self.needs_rebuild = true;
        &mut self.particles
    }

    /// Re-evaluates the forces at the current state (rebuilding the list), without
    /// advancing the tangential histories.
    pub fn refresh_forces(&mut self) {
        self.rebuild();
        self.record_next = true;
        self.evaluate_forces(0.0);
    }

    /// Particles present (not removed).
    pub fn particle_count(&self) -> usize {
        self.particles.len() - self.pending_count()
    }

    /// Particles removed by the sink so far.
    pub fn removed_count(&self) -> u64 {
        self.removed_total
    }

    /// The walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Whether wall `w` is active now.
    pub fn wall_is_active(&self, w: usize) -> bool {
        self.wall_active[w]
    }

    /// The contact model.
    pub fn model(&self) -> &ContactModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &SimulationParams {
        &self.params
    }

    /// Switches the parallel path on or off (results are identical either way).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.params.parallel = parallel;
    }

    /// The sink, if any.
    pub fn sink(&self) -> Option<Sink> {
        self.sink
    }

    /// Stage timers and counters.
    pub fn counters(&self) -> &StepCounters {
        &self.counters
    }

    /// The neighbour list (statistics).
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// Pair contacts recorded at the last recorded step (internal indices), if that step is
    /// the current one.
    pub fn pair_record(&self) -> Option<&PairRecord> {
        (self.recorded_step == Some(self.step)).then_some(&self.pair_record)
    }

    /// Wall contacts recorded at the last recorded step, if that step is the current one.
    pub fn wall_record(&self) -> Option<&WallRecord> {
        (self.recorded_step == Some(self.step)).then_some(&self.wall_record)
    }

    /// Kinetic, gravitational and elastic energies now.
    pub fn energies(&self) -> Energies {
        let p = &self.particles;
        let nl = &self.neighbors;
        let image = self.periodic_box().map(MinimumImage::new);
        let mut elastic = 0.0;
        for i in 0..p.len() {
            for k in nl.row(i) {
                let j = nl.nbr[k] as usize;
                let rs = p.radius[i] + p.radius[j];
                let d = p.position[j] - p.position[i];
                let d = image.map_or(d, |m| m.apply(d)).length();
                if d < rs {
                    let c = self.model.pair_constants(p.material[i], p.material[j]);
                    elastic += crate::contact::hertz_mindlin::elastic_energy(
                        c,
                        p.radius[i] * p.radius[j] / rs,
                        rs - d,
                        nl.history[k],
                    );
                }
            }
            for k in nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize {
                let wall = &self.walls[nl.wall_index[k] as usize];
                if let Some(g) = wall.shape.contact(p.position[i], p.radius[i]) {
                    let c = self.model.wall_constants(p.material[i], wall.material);
                    elastic +=
                        crate::contact::hertz_mindlin::elastic_energy(c, p.radius[i], g.overlap, nl.wall_history[k]);
                }
            }
        }
        Energies {
            translational: p.translational_energy(),
            rotational: p.rotational_energy(),
            gravitational: p.potential_energy(self.params.gravity),
            elastic,
        }
    }

    /// Time-step warnings for the current particles and walls at impact speed `impact_speed`
    /// (criteria in [`crate::integrate::timestep`]); empty when Δt is fine.
    pub fn timestep_warnings(&self, impact_speed: Real) -> Vec<TimestepWarning> {
        let p = &self.particles;
        let dt = self.params.dt;
        let mut tr = Real::INFINITY;
        let mut tc = Real::INFINITY;
        for i in 0..p.len() {
            if p.removed[i] {
                continue;
            }
            let (r, m, mat) = (p.radius[i], p.mass[i], p.material[i]);
            let material = self.model.materials[mat as usize];
            let density = m / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
            tr = tr.min(rayleigh_time(
                r,
                density,
                material.youngs_modulus,
                material.poisson_ratio,
            ));
            let e_pair = self.model.effective_modulus(mat, mat);
            tc = tc.min(hertz_contact_time(0.5 * m, 0.5 * r, e_pair, impact_speed));
            for w in &self.walls {
                let e_wall = self.model.effective_modulus(mat, w.material);
                tc = tc.min(hertz_contact_time(m, r, e_wall, impact_speed));
            }
        }
        let mut out = Vec::new();
        if dt > RAYLEIGH_FRACTION * tr {
            out.push(TimestepWarning::Rayleigh { dt, rayleigh_time: tr });
        }
        if dt > CONTACT_FRACTION * tc {
            out.push(TimestepWarning::ContactTime {
                dt,
                contact_time: tc,
                impact_speed,
            });
        }
        out
    }
}
