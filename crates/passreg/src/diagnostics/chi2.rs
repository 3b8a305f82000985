//! The χ² tail probability of the goodness-of-fit test (math.md §10): the regularised upper
//! incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)`, with
//! `P(χ²_ν > c) = Q(ν/2, c/2)`.
//!
//! `Q` is computed as in Numerical Recipes (§6.2): by the series of `P = 1 − Q` when
//! `x < a + 1`, else by the continued fraction of `Q` (modified Lentz). Both need
//! `O(√a)` terms, a few thousand for a million degrees of freedom, once per estimate.
//! `ln Γ` is Stirling's series (shifted up to `x ≥ 15`), accurate to about 1e-15.

use std::f64::consts::PI;

/// Most terms of the series or the continued fraction.
const MAX_TERMS: usize = 1_000_000;
/// Relative size of the last term (or last change) at which a sum has converged.
const EPS: f64 = 1e-16;

/// `ln Γ(x)` for `x > 0`: Stirling's series
/// `(x − ½) ln x − x + ½ ln 2π + 1/(12x) − 1/(360x³) + 1/(1260x⁵) − 1/(1680x⁷) + 1/(1188x⁹)`
/// at `x + k ≥ 15` (the next term is below 5e-16 there), shifted back by `ln Γ(x) = ln Γ(x + k) − ln(x (x+1) ⋯ (x+k−1))`.
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    let mut shift = 0.0;
    let mut z = x;
    let mut product = 1.0;
    while z < 15.0 {
        product *= z;
        z += 1.0;
    }
    if product != 1.0 {
        shift = product.ln();
    }
    let zi = 1.0 / z;
    let zi2 = zi * zi;
    let series = zi
        * (1.0 / 12.0
            - zi2 * (1.0 / 360.0 - zi2 * (1.0 / 1260.0 - zi2 * (1.0 / 1680.0 - zi2 / 1188.0))));
    (z - 0.5) * z.ln() - z + 0.5 * (2.0 * PI).ln() + series - shift
}

/// The regularised upper incomplete gamma function `Q(a, x)` for `a > 0`, `x ≥ 0`
/// (NaN otherwise).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if a.is_nan() || a <= 0.0 || x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return 1.0;
    }
    if x.is_infinite() {
        return 0.0;
    }
    // x^a e^{−x} / Γ(a), in logarithms.
    let log_front = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) = x^a e^{−x} / Γ(a + 1) · Σ_n x^n / ((a+1)⋯(a+n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut ap = a;
        for _ in 0..MAX_TERMS {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        (1.0 - sum * log_front.exp()).clamp(0.0, 1.0)
    } else {
        // Q(a, x) = x^a e^{−x} / Γ(a) · 1/(x+1−a− 1·(1−a)/(x+3−a− 2·(2−a)/(x+5−a− ⋯))).
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..MAX_TERMS {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < EPS {
                break;
            }
        }
        (log_front.exp() * h).clamp(0.0, 1.0)
    }
}

/// The probability that a χ² variable of `dof` degrees of freedom exceeds `chi2`:
/// `Q(dof/2, chi2/2)`. `None` for `dof ≤ 0` or a negative or non-finite `chi2`.
pub fn chi_square_p_value(chi2: f64, dof: f64) -> Option<f64> {
    if dof.is_nan() || dof <= 0.0 || !chi2.is_finite() || chi2 < 0.0 {
        return None;
    }
    Some(gamma_q(0.5 * dof, 0.5 * chi2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials_and_half_integers() {
        let mut f = 1.0f64;
        for n in 1..30 {
            // Γ(n) = (n−1)!
            let g = ln_gamma(n as f64);
            assert!(
                (g - f.ln()).abs() <= 1e-13 * f.ln().abs().max(1.0),
                "{n}: {g}"
            );
            f *= n as f64;
        }
        // Γ(½) = √π, Γ(3/2) = √π / 2.
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(1.5) - (PI.sqrt() / 2.0).ln()).abs() < 1e-14);
        assert!(ln_gamma(0.0).is_nan() && ln_gamma(-1.0).is_nan());
    }

    /// Table values of the χ² distribution (the 95 % and 99.9 % quantiles) and the closed
    /// form of two degrees of freedom, `P(χ²₂ > c) = e^{−c/2}`.
    #[test]
    fn p_values_match_tables_and_closed_forms() {
        let table = [
            (3.841_458_820_694_124, 1.0, 0.05),
            (18.307_038_053_275_146, 10.0, 0.05),
            (124.342_113_404_004_07, 100.0, 0.05),
            (10.827_566_170_662_733, 1.0, 0.001),
            (149.449_252_779_741_3, 100.0, 0.001),
            (0.454_936_423_119_572_7, 1.0, 0.5),
            (99.334_129_235_988_74, 100.0, 0.5),
        ];
        for (c, k, p) in table {
            let got = chi_square_p_value(c, k).unwrap();
            assert!(
                (got - p).abs() < 1e-9 * p.max(1e-3),
                "χ²({k}) > {c}: {got} vs {p}"
            );
        }
        for c in [0.0, 0.1, 1.0, 2.0, 10.0, 50.0, 700.0] {
            let got = chi_square_p_value(c, 2.0).unwrap();
            let want = (-0.5 * c).exp();
            assert!(
                (got - want).abs() <= 1e-13 * want.max(1e-300),
                "{c}: {got} vs {want}"
            );
        }
        assert_eq!(chi_square_p_value(1.0, 0.0), None);
        assert_eq!(chi_square_p_value(-1.0, 3.0), None);
        assert_eq!(chi_square_p_value(f64::NAN, 3.0), None);
    }

    /// Large degrees of freedom, where the sums need thousands of terms: the median and the
    /// tails agree with the Wilson–Hilferty normal approximation, which is accurate there.
    #[test]
    fn large_dof_agrees_with_wilson_hilferty() {
        let normal_sf = |z: f64| 0.5 * libm_erfc(z / std::f64::consts::SQRT_2);
        for dof in [1e4, 1e6] {
            for z in [-3.0, -1.0, 0.0, 1.0, 3.0, 5.0] {
                let a: f64 = 2.0 / (9.0 * dof);
                let c = dof * (1.0 - a + z * a.sqrt()).powi(3);
                let got = chi_square_p_value(c, dof).unwrap();
                let want = normal_sf(z);
                assert!(
                    (got - want).abs() < 2e-3 * want.max(1e-3),
                    "dof {dof} z {z}: {got} vs {want}"
                );
            }
        }
        // Monotone and in [0, 1] across the switch between series and fraction.
        let mut last = 1.0;
        for i in 0..200 {
            let c = 40.0 + 0.1 * i as f64;
            let p = chi_square_p_value(c, 50.0).unwrap();
            assert!(p <= last && (0.0..=1.0).contains(&p));
            last = p;
        }
    }

    /// `erfc(x) = 2/√π ∫ₓ^∞ e^{−t²} dt` by Simpson's rule on [x, x + 12] (test oracle,
    /// independent of the function under test).
    fn libm_erfc(x: f64) -> f64 {
        if x < 0.0 {
            return 2.0 - libm_erfc(-x);
        }
        let (a, b, n) = (x, x + 12.0, 20_000);
        let h = (b - a) / n as f64;
        let f = |t: f64| (-t * t).exp();
        let mut s = f(a) + f(b);
        for i in 1..n {
            let t = a + i as f64 * h;
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(t);
        }
        s * h / 3.0 * 2.0 / PI.sqrt()
    }
}
