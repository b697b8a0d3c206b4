//! Scalar, vector and tensor types: the one place that picks them.
//!
//! Scalars are `f64` ([`Real`]); vectors are [`glam::DVec3`] ([`Vec3`]). Second-order tensors
//! are [`Tensor3`], a row-major `[[f64; 3]; 3]` with `t[k][l]` = T_kl, so that the *first*
//! index is the row. Conventions (docs/method.md §1): (a⊗b)_kl = a_k b_l; the divergence of a tensor
//! acts on its first index, (∇·A)_l = ∂_k A_kl.

/// The scalar type of every physical quantity.
pub type Real = f64;

/// A 3-vector of [`Real`].
pub type Vec3 = glam::DVec3;

/// A second-order tensor, row-major: `t[k][l]` is T_kl (first index = row).
pub type Tensor3 = [[Real; 3]; 3];

/// The zero tensor.
pub const TENSOR_ZERO: Tensor3 = [[0.0; 3]; 3];

/// The outer product a⊗b, (a⊗b)_kl = a_k b_l.
#[inline]
pub fn outer(a: Vec3, b: Vec3) -> Tensor3 {
    [
        [a.x * b.x, a.x * b.y, a.x * b.z],
        [a.y * b.x, a.y * b.y, a.y * b.z],
        [a.z * b.x, a.z * b.y, a.z * b.z],
    ]
}

/// Q·T·Qᵀ for a rotation (or any) matrix Q given as rows `q[k]`.
pub fn rotate_tensor(q: &Tensor3, t: &Tensor3) -> Tensor3 {
    let mut qt = TENSOR_ZERO;
    for k in 0..3 {
        for l in 0..3 {
            qt[k][l] = (0..3).map(|m| q[k][m] * t[m][l]).sum();
        }
    }
    let mut out = TENSOR_ZERO;
    for k in 0..3 {
        for l in 0..3 {
            out[k][l] = (0..3).map(|m| qt[k][m] * q[l][m]).sum();
        }
    }
    out
}

/// Q·v for a matrix Q given as rows.
#[inline]
pub fn rotate_vector(q: &Tensor3, v: Vec3) -> Vec3 {
    Vec3::new(
        q[0][0] * v.x + q[0][1] * v.y + q[0][2] * v.z,
        q[1][0] * v.x + q[1][1] * v.y + q[1][2] * v.z,
        q[2][0] * v.x + q[2][1] * v.y + q[2][2] * v.z,
    )
}

/// Qᵀ·v for a matrix Q given as rows.
#[inline]
pub fn rotate_vector_back(q: &Tensor3, v: Vec3) -> Vec3 {
    Vec3::new(
        q[0][0] * v.x + q[1][0] * v.y + q[2][0] * v.z,
        q[0][1] * v.x + q[1][1] * v.y + q[2][1] * v.z,
        q[0][2] * v.x + q[1][2] * v.y + q[2][2] * v.z,
    )
}

/// Transpose of a tensor.
pub fn transpose(t: &Tensor3) -> Tensor3 {
    let mut out = TENSOR_ZERO;
    for (k, row) in t.iter().enumerate() {
        for (l, v) in row.iter().enumerate() {
            out[l][k] = *v;
        }
    }
    out
}

/// A right-handed orthonormal basis (e1, e2, e3) with e3 along `axis` (need not be unit).
/// Returns `None` for a zero axis.
pub fn basis_from_axis(axis: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
    let e3 = axis.try_normalize()?;
    let helper = if e3.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let e1 = (helper - e3 * helper.dot(e3)).normalize();
    let e2 = e3.cross(e1);
    Some((e1, e2, e3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_round_trip_and_outer_product_index_order() {
        let a = Vec3::new(1.0, 2.0, 3.0);
        let b = Vec3::new(-1.0, 0.5, 4.0);
        let t = outer(a, b);
        assert_eq!(t[0][2], a.x * b.z);
        assert_eq!(t[2][0], a.z * b.x);
        let (e1, e2, e3) = basis_from_axis(Vec3::new(0.3, -0.2, 1.0)).unwrap();
        let q = [e1.to_array(), e2.to_array(), e3.to_array()];
        // Q (a⊗b) Qᵀ = (Qa)⊗(Qb)
        let lhs = rotate_tensor(&q, &t);
        let rhs = outer(rotate_vector(&q, a), rotate_vector(&q, b));
        for k in 0..3 {
            for l in 0..3 {
                assert!((lhs[k][l] - rhs[k][l]).abs() < 1e-12);
            }
        }
        let back = rotate_vector_back(&q, rotate_vector(&q, a));
        assert!((back - a).length() < 1e-14);
        assert!((e1.cross(e2) - e3).length() < 1e-14);
    }
}
