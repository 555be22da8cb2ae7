//! Symmetric 3×3 matrices stored as their six entries: the lubrication solve's preconditioner
//! blocks.

use super::V3;

/// A symmetric 3×3 matrix as (xx, yy, zz, xy, xz, yz).
pub(super) type Sym = [f64; 6];

#[inline(always)]
pub(super) fn sym_add(a: &mut Sym, b: &Sym) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

/// s n nᵀ.
#[inline(always)]
pub(super) fn sym_outer(n: &V3, s: f64) -> Sym {
    [n.x * n.x * s, n.y * n.y * s, n.z * n.z * s, n.x * n.y * s, n.x * n.z * s, n.y * n.z * s]
}

/// The inverse of a symmetric positive definite matrix (cofactors over the determinant), or
/// `fallback()` if it is singular (a closure: the fallback's divisions were a third of the
/// preconditioner's cost when computed for every particle).
#[inline]
pub(super) fn sym_inverse(m: &Sym, fallback: impl FnOnce() -> Sym) -> Sym {
    let [xx, yy, zz, xy, xz, yz] = *m;
    let a = yy * zz - yz * yz;
    let b = xz * yz - xy * zz;
    let c = xy * yz - xz * yy;
    let det = xx * a + xy * b + xz * c;
    if !(det.is_finite() && det > 0.0) {
        return fallback();
    }
    let inv = 1.0 / det;
    let d = xx * zz - xz * xz;
    let e = xy * xz - xx * yz;
    let f = xx * yy - xy * xy;
    [a * inv, d * inv, f * inv, b * inv, c * inv, e * inv]
}

#[inline(always)]
pub(super) fn sym_mul(m: &Sym, r: &V3) -> V3 {
    V3::new(
        m[0] * r.x + m[3] * r.y + m[4] * r.z,
        m[3] * r.x + m[1] * r.y + m[5] * r.z,
        m[4] * r.x + m[5] * r.y + m[2] * r.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_inverse_is_the_inverse() {
        let m: Sym = [4.0, 5.0, 6.0, 1.0, 0.5, -0.7];
        let inv = sym_inverse(&m, || [0.0; 6]);
        for e in [V3::x(), V3::y(), V3::z(), V3::new(0.3, -1.0, 2.0)] {
            let back = sym_mul(&m, &sym_mul(&inv, &e));
            assert!((back - e).norm() < 1e-12, "{back:?} vs {e:?}");
        }
        assert_eq!(sym_inverse(&[0.0; 6], || [1.0; 6]), [1.0; 6]);
    }
}
