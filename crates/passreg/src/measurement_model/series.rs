//! The bearing residual `wrap(z − β − h(x))` without `atan2` in the common case: the hot
//! loop's one transcendental function, by rotation identities and the series of `atan`
//! (the arithmetic of [`super::PlanarAzimuth`]).

use super::fma::mul_add;

/// Largest `|tan r|` for which [`residual`] uses the series of `atan` directly.
const SERIES_LIMIT: f64 = 0.1;

/// The residual `wrap(z − β − θ)` with `θ = atan2(Δx, Δy)`, in (−π, π], from
/// `(sin z, cos z)`, `(cos β, sin β)` and `(Δx, Δy)` without evaluating `θ`:
///
/// ```text
/// z' = z − β:  sin z' = sin z cos β − cos z sin β,   cos z' = cos z cos β + sin z sin β
/// ρ sin(z' − θ) = sin z' Δy − cos z' Δx,   ρ cos(z' − θ) = cos z' Δy + sin z' Δx
/// r = atan2(ρ sin(z' − θ), ρ cos(z' − θ))
/// ```
///
/// The angle comes out wrapped. When `|tan r| ≤ 0.1` (nearly always: residuals are a few σ)
/// `atan` is its Taylor series to `t¹⁷` (truncation below 1e-19 relative); up to
/// `|tan r| ≤ 1` (45°, the first iterations from β = 0 and large biases) it is
/// `atan c + atan((|t| − c)/(1 + |t| c))` with `c = k/8` the nearest eighth (the second term
/// by the same series, `|u| ≤ 1/16`); otherwise libm's `atan2`.
#[inline(always)]
pub(crate) fn residual<const F: bool>(sz: f64, cz: f64, rot: (f64, f64), dx: f64, dy: f64) -> f64 {
    let (cb, sb) = rot;
    let szp = mul_add::<F>(sz, cb, -cz * sb);
    let czp = mul_add::<F>(cz, cb, sz * sb);
    let num = mul_add::<F>(szp, dy, -czp * dx);
    let den = mul_add::<F>(czp, dy, szp * dx);
    if den > 0.0 && num.abs() <= SERIES_LIMIT * den {
        atan_series::<F>(num / den)
    } else if den > 0.0 && num.abs() <= den {
        let t = num / den;
        let a = t.abs();
        let k = (8.0 * a + 0.5) as usize;
        let c = 0.125 * k as f64;
        let u = (a - c) / mul_add::<F>(a, c, 1.0);
        (ATAN_EIGHTHS[k] + atan_series::<F>(u)).copysign(t)
    } else {
        let r = num.atan2(den);
        if r <= -std::f64::consts::PI {
            std::f64::consts::PI
        } else {
            r
        }
    }
}

/// `atan(k/8)`, `k = 0..=8` (libm's values of the exactly representable `k/8`).
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    std::f64::consts::FRAC_PI_4,
];

/// `atan t` for `|t| ≤ 0.1`: `t Σ_k (−1)^k t^{2k} / (2k + 1)`, `k = 0..8` (Horner; the
/// truncation is below 1e-19 relative).
#[inline(always)]
pub(crate) fn atan_series<const F: bool>(t: f64) -> f64 {
    let t2 = t * t;
    let p = 1.0 / 17.0;
    let p = mul_add::<F>(t2, p, -1.0 / 15.0);
    let p = mul_add::<F>(t2, p, 1.0 / 13.0);
    let p = mul_add::<F>(t2, p, -1.0 / 11.0);
    let p = mul_add::<F>(t2, p, 1.0 / 9.0);
    let p = mul_add::<F>(t2, p, -1.0 / 7.0);
    let p = mul_add::<F>(t2, p, 1.0 / 5.0);
    let p = mul_add::<F>(t2, p, -1.0 / 3.0);
    let p = mul_add::<F>(t2, p, 1.0);
    t * p
}
