//! Which sums, passes and items the requested fields need ([`Needs`]), decided once when the
//! averager is built; frame preparation and both traversals skip what no field asks for.

use crate::boundary::Treatment;
use crate::error::CgError;
use crate::field::slots::{DensityLayout, FluxLayout};
use crate::field::Field;
use crate::probe::ProbeSet;

/// What the requested fields need computed.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Needs {
    /// Pass 2 at all.
    pub(super) fluxes: bool,
    /// Which kinetic (particle) sums of pass 2.
    pub(super) kinetic: KineticNeeds,
    /// Pair contact sums with ψ (T_c, M_c, q_E).
    pub(super) contact_stress: bool,
    /// Pair torques (M_c, M′, q_E, Γ).
    pub(super) torques: bool,
    /// Pair point weights h_i + h_j (M′, Γ).
    pub(super) contact_sources: bool,
    /// Contact powers (q_E, Γ).
    pub(super) powers: bool,
    /// Wall terms (T_b, M_b, t, tq, wall part of q_E).
    pub(super) walls: bool,
    /// Wall torques.
    pub(super) wall_torques: bool,
    /// Balance residuals.
    pub(super) balance: bool,
    /// The gradient pass (∇ρ, ∇(ρu), Σ h m d) of the derived fields (docs/method.md §13).
    pub(super) gradients: bool,
    /// Contact fabric Σ ψ n̂⊗n̂ and contact number density Σ ψ.
    pub(super) contact_fabric: bool,
    /// The normal-force part of T_c.
    pub(super) contact_normal: bool,
    /// Which pass-1 sums the item-major traversal keeps by slot (and its terms add).
    pub(super) density: DensityLayout,
}

impl Needs {
    /// The needs of `fields` under the wall treatment `treatment` (no wall terms without one).
    pub(super) fn of(fields: &[Field], treatment: Treatment) -> Self {
        let mut n = Needs::default();
        for f in fields {
            match f {
                Field::Kf => {
                    n.fluxes = true;
                    n.kinetic.fluctuation_energy = true;
                }
                Field::TKin => {
                    n.fluxes = true;
                    n.kinetic.stress = true;
                }
                Field::MKin => {
                    n.fluxes = true;
                    n.kinetic.couple = true;
                }
                Field::T | Field::TC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    if *f == Field::T {
                        n.walls = true;
                        n.kinetic.stress = true;
                    }
                }
                Field::M | Field::MC => {
                    n.fluxes = true;
                    n.contact_stress = true;
                    n.torques = true;
                    if *f == Field::M {
                        n.walls = true;
                        n.wall_torques = true;
                        n.kinetic.couple = true;
                    }
                }
                Field::TB | Field::ForceDensity => {
                    n.fluxes = true;
                    n.walls = true;
                }
                Field::MB | Field::TorqueDensity => {
                    n.fluxes = true;
                    n.walls = true;
                    n.wall_torques = true;
                }
                Field::Mp => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.torques = true;
                }
                Field::QE => {
                    n.fluxes = true;
                    n.kinetic.energy_flux = true;
                    n.contact_stress = true;
                    n.torques = true;
                    n.powers = true;
                    n.walls = true;
                    n.wall_torques = true;
                }
                Field::Gamma => {
                    n.fluxes = true;
                    n.contact_sources = true;
                    n.powers = true;
                    n.torques = true;
                }
                Field::ResMass | Field::ResMom | Field::ImageForce | Field::ImageTraction => n.balance = true,
                Field::ResAng => {
                    n.balance = true;
                    n.torques = true;
                    n.wall_torques = true;
                }
                Field::ResEnergy => {
                    n.balance = true;
                    n.torques = true;
                    n.powers = true;
                    n.wall_torques = true;
                }
                _ => n.add_derived(*f),
            }
        }
        if n.balance {
            n.walls = true;
        }
        n.density = density_layout(fields, &n);
        if treatment == Treatment::None {
            n.walls = false;
        }
        n
    }
}

/// The pass-1 sums `fields` read, with the needs `n` of pass 2: ρ and ρu always (u, and the
/// ratios by ρ), ρι and ρι·ω when a field or a pass-2 term reads ω (ω′ in K′, T_gran_rot and
/// the kinetic q_E; the contact and wall powers), the rest only for the fields that read them.
fn density_layout(fields: &[Field], n: &Needs) -> DensityLayout {
    let any = |fs: &[Field]| fields.iter().any(|f| fs.contains(f));
    let k = n.kinetic;
    let spin = any(&[Field::Iota, Field::Omega, Field::K])
        || k.fluctuation_energy
        || k.spin_fluctuation
        || k.energy_flux
        || n.powers
        || n.walls;
    DensityLayout {
        mass: true,
        momentum: true,
        inertia: spin,
        spin,
        energy: any(&[Field::E]),
        intrinsic: any(&[Field::UInt]),
        heat: any(&[Field::Eta]),
        number: any(&[Field::Coordination]),
        volume: any(&[Field::Phi, Field::InertialNumber]),
    }
}

impl Needs {
    /// The needs of a derived field of docs/method.md §13 (nothing for the others).
    fn add_derived(&mut self, f: Field) {
        let stress = |n: &mut Needs| {
            n.fluxes = true;
            n.contact_stress = true;
            n.walls = true;
            n.kinetic.stress = true;
        };
        match f {
            Field::GradU | Field::StrainRate | Field::Spin | Field::ShearRate => self.gradients = true,
            Field::Pressure | Field::DeviatoricStress | Field::ShearStress | Field::StressRatio => stress(self),
            Field::InertialNumber => {
                stress(self);
                self.gradients = true;
            }
            Field::GranularTemperature => {
                self.fluxes = true;
                self.kinetic.velocity_fluctuation = true;
            }
            Field::RotationalTemperature => {
                self.fluxes = true;
                self.kinetic.spin_fluctuation = true;
            }
            Field::Fabric | Field::Coordination => {
                self.fluxes = true;
                self.contact_stress = true;
                self.contact_fabric = true;
            }
            Field::TCNormal | Field::TCTangential => {
                self.fluxes = true;
                self.contact_stress = true;
                self.contact_normal = true;
            }
            _ => {}
        }
    }

    /// Refuses fields the probes cannot give: the balance residuals are derivatives at a
    /// point, which a footprint that integrates a direction out does not have.
    pub(super) fn check(&self, probes: &ProbeSet) -> Result<(), CgError> {
        if self.gradients && !probes.footprint().is_point() {
            return Err(CgError::Probes(
                "velocity gradients (grad_u, D, W, shear_rate, I) are computed at point probes; a grid with n = 1 in \
                 a direction integrates it out (use n > 1 there, or point or cylindrical probes)"
                    .into(),
            ));
        }
        if self.balance && !probes.footprint().is_point() {
            return Err(CgError::Probes(
                "balance residuals are computed at point probes; a grid with n = 1 in a direction integrates it out \
                 (use n > 1 there, or point or cylindrical probes)"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Whether pass 2 visits the pair contacts.
    pub(super) fn contact_fluxes(&self) -> bool {
        self.contact_stress || self.contact_sources
    }

    /// Contact terms that need both particles of a contact (torques, powers, end-point
    /// weights): not defined for a contact end (partial averages, `crate::species`).
    pub(super) fn needs_both_ends(&self) -> bool {
        self.torques || self.powers || self.contact_sources
    }

    /// Whether a prepared frame needs its pair contacts (branches, cell list).
    pub(super) fn contacts(&self) -> bool {
        self.contact_stress || self.contact_sources || self.balance
    }

    /// For a frame with mirror images (`imaged`) or without: the energy-like sums the images
    /// carry (K′ and the granular temperatures, which see the same entries as ρ), and the
    /// kinetic sums the particles themselves owe (those only when there are no images).
    pub(super) fn kinetic_for(&self, imaged: bool) -> (KineticNeeds, KineticNeeds) {
        let kinetic = self.kinetic;
        let images = KineticNeeds {
            fluctuation_energy: kinetic.fluctuation_energy && imaged,
            velocity_fluctuation: kinetic.velocity_fluctuation && imaged,
            spin_fluctuation: kinetic.spin_fluctuation && imaged,
            ..KineticNeeds::default()
        };
        let plain = KineticNeeds {
            fluctuation_energy: kinetic.fluctuation_energy && !imaged,
            velocity_fluctuation: kinetic.velocity_fluctuation && !imaged,
            spin_fluctuation: kinetic.spin_fluctuation && !imaged,
            ..kinetic
        };
        (images, plain)
    }

    /// The pass-2 sums the item-major traversal keeps a slot array of under the wall
    /// treatment `treatment`: every sum a term of `terms.rs` can write under these needs, and
    /// no other. The conditions restate those of the terms: a contact's ψ terms (T_c, M_c, the
    /// fabric, the normal part, the contact part of q_E) only with ψ computed, its h_i + h_j
    /// terms (M′, Γ) only with the end-point weights, the powers only in frames prepared with
    /// them; a wall's ray terms with the wall sums, its contact-point terms (t, tq) only for
    /// Weinhart's branches.
    pub(super) fn flux_layout(&self, treatment: Treatment) -> FluxLayout {
        let k = self.kinetic;
        let psi = self.contact_stress;
        let ends = self.contact_sources;
        let walls = self.walls;
        FluxLayout {
            fluctuation_energy: k.fluctuation_energy,
            stress_kinetic: k.stress,
            couple_kinetic: k.couple,
            energy_flux_kinetic: k.energy_flux,
            velocity_fluctuation: k.velocity_fluctuation,
            spin_fluctuation: k.spin_fluctuation,
            stress_contact: psi,
            couple_contact: psi && self.torques,
            fabric: psi && self.contact_fabric,
            contact_number: psi && self.contact_fabric,
            stress_contact_normal: psi && self.contact_normal,
            energy_flux_contact: psi && self.powers,
            spin_supply: ends,
            energy_source: ends && self.powers,
            stress_boundary: walls,
            couple_boundary: walls,
            energy_flux_boundary: walls,
            force_density: walls && treatment == Treatment::Weinhart,
            torque_density: walls && treatment == Treatment::Weinhart,
        }
    }

    /// The pair-contact sums the fields need.
    pub(super) fn contact(&self) -> ContactNeeds {
        ContactNeeds {
            stress: self.contact_stress,
            torques: self.torques,
            sources: self.contact_sources,
            fabric: self.contact_fabric,
            normal: self.contact_normal,
        }
    }
}

/// Which kinetic (particle) sums of pass 2 the fields need.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct KineticNeeds {
    /// K′ (2ρK′ = Σ h (m v′·v′ + I ω′·ω′)).
    pub fluctuation_energy: bool,
    /// T_kin.
    pub stress: bool,
    /// M_kin.
    pub couple: bool,
    /// The kinetic part of q_E.
    pub energy_flux: bool,
    /// Σ h m v′·v′ (T_gran).
    pub velocity_fluctuation: bool,
    /// Σ h I ω′·ω′ (T_gran_rot).
    pub spin_fluctuation: bool,
}

impl KineticNeeds {
    /// Any of them.
    pub fn any(&self) -> bool {
        self.fluctuation_energy
            || self.stress
            || self.couple
            || self.energy_flux
            || self.velocity_fluctuation
            || self.spin_fluctuation
    }
}

/// Which pair-contact sums the fields need.
#[derive(Clone, Copy, Debug)]
pub(super) struct ContactNeeds {
    /// T_c (and q_E, M_c): the segment weight ψ.
    pub stress: bool,
    /// M_c.
    pub torques: bool,
    /// M′, Γ: the end-point weights h_i + h_j.
    pub sources: bool,
    /// The fabric Σ ψ n̂⊗n̂ and Σ ψ (with ψ from `stress`).
    pub fabric: bool,
    /// The normal-force part of T_c (with ψ from `stress`).
    pub normal: bool,
}
