//! Contacts: the model's parameters (this file), the force law and the two contact loops.
//!
//! The law, shared by pair and wall contacts:
//! - [`hertz_mindlin`]: the law of docs/method.md §10 (Hertz normal force with
//!   critical-fraction damping, simplified Mindlin–Deresiewicz tangential force with damping
//!   and the Coulomb limit);
//! - [`rolling`]: the rolling-friction torque and the per-particle spin data it reads;
//! - [`tangential`]: the tangential displacement history δ_t (rotation into the current
//!   tangent plane, transfer across neighbour-list rebuilds).
//!
//! The machinery both loops run on (internal):
//! - `schedule`: which rows each parallel task walks and where it writes (two colours of
//!   chunks for pairs, plain chunks of particles for walls; serial and parallel bit-identical);
//! - `batch`: the structure-of-arrays batch of touching contacts that a loop gathers, runs
//!   the law over and flushes back in order;
//! - `lanes`: the vectorised lane loop of the law and its run-time AVX2/scalar dispatch.
//!
//! The loops, each with only what is specific to its kind:
//! - [`sphere_sphere`]: pairs over the half neighbour list, run first;
//! - [`sphere_wall`]: particle–wall contacts over the wall candidate lists, run second (it
//!   also adds the pairs' own-spin rolling torques).
//!
//! Conventions (docs/method.md §1, §10): for a pair (i, j) the normal n = (r_j − r_i)/|r_j − r_i|
//! points from i to j; for a wall contact n points from the particle centre into the wall (the
//! wall plays j, at rest, with R_j = 0). Forces and torques are those **on i**; the relative
//! velocity at the contact is v_c = v_i − v_j + (R_i ω_i + R_j ω_j) × n. Overlap δ_n > 0.

pub(crate) mod batch;
pub mod hertz_mindlin;
pub(crate) mod lanes;
pub mod rolling;
pub(crate) mod schedule;
pub mod sphere_sphere;
pub mod sphere_wall;
pub mod tangential;

use grainfield_core::Real;

use crate::error::DemError;

/// Elastic constants of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus E (reduced units mg/d²; the paper: 5·10⁴).
    pub youngs_modulus: Real,
    /// Poisson's ratio ν (the paper: 0.3; range 0–0.5).
    pub poisson_ratio: Real,
}

/// Coefficients of one kind of interaction (a pair of materials, particle–particle or
/// particle–wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// Sliding friction coefficient μ_s (the paper: 0.6 particle–particle, 0.3 particle–wall).
    pub friction: Real,
    /// Rolling friction coefficient μ_r, a length (the paper: 0.001 d).
    pub rolling_friction: Real,
    /// Normal damping c_n as a fraction of critical damping (the paper: 0.1; 0 = elastic).
    pub normal_damping: Real,
    /// Tangential damping c_t as a fraction of critical damping (the paper: 0.3).
    pub tangential_damping: Real,
}

/// Which angular velocity the rolling-friction torque opposes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum RollingMode {
    /// The particle's own ω_i (the paper's model): M_r,i = −μ_r |F_n| ω̂_i, M_r,j = −μ_r |F_n| ω̂_j.
    #[default]
    Own,
    /// The relative angular velocity ω_i − ω_j (LIGGGHTS "cdt"): M_r,i = −M_r,j =
    /// −μ_r |F_n| (ω_i − ω_j)^.
    Relative,
}

/// Options and prefactors of the contact law; [`Default`] is docs/method.md §10 exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// Clamp the total normal force at ≥ 0 (no attraction during unloading). Default true
    /// (gives e_n = 0.725 at c_n = 0.1; 0.707 without the clamp).
    pub clamp_normal: bool,
    /// Rolling-friction mode. Default [`RollingMode::Own`].
    pub rolling: RollingMode,
    /// Hertz prefactor a in F_cn = a E* √R* δ^{3/2}. Default 4/3.
    pub hertz_prefactor: Real,
    /// b in the normal damping F_dn = c_n √(b m* E* √(R* δ)) v_n. Default 8 (critical).
    pub normal_damping_prefactor: Real,
    /// b in the tangential damping F_dt = c_t √(b μ_s m* |F_cn| √(1 − ξ)/δ_t,max) v_t.
    /// Default 6 (critical for the Mindlin stiffness).
    pub tangential_damping_prefactor: Real,
    /// s in δ_t,max = μ_s s δ_n. Default `None`: the Mindlin value (2 − ν)/(2(1 − ν)) of the
    /// pair (for two materials the mean of theirs).
    pub slip_factor: Option<Real>,
    /// Cap the total tangential force (spring + damping) at μ_s |F_cn| (the Coulomb limit).
    /// Default true.
    pub coulomb_cap: bool,
    /// Smallest |ω| used to normalise ω̂ in the rolling torque (regularisation). Default 1e-9.
    pub rolling_omega_min: Real,
    /// The rolling torque is linear in ω below ω₀ = n μ_r |F_n| Δt / I, so that it cannot
    /// reverse the spin within one step while a particle has at most n rolling contacts.
    /// Default n = 16 (a monodisperse sphere has at most 12 neighbours).
    pub rolling_max_contacts: Real,
    /// Lever arm of the tangential force: `false` (default) the radius R_i (docs/method.md §10:
    /// torque R_i n × F_t); `true` the distance to the contact point R_i − δ_n/2.
    pub lever_to_contact_point: bool,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            clamp_normal: true,
            rolling: RollingMode::Own,
            hertz_prefactor: 4.0 / 3.0,
            normal_damping_prefactor: 8.0,
            tangential_damping_prefactor: 6.0,
            slip_factor: None,
            coulomb_cap: true,
            rolling_omega_min: 1e-9,
            rolling_max_contacts: 16.0,
            lever_to_contact_point: false,
        }
    }
}

/// Precomputed constants of one interaction (one pair of materials).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawConstants {
    /// a E*: F_cn = hertz √(R* δ) δ.
    pub hertz: Real,
    /// c_n √(b E*): F_dn = damp_n √(m* √(R* δ)) v_n.
    pub damp_n: Real,
    /// μ_s.
    pub friction: Real,
    /// μ_s s: δ_t,max = slip δ_n.
    pub slip: Real,
    /// c_t √(b μ_s): F_dt = damp_t √(m* |F_cn| √(1 − ξ)/δ_t,max) v_t.
    pub damp_t: Real,
    /// μ_r.
    pub rolling: Real,
    /// E* (for energies and time-step estimates).
    pub effective_modulus: Real,
}

/// The contact model: materials, per-material-pair coefficients for particle–particle and
/// particle–wall contacts, and the law's options.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactModel {
    /// Materials; particles and walls index into this list.
    pub materials: Vec<Material>,
    /// Options and prefactors.
    pub options: ContactOptions,
    /// Particle–particle coefficients, `n × n` symmetric (row-major by material index).
    pair: Vec<Interaction>,
    /// Particle–wall coefficients, `[particle material][wall material]`.
    wall: Vec<Interaction>,
    /// Precomputed constants, same layout as `pair`.
    pair_constants: Vec<LawConstants>,
    /// Precomputed constants, same layout as `wall`.
    wall_constants: Vec<LawConstants>,
}

impl ContactModel {
    /// A model over `materials` where every particle–particle interaction uses `pair` and every
    /// particle–wall interaction uses `wall`; refine with [`Self::set_pair`] and
    /// [`Self::set_wall`].
    pub fn new(materials: Vec<Material>, pair: Interaction, wall: Interaction, options: ContactOptions) -> Self {
        let n = materials.len();
        let mut m = ContactModel {
            materials,
            options,
            pair: vec![pair; n * n],
            wall: vec![wall; n * n],
            pair_constants: Vec::new(),
            wall_constants: Vec::new(),
        };
        m.update_constants();
        m
    }

    /// One material for particles and walls (the paper's case).
    pub fn single(material: Material, pair: Interaction, wall: Interaction, options: ContactOptions) -> Self {
        Self::new(vec![material], pair, wall, options)
    }

    /// Checks every parameter against its range: at least one material; for each material
    /// E > 0 and ν in (−1, 0.5); for each interaction μ_s ≥ 0, μ_r ≥ 0, c_n and c_t in
    /// [0, 1]; the prefactors, the slip factor and the rolling contact count > 0. The error
    /// names the parameter as `materials[k].<field>`, `pair[a][b].<field>`,
    /// `wall[particle][wall].<field>` or `options.<field>`. [`crate::pipeline::Simulation`]
    /// checks its model with it; configs call it to report the key they read.
    pub fn validate(&self) -> Result<(), DemError> {
        if self.materials.is_empty() {
            return Err(DemError::parameter("materials", "at least one material is needed"));
        }
        for (k, m) in self.materials.iter().enumerate() {
            DemError::check_positive(format!("materials[{k}].youngs_modulus"), m.youngs_modulus)?;
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return Err(DemError::parameter(
                    format!("materials[{k}].poisson_ratio"),
                    format!("expected a value in (-1, 0.5), found {}", m.poisson_ratio),
                ));
            }
        }
        let n = self.materials.len();
        for (kind, table) in [("pair", &self.pair), ("wall", &self.wall)] {
            for (k, c) in table.iter().enumerate() {
                let name = |field: &str| format!("{kind}[{}][{}].{field}", k / n, k % n);
                for (field, v) in [("friction", c.friction), ("rolling_friction", c.rolling_friction)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(DemError::parameter(
                            name(field),
                            format!("expected a number >= 0, found {v}"),
                        ));
                    }
                }
                for (field, v) in [
                    ("normal_damping", c.normal_damping),
                    ("tangential_damping", c.tangential_damping),
                ] {
                    if !(0.0..=1.0).contains(&v) {
                        return Err(DemError::parameter(
                            name(field),
                            format!("expected a value in [0, 1], found {v}"),
                        ));
                    }
                }
            }
        }
        let o = &self.options;
        for (field, v) in [
            ("hertz_prefactor", Some(o.hertz_prefactor)),
            ("normal_damping_prefactor", Some(o.normal_damping_prefactor)),
            ("tangential_damping_prefactor", Some(o.tangential_damping_prefactor)),
            ("slip_factor", o.slip_factor),
            ("rolling_max_contacts", Some(o.rolling_max_contacts)),
        ] {
            if let Some(v) = v {
                DemError::check_positive(format!("options.{field}"), v)?;
            }
        }
        Ok(())
    }

    /// Sets the particle–particle coefficients of materials `a` and `b` (both orders).
    pub fn set_pair(&mut self, a: u16, b: u16, c: Interaction) {
        let n = self.materials.len();
        self.pair[a as usize * n + b as usize] = c;
        self.pair[b as usize * n + a as usize] = c;
        self.update_constants();
    }

    /// Sets the coefficients between particles of material `particle` and walls of material
    /// `wall`.
    pub fn set_wall(&mut self, particle: u16, wall: u16, c: Interaction) {
        let n = self.materials.len();
        self.wall[particle as usize * n + wall as usize] = c;
        self.update_constants();
    }

    /// Sets the options (prefactors) and recomputes the constants.
    pub fn set_options(&mut self, options: ContactOptions) {
        self.options = options;
        self.update_constants();
    }

    /// The particle–particle coefficients of materials `a`, `b`.
    pub fn pair_interaction(&self, a: u16, b: u16) -> Interaction {
        self.pair[a as usize * self.materials.len() + b as usize]
    }

    /// The particle–wall coefficients.
    pub fn wall_interaction(&self, particle: u16, wall: u16) -> Interaction {
        self.wall[particle as usize * self.materials.len() + wall as usize]
    }

    /// Number of materials.
    pub fn n_materials(&self) -> usize {
        self.materials.len()
    }

    /// Constants of the particle–particle interaction of materials `a`, `b`.
    #[inline]
    pub fn pair_constants(&self, a: u16, b: u16) -> &LawConstants {
        &self.pair_constants[a as usize * self.materials.len() + b as usize]
    }

    /// Constants of the particle–wall interaction.
    #[inline]
    pub fn wall_constants(&self, particle: u16, wall: u16) -> &LawConstants {
        &self.wall_constants[particle as usize * self.materials.len() + wall as usize]
    }

    /// Effective modulus 1/E* = (1 − ν_a²)/E_a + (1 − ν_b²)/E_b.
    pub fn effective_modulus(&self, a: u16, b: u16) -> Real {
        let (ma, mb) = (self.materials[a as usize], self.materials[b as usize]);
        1.0 / ((1.0 - ma.poisson_ratio.powi(2)) / ma.youngs_modulus
            + (1.0 - mb.poisson_ratio.powi(2)) / mb.youngs_modulus)
    }

    fn constants(&self, a: u16, b: u16, c: &Interaction) -> LawConstants {
        let o = &self.options;
        let e = self.effective_modulus(a, b);
        let mindlin = |nu: Real| (2.0 - nu) / (2.0 * (1.0 - nu));
        let s = o.slip_factor.unwrap_or_else(|| {
            0.5 * (mindlin(self.materials[a as usize].poisson_ratio)
                + mindlin(self.materials[b as usize].poisson_ratio))
        });
        LawConstants {
            hertz: o.hertz_prefactor * e,
            damp_n: c.normal_damping * (o.normal_damping_prefactor * e).sqrt(),
            friction: c.friction,
            slip: c.friction * s,
            damp_t: c.tangential_damping * (o.tangential_damping_prefactor * c.friction).sqrt(),
            rolling: c.rolling_friction,
            effective_modulus: e,
        }
    }

    fn update_constants(&mut self) {
        let n = self.materials.len();
        let mut pc = Vec::with_capacity(n * n);
        let mut wc = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                pc.push(self.constants(a as u16, b as u16, &self.pair[a * n + b]));
                wc.push(self.constants(a as u16, b as u16, &self.wall[a * n + b]));
            }
        }
        self.pair_constants = pc;
        self.wall_constants = wc;
    }
}

/// Pair contacts recorded during one force evaluation (internal particle indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairRecord {
    /// Particle i (internal index).
    pub i: Vec<u32>,
    /// Particle j (internal index).
    pub j: Vec<u32>,
    /// f_ij, force on i from j.
    pub force: Vec<grainfield_core::Vec3>,
    /// m_ij, torque on i about its centre.
    pub torque_i: Vec<grainfield_core::Vec3>,
    /// m_ji, torque on j about its centre.
    pub torque_j: Vec<grainfield_core::Vec3>,
    /// Contact point r_i + (R_i − δ_n/2) n (middle of the overlap).
    pub point: Vec<grainfield_core::Vec3>,
}

impl PairRecord {
    /// Empties the record, keeping its buffers.
    pub fn clear(&mut self) {
        self.i.clear();
        self.j.clear();
        self.force.clear();
        self.torque_i.clear();
        self.torque_j.clear();
        self.point.clear();
    }
}

/// Wall contacts recorded during one force evaluation (internal particle indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallRecord {
    /// Particle (internal index).
    pub particle: Vec<u32>,
    /// Wall index.
    pub wall: Vec<u32>,
    /// Force on the particle.
    pub force: Vec<grainfield_core::Vec3>,
    /// Contact point on the wall surface.
    pub point: Vec<grainfield_core::Vec3>,
    /// Unit normal from the particle centre into the wall.
    pub normal: Vec<grainfield_core::Vec3>,
    /// Torque on the particle about its centre.
    pub torque: Vec<grainfield_core::Vec3>,
}

impl WallRecord {
    /// Empties the record, keeping its buffers.
    pub fn clear(&mut self) {
        self.particle.clear();
        self.wall.clear();
        self.force.clear();
        self.point.clear();
        self.normal.clear();
        self.torque.clear();
    }
}

/// The per-step constants the contact loops need besides the model.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepConstants {
    pub dt: Real,
    /// Δt used for the history increment (0 in the initial force evaluation, as LAMMPS's setup).
    pub hist_dt: Real,
    pub clamp: bool,
    pub cap: bool,
    pub rolling: RollingMode,
    pub omega_min: Real,
    pub max_contacts: Real,
    pub lever_to_point: bool,
    /// n_max Δt (ω₀ = n_max μ_r |F_n| Δt / I).
    pub rolling_k: Real,
    /// 1/(n_max Δt).
    pub rolling_lin: Real,
    /// The minimum image of the pair branches, in a periodic box (`None`: no periodic axis).
    pub image: Option<crate::periodic::MinimumImage>,
}

impl StepConstants {
    pub fn new(o: &ContactOptions, dt: Real) -> Self {
        StepConstants {
            dt,
            hist_dt: dt,
            clamp: o.clamp_normal,
            cap: o.coulomb_cap,
            rolling: o.rolling,
            omega_min: o.rolling_omega_min,
            max_contacts: o.rolling_max_contacts,
            lever_to_point: o.lever_to_contact_point,
            rolling_k: o.rolling_max_contacts * dt,
            rolling_lin: 1.0 / (o.rolling_max_contacts * dt),
            image: None,
        }
    }
}
