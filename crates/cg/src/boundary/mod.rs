//! Walls in the averaging (docs/method.md §5, §6): boundary contact terms, mirror images and
//! periodic images.
//!
//! - [`Treatment`]: how wall contacts enter the stress. `ZhuYu` adds T_b = Σ ψ_i^b d_i^b⊗f_i^b
//!   with the semi-infinite ray ψ_i^b d_i^b = n_i^b ∫₀^∞ φ(r_i + λ n_i^b − r) dλ (its divergence
//!   is the wall force at the particle centre, which closes the momentum balance at walls);
//!   `Weinhart` stops the branch at the contact point c_i^b and adds the interaction force
//!   density t(r) = Σ f_i^b φ(c_i^b − r); `None` (Babic) has no wall term.
//! - [`MirrorMode`]: images of particles behind every wall within the kernel's reach (and the
//!   double image in a corner), for the densities only (ρ, ρu, ρι, ρι·ω, ρE and K′). Stresses
//!   and the balance residuals keep the plain kernel with the boundary rays (balance-exact).
//!   No image exists across an orifice.
//! - [`ImageScope`]: `Densities` (the default above), or `All`: every field, fluxes and
//!   residuals included, averages the image-extended frame of `image_frame.rs` (the paper's
//!   eq. 7 applied to every sum; wall contacts become contacts with the image), with the
//!   image body force ρ″(Rg − g) and the unopposed wall traction in the momentum balance
//!   (docs/method.md §6).
//! - [`ImageVelocity`]: images carry the reflected velocity v − 2(v·n)n and the mirrored spin
//!   −(ω − 2(ω·n)n) (an axial vector under a reflection) by default, or the unchanged ones.
//! - Periodic directions: particles and contacts within the kernel's reach of a periodic face
//!   get ghost copies shifted by the box length, so kernels see minimum images; branch
//!   vectors are minimum images (`Frame::branch`).

pub mod image_frame;

use grainfield_core::wall::{MirrorMode as WallMirror, WallShape};
use grainfield_core::{Frame, SimBox, Vec3};

/// How wall contacts enter the stress.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum Treatment {
    /// Zhu–Yu boundary rays (default).
    #[default]
    ZhuYu,
    /// Weinhart et al. (2012): branch to the contact point plus an interaction force density.
    Weinhart,
    /// No wall term (Babic 1997).
    None,
}

/// Mirror images for the densities.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum MirrorMode {
    /// No images.
    #[default]
    Off,
    /// Volume-preserving images (exact weight at flat and cylindrical walls).
    VolumePreserving,
    /// Naive reflections (2R − ρ at a cylinder).
    Naive,
}

/// What velocity an image carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum ImageVelocity {
    /// Reflected (the mass balance then holds exactly).
    #[default]
    Reflected,
    /// Unchanged (the paper's literal reading).
    Unchanged,
}

/// Which fields the mirror images enter (docs/method.md §6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum ImageScope {
    /// The densities (ρ, ρu, ρι, ρι·ω, ρE, K′) only; stresses, fluxes and residuals use the
    /// plain kernel with the boundary rays (default).
    #[default]
    Densities,
    /// Every field: image particles, image contacts and image wall rays (the paper's eq. 7
    /// for every average; a wall contact becomes a contact with the image); the momentum
    /// residual includes the image body force `b_image` and the wall traction `t_image`.
    All,
}

/// Boundary options of an averager.
#[derive(Clone, Debug, Default)]
pub struct BoundaryOptions {
    /// Wall-contact treatment.
    pub treatment: Treatment,
    /// Mirror images.
    pub mirror: MirrorMode,
    /// Image velocities.
    pub image_velocity: ImageVelocity,
    /// Which fields the images enter (only with `mirror` on).
    pub images: ImageScope,
    /// Configured walls (for images, distances to walls and deriving missing contact data).
    pub walls: Vec<WallShape>,
    /// Periodic directions and box, overriding the frame's box when set.
    pub periodic_box: Option<SimBox>,
    /// Periodic flags overriding the frame box's flags (the bounds still come from the frame).
    pub periodic_flags: Option<[bool; 3]>,
    /// Derive missing wall torques as (c − r_i) × f (ignores any rolling-resistance torque the
    /// wall applied); without it a field needing wall torques refuses to run.
    pub derive_wall_torque: bool,
}

impl BoundaryOptions {
    /// The box whose periodic directions apply to `frame`.
    pub fn periodic_box(&self, frame: &Frame) -> Option<SimBox> {
        let b = self.periodic_box.or_else(|| {
            frame.sim_box.map(|mut b| {
                if let Some(flags) = self.periodic_flags {
                    b.periodic = flags;
                }
                b
            })
        });
        b.filter(|b| b.periodic.iter().any(|&p| p))
    }

    /// Distance from `x` to the nearest configured wall (∞ without walls).
    pub fn wall_distance(&self, x: Vec3) -> f64 {
        self.walls
            .iter()
            .map(|w| w.signed_distance(x).abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// Particle entries seen by the kernel: originals, periodic ghosts and (for densities) images.
#[derive(Clone, Debug, Default)]
pub struct ParticleEntries {
    /// Positions.
    pub position: Vec<Vec3>,
    /// Velocities (reflected for images when asked).
    pub velocity: Vec<Vec3>,
    /// Spins (mirrored for images when asked).
    pub spin: Vec<Vec3>,
    /// Index of the particle in the frame.
    pub source: Vec<u32>,
}

impl ParticleEntries {
    fn push(&mut self, x: Vec3, v: Vec3, w: Vec3, src: usize) {
        self.position.push(x);
        self.velocity.push(v);
        self.spin.push(w);
        self.source.push(src as u32);
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True without entries.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// Shifts (multiples of the box lengths) under which a span [lo, hi] of coordinates comes
/// within `reach` of the other side of a periodic box; always includes the zero shift.
pub fn periodic_shifts(b: &SimBox, lo: Vec3, hi: Vec3, reach: f64) -> Vec<Vec3> {
    let len = b.lengths();
    let mut per_axis: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
    for a in 0..3 {
        if b.periodic[a] {
            if lo[a] - b.lo[a] < reach {
                per_axis[a].push(len[a]);
            }
            if b.hi[a] - hi[a] < reach {
                per_axis[a].push(-len[a]);
            }
        }
    }
    let mut out = Vec::new();
    for &x in &per_axis[0] {
        for &y in &per_axis[1] {
            for &z in &per_axis[2] {
                out.push(Vec3::new(x, y, z));
            }
        }
    }
    out
}

/// The plain entries of a frame: every particle plus its periodic ghosts within `reach`.
pub fn plain_entries(frame: &Frame, periodic: Option<&SimBox>, reach: f64) -> ParticleEntries {
    let ps = &frame.particles;
    let mut e = ParticleEntries::default();
    for i in 0..ps.len() {
        let x = ps.position[i];
        match periodic {
            None => e.push(x, ps.velocity[i], ps.spin[i], i),
            Some(b) => {
                for s in periodic_shifts(b, x, x, reach) {
                    e.push(x + s, ps.velocity[i], ps.spin[i], i);
                }
            }
        }
    }
    e
}

/// Entries for the densities: the plain entries plus their images behind every wall that lie
/// within `reach` of it (the volume-preserving cylinder image of a point up to ~1.4 `reach`
/// deep lands within `reach`), and the double image behind a corner of two such walls.
pub fn imaged_entries(
    plain: &ParticleEntries,
    walls: &[WallShape],
    mode: MirrorMode,
    velocity: ImageVelocity,
    reach: f64,
) -> ParticleEntries {
    let wall_mode = match mode {
        MirrorMode::Naive => WallMirror::Naive,
        _ => WallMirror::VolumePreserving,
    };
    let mut e = plain.clone();
    let reflect = |w: &WallShape, x: Vec3, v: Vec3, s: Vec3| match velocity {
        ImageVelocity::Unchanged => (v, s),
        ImageVelocity::Reflected => {
            let n = w.normal(x);
            (v - 2.0 * v.dot(n) * n, -(s - 2.0 * s.dot(n) * n))
        }
    };
    // The image of x in wall w, if it lies behind w within `reach`.
    let image = |w: &WallShape, x: Vec3| -> Option<Vec3> {
        let d = w.signed_distance(x);
        if !d.is_finite() || d > 3.0 * reach {
            return None;
        }
        let y = w.mirror(x, wall_mode)?;
        let dy = w.signed_distance(y);
        (dy.is_finite() && dy.abs() < reach).then_some(y)
    };
    for k in 0..plain.len() {
        let (x, v, s, src) = (
            plain.position[k],
            plain.velocity[k],
            plain.spin[k],
            plain.source[k] as usize,
        );
        for (a, wa) in walls.iter().enumerate() {
            let Some(xa) = image(wa, x) else { continue };
            let (va, sa) = reflect(wa, x, v, s);
            e.push(xa, va, sa, src);
            for wb in &walls[a + 1..] {
                // The corner's double image: the image of the first image in the second wall,
                // when the original also has an image in that wall.
                if image(wb, x).is_none() {
                    continue;
                }
                if let Some(xab) = wb.mirror(xa, wall_mode) {
                    let (vab, sab) = reflect(wb, xa, va, sa);
                    e.push(xab, vab, sab, src);
                }
            }
        }
    }
    e
}
