//! The image-extended frame of the paper's eq. 7 for every field (`[boundary] images = "all"`,
//! docs/method.md §6): the real frame plus, behind each wall within the kernel's reach, the
//! image of the particles near it with their contacts and wall contacts, and the double image
//! behind a corner of two walls.
//!
//! Conventions of the map of one wall (or of the chain of two walls of a corner image), at the
//! real point x with the wall normal n = n_w(x) (for a cylinder the radial direction, which the
//! image shares):
//! - positions: the wall's mirror map (`WallShape::mirror`; plane and cone reflections, the
//!   cylinder's volume-preserving or naive radial image);
//! - polar vectors (velocity, force, wall normal, gravity): the reflection R v = v − 2(v·n)n;
//! - axial vectors (spin, torque): det(R) R v = −R v, so that r × f maps as the cross product of
//!   the mapped vectors;
//! - scalars (mass, inertia, powers, heat flows, energies) are copied.
//!
//! Branch vectors of image contacts are taken from the image positions (r″_j − r″_i), so every
//! per-item identity of the fields (d·∇ψ = h_j − h_i along a segment, the ray's divergence)
//! holds for the images as it does for the real items. At a flat wall the map is an isometry
//! and the image system obeys the reflected equations of motion exactly, with one exception:
//! gravity is not reflected with it. [`ImageFrame::image_acceleration`] is R g − g per
//! particle (zero for the real ones), which the momentum balance adds as the image body force.

use super::{ImageVelocity, MirrorMode};
use grainfield_core::wall::{MirrorMode as WallMirror, WallShape};
use grainfield_core::{Frame, Vec3};

/// A frame extended by its images.
#[derive(Clone, Debug)]
pub struct ImageFrame {
    /// The real particles first (same indices as the input), then the images; likewise for
    /// the pair and wall contacts.
    pub frame: Frame,
    /// Per particle, R g − g: the acceleration its image's gravity lacks (zero for real
    /// particles and wherever the map leaves g unchanged, e.g. behind a vertical wall).
    pub image_acceleration: Vec<Vec3>,
    /// Number of real particles (the first ones of `frame`).
    pub real_particles: usize,
}

/// One image map: the walls reflected across, in order (one wall, or two for a corner).
struct Chain<'a> {
    walls: Vec<&'a WallShape>,
    mode: WallMirror,
}

impl Chain<'_> {
    /// The image of `x` and the wall normals met on the way (None where a wall has no mirror).
    fn point(&self, x: Vec3) -> Option<(Vec3, [Vec3; 2])> {
        let mut y = x;
        let mut normals = [Vec3::ZERO; 2];
        for (k, w) in self.walls.iter().enumerate() {
            normals[k] = w.normal(y);
            y = w.mirror(y, self.mode)?;
            if !y.is_finite() {
                return None;
            }
        }
        Some((y, normals))
    }

    /// A polar vector mapped with the normals of [`Chain::point`].
    fn polar(&self, normals: &[Vec3; 2], v: Vec3) -> Vec3 {
        normals[..self.walls.len()]
            .iter()
            .fold(v, |v, n| v - 2.0 * v.dot(*n) * *n)
    }

    /// An axial vector: the polar map times det R = (−1)^(number of reflections).
    fn axial(&self, normals: &[Vec3; 2], v: Vec3) -> Vec3 {
        let r = self.polar(normals, v);
        if self.walls.len() % 2 == 1 {
            -r
        } else {
            r
        }
    }
}

/// The frame with the images of its particles, contacts and wall contacts behind `walls`.
///
/// A particle is imaged in a wall when its image lies less than `reach` behind that wall
/// (beyond, no probe on the material side sees it), and doubly imaged in a pair of walls when
/// it is imaged in both. The partners of its contacts are imaged with it (where the map
/// exists), so that every image particle keeps all its contact forces; an image contact needs
/// both ends. No image exists across an orifice (the plate has no mirror there).
pub fn image_frame(
    frame: &Frame,
    walls: &[WallShape],
    mode: MirrorMode,
    velocity: ImageVelocity,
    gravity: Vec3,
    reach: f64,
) -> ImageFrame {
    let wall_mode = match mode {
        MirrorMode::Naive => WallMirror::Naive,
        _ => WallMirror::VolumePreserving,
    };
    let ps = &frame.particles;
    let n = ps.len();
    // Whether x has an image behind w within `reach` (the test of the density images).
    let near = |w: &WallShape, x: Vec3| -> bool {
        let d = w.signed_distance(x);
        if !d.is_finite() || d > 3.0 * reach {
            return false;
        }
        w.mirror(x, wall_mode)
            .map(|y| w.signed_distance(y))
            .is_some_and(|dy| dy.is_finite() && dy.abs() < reach)
    };
    let mut chains = Vec::new();
    for (a, wa) in walls.iter().enumerate() {
        chains.push((
            vec![a],
            Chain {
                walls: vec![wa],
                mode: wall_mode,
            },
        ));
        for (b, wb) in walls.iter().enumerate().skip(a + 1) {
            chains.push((
                vec![a, b],
                Chain {
                    walls: vec![wa, wb],
                    mode: wall_mode,
                },
            ));
        }
    }
    let mut out = frame.clone();
    let mut accel = vec![Vec3::ZERO; n];
    let pc = &frame.pairs;
    let wc = &frame.walls;
    for (ids, chain) in &chains {
        // Which particles this chain images: those near every wall of the chain...
        let mut take = vec![false; n];
        for (i, t) in take.iter_mut().enumerate() {
            *t = ids.iter().all(|&w| near(&walls[w], ps.position[i]));
        }
        // ... and their contact partners.
        let seeds = take.clone();
        for k in 0..pc.len() {
            let (i, j) = (pc.i[k] as usize, pc.j[k] as usize);
            if seeds[i] || seeds[j] {
                take[i] = true;
                take[j] = true;
            }
        }
        let mut index = vec![u32::MAX; n];
        let mut normals_of = vec![[Vec3::ZERO; 2]; n];
        for i in (0..n).filter(|&i| take[i]) {
            let Some((y, normals)) = chain.point(ps.position[i]) else {
                continue;
            };
            index[i] = out.particles.len() as u32;
            normals_of[i] = normals;
            let (v, w) = match velocity {
                ImageVelocity::Reflected => (chain.polar(&normals, ps.velocity[i]), chain.axial(&normals, ps.spin[i])),
                ImageVelocity::Unchanged => (ps.velocity[i], ps.spin[i]),
            };
            let o = &mut out.particles;
            o.id.push(ps.id[i]);
            o.position.push(y);
            o.velocity.push(v);
            o.spin.push(w);
            o.radius.push(ps.radius[i]);
            o.mass.push(ps.mass[i]);
            o.inertia.push(ps.inertia[i]);
            if let (Some(dst), Some(src)) = (&mut o.intrinsic_energy, &ps.intrinsic_energy) {
                dst.push(src[i]);
            }
            if let (Some(dst), Some(src)) = (&mut o.heat_source, &ps.heat_source) {
                dst.push(src[i]);
            }
            accel.push(chain.polar(&normals, gravity) - gravity);
        }
        for k in 0..pc.len() {
            let (i, j) = (pc.i[k] as usize, pc.j[k] as usize);
            if index[i] == u32::MAX || index[j] == u32::MAX {
                continue;
            }
            // Vectors of a contact map with the normals at its first particle (at a flat wall
            // every point has the same normal).
            let nrm = &normals_of[i];
            let o = &mut out.pairs;
            o.i.push(index[i]);
            o.j.push(index[j]);
            o.force.push(chain.polar(nrm, pc.force[k]));
            if let (Some(dst), Some(src)) = (&mut o.point, &pc.point) {
                let mid = 0.5 * (out.particles.position[index[i] as usize] + out.particles.position[index[j] as usize]);
                dst.push(chain.point(src[k]).map_or(mid, |(y, _)| y));
            }
            for (dst, src) in [(&mut o.torque_i, &pc.torque_i), (&mut o.torque_j, &pc.torque_j)] {
                if let (Some(dst), Some(src)) = (dst, src) {
                    dst.push(chain.axial(nrm, src[k]));
                }
            }
            for (dst, src) in [
                (&mut o.power_i, &pc.power_i),
                (&mut o.power_j, &pc.power_j),
                (&mut o.heat_i, &pc.heat_i),
                (&mut o.heat_j, &pc.heat_j),
            ] {
                if let (Some(dst), Some(src)) = (dst, src) {
                    dst.push(src[k]);
                }
            }
        }
        for k in 0..wc.len() {
            let i = wc.particle[k] as usize;
            if index[i] == u32::MAX {
                continue;
            }
            let nrm = &normals_of[i];
            let o = &mut out.walls;
            o.particle.push(index[i]);
            o.wall.push(wc.wall[k]);
            o.force.push(chain.polar(nrm, wc.force[k]));
            // A contact point on the wall maps onto the wall; at a rim edge, where the plate
            // has no mirror, the image centre plus the mapped centre-to-point vector.
            let centre = out.particles.position[index[i] as usize];
            let arm = wc.point[k] - ps.position[i];
            o.point.push(
                chain
                    .point(wc.point[k])
                    .map_or_else(|| centre + chain.polar(nrm, arm), |(y, _)| y),
            );
            o.normal.push(chain.polar(nrm, wc.normal[k]));
            if let (Some(dst), Some(src)) = (&mut o.torque, &wc.torque) {
                dst.push(chain.axial(nrm, src[k]));
            }
            for (dst, src) in [(&mut o.power, &wc.power), (&mut o.heat, &wc.heat)] {
                if let (Some(dst), Some(src)) = (dst, src) {
                    dst.push(src[k]);
                }
            }
        }
    }
    ImageFrame {
        frame: out,
        image_acceleration: accel,
        real_particles: n,
    }
}
