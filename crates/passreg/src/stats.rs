//! The few distributions passreg needs: the χ² tail probability of a fit's cost (its
//! goodness of fit), the χ² and normal quantiles (thresholds of tests).

/// `ln Γ(x)` for `x > 0`, by Lanczos' approximation (g = 7, 9 terms; relative error below
/// 2e-15 for the arguments used here), with the reflection formula below 0.5.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised upper incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)` for `a > 0`,
/// `x ≥ 0`: by its power series for `x < a + 1` (as `1 − P`), else by Lentz's continued
/// fraction (Numerical Recipes' `gammq`), to a relative accuracy of about 1e-14.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x.is_nan() || a.is_nan() || a <= 0.0 {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if x.is_infinite() {
        return 0.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) = e^{−x} x^a / Γ(a + 1) Σ_k x^k / ((a + 1)…(a + k)).
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..MAX_TERMS {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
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
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        log_prefactor.exp() * h
    }
}

/// Most terms of the series or the continued fraction of [`gamma_q`] (both need `O(√a)`
/// terms: a few thousand for a million degrees of freedom).
const MAX_TERMS: usize = 1_000_000;

/// The p-value of a fit of cost `chi2` with `dof` degrees of freedom, the upper tail
/// `P(χ²_dof > chi2) = Q(dof/2, chi2/2)` of the χ² distribution; `None` when there is no degree of freedom or the cost is not a finite
/// number ≥ 0.
pub fn chi_square_p_value(chi2: f64, dof: f64) -> Option<f64> {
    if dof.is_nan() || dof <= 0.0 || !chi2.is_finite() || chi2 < 0.0 {
        return None;
    }
    Some(chi_square_sf(chi2, dof))
}

/// The probability that a χ² variable with `dof` degrees of freedom exceeds `x`:
/// `Q(dof/2, x/2)` (the p-value of a fit whose cost is `x`). `dof > 0`.
pub fn chi_square_sf(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x).clamp(0.0, 1.0)
}

/// The `p` quantile of `χ²(dof)` by the Wilson–Hilferty approximation: `(χ²/ν)^{1/3}` is
/// nearly normal with mean `1 − 2/(9ν)` and variance `2/(9ν)`, so
///
/// ```text
/// χ²_p(ν) ≈ ν (1 − 2/(9ν) + z_p √(2/(9ν)))³,   z_p = Φ⁻¹(p).
/// ```
///
/// At `p = 0.999` it is high by 2.3 % at `ν = 2` (14.13 instead of 13.82), 0.6 % at
/// `ν = 10` and below 0.1 % from `ν = 50`. `dof > 0`, `0 < p < 1`.
pub fn chi_square_quantile(p: f64, dof: f64) -> f64 {
    let a = 2.0 / (9.0 * dof);
    let c = 1.0 - a + normal_quantile(p) * a.sqrt();
    dof * c.max(0.0).powi(3)
}

/// The standard normal quantile `Φ⁻¹(p)`, `0 < p < 1`, by Acklam's rational approximation
/// (relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials_and_half_integers() {
        let mut f = 1.0f64;
        for n in 1..30 {
            // Γ(n) = (n − 1)!
            assert!(
                (ln_gamma(n as f64) - f.ln()).abs() < 1e-12 * f.ln().max(1.0),
                "{n}"
            );
            f *= n as f64;
        }
        // Γ(1/2) = √π, Γ(3/2) = √π / 2.
        let sqrt_pi = std::f64::consts::PI.sqrt();
        assert!((ln_gamma(0.5) - sqrt_pi.ln()).abs() < 1e-14);
        assert!((ln_gamma(1.5) - (sqrt_pi / 2.0).ln()).abs() < 1e-14);
    }

    /// Values from the closed forms: χ²(2) tail `e^{−x/2}`, χ²(1) tail `erfc(√(x/2))`, and for
    /// even `ν` the finite sum `e^{−x/2} Σ_{i<ν/2} (x/2)^i / i!` evaluated to 50 digits.
    #[test]
    fn chi_square_tail_known_values() {
        for x in [0.1, 1.0, 5.0, 20.0, 80.0] {
            let want = (-x / 2.0f64).exp();
            let got = chi_square_sf(x, 2.0);
            assert!(
                (got - want).abs() <= 1e-13 * want.max(1e-300),
                "{x}: {got} {want}"
            );
        }
        // erfc(√(x/2)) for x = 3.841458820694124 (the 0.95 quantile of χ²(1)) is 0.05.
        assert!((chi_square_sf(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-12);
        let even = [
            (29.588_298_445_074_61, 10.0, 0.000_999_999_999_999_928_3),
            (124.342_113_404_004_07, 100.0, 0.050_000_000_000_000_07),
            (150.0, 100.0, 0.000_903_932_042_354_009_1),
            (7.3, 6.0, 0.293_992_155_398_696_4),
        ];
        for (x, dof, want) in even {
            let got = chi_square_sf(x, dof);
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{x}, {dof}: {got} {want}"
            );
        }
        // Both branches meet at x = a + 1 continuously.
        let a = 7.5;
        let (lo, hi) = (gamma_q(a, a + 1.0 - 1e-9), gamma_q(a, a + 1.0 + 1e-9));
        assert!((lo - hi).abs() < 1e-8);
        assert_eq!(chi_square_sf(0.0, 3.0), 1.0);
        assert_eq!(chi_square_sf(f64::INFINITY, 3.0), 0.0);
        assert!(chi_square_sf(1e5, 300.0) < 1e-300);
    }

    #[test]
    fn quantile_and_tail_agree() {
        for dof in [5.0, 50.0, 500.0] {
            let q = chi_square_quantile(0.999, dof);
            let p = chi_square_sf(q, dof);
            // Wilson–Hilferty is within a few percent of the quantile here.
            assert!((p - 0.001).abs() < 0.0005, "{dof}: {p}");
        }
    }
}
