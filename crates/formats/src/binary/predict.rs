//! The predictors of versions 2 and 3: values a reader computes from arrays it has already
//! decoded, so that only the (usually small) difference to the real value is stored. Each is
//! written out in scalar f64 arithmetic in a fixed order, with no fused multiply-add, because the
//! reader must reproduce the writer's prediction bit for bit; `docs/formats.md` states the
//! same formulas. A prediction that is far off costs bytes, never exactness.
//!
//! Never change these formulas for versions 2 and 3: files already written depend on them.

use grainfield_core::{SimBox, Vec3};

/// Unit normal n = d (1/|d|) from particle i to particle j (d = x_j − x_i, minimum image on the
/// periodic axes of the box) and |d|, per pair; n = 0 when |d| = 0.
pub fn pair_normals(pos: &[Vec3], i: &[u32], j: &[u32], sim_box: Option<&SimBox>) -> Vec<(Vec3, f64)> {
    let mut out = Vec::with_capacity(i.len());
    pair_normals_into(pos, i, j, sim_box, &mut out);
    out
}

/// [`pair_normals`] appended to `out`.
pub fn pair_normals_into(pos: &[Vec3], i: &[u32], j: &[u32], sim_box: Option<&SimBox>, out: &mut Vec<(Vec3, f64)>) {
    let period = |a: usize| -> Option<f64> {
        sim_box
            .filter(|b| b.periodic[a])
            .map(|b| b.hi[a] - b.lo[a])
            .filter(|l| *l > 0.0)
    };
    let per = [period(0), period(1), period(2)];
    out.extend(i.iter().zip(j).map(|(&i, &j)| {
        let (a, b) = (pos[i as usize], pos[j as usize]);
        let mut d = [b.x - a.x, b.y - a.y, b.z - a.z];
        for (x, p) in d.iter_mut().zip(per) {
            if let Some(l) = p {
                *x -= l * (*x / l).round();
            }
        }
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len > 0.0 {
            let inv = 1.0 / len;
            (Vec3::new(d[0] * inv, d[1] * inv, d[2] * inv), len)
        } else {
            (Vec3::ZERO, 0.0)
        }
    }));
}

/// Pair contact point x_i + s n with s = R_i − ((R_i + R_j) − |d|)/2 (the middle of the
/// overlap); x_i when |d| = 0.
pub fn pair_point(pos: &[Vec3], radius: &[f64], i: &[u32], j: &[u32], normals: &[(Vec3, f64)]) -> Vec<Vec3> {
    (0..i.len())
        .map(|k| pair_point_row(pos, radius, i[k], j[k], normals[k]))
        .collect()
}

/// [`pair_point`] of one contact.
#[inline]
pub fn pair_point_row(pos: &[Vec3], radius: &[f64], i: u32, j: u32, (n, len): (Vec3, f64)) -> Vec3 {
    let x = pos[i as usize];
    if len > 0.0 {
        let (ri, rj) = (radius[i as usize], radius[j as usize]);
        let s = ri - 0.5 * ((ri + rj) - len);
        Vec3::new(x.x + s * n.x, x.y + s * n.y, x.z + s * n.z)
    } else {
        x
    }
}

/// Torque of the tangential force about a centre at distance R along n: R (n × F), per
/// contact, with R = `radius[idx[k]]`.
pub fn lever_torque(radius: &[f64], idx: &[u32], normal: impl Iterator<Item = Vec3>, force: &[Vec3]) -> Vec<Vec3> {
    idx.iter()
        .zip(normal)
        .zip(force)
        .map(|((&p, n), f)| lever_row(radius[p as usize], n, *f))
        .collect()
}

/// [`lever_torque`] of one contact.
#[inline]
pub fn lever_row(r: f64, n: Vec3, f: Vec3) -> Vec3 {
    Vec3::new(
        r * (n.y * f.z - n.z * f.y),
        r * (n.z * f.x - n.x * f.z),
        r * (n.x * f.y - n.y * f.x),
    )
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// Power of a contact on a particle: σ (F · v) + t · ω (the second term only when the torque
/// array is stored), σ = +1 on i and walls, −1 on j (the force on j is −F).
pub fn power(sign: f64, force: &[Vec3], idx: &[u32], vel: &[Vec3], torque: Option<&[Vec3]>, spin: &[Vec3]) -> Vec<f64> {
    (0..force.len())
        .map(|k| power_row(sign, force[k], idx[k], vel, torque.map(|t| t[k]), spin))
        .collect()
}

/// [`power`] of one contact.
#[inline]
pub fn power_row(sign: f64, f: Vec3, p: u32, vel: &[Vec3], torque: Option<Vec3>, spin: &[Vec3]) -> f64 {
    let fv = sign * dot(f, vel[p as usize]);
    match torque {
        Some(t) => fv + dot(t, spin[p as usize]),
        None => fv,
    }
}

/// Wall normal from the particle centre to the contact point: e (1/|e|), e = c − x_p; 0 when
/// |e| = 0.
pub fn wall_normal(pos: &[Vec3], particle: &[u32], point: &[Vec3]) -> Vec<Vec3> {
    particle
        .iter()
        .zip(point)
        .map(|(&p, c)| wall_normal_row(pos[p as usize], *c))
        .collect()
}

/// [`wall_normal`] of one contact: centre `x`, contact point `c`.
#[inline]
pub fn wall_normal_row(x: Vec3, c: Vec3) -> Vec3 {
    let e = [c.x - x.x, c.y - x.y, c.z - x.z];
    let len = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    if len > 0.0 {
        let inv = 1.0 / len;
        Vec3::new(e[0] * inv, e[1] * inv, e[2] * inv)
    } else {
        Vec3::ZERO
    }
}
