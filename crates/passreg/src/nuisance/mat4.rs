//! 4×4 kernels of the motion models (math.md §11): a target state `(x, vx, y, vy)` has four
//! unknowns. Written out on arrays because they sit in the per-time loop of the NCV
//! elimination: nalgebra's `Cholesky<Matrix4>` allocates nothing either, but returns a
//! factor whose solves go through generic code paths the loop does not need (these are a
//! handful of lines each and fully unrolled by the compiler).

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

/// A 4×4 matrix, row-major.
pub(crate) type M4 = [[f64; 4]; 4];
/// A 4-vector.
pub(crate) type V4 = [f64; 4];

/// The zero matrix.
pub(crate) const ZERO4: M4 = [[0.0; 4]; 4];

/// The lower Cholesky factor `L` (`A = L Lᵀ`) of the symmetric `a` (its lower triangle is
/// read); `None` unless positive definite.
#[inline(always)]
pub(crate) fn cholesky(a: &M4) -> Option<M4> {
    let mut l = ZERO4;
    for j in 0..4 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        let inv = 1.0 / d;
        for i in j + 1..4 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    Some(l)
}

/// `L⁻¹ b` for lower-triangular `L`.
#[inline(always)]
pub(crate) fn solve_lower(l: &M4, b: &V4) -> V4 {
    let mut x = [0.0; 4];
    for i in 0..4 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// `L⁻ᵀ b` for lower-triangular `L`.
#[inline(always)]
pub(crate) fn solve_lower_t(l: &M4, b: &V4) -> V4 {
    let mut x = [0.0; 4];
    for i in (0..4).rev() {
        let mut s = b[i];
        for k in i + 1..4 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// `A b`.
#[inline(always)]
pub(crate) fn mul_vec(a: &M4, b: &V4) -> V4 {
    let mut y = [0.0; 4];
    for i in 0..4 {
        y[i] = a[i][0] * b[0] + a[i][1] * b[1] + a[i][2] * b[2] + a[i][3] * b[3];
    }
    y
}

/// `Aᵀ b`.
#[inline(always)]
#[cfg(test)]
pub(crate) fn mul_t_vec(a: &M4, b: &V4) -> V4 {
    let mut y = [0.0; 4];
    for j in 0..4 {
        y[j] = a[0][j] * b[0] + a[1][j] * b[1] + a[2][j] * b[2] + a[3][j] * b[3];
    }
    y
}

/// `a · b`.
#[inline(always)]
pub(crate) fn dot(a: &V4, b: &V4) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// The inverse of the symmetric positive definite `a` through its Cholesky factor; `None`
/// unless positive definite.
#[inline(always)]
pub(crate) fn inverse_spd(a: &M4) -> Option<M4> {
    let l = cholesky(a)?;
    let mut inv = ZERO4;
    for j in 0..4 {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        let col = solve_lower_t(&l, &solve_lower(&l, &e));
        for i in 0..4 {
            inv[i][j] = col[i];
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_inverse() {
        let a: M4 = [
            [4.0, 1.0, 0.5, 0.2],
            [1.0, 3.0, 0.1, 0.3],
            [0.5, 0.1, 2.0, 0.4],
            [0.2, 0.3, 0.4, 1.5],
        ];
        let l = cholesky(&a).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                let s: f64 = (0..4).map(|k| l[i][k] * l[j][k]).sum();
                assert!((s - a[i][j]).abs() < 1e-14);
            }
        }
        let b = [1.0, -2.0, 0.5, 3.0];
        let x = solve_lower_t(&l, &solve_lower(&l, &b));
        let ax = mul_vec(&a, &x);
        for i in 0..4 {
            assert!((ax[i] - b[i]).abs() < 1e-13);
        }
        let inv = inverse_spd(&a).unwrap();
        let y = mul_vec(&inv, &b);
        for i in 0..4 {
            assert!((y[i] - x[i]).abs() < 1e-13);
        }
        assert_eq!(mul_t_vec(&a, &b), mul_vec(&a, &b));
        let mut bad = a;
        bad[3][3] = -1.0;
        assert!(cholesky(&bad).is_none());
    }
}
