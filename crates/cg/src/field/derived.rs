//! The derived fields of docs/method.md §13 (velocity gradient, strain rate, pressure, μ, I,
//! granular temperatures, fabric, coordination, the normal/tangential split of T_c), formed
//! from the pass sums, and the sums of the gradient pass they need beyond passes 1 and 2.
//!
//! Conventions: tensors row-major, first index first (grad_u_ab = ∂_a u_b, the divergence
//! index first as everywhere in docs/method.md §1); T is tension positive, so p = −tr(T)/3 is
//! positive in compression. Everything here is in the probe's basis, like the sums it reads.
//! Ratios are NaN where their denominator is 0 (ρ = 0, p = 0, no particles); I is NaN where
//! p ≤ 0 (a tensile state has no inertial number).

use crate::field::sums::{flat, DensitySums, FluxSums};
use crate::field::Field;
use grainfield_core::math::{rotate_tensor, rotate_vector, Tensor3, TENSOR_ZERO};
use grainfield_core::Vec3;

/// Sums of the gradient pass over the density entries (particles, periodic copies and,
/// when on, mirror images), with ∇_r h(r_i − r) = −∇φ(r_i − r) from the kernel's exact
/// derivative and the time weights w_k folded in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedSums {
    /// ∂_a ρ = −Σ h′ m (h′ = ∇φ).
    pub density_gradient: Vec3,
    /// ∂_a(ρu_b) = −Σ m (∇φ)_a v_b.
    pub momentum_gradient: Tensor3,
    /// Σ h m_i d_i (d_i = 2R_i): ρ times the mass-weighted mean diameter.
    pub diameter: f64,
}

impl Default for DerivedSums {
    fn default() -> Self {
        DerivedSums {
            density_gradient: Vec3::ZERO,
            momentum_gradient: TENSOR_ZERO,
            diameter: 0.0,
        }
    }
}

impl DerivedSums {
    /// Adds `other` scaled by `w`.
    pub(crate) fn add_scaled(&mut self, other: &DerivedSums, w: f64) {
        self.density_gradient += w * other.density_gradient;
        for (a, b) in self.momentum_gradient.iter_mut().zip(&other.momentum_gradient) {
            for (a, b) in a.iter_mut().zip(b) {
                *a += w * b;
            }
        }
        self.diameter += w * other.diameter;
    }

    /// Rotates the vector and tensor sums from Cartesian components into the basis `q`.
    pub(crate) fn rotate(&mut self, q: &Tensor3) {
        self.density_gradient = rotate_vector(q, self.density_gradient);
        self.momentum_gradient = rotate_tensor(q, &self.momentum_gradient);
    }

    /// grad_u_ab = ∂_a u_b = (∂_a(ρu_b) − u_b ∂_aρ)/ρ, the exact derivative of u = ρu/ρ.
    pub fn velocity_gradient(&self, d: &DensitySums) -> Tensor3 {
        let u = d.velocity();
        let mut g = TENSOR_ZERO;
        for (a, row) in g.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = (self.momentum_gradient[a][b] - u[b] * self.density_gradient[a]) / d.mass;
            }
        }
        g
    }
}

/// D = ½(G + Gᵀ) (`sign` = +1) or W = ½(G − Gᵀ) (`sign` = −1).
fn symmetric_part(g: &Tensor3, sign: f64) -> Tensor3 {
    let mut out = TENSOR_ZERO;
    for (a, row) in out.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = 0.5 * (g[a][b] + sign * g[b][a]);
        }
    }
    out
}

fn trace(t: &Tensor3) -> f64 {
    t[0][0] + t[1][1] + t[2][2]
}

/// A − (tr A/3) 1.
fn deviator(t: &Tensor3) -> Tensor3 {
    let third = trace(t) / 3.0;
    let mut out = *t;
    for (a, row) in out.iter_mut().enumerate() {
        row[a] -= third;
    }
    out
}

/// A:A = Σ_ab A_ab A_ab.
fn double_dot(t: &Tensor3) -> f64 {
    t.iter().flatten().map(|v| v * v).sum()
}

fn sub(a: &Tensor3, b: &Tensor3) -> Tensor3 {
    let mut out = *a;
    for (row, b) in out.iter_mut().zip(b) {
        for (v, b) in row.iter_mut().zip(b) {
            *v -= b;
        }
    }
    out
}

/// √(2 D′:D′).
fn shear_rate(g: &DerivedSums, d: &DensitySums) -> f64 {
    let dev = deviator(&symmetric_part(&g.velocity_gradient(d), 1.0));
    (2.0 * double_dot(&dev)).sqrt()
}

/// p = −tr(T)/3.
fn pressure(f: &FluxSums) -> f64 {
    -trace(&f.stress()) / 3.0
}

/// √(τ:τ/2), τ = T + p1 the deviator of T.
fn shear_stress(f: &FluxSums) -> f64 {
    (0.5 * double_dot(&deviator(&f.stress()))).sqrt()
}

/// The values of a derived field (docs/method.md §13); nothing for the fields of §3.
pub(crate) fn derived_values(field: Field, d: &DensitySums, f: &FluxSums, g: &DerivedSums, out: &mut Vec<f64>) {
    match field {
        Field::GradU => out.extend(flat(&g.velocity_gradient(d))),
        Field::StrainRate => out.extend(flat(&symmetric_part(&g.velocity_gradient(d), 1.0))),
        Field::Spin => out.extend(flat(&symmetric_part(&g.velocity_gradient(d), -1.0))),
        Field::ShearRate => out.push(shear_rate(g, d)),
        Field::Pressure => out.push(pressure(f)),
        Field::DeviatoricStress => out.extend(flat(&deviator(&f.stress()))),
        Field::ShearStress => out.push(shear_stress(f)),
        Field::StressRatio => out.push(shear_stress(f) / pressure(f)),
        Field::InertialNumber => {
            // d̄ = Σ h m d / Σ h m (mass-weighted), ρ_p = Σ h m / Σ h V (the particles' own).
            let p = pressure(f);
            let mean_diameter = g.diameter / d.mass;
            let solid_density = d.mass / d.volume;
            let i = if p > 0.0 {
                shear_rate(g, d) * mean_diameter / (p / solid_density).sqrt()
            } else {
                f64::NAN
            };
            out.push(i)
        }
        Field::GranularTemperature => out.push(f.velocity_fluctuation / (3.0 * d.mass)),
        Field::RotationalTemperature => out.push(f.spin_fluctuation / (3.0 * d.mass)),
        Field::Fabric => out.extend(flat(&f.fabric)),
        Field::Coordination => out.push(2.0 * f.contact_number / d.number),
        Field::TCNormal => out.extend(flat(&f.stress_contact_normal)),
        Field::TCTangential => out.extend(flat(&sub(&f.stress_contact, &f.stress_contact_normal))),
        _ => {}
    }
}
