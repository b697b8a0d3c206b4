//! The particle store: structure-of-arrays, in the engine's internal (spatially sorted) order.
//!
//! Particles are solid spheres: inertia I = (2/5) m R² (a scalar times the identity). The
//! internal order changes at every neighbour-list rebuild (particles are re-sorted by cell for
//! memory locality); `id` is the stable identity that outputs, histories and checkpoints use.
//! Every array has the same length; nothing here allocates per step.

use grainfield_core::{Real, Vec3};

/// One particle to add (see [`ParticleSet::push`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Stable id (unique).
    pub id: u64,
    /// Centre position.
    pub position: Vec3,
    /// Translational velocity.
    pub velocity: Vec3,
    /// Angular velocity.
    pub spin: Vec3,
    /// Radius R (reduced units: d = 1 gives R = 0.5).
    pub radius: Real,
    /// Mass m (reduced units: 1 for the reference sphere).
    pub mass: Real,
    /// Material index into the contact model's material list.
    pub material: u16,
}

/// The particles, structure-of-arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet {
    /// Stable ids.
    pub id: Vec<u64>,
    /// Centre positions r_i.
    pub position: Vec<Vec3>,
    /// Velocities v_i.
    pub velocity: Vec<Vec3>,
    /// Angular velocities ω_i.
    pub spin: Vec<Vec3>,
    /// Total force on each particle from contacts and walls (gravity excluded), of the last
    /// force evaluation.
    pub force: Vec<Vec3>,
    /// Total torque about each centre from contacts and walls, of the last force evaluation.
    pub torque: Vec<Vec3>,
    /// Radii R_i.
    pub radius: Vec<Real>,
    /// Masses m_i.
    pub mass: Vec<Real>,
    /// 1/m_i.
    pub inv_mass: Vec<Real>,
    /// Scalar moments of inertia I_i = (2/5) m_i R_i².
    pub inertia: Vec<Real>,
    /// 1/I_i.
    pub inv_inertia: Vec<Real>,
    /// Material indices.
    pub material: Vec<u16>,
    /// Positions at the last neighbour-list rebuild (for the half-skin criterion).
    pub position_at_rebuild: Vec<Vec3>,
    /// True for particles removed by the sink and parked until the next rebuild compacts them.
    pub removed: Vec<bool>,
}

impl ParticleSet {
    /// Number of particles (removed ones still parked included).
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Number of particles not removed.
    pub fn active_count(&self) -> usize {
        self.removed.iter().filter(|&&r| !r).count()
    }

    /// Appends a solid sphere.
    pub fn push(&mut self, p: ParticleSpec) {
        let inertia = 0.4 * p.mass * p.radius * p.radius;
        self.id.push(p.id);
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.spin.push(p.spin);
        self.force.push(Vec3::ZERO);
        self.torque.push(Vec3::ZERO);
        self.radius.push(p.radius);
        self.mass.push(p.mass);
        self.inv_mass.push(1.0 / p.mass);
        self.inertia.push(inertia);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(p.material);
        self.position_at_rebuild.push(p.position);
        self.removed.push(false);
    }

    /// Reorders every array so that new index k holds old index `order[k]`; `scratch` buffers
    /// are reused. `order` may be shorter than `len()` (dropping the others).
    pub(crate) fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32], tmp: &mut Vec<T>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&o| v[o as usize]));
            std::mem::swap(v, tmp);
        }
        apply(&mut self.id, order, &mut scratch.u64s);
        apply(&mut self.position, order, &mut scratch.vecs);
        apply(&mut self.velocity, order, &mut scratch.vecs);
        apply(&mut self.spin, order, &mut scratch.vecs);
        apply(&mut self.force, order, &mut scratch.vecs);
        apply(&mut self.torque, order, &mut scratch.vecs);
        apply(&mut self.position_at_rebuild, order, &mut scratch.vecs);
        apply(&mut self.radius, order, &mut scratch.reals);
        apply(&mut self.mass, order, &mut scratch.reals);
        apply(&mut self.inv_mass, order, &mut scratch.reals);
        apply(&mut self.inertia, order, &mut scratch.reals);
        apply(&mut self.inv_inertia, order, &mut scratch.reals);
        apply(&mut self.material, order, &mut scratch.u16s);
        apply(&mut self.removed, order, &mut scratch.bools);
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> Real {
        self.radius.iter().copied().fold(0.0, Real::max)
    }

    /// Translational kinetic energy Σ ½ m v² of the particles not removed.
    pub fn translational_energy(&self) -> Real {
        (0..self.len())
            .filter(|&i| !self.removed[i])
            .map(|i| 0.5 * self.mass[i] * self.velocity[i].length_squared())
            .sum()
    }

    /// Rotational kinetic energy Σ ½ I ω² of the particles not removed.
    pub fn rotational_energy(&self) -> Real {
        (0..self.len())
            .filter(|&i| !self.removed[i])
            .map(|i| 0.5 * self.inertia[i] * self.spin[i].length_squared())
            .sum()
    }

    /// Gravitational potential energy −Σ m g·r of the particles not removed.
    pub fn potential_energy(&self, gravity: Vec3) -> Real {
        (0..self.len())
            .filter(|&i| !self.removed[i])
            .map(|i| -self.mass[i] * gravity.dot(self.position[i]))
            .sum()
    }
}

/// Reusable buffers for [`ParticleSet::permute`].
#[derive(Clone, Debug, Default)]
pub(crate) struct PermuteScratch {
    u64s: Vec<u64>,
    vecs: Vec<Vec3>,
    reals: Vec<Real>,
    u16s: Vec<u16>,
    bools: Vec<bool>,
}
