//! Checkpoints: the exact dynamic state, so that a restarted run reproduces the uninterrupted
//! one bit for bit (for the same thread count — and, the paths being bit-identical, for any).
//!
//! What is saved: the step, the particles in their internal order with every array (positions,
//! velocities, spins, the last forces and torques, reference positions of the skin criterion,
//! removed flags), the neighbour and wall lists with their tangential histories, the wall
//! switching state and the sink count. The static description (walls, contact model,
//! parameters, sink) comes from the config again at restart; Δt, the skin, the periodic box
//! and the number of walls are checked against the saved values. The caller's tag
//! ([`Simulation::set_checkpoint_tag`], e.g. a fingerprint of the config that describes the
//! run) is saved too, so that a program can refuse a checkpoint of another run.
//!
//! Format (little-endian): the 8 bytes `GFDEMCK\0`, a `u32` version (4), then the fields in
//! a fixed order, each array as a `u64` length followed by its elements (f64 as IEEE bits,
//! vectors as three f64); version 2 added the tag (`u64`) after the step, version 3 the
//! periodic box after the start time: a `u64` of axis flags (bit 0 x, bit 1 y, bit 2 z; 0
//! for none) and the corners lo, hi (zero without a periodic axis), version 4 a trailing
//! `u32`: the CRC-32 (IEEE, `crc32fast`) of every byte before it. A version 4 file whose
//! checksum does not match is refused before anything in it is read: any single flipped bit
//! is caught (a flip in the magic or the version is refused as a bad magic or version), so a
//! damaged checkpoint cannot restart a silently different run. Version 1 files (no tag: tag
//! 0), version 2 files (no box: no periodic axis) and version 3 files (no checksum) are still
//! read. Files are written atomically ([`grainfield_core::atomic`]).

use std::path::Path;

use grainfield_core::{atomic, Real, Vec3};

use crate::contact::ContactModel;
use crate::error::DemError;
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::periodic::{PeriodicBox, AXES};
use crate::pipeline::{Simulation, SimulationParams};
use crate::wall::{Sink, Wall};

const MAGIC: &[u8; 8] = b"GFDEMCK\0";
const VERSION: u32 = 4;
/// Bytes of the trailing checksum (version 4 on).
const CHECKSUM_BYTES: usize = 4;

/// The periodic box as saved: axis flags (bit a for axis a), lo, hi; zeros without a
/// periodic axis.
fn box_fields(params: &SimulationParams) -> (u64, Vec3, Vec3) {
    match params.periodic.filter(PeriodicBox::any_periodic) {
        Some(b) => ((0..3).filter(|&a| b.periodic[a]).map(|a| 1u64 << a).sum(), b.lo, b.hi),
        None => (0, Vec3::ZERO, Vec3::ZERO),
    }
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: Real) {
        self.u64(v.to_bits());
    }
    fn vec3(&mut self, v: Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn u64s(&mut self, v: impl ExactSizeIterator<Item = u64>) {
        self.u64(v.len() as u64);
        for x in v {
            self.u64(x);
        }
    }
    fn reals(&mut self, v: &[Real]) {
        self.u64s(v.iter().map(|x| x.to_bits()));
    }
    fn vecs(&mut self, v: &[Vec3]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.vec3(x);
        }
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn bad(&self, what: &str) -> DemError {
        DemError::Checkpoint(format!("truncated or corrupt at byte {} (reading {what})", self.at))
    }
    fn u64(&mut self, what: &str) -> Result<u64, DemError> {
        let b = self.data.get(self.at..self.at + 8).ok_or_else(|| self.bad(what))?;
        self.at += 8;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn f64(&mut self, what: &str) -> Result<Real, DemError> {
        Ok(Real::from_bits(self.u64(what)?))
    }
    fn vec3(&mut self, what: &str) -> Result<Vec3, DemError> {
        Ok(Vec3::new(self.f64(what)?, self.f64(what)?, self.f64(what)?))
    }
    fn len(&mut self, what: &str, elem: usize) -> Result<usize, DemError> {
        let n = self.u64(what)? as usize;
        if n.saturating_mul(elem) > self.data.len() - self.at {
            return Err(self.bad(what));
        }
        Ok(n)
    }
    fn u64s(&mut self, what: &str) -> Result<Vec<u64>, DemError> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.u64(what)).collect()
    }
    fn u32s(&mut self, what: &str) -> Result<Vec<u32>, DemError> {
        Ok(self.u64s(what)?.into_iter().map(|v| v as u32).collect())
    }
    fn reals(&mut self, what: &str) -> Result<Vec<Real>, DemError> {
        Ok(self.u64s(what)?.into_iter().map(Real::from_bits).collect())
    }
    fn vecs(&mut self, what: &str) -> Result<Vec<Vec3>, DemError> {
        let n = self.len(what, 24)?;
        (0..n).map(|_| self.vec3(what)).collect()
    }
}

impl Simulation {
    /// The checkpoint bytes of the current state (see the module head).
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut w = Writer(Vec::with_capacity(256 + self.particles.len() * 256));
        w.0.extend_from_slice(MAGIC);
        w.0.extend_from_slice(&VERSION.to_le_bytes());
        w.u64(self.step);
        w.u64(self.checkpoint_tag);
        w.f64(self.params.dt);
        w.f64(self.params.skin);
        w.f64(self.params.start_time);
        let (flags, lo, hi) = box_fields(&self.params);
        w.u64(flags);
        w.vec3(lo);
        w.vec3(hi);
        w.u64(self.removed_total);
        w.u64(self.pending_removal as u64);
        w.u64(self.needs_rebuild as u64);
        w.u64(self.record_next as u64);
        w.u64s(self.wall_active.iter().map(|&a| a as u64));
        w.u64(self.counters.steps);
        w.u64(self.counters.rebuilds);
        w.u64(self.counters.particle_steps);
        let p = &self.particles;
        w.u64s(p.id.iter().copied());
        w.vecs(&p.position);
        w.vecs(&p.velocity);
        w.vecs(&p.spin);
        w.vecs(&p.force);
        w.vecs(&p.torque);
        w.reals(&p.radius);
        w.reals(&p.mass);
        w.u64s(p.material.iter().map(|&m| m as u64));
        w.vecs(&p.position_at_rebuild);
        w.u64s(p.removed.iter().map(|&r| r as u64));
        let nl = &self.neighbors;
        w.u64(nl.builds);
        w.u64s(nl.start.iter().map(|&x| x as u64));
        w.u64s(nl.nbr.iter().map(|&x| x as u64));
        w.vecs(&nl.history);
        w.u64s(nl.wall_start.iter().map(|&x| x as u64));
        w.u64s(nl.wall_index.iter().map(|&x| x as u64));
        w.vecs(&nl.wall_history);
        let crc = crc32fast::hash(&w.0);
        w.0.extend_from_slice(&crc.to_le_bytes());
        w.0
    }

    /// Writes a checkpoint atomically ([`grainfield_core::atomic`]: temporary file, sync,
    /// rename).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), DemError> {
        let bytes = self.checkpoint_bytes();
        atomic::write_atomically(path, |w| w.write_all(&bytes)).map_err(|e| DemError::Io {
            path: path.to_path_buf(),
            source: e,
        })
    }

    /// Restores a simulation from checkpoint bytes and the static description (which must be
    /// the one the checkpoint was written with).
    pub fn restore(
        bytes: &[u8],
        walls: Vec<Wall>,
        model: ContactModel,
        params: SimulationParams,
        sink: Option<Sink>,
    ) -> Result<Simulation, DemError> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(DemError::Checkpoint(
                "not a grainfield DEM checkpoint (bad magic bytes)".into(),
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if !(1..=VERSION).contains(&version) {
            return Err(DemError::Checkpoint(format!(
                "version {version}, expected 1 to {VERSION}"
            )));
        }
        let bytes = if version >= 4 {
            let Some(body_len) = bytes.len().checked_sub(CHECKSUM_BYTES).filter(|&n| n >= 12) else {
                return Err(DemError::Checkpoint(
                    "truncated or corrupt: no room for the checksum".into(),
                ));
            };
            let (body, stored) = bytes.split_at(body_len);
            let stored = u32::from_le_bytes(stored.try_into().expect("4 bytes"));
            let computed = crc32fast::hash(body);
            if stored != computed {
                return Err(DemError::Checkpoint(format!(
                    "checksum mismatch: the file is truncated or corrupt (CRC-32 of its {body_len} bytes is {computed:08x}, the file stores {stored:08x}); restart from an intact checkpoint"
                )));
            }
            body
        } else {
            bytes
        };
        let mut r = Reader { data: bytes, at: 12 };
        let step = r.u64("step")?;
        let tag = if version >= 2 { r.u64("tag")? } else { 0 };
        let dt = r.f64("dt")?;
        let skin = r.f64("skin")?;
        let start_time = r.f64("start_time")?;
        if dt != params.dt || skin != params.skin || start_time != params.start_time {
            return Err(DemError::Checkpoint(format!(
                "written with dt = {dt}, skin = {skin}, start time = {start_time}; the config has dt = {}, skin = {}, start time = {}",
                params.dt, params.skin, params.start_time
            )));
        }
        let saved = if version >= 3 {
            (
                r.u64("periodic flags")?,
                r.vec3("periodic box")?,
                r.vec3("periodic box")?,
            )
        } else {
            (0, Vec3::ZERO, Vec3::ZERO)
        };
        let wanted = box_fields(&params);
        // Compared bit for bit (−0.0 and 0.0 differ, as everything else a checkpoint holds).
        let bits =
            |(f, lo, hi): (u64, Vec3, Vec3)| (f, lo.to_array().map(f64::to_bits), hi.to_array().map(f64::to_bits));
        if bits(saved) != bits(wanted) {
            let show = |(f, lo, hi): (u64, Vec3, Vec3)| {
                if f == 0 {
                    "no periodic axis".to_string()
                } else {
                    let axes: Vec<&str> = (0..3).filter(|a| f >> a & 1 == 1).map(|a| AXES[a]).collect();
                    format!("periodic {} in the box {lo} to {hi}", axes.join(", "))
                }
            };
            return Err(DemError::Checkpoint(format!(
                "written with {}; the config has {}",
                show(saved),
                show(wanted)
            )));
        }
        let removed_total = r.u64("removed count")?;
        let pending_removal = r.u64("flags")? != 0;
        let needs_rebuild = r.u64("flags")? != 0;
        let record_next = r.u64("flags")? != 0;
        let wall_active: Vec<bool> = r.u64s("wall states")?.into_iter().map(|a| a != 0).collect();
        if wall_active.len() != walls.len() {
            return Err(DemError::Checkpoint(format!(
                "written with {} walls; the config has {}",
                wall_active.len(),
                walls.len()
            )));
        }
        let (steps, rebuilds, particle_steps) = (r.u64("counters")?, r.u64("counters")?, r.u64("counters")?);
        let id = r.u64s("ids")?;
        let position = r.vecs("positions")?;
        let velocity = r.vecs("velocities")?;
        let spin = r.vecs("spins")?;
        let force = r.vecs("forces")?;
        let torque = r.vecs("torques")?;
        let radius = r.reals("radii")?;
        let mass = r.reals("masses")?;
        let material: Vec<u16> = r.u64s("materials")?.into_iter().map(|m| m as u16).collect();
        let position_at_rebuild = r.vecs("reference positions")?;
        let removed: Vec<bool> = r.u64s("removed flags")?.into_iter().map(|x| x != 0).collect();
        let n = id.len();
        let lens = [
            position.len(),
            velocity.len(),
            spin.len(),
            force.len(),
            torque.len(),
            radius.len(),
            mass.len(),
            material.len(),
            position_at_rebuild.len(),
            removed.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(DemError::Checkpoint("particle arrays of different lengths".into()));
        }
        let inertia: Vec<Real> = (0..n).map(|i| 0.4 * mass[i] * radius[i] * radius[i]).collect();
        let particles = ParticleSet {
            inv_mass: mass.iter().map(|m| 1.0 / m).collect(),
            inv_inertia: inertia.iter().map(|i| 1.0 / i).collect(),
            inertia,
            id,
            position,
            velocity,
            spin,
            force,
            torque,
            radius,
            mass,
            material,
            position_at_rebuild,
            removed,
        };
        let mut nl = NeighborList::new(skin);
        nl.builds = r.u64("builds")?;
        nl.start = r.u32s("list")?;
        nl.nbr = r.u32s("list")?;
        nl.history = r.vecs("histories")?;
        nl.wall_start = r.u32s("wall list")?;
        nl.wall_index = r.u32s("wall list")?;
        nl.wall_history = r.vecs("wall histories")?;
        let entries = nl.nbr.len();
        let ok = nl.start.len() == n + 1
            && nl.start.last().is_some_and(|&e| e as usize == entries)
            && nl.history.len() == entries
            && nl.wall_start.len() == n + 1
            && nl.wall_start.last().is_some_and(|&e| e as usize == nl.wall_index.len())
            && nl.wall_history.len() == nl.wall_index.len()
            && nl.start.windows(2).all(|w| w[0] <= w[1])
            && (0..n).all(|i| {
                nl.nbr[nl.start[i] as usize..nl.start[i + 1] as usize]
                    .iter()
                    .all(|&j| (j as usize) > i && (j as usize) < n)
            })
            && nl.wall_index.iter().all(|&w| (w as usize) < walls.len());
        if !ok {
            return Err(DemError::Checkpoint("inconsistent neighbour lists".into()));
        }
        nl.update_derived();
        if r.at != bytes.len() {
            return Err(DemError::Checkpoint(format!("{} trailing bytes", bytes.len() - r.at)));
        }
        Simulation::validate(&particles, &walls, &model, &params, sink.as_ref())?;
        let mut sim = Simulation::assemble(particles, walls, model, params, sink, nl, wall_active);
        sim.step = step;
        sim.checkpoint_tag = tag;
        sim.removed_total = removed_total;
        sim.pending_removal = pending_removal;
        sim.needs_rebuild = needs_rebuild;
        sim.record_next = record_next;
        sim.counters.steps = steps;
        sim.counters.rebuilds = rebuilds;
        sim.counters.particle_steps = particle_steps;
        sim.counters.steps_at_start = steps;
        sim.counters.particle_steps_at_start = particle_steps;
        Ok(sim)
    }

    /// [`Self::restore`] from a file.
    pub fn load_checkpoint(
        path: &Path,
        walls: Vec<Wall>,
        model: ContactModel,
        params: SimulationParams,
        sink: Option<Sink>,
    ) -> Result<Simulation, DemError> {
        let bytes = std::fs::read(path).map_err(|e| DemError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::restore(&bytes, walls, model, params, sink).map_err(|e| match e {
            DemError::Checkpoint(m) => DemError::Checkpoint(format!("{}: {m}", path.display())),
            e => e,
        })
    }
}
