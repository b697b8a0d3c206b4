//! Per-probe sums of the two passes, and the arithmetic that turns them into fields.
//!
//! Pass 1 gives the densities Σ h m, Σ h m v, Σ h I, Σ h I ω, Σ h E_i, Σ h ε_i, Σ h H_i and
//! from them u, ι, ω (docs/method.md §3). Pass 2 needs u and ω at the probe (or at each
//! particle) for the fluctuations v′ = v − u, ω′ = ω_i − ω and adds the fluctuation and
//! contact sums. The averager accumulates the sums of a sample in Cartesian components and
//! rotates them once into the probe's local basis (see [`crate::probe`]); a probe's sums, and
//! the fields derived from them here, are in that basis.
//!
//! The methods here are the only place where sums are scaled, rotated or combined, so that
//! both traversals of the averager do that arithmetic in the same order.

use crate::field::derived::{derived_values, DerivedSums};
use crate::field::Field;
use crate::probe::IDENTITY;
use grainfield_core::math::{rotate_tensor, rotate_vector, Tensor3, TENSOR_ZERO};
use grainfield_core::Vec3;

/// Sums of pass 1 (densities).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensitySums {
    /// ρ = Σ h m.
    pub mass: f64,
    /// ρu = Σ h m v.
    pub momentum: Vec3,
    /// ρι = Σ h I.
    pub inertia: f64,
    /// ρι·ω = Σ h I ω_i.
    pub spin: Vec3,
    /// ρE = Σ h (ε + K_i).
    pub energy: f64,
    /// ρU = Σ h ε.
    pub intrinsic: f64,
    /// ρη = Σ h H.
    pub heat: f64,
    /// Number density n = Σ h.
    pub number: f64,
    /// Solid fraction Σ h V_i, V_i = (4/3)πR_i³ (each particle's own volume).
    pub volume: f64,
}

impl DensitySums {
    /// u = ρu/ρ (NaN where ρ = 0).
    pub fn velocity(&self) -> Vec3 {
        self.momentum / self.mass
    }

    /// ω = (ρι)⁻¹ ρι·ω (NaN where ρ = 0).
    pub fn spin_velocity(&self) -> Vec3 {
        self.spin / self.inertia
    }

    /// Adds `other` scaled by `w`.
    pub fn add_scaled(&mut self, other: &DensitySums, w: f64) {
        self.mass += w * other.mass;
        self.momentum += w * other.momentum;
        self.inertia += w * other.inertia;
        self.spin += w * other.spin;
        self.energy += w * other.energy;
        self.intrinsic += w * other.intrinsic;
        self.heat += w * other.heat;
        self.number += w * other.number;
        self.volume += w * other.volume;
    }

    /// Rotates the vector sums (ρu, ρι·ω) from Cartesian components into the basis `q`.
    pub(crate) fn rotate(&mut self, q: &Tensor3) {
        self.momentum = rotate_vector(q, self.momentum);
        self.spin = rotate_vector(q, self.spin);
    }

    /// ι = ρι/ρ (NaN where ρ = 0).
    pub(crate) fn inertia_per_mass(&self) -> f64 {
        self.inertia / self.mass
    }
}

/// Sums of pass 2 (fluctuations and contacts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluxSums {
    /// Σ h (m v′·v′ + I ω′·ω′) = 2ρK′.
    pub fluctuation_energy: f64,
    /// T_kin = −Σ h m v′⊗v′.
    pub stress_kinetic: Tensor3,
    /// T_c = Σ ψ d⊗f.
    pub stress_contact: Tensor3,
    /// M_kin = −Σ h v′⊗(I ω_i).
    pub couple_kinetic: Tensor3,
    /// M_c = ½ Σ ψ d⊗(m_ij − m_ji).
    pub couple_contact: Tensor3,
    /// M′ = ½ Σ (m_ij + m_ji)(h_i + h_j).
    pub spin_supply: Vec3,
    /// Kinetic part of q_E.
    pub energy_flux_kinetic: Vec3,
    /// Contact part of q_E.
    pub energy_flux_contact: Vec3,
    /// Γ = ½ Σ (h_i + h_j)(W_ij + W_ji + Q_ij + Q_ji).
    pub energy_source: f64,
    /// T_b: wall rays (Zhu–Yu) or branches to the contact point (Weinhart).
    pub stress_boundary: Tensor3,
    /// M_b likewise with the wall torques.
    pub couple_boundary: Tensor3,
    /// Wall part of q_E.
    pub energy_flux_boundary: Vec3,
    /// Weinhart's t = Σ f_i^b φ(c_i^b − r).
    pub force_density: Vec3,
    /// Weinhart's torque density Σ m_i^b φ(c_i^b − r).
    pub torque_density: Vec3,
    /// Σ h m v′·v′ (3ρ T_gran; with images when they are on, like K′).
    pub velocity_fluctuation: f64,
    /// Σ h I ω′·ω′ (3ρ T_gran_rot; likewise).
    pub spin_fluctuation: f64,
    /// Contact fabric Σ ψ n̂⊗n̂ (n̂ = d_ij/|d_ij|).
    pub fabric: Tensor3,
    /// Contact number density Σ ψ (the trace of the fabric, summed on its own).
    pub contact_number: f64,
    /// Normal-force part of T_c: Σ ψ d⊗(f·n̂)n̂.
    pub stress_contact_normal: Tensor3,
}

/// Balance residual sums (plain kernel, exact derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceSums {
    /// ∂_tρ + ∇·(ρu).
    pub mass: f64,
    /// ∂_t(ρu) + ∇·(ρu⊗u) − ∇·T − ρg (− t).
    pub momentum: Vec3,
    /// ∂_t(ρι·ω) + ∇·(u⊗ρι·ω) − ∇·M − M′ (− tq).
    pub angular: Vec3,
    /// ∂_t(ρE) + ∇·(uρE) − ∇·(T·u + M·ω) − ∇·q_E − ρg·u − ρη − Γ, from the item sums of
    /// docs/method.md §9 (with images for every field, minus the image body force's power
    /// Σ″ h″ m (Rg − g)·v″ as well).
    pub energy: f64,
    /// The image body force b_image = Σ h″ m (R g − g) of images for every field (in the
    /// momentum residual; zero otherwise).
    pub image_force: Vec3,
    /// The unopposed wall traction t_image = Σ h″ 2 f_t of images for every field (in the
    /// momentum residual; zero otherwise).
    pub image_traction: Vec3,
}

impl Default for BalanceSums {
    fn default() -> Self {
        BalanceSums {
            mass: 0.0,
            momentum: Vec3::ZERO,
            angular: Vec3::ZERO,
            energy: 0.0,
            image_force: Vec3::ZERO,
            image_traction: Vec3::ZERO,
        }
    }
}

impl Default for FluxSums {
    fn default() -> Self {
        FluxSums {
            fluctuation_energy: 0.0,
            stress_kinetic: TENSOR_ZERO,
            stress_contact: TENSOR_ZERO,
            couple_kinetic: TENSOR_ZERO,
            couple_contact: TENSOR_ZERO,
            spin_supply: Vec3::ZERO,
            energy_flux_kinetic: Vec3::ZERO,
            energy_flux_contact: Vec3::ZERO,
            energy_source: 0.0,
            stress_boundary: TENSOR_ZERO,
            couple_boundary: TENSOR_ZERO,
            energy_flux_boundary: Vec3::ZERO,
            force_density: Vec3::ZERO,
            torque_density: Vec3::ZERO,
            velocity_fluctuation: 0.0,
            spin_fluctuation: 0.0,
            fabric: TENSOR_ZERO,
            contact_number: 0.0,
            stress_contact_normal: TENSOR_ZERO,
        }
    }
}

impl FluxSums {
    /// Adds `other` scaled by `w`.
    pub(crate) fn add_scaled(&mut self, other: &FluxSums, w: f64) {
        self.fluctuation_energy += w * other.fluctuation_energy;
        for (a, b) in [
            (&mut self.stress_kinetic, &other.stress_kinetic),
            (&mut self.stress_contact, &other.stress_contact),
            (&mut self.couple_kinetic, &other.couple_kinetic),
            (&mut self.couple_contact, &other.couple_contact),
            (&mut self.stress_boundary, &other.stress_boundary),
            (&mut self.couple_boundary, &other.couple_boundary),
            (&mut self.fabric, &other.fabric),
            (&mut self.stress_contact_normal, &other.stress_contact_normal),
        ] {
            for k in 0..3 {
                for l in 0..3 {
                    a[k][l] += w * b[k][l];
                }
            }
        }
        self.spin_supply += w * other.spin_supply;
        self.energy_flux_kinetic += w * other.energy_flux_kinetic;
        self.energy_flux_contact += w * other.energy_flux_contact;
        self.energy_flux_boundary += w * other.energy_flux_boundary;
        self.energy_source += w * other.energy_source;
        self.force_density += w * other.force_density;
        self.torque_density += w * other.torque_density;
        self.velocity_fluctuation += w * other.velocity_fluctuation;
        self.spin_fluctuation += w * other.spin_fluctuation;
        self.contact_number += w * other.contact_number;
    }

    /// Rotates every tensor and vector sum from Cartesian components into the basis `q`
    /// (left as it is for the identity, so that a point probe keeps its sums to the bit).
    pub(crate) fn rotate(&mut self, q: &Tensor3) {
        if *q == IDENTITY {
            return;
        }
        for t in [
            &mut self.stress_kinetic,
            &mut self.stress_contact,
            &mut self.couple_kinetic,
            &mut self.couple_contact,
            &mut self.stress_boundary,
            &mut self.couple_boundary,
            &mut self.fabric,
            &mut self.stress_contact_normal,
        ] {
            *t = rotate_tensor(q, t);
        }
        for v in [
            &mut self.spin_supply,
            &mut self.energy_flux_kinetic,
            &mut self.energy_flux_contact,
            &mut self.energy_flux_boundary,
            &mut self.force_density,
            &mut self.torque_density,
        ] {
            *v = rotate_vector(q, *v);
        }
    }

    /// T = T_kin + T_c + T_b.
    pub(crate) fn stress(&self) -> Tensor3 {
        add3(&self.stress_kinetic, &self.stress_contact, &self.stress_boundary)
    }

    /// M = M_kin + M_c + M_b.
    pub(crate) fn couple(&self) -> Tensor3 {
        add3(&self.couple_kinetic, &self.couple_contact, &self.couple_boundary)
    }

    /// q_E: its kinetic, contact and wall parts.
    pub(crate) fn energy_flux(&self) -> Vec3 {
        self.energy_flux_kinetic + self.energy_flux_contact + self.energy_flux_boundary
    }

    /// K′ = ½ Σ h (m v′·v′ + I ω′·ω′) / ρ, with ρ from pass 1 (NaN where ρ = 0).
    pub(crate) fn fluctuation_energy_per_mass(&self, d: &DensitySums) -> f64 {
        0.5 * self.fluctuation_energy / d.mass
    }
}

impl BalanceSums {
    /// Adds the Cartesian residual sums `other`, rotated into the basis `q` and scaled by `w`.
    pub(crate) fn add_rotated(&mut self, other: &BalanceSums, q: &Tensor3, w: f64) {
        self.mass += w * other.mass;
        self.momentum += w * rotate_vector(q, other.momentum);
        self.angular += w * rotate_vector(q, other.angular);
        self.image_force += w * rotate_vector(q, other.image_force);
        self.image_traction += w * rotate_vector(q, other.image_traction);
        self.energy += w * other.energy;
    }
}

/// `acc += w a⊗b`.
#[inline]
pub fn add_outer(acc: &mut Tensor3, w: f64, a: Vec3, b: Vec3) {
    let wa = a * w;
    for (k, row) in acc.iter_mut().enumerate() {
        row[0] += wa[k] * b.x;
        row[1] += wa[k] * b.y;
        row[2] += wa[k] * b.z;
    }
}

fn add(a: &Tensor3, b: &Tensor3) -> Tensor3 {
    let mut out = *a;
    for k in 0..3 {
        for l in 0..3 {
            out[k][l] += b[k][l];
        }
    }
    out
}

fn add3(a: &Tensor3, b: &Tensor3, c: &Tensor3) -> Tensor3 {
    add(&add(a, b), c)
}

pub(crate) fn flat(t: &Tensor3) -> [f64; 9] {
    [
        t[0][0], t[0][1], t[0][2], t[1][0], t[1][1], t[1][2], t[2][0], t[2][1], t[2][2],
    ]
}

/// The values of one field from the sums (`particle_density` converts ρ to φ; `None`: φ from
/// each particle's own volume, for mixed material densities).
pub fn field_values(
    field: Field,
    d: &DensitySums,
    f: &FluxSums,
    b: &BalanceSums,
    g: &DerivedSums,
    particle_density: Option<f64>,
    out: &mut Vec<f64>,
) {
    let u = d.velocity();
    let w = d.spin_velocity();
    let iota = d.inertia_per_mass();
    match field {
        Field::Rho => out.push(d.mass),
        Field::Phi => out.push(particle_density.map_or(d.volume, |rho_p| d.mass / rho_p)),
        Field::U => out.extend(u.to_array()),
        Field::Iota => out.push(iota),
        Field::Omega => out.extend(w.to_array()),
        Field::K => out.push(0.5 * (u.length_squared() + iota * w.length_squared())),
        Field::Kf => out.push(f.fluctuation_energy_per_mass(d)),
        Field::E => out.push(d.energy / d.mass),
        Field::UInt => out.push(d.intrinsic / d.mass),
        Field::T => out.extend(flat(&f.stress())),
        Field::TKin => out.extend(flat(&f.stress_kinetic)),
        Field::TC => out.extend(flat(&f.stress_contact)),
        Field::M => out.extend(flat(&f.couple())),
        Field::MKin => out.extend(flat(&f.couple_kinetic)),
        Field::MC => out.extend(flat(&f.couple_contact)),
        Field::TB => out.extend(flat(&f.stress_boundary)),
        Field::MB => out.extend(flat(&f.couple_boundary)),
        Field::ForceDensity => out.extend(f.force_density.to_array()),
        Field::TorqueDensity => out.extend(f.torque_density.to_array()),
        Field::ResMass => out.push(b.mass),
        Field::ResMom => out.extend(b.momentum.to_array()),
        Field::ResAng => out.extend(b.angular.to_array()),
        Field::ImageForce => out.extend(b.image_force.to_array()),
        Field::ImageTraction => out.extend(b.image_traction.to_array()),
        Field::ResEnergy => out.push(b.energy),
        Field::Mp => out.extend(f.spin_supply.to_array()),
        Field::QE => out.extend(f.energy_flux().to_array()),
        Field::Gamma => out.push(f.energy_source),
        Field::Eta => out.push(d.heat / d.mass),
        derived => derived_values(derived, d, f, g, out),
    }
}

/// One probe's row: `row` (its start, such as the time and coordinates) extended by the
/// values of `fields` in order, from its sums.
pub(crate) fn field_row(
    mut row: Vec<f64>,
    fields: &[Field],
    d: &DensitySums,
    f: &FluxSums,
    b: &BalanceSums,
    g: &DerivedSums,
    particle_density: Option<f64>,
) -> Vec<f64> {
    for field in fields {
        field_values(*field, d, f, b, g, particle_density, &mut row);
    }
    row
}
