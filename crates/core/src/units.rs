//! Units: one internal system, conversions only at the edges.
//!
//! Inside grainfield every quantity is in **reduced units** (docs/method.md §1): particle diameter
//! d = 1, particle mass m = 1, gravity g = 1. Derived units: time √(d/g), velocity √(gd), force
//! mg, stress mg/d², couple stress mg/d, mass density m/d³, energy per mass g d. With
//! m = π ρ_p d³/6 the particle density is ρ_p = 6/π in these units, and the paper's
//! non-dimensional fields (ρ̄ = ρ/(πρ_p/6), ū = u/√(gd), T̄ = T/(πρ_p d g/6),
//! M̄ = M/(πρ_p d² g/6)) are numerically the reduced values: the two systems differ only in
//! their labels.
//!
//! A [`UnitScales`] holds the SI values of d, m and g, and converts reduced values of a given
//! [`Dimension`] to SI and back.

use crate::math::Real;

/// The SI size of the reduced units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitScales {
    /// Particle diameter d in metres.
    pub length: Real,
    /// Particle mass m in kilograms.
    pub mass: Real,
    /// Gravitational acceleration g in m/s².
    pub gravity: Real,
}

/// Physical dimension of a quantity, as powers of length, mass and time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dimension {
    /// Power of length.
    pub length: i32,
    /// Power of mass.
    pub mass: i32,
    /// Power of time.
    pub time: i32,
}

impl Dimension {
    /// Dimensionless.
    pub const NONE: Dimension = Dimension::new(0, 0, 0);
    /// Length.
    pub const LENGTH: Dimension = Dimension::new(1, 0, 0);
    /// Time.
    pub const TIME: Dimension = Dimension::new(0, 0, 1);
    /// Mass.
    pub const MASS: Dimension = Dimension::new(0, 1, 0);
    /// Mass density, M L⁻³.
    pub const DENSITY: Dimension = Dimension::new(-3, 1, 0);
    /// Velocity, L T⁻¹.
    pub const VELOCITY: Dimension = Dimension::new(1, 0, -1);
    /// Angular velocity, T⁻¹.
    pub const ANGULAR_VELOCITY: Dimension = Dimension::new(0, 0, -1);
    /// Force, M L T⁻².
    pub const FORCE: Dimension = Dimension::new(1, 1, -2);
    /// Torque, M L² T⁻².
    pub const TORQUE: Dimension = Dimension::new(2, 1, -2);
    /// Stress, M L⁻¹ T⁻².
    pub const STRESS: Dimension = Dimension::new(-1, 1, -2);
    /// Couple stress, M T⁻².
    pub const COUPLE_STRESS: Dimension = Dimension::new(0, 1, -2);
    /// Energy per unit mass, L² T⁻².
    pub const SPECIFIC_ENERGY: Dimension = Dimension::new(2, 0, -2);
    /// Inertia per unit mass, L².
    pub const SPECIFIC_INERTIA: Dimension = Dimension::new(2, 0, 0);
    /// Energy flux, M T⁻³.
    pub const ENERGY_FLUX: Dimension = Dimension::new(0, 1, -3);
    /// Power density, M L⁻¹ T⁻³.
    pub const POWER_DENSITY: Dimension = Dimension::new(-1, 1, -3);
    /// Spin supply (torque density), M L⁻¹ T⁻².
    pub const TORQUE_DENSITY: Dimension = Dimension::new(-1, 1, -2);
    /// Heat source per unit mass, L² T⁻³.
    pub const SPECIFIC_POWER: Dimension = Dimension::new(2, 0, -3);

    /// A dimension from its powers of length, mass and time.
    pub const fn new(length: i32, mass: i32, time: i32) -> Self {
        Dimension { length, mass, time }
    }

    /// SI unit symbol, e.g. `kg m^-1 s^-2`.
    pub fn si_symbol(&self) -> String {
        let mut parts = Vec::new();
        for (sym, p) in [("kg", self.mass), ("m", self.length), ("s", self.time)] {
            match p {
                0 => {}
                1 => parts.push(sym.to_string()),
                _ => parts.push(format!("{sym}^{p}")),
            }
        }
        if parts.is_empty() {
            "1".into()
        } else {
            parts.join(" ")
        }
    }
}

impl UnitScales {
    /// Scales from the particle diameter (m), particle material density (kg/m³) and gravity
    /// (m/s²): m = π ρ_p d³/6.
    pub fn from_particle(diameter: Real, particle_density: Real, gravity: Real) -> Self {
        UnitScales {
            length: diameter,
            mass: std::f64::consts::PI * particle_density * diameter.powi(3) / 6.0,
            gravity,
        }
    }

    /// The SI time unit √(d/g).
    pub fn time(&self) -> Real {
        (self.length / self.gravity).sqrt()
    }

    /// The SI value of one reduced unit of dimension `dim`.
    pub fn si_factor(&self, dim: Dimension) -> Real {
        self.length.powi(dim.length) * self.mass.powi(dim.mass) * self.time().powi(dim.time)
    }

    /// Converts a reduced value of dimension `dim` to SI.
    pub fn to_si(&self, value: Real, dim: Dimension) -> Real {
        value * self.si_factor(dim)
    }

    /// Converts an SI value of dimension `dim` to reduced units.
    pub fn from_si(&self, value: Real, dim: Dimension) -> Real {
        value / self.si_factor(dim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/method.md §11: d = 3 mm, ρ_p = 2500 kg/m³: m = 3.534e-5 kg, mg/d² = 38.52 Pa,
    /// √(d/g) = 0.01749 s, E = 5e4 mg/d² = 1.93 MPa.
    #[test]
    fn paper_si_values() {
        let s = UnitScales::from_particle(0.003, 2500.0, 9.81);
        assert!((s.mass - 3.534e-5).abs() < 1e-8);
        assert!((s.si_factor(Dimension::STRESS) - 38.52).abs() < 0.01);
        assert!((s.time() - 0.01749).abs() < 1e-5);
        assert!((s.to_si(5e4, Dimension::STRESS) - 1.93e6).abs() < 0.01e6);
        let v = 1.234;
        assert!((s.from_si(s.to_si(v, Dimension::FORCE), Dimension::FORCE) - v).abs() < 1e-15);
        assert_eq!(Dimension::STRESS.si_symbol(), "kg m^-1 s^-2");
    }
}
