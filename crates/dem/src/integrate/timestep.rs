//! Time-step checks: the Rayleigh time and the Hertz contact time.
//!
//! - Rayleigh time T_R = π R √(ρ/G)/(0.1631 ν + 0.8766), G = E/(2(1 + ν)): the time a
//!   Rayleigh surface wave needs to cross a particle. Criterion: Δt ≤ 0.2 T_R.
//! - Hertz contact time of two spheres meeting at speed v (undamped, Johnson's *Contact
//!   Mechanics* §11.4): t_c = 2.868 (m*²/(R* E*² v))^{1/5}. Criterion: Δt ≤ t_c/20 (at least 20
//!   steps per collision) at a typical impact speed.
//!
//! For the paper's hopper (R = 0.5, ρ = 6/π, E = 5·10⁴, ν = 0.3, v = 1): T_R = 0.0169,
//! t_c = 0.048, Δt = 0.001 passes both.

use grainfield_core::Real;

/// Largest Δt / T_R before a warning.
pub const RAYLEIGH_FRACTION: Real = 0.2;
/// Largest Δt / t_c before a warning.
pub const CONTACT_FRACTION: Real = 0.05;

/// Rayleigh time of a sphere of radius `radius`, density `density`, modulus `e`, ratio `nu`.
pub fn rayleigh_time(radius: Real, density: Real, e: Real, nu: Real) -> Real {
    let g = e / (2.0 * (1.0 + nu));
    std::f64::consts::PI * radius * (density / g).sqrt() / (0.1631 * nu + 0.8766)
}

/// Undamped Hertz contact time for effective mass `m`, radius `r`, modulus `e_star`, impact
/// speed `v`.
pub fn hertz_contact_time(m: Real, r: Real, e_star: Real, v: Real) -> Real {
    2.868 * (m * m / (r * e_star * e_star * v)).powf(0.2)
}

/// A time-step warning.
#[derive(Clone, Debug, PartialEq)]
pub enum TimestepWarning {
    /// Δt exceeds [`RAYLEIGH_FRACTION`] of the Rayleigh time.
    Rayleigh {
        /// The step.
        dt: Real,
        /// The Rayleigh time of the smallest particle.
        rayleigh_time: Real,
    },
    /// Δt exceeds [`CONTACT_FRACTION`] of the contact time.
    ContactTime {
        /// The step.
        dt: Real,
        /// The contact time.
        contact_time: Real,
        /// The impact speed it was computed for.
        impact_speed: Real,
    },
}

impl std::fmt::Display for TimestepWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimestepWarning::Rayleigh { dt, rayleigh_time } => write!(
                f,
                "time step {dt} exceeds {RAYLEIGH_FRACTION} of the Rayleigh time {rayleigh_time:.4e} (Δt/T_R = {:.3})",
                dt / rayleigh_time
            ),
            TimestepWarning::ContactTime {
                dt,
                contact_time,
                impact_speed,
            } => write!(
                f,
                "time step {dt} gives only {:.1} steps per collision (Hertz contact time {contact_time:.4e} at impact speed {impact_speed}); at least {} are advised",
                contact_time / dt,
                (1.0 / CONTACT_FRACTION).round()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the numbers quoted in the module head for the paper's hopper.
    #[test]
    fn paper_hopper_times() {
        let tr = rayleigh_time(0.5, 6.0 / std::f64::consts::PI, 5e4, 0.3);
        assert!((tr - 0.0169).abs() < 1e-4, "{tr}");
        let e_star = 5e4 / (2.0 * (1.0 - 0.09));
        let tc = hertz_contact_time(0.5, 0.25, e_star, 1.0);
        assert!((tc - 0.048).abs() < 1e-3, "{tc}");
    }
}
