//! Helpers shared by the DEM tests: the paper's contact model and small scenes.
#![allow(dead_code)]

use grainfield_core::wall::plane::Plane;
use grainfield_core::wall::WallShape;
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

/// The paper's material (Table II): E = 5e4, ν = 0.3.
pub const PAPER_MATERIAL: Material = Material {
    youngs_modulus: 5e4,
    poisson_ratio: 0.3,
};

/// An interaction with the given coefficients.
pub fn interaction(mu_s: f64, mu_r: f64, c_n: f64, c_t: f64) -> Interaction {
    Interaction {
        friction: mu_s,
        rolling_friction: mu_r,
        normal_damping: c_n,
        tangential_damping: c_t,
    }
}

/// The paper's model: μ_s 0.6 / 0.3, μ_r 0.001, c_n 0.1, c_t 0.3.
pub fn paper_model() -> ContactModel {
    ContactModel::single(
        PAPER_MATERIAL,
        interaction(0.6, 0.001, 0.1, 0.3),
        interaction(0.3, 0.001, 0.1, 0.3),
        ContactOptions::default(),
    )
}

/// A model with the same coefficients for pairs and walls.
pub fn model_with(i: Interaction, options: ContactOptions) -> ContactModel {
    ContactModel::single(PAPER_MATERIAL, i, i, options)
}

/// A unit sphere (d = 1, m = 1) at `x` moving with `v`.
pub fn sphere(id: u64, x: Vec3, v: Vec3) -> ParticleSpec {
    ParticleSpec {
        id,
        position: x,
        velocity: v,
        spin: Vec3::ZERO,
        radius: 0.5,
        mass: 1.0,
        material: 0,
    }
}

/// A plane wall through `p` with normal `n` into the material.
pub fn plane(p: Vec3, n: Vec3) -> Wall {
    Wall::new(WallShape::Plane(Plane::new(p, n).unwrap()))
}

/// Parameters: Δt, gravity, serial.
pub fn params(dt: f64, gravity: Vec3) -> SimulationParams {
    SimulationParams {
        dt,
        gravity,
        skin: 0.2,
        parallel: false,
        start_time: 0.0,
        periodic: None,
    }
}
