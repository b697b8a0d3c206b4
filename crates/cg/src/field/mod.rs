//! The fields of docs/method.md §3 and the output table.
//!
//! Names used in configs and column headers (tensor components `T_ab`, a = first index = plane
//! normal, b = force direction; vectors `u_a`):
//!
//! | name | field | kind |
//! |---|---|---|
//! | `rho` | mass density ρ | scalar |
//! | `phi` | packing fraction ρ/ρ_p | scalar |
//! | `u` | velocity | vector |
//! | `iota` | inertia per unit mass ι (isotropic for spheres: the scalar ι₁₁) | scalar |
//! | `omega` | spin ω = (ρι)⁻¹ Σ h I ω_i | vector |
//! | `K` | mean kinetic energy ½(u·u + ω·ι·ω) | scalar |
//! | `Kf` | fluctuation kinetic energy K′ | scalar |
//! | `E` | energy per unit mass (= K + K′ + U exactly) | scalar |
//! | `U` | intrinsic energy per unit mass | scalar |
//! | `T` | stress T_kin + T_c (+ T_b with walls), tension positive | tensor |
//! | `T_kin`, `T_c` | its kinetic and contact parts | tensor |
//! | `M` | couple stress M_kin + M_c | tensor |
//! | `M_kin`, `M_c` | its parts | tensor |
//! | `T_b`, `M_b` | wall (boundary) parts: Zhu–Yu rays, or Weinhart's branch to the contact point | tensor |
//! | `t`, `tq` | Weinhart's interaction force and torque densities (zero otherwise) | vector |
//! | `Mp` | spin supply M′ | vector |
//! | `qE` | energy flux q_E (an influx; the usual heat flux is −q_E) | vector |
//! | `Gamma` | energy source Γ (minus the collisional dissipation) | scalar |
//! | `eta` | heat source per unit mass η | scalar |
//! | `res_mass` | mass residual ∂_tρ + ∇·(ρu) (plain kernel) | scalar |
//! | `res_mom` | momentum residual ∂_t(ρu) + ∇·(ρu⊗u) − ∇·T − ρg (− t) (− b_image − t_image) | vector |
//! | `res_ang` | angular residual ∂_t(ρι·ω) + ∇·(u⊗ρι·ω) − ∇·M − M′ (− tq) | vector |
//! | `res_energy` | energy residual ∂_t(ρE) + ∇·(uρE) − ∇·(T·u + M·ω) − ∇·q_E − ρg·u − ρη − Γ | scalar |
//! | `b_image` | image body force Σ h″ m (Rg − g) of images for every field (zero otherwise) | vector |
//! | `t_image` | unopposed wall traction Σ h″ 2f_t of images for every field (zero otherwise) | vector |
//!
//! Derived fields (docs/method.md §13; formed from the sums in [`derived`]): `grad_u`
//! (∂_a u_b, tensor), `D`, `W` (its symmetric and antisymmetric parts), `shear_rate`, `p`,
//! `tau`, `shear_stress`, `mu`, `I`, `T_gran`, `T_gran_rot`, `fabric` (tensor), `Z`, `T_c_n`,
//! `T_c_t` (tensors).
//!
//! The residuals are computed exactly from kernel derivatives (∂_t of the renormalised time
//! weights, ∇φ, and d·∇ψ = φ(r_j − r) − φ(r_i − r) for line and ray weights), not by finite
//! differences on the output grid; with time kernel `none` the ∂_t terms are omitted (static).
//!
//! Ratios by ρ (u, ι, ω, K, K′, E, U, η) are NaN where ρ = 0.

pub mod derived;
pub(crate) mod slots;
pub mod sums;

use crate::error::CgError;
use crate::probe::Components;
use grainfield_core::units::{Dimension, UnitScales};

/// Whether a field is a scalar, a vector or a second-order tensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rank {
    /// One value.
    Scalar,
    /// Three components.
    Vector,
    /// Nine components, row-major.
    Tensor,
}

/// A field the averager can compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)]
pub enum Field {
    Rho,
    Phi,
    U,
    Iota,
    Omega,
    K,
    Kf,
    E,
    UInt,
    T,
    TKin,
    TC,
    M,
    MKin,
    MC,
    TB,
    MB,
    ForceDensity,
    TorqueDensity,
    Mp,
    QE,
    Gamma,
    Eta,
    ResMass,
    ResMom,
    ResAng,
    ResEnergy,
    ImageForce,
    ImageTraction,
    // Derived fields (docs/method.md §13).
    GradU,
    StrainRate,
    Spin,
    ShearRate,
    Pressure,
    DeviatoricStress,
    ShearStress,
    StressRatio,
    InertialNumber,
    GranularTemperature,
    RotationalTemperature,
    Fabric,
    Coordination,
    TCNormal,
    TCTangential,
}

impl Field {
    /// Every field, in output order.
    pub const ALL: [Field; 44] = [
        Field::Rho,
        Field::Phi,
        Field::U,
        Field::Iota,
        Field::Omega,
        Field::K,
        Field::Kf,
        Field::E,
        Field::UInt,
        Field::T,
        Field::TKin,
        Field::TC,
        Field::M,
        Field::MKin,
        Field::MC,
        Field::TB,
        Field::MB,
        Field::ForceDensity,
        Field::TorqueDensity,
        Field::Mp,
        Field::QE,
        Field::Gamma,
        Field::Eta,
        Field::ResMass,
        Field::ResMom,
        Field::ResAng,
        Field::ResEnergy,
        Field::ImageForce,
        Field::ImageTraction,
        Field::GradU,
        Field::StrainRate,
        Field::Spin,
        Field::ShearRate,
        Field::Pressure,
        Field::DeviatoricStress,
        Field::ShearStress,
        Field::StressRatio,
        Field::InertialNumber,
        Field::GranularTemperature,
        Field::RotationalTemperature,
        Field::Fabric,
        Field::Coordination,
        Field::TCNormal,
        Field::TCTangential,
    ];

    /// The config and column name.
    pub fn name(&self) -> &'static str {
        match self {
            Field::Rho => "rho",
            Field::Phi => "phi",
            Field::U => "u",
            Field::Iota => "iota",
            Field::Omega => "omega",
            Field::K => "K",
            Field::Kf => "Kf",
            Field::E => "E",
            Field::UInt => "U",
            Field::T => "T",
            Field::TKin => "T_kin",
            Field::TC => "T_c",
            Field::M => "M",
            Field::MKin => "M_kin",
            Field::MC => "M_c",
            Field::TB => "T_b",
            Field::MB => "M_b",
            Field::ForceDensity => "t",
            Field::TorqueDensity => "tq",
            Field::Mp => "Mp",
            Field::QE => "qE",
            Field::Gamma => "Gamma",
            Field::Eta => "eta",
            Field::ResMass => "res_mass",
            Field::ResMom => "res_mom",
            Field::ResAng => "res_ang",
            Field::ResEnergy => "res_energy",
            Field::ImageForce => "b_image",
            Field::ImageTraction => "t_image",
            Field::GradU => "grad_u",
            Field::StrainRate => "D",
            Field::Spin => "W",
            Field::ShearRate => "shear_rate",
            Field::Pressure => "p",
            Field::DeviatoricStress => "tau",
            Field::ShearStress => "shear_stress",
            Field::StressRatio => "mu",
            Field::InertialNumber => "I",
            Field::GranularTemperature => "T_gran",
            Field::RotationalTemperature => "T_gran_rot",
            Field::Fabric => "fabric",
            Field::Coordination => "Z",
            Field::TCNormal => "T_c_n",
            Field::TCTangential => "T_c_t",
        }
    }

    /// Parses a config name.
    pub fn parse(name: &str) -> Result<Field, CgError> {
        Field::ALL
            .iter()
            .copied()
            .find(|f| f.name() == name)
            .ok_or_else(|| CgError::UnknownField {
                name: name.to_string(),
                valid: Field::ALL.map(|f| f.name()).join(", "),
            })
    }

    /// Scalar, vector or tensor.
    pub fn rank(&self) -> Rank {
        match self {
            Field::U
            | Field::Omega
            | Field::Mp
            | Field::QE
            | Field::ForceDensity
            | Field::TorqueDensity
            | Field::ResMom
            | Field::ResAng
            | Field::ImageForce
            | Field::ImageTraction => Rank::Vector,
            Field::T | Field::TKin | Field::TC | Field::TB | Field::M | Field::MKin | Field::MC | Field::MB => {
                Rank::Tensor
            }
            Field::GradU
            | Field::StrainRate
            | Field::Spin
            | Field::DeviatoricStress
            | Field::Fabric
            | Field::TCNormal
            | Field::TCTangential => Rank::Tensor,
            _ => Rank::Scalar,
        }
    }

    /// Physical dimension (for unit conversion at output).
    pub fn dimension(&self) -> Dimension {
        match self {
            Field::Rho => Dimension::DENSITY,
            Field::Phi => Dimension::NONE,
            Field::U => Dimension::VELOCITY,
            Field::Iota => Dimension::SPECIFIC_INERTIA,
            Field::Omega => Dimension::ANGULAR_VELOCITY,
            Field::K | Field::Kf | Field::E | Field::UInt => Dimension::SPECIFIC_ENERGY,
            Field::T | Field::TKin | Field::TC | Field::TB => Dimension::STRESS,
            Field::M | Field::MKin | Field::MC | Field::MB => Dimension::COUPLE_STRESS,
            Field::ForceDensity | Field::ImageForce | Field::ImageTraction => Dimension::new(-2, 1, -2),
            Field::TorqueDensity | Field::Mp => Dimension::TORQUE_DENSITY,
            Field::ResMass => Dimension::new(-3, 1, -1),
            Field::ResMom => Dimension::new(-2, 1, -2),
            Field::ResAng => Dimension::TORQUE_DENSITY,
            Field::QE => Dimension::ENERGY_FLUX,
            Field::Gamma | Field::ResEnergy => Dimension::POWER_DENSITY,
            Field::Eta => Dimension::SPECIFIC_POWER,
            Field::GradU | Field::StrainRate | Field::Spin | Field::ShearRate => Dimension::new(0, 0, -1),
            Field::Pressure | Field::DeviatoricStress | Field::ShearStress | Field::TCNormal | Field::TCTangential => {
                Dimension::STRESS
            }
            Field::StressRatio | Field::InertialNumber | Field::Coordination => Dimension::NONE,
            Field::GranularTemperature | Field::RotationalTemperature => Dimension::SPECIFIC_ENERGY,
            Field::Fabric => Dimension::new(-3, 0, 0),
        }
    }

    /// Column names of this field for the given component basis.
    pub fn columns(&self, components: Components) -> Vec<String> {
        let c = components.names();
        match self.rank() {
            Rank::Scalar => vec![self.name().to_string()],
            Rank::Vector => c.iter().map(|a| format!("{}_{a}", self.name())).collect(),
            Rank::Tensor => {
                let mut v = Vec::with_capacity(9);
                for a in c {
                    for b in c {
                        v.push(format!("{}_{a}{b}", self.name()));
                    }
                }
                v
            }
        }
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        match self.rank() {
            Rank::Scalar => 1,
            Rank::Vector => 3,
            Rank::Tensor => 9,
        }
    }
}

/// The averager's output table; the type lives in `grainfield_core` so that the field
/// writers need not depend on this crate.
pub use grainfield_core::{FieldColumns, FieldTable};

/// Builds the table from its columns, rows and the fields with their first column index.
pub fn table(columns: Vec<String>, rows: Vec<Vec<f64>>, fields: Vec<(Field, usize)>) -> FieldTable {
    let fields = fields
        .into_iter()
        .map(|(f, start)| FieldColumns {
            name: f.name().to_string(),
            start,
            width: f.width(),
        })
        .collect();
    FieldTable { columns, rows, fields }
}

/// What the averaging engine knows about a [`FieldTable`]'s fields: typed access, unit
/// scaling and the compression-positive stress columns.
pub trait FieldTableExt {
    /// The fields of the table with their first column index, in column order (names the
    /// engine does not know are skipped).
    fn typed_fields(&self) -> Vec<(Field, usize)>;

    /// The values of `field` at `row`: 1, 3 or 9 numbers (tensors row-major); `None` when the
    /// table does not hold the field.
    fn field_at(&self, row: usize, field: Field) -> Option<&[f64]>;

    /// Multiplies every field column by `factor(field)`, the time column by `time_factor`
    /// and the coordinate columns by `length_factor` (θ is left alone): a unit conversion.
    fn scale_units(&mut self, factor: impl Fn(Field) -> f64, time_factor: f64, length_factor: f64);

    /// Converts the table from the input's units to SI (`to_si`) or from SI to reduced units,
    /// with the scales of the run: every field by its dimension, times and lengths likewise.
    fn convert_units(&mut self, scales: &UnitScales, to_si: bool) {
        let f = |d| {
            if to_si {
                scales.si_factor(d)
            } else {
                1.0 / scales.si_factor(d)
            }
        };
        self.scale_units(|field| f(field.dimension()), f(Dimension::TIME), f(Dimension::LENGTH));
    }

    /// Appends, for each stress field (T, T_kin, T_c, T_b), its compression-positive form
    /// S = −Tᵀ as columns `S_ab`, `S_kin_ab`, `S_c_ab`, `S_b_ab` (the geomechanics and
    /// MercuryDPM convention; Goldhirsch's σ is Tᵀ).
    fn add_compression_positive(&mut self, components: Components);
}

impl FieldTableExt for FieldTable {
    fn typed_fields(&self) -> Vec<(Field, usize)> {
        self.fields
            .iter()
            .filter_map(|c| Field::parse(&c.name).ok().map(|f| (f, c.start)))
            .collect()
    }

    fn field_at(&self, row: usize, field: Field) -> Option<&[f64]> {
        let c = self.field(field.name())?;
        self.rows.get(row).map(|r| &r[c.start..c.start + c.width])
    }

    fn scale_units(&mut self, factor: impl Fn(Field) -> f64, time_factor: f64, length_factor: f64) {
        let first_field = self.first_field_column();
        let mut col_factor = vec![1.0; self.columns.len()];
        col_factor[0] = time_factor;
        for (k, name) in self.columns.iter().enumerate().take(first_field).skip(1) {
            if name != "theta" {
                col_factor[k] = length_factor;
            }
        }
        for (f, start) in self.typed_fields() {
            let s = factor(f);
            col_factor[start..start + f.width()].iter_mut().for_each(|c| *c = s);
        }
        for row in &mut self.rows {
            for (v, s) in row.iter_mut().zip(&col_factor) {
                *v *= s;
            }
        }
    }

    fn add_compression_positive(&mut self, components: Components) {
        let stresses: Vec<(Field, usize)> = self
            .typed_fields()
            .into_iter()
            .filter(|(f, _)| matches!(f, Field::T | Field::TKin | Field::TC | Field::TB))
            .collect();
        // Each row grows once, by exactly the new columns (a row left to double its capacity
        // holds up to twice the values it has).
        for row in &mut self.rows {
            row.reserve_exact(9 * stresses.len());
        }
        let c = components.names();
        for (f, start) in stresses {
            let prefix = match f {
                Field::T => "S",
                Field::TKin => "S_kin",
                Field::TB => "S_b",
                _ => "S_c",
            };
            for a in 0..3 {
                for b in 0..3 {
                    self.columns.push(format!("{prefix}_{}{}", c[a], c[b]));
                }
            }
            for row in &mut self.rows {
                for a in 0..3 {
                    for b in 0..3 {
                        row.push(-row[start + 3 * b + a]);
                    }
                }
            }
        }
    }
}
