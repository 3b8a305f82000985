//! Fast paths for the decimal numbers of CSV files: plain integers and plain decimals
//! (`-37.45234603868078`), which are nearly every number a file holds. Each gives exactly
//! the value of the standard library's parser, or `None` to leave the text to it (exponents,
//! `inf`, `.5`, more than 19 digits, anything unusual).
//!
//! A decimal `±w / 10^k` with `w < 10^19` and `k ≤ 22` is rounded correctly to `f64`:
//!
//! - `w ≤ 2^53` (Clinger's fast path): `w` and `10^k` are exact `f64`s and one IEEE
//!   division rounds the quotient correctly;
//! - otherwise the quotient of `w · 2^s` by `10^k` in integers (62 to 64 bits for
//!   `k ≤ 19`, more above), rounded to 53 bits to nearest, ties to even, with the
//!   remainder as the sticky bit.

/// `10^k` for `k ≤ 22`, exact in `f64`.
const POW10_F64: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `10^k` for `k ≤ 22` as integers.
const POW10_U128: [u128; 23] = {
    let mut t = [1u128; 23];
    let mut k = 1;
    while k < 23 {
        t[k] = t[k - 1] * 10;
        k += 1;
    }
    t
};

/// Digits accumulated into a `u64` without overflow (`10^19 - 1 < 2^64`).
const MAX_DIGITS: usize = 19;

/// Reads the ASCII digits of `b` from `i` on into `w` (wrapping beyond 19 digits: callers
/// count them); returns the index after them. Eight digits at a time while they last
/// (the SWAR test and conversion of fast_float).
#[inline]
fn digits(b: &[u8], mut i: usize, w: &mut u64) -> usize {
    while let Some(chunk) = b.get(i..i + 8) {
        let v = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
        let all_digits = ((v & 0xf0f0_f0f0_f0f0_f0f0)
            | ((v.wrapping_add(0x0606_0606_0606_0606) & 0xf0f0_f0f0_f0f0_f0f0) >> 4))
            == 0x3333_3333_3333_3333;
        if !all_digits {
            break;
        }
        *w = w.wrapping_mul(100_000_000).wrapping_add(eight_digits(v));
        i += 8;
    }
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *w = w.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// The value of eight ASCII digits, the first in the lowest byte.
#[inline]
fn eight_digits(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00ff_0000_00ff;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let v = v - 0x3030_3030_3030_3030;
    // Pairs of digits, then their pairs: 2-digit values in bytes 0, 2, 4, 6.
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    ((v & MASK)
        .wrapping_mul(MUL1)
        .wrapping_add(((v >> 16) & MASK).wrapping_mul(MUL2)))
        >> 32
}

/// An optional sign: (negative, index after it).
#[inline]
fn sign(b: &[u8]) -> (bool, usize) {
    match b.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    }
}

/// `[+-]?[0-9]{1,18}` as an `i64`, exactly as `str::parse::<i64>` reads it; `None` for
/// anything else (which the standard parser then reads or rejects).
#[inline]
pub(crate) fn fast_i64(text: &str) -> Option<i64> {
    let b = text.as_bytes();
    let (negative, start) = sign(b);
    let mut w = 0u64;
    let end = digits(b, start, &mut w);
    if end != b.len() || end == start || end - start > 18 {
        return None;
    }
    // w < 10^18 fits in an i64.
    let v = w as i64;
    Some(if negative { -v } else { v })
}

/// `[+-]?[0-9]+(\.[0-9]+)?` with at most 19 digits as the nearest `f64`, exactly as
/// `str::parse::<f64>` reads it; `None` for anything else.
#[inline]
pub(crate) fn fast_f64(text: &str) -> Option<f64> {
    let b = text.as_bytes();
    let (negative, start) = sign(b);
    let mut w = 0u64;
    let int_end = digits(b, start, &mut w);
    if int_end == start {
        return None;
    }
    let mut end = int_end;
    let mut k = 0;
    if b.get(end) == Some(&b'.') {
        end = digits(b, int_end + 1, &mut w);
        k = end - int_end - 1;
        if k == 0 {
            return None;
        }
    }
    if end != b.len() || int_end - start + k > MAX_DIGITS || k >= POW10_F64.len() {
        return None;
    }
    let v = if w <= 1 << 53 {
        w as f64 / POW10_F64[k]
    } else if k == 0 {
        // Integer to float conversion rounds to nearest, ties to even.
        w as f64
    } else {
        checked_quotient(w, k)
    };
    Some(if negative { -v } else { v })
}

/// `5^k` for `k ≤ 22` (`5^22 < 2^52`).
const POW5: [u64; 23] = {
    let mut t = [1u64; 23];
    let mut k = 1;
    while k < 23 {
        t[k] = t[k - 1] * 5;
        k += 1;
    }
    t
};

/// `10^-k`, rounded.
const INV_POW10: [f64; 23] = [
    1e0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14,
    1e-15, 1e-16, 1e-17, 1e-18, 1e-19, 1e-20, 1e-21, 1e-22,
];

/// The nearest `f64` to `v = w / 10^k` for `2^53 < w < 2^64` and `1 ≤ k ≤ 22`, without a
/// division: a candidate `x = m · 2^e` from floating point (within two ulps), checked and
/// moved one ulp at a time by exact integer comparisons of `v` with the midpoints
/// `(m ± ½) · 2^e`, i.e. of `2w · 2^(−e−k)` with `(2m ± 1) · 5^k` (at most 117 bits).
/// The bottom of a binade (`m = 2^52`, whose lower midpoint is closer) goes to
/// [`quotient`].
#[inline]
fn checked_quotient(w: u64, k: usize) -> f64 {
    let mut x = w as f64 * INV_POW10[k];
    let five = u128::from(POW5[k]);
    for _ in 0..4 {
        let bits = x.to_bits();
        let m = (bits & ((1 << 52) - 1)) | (1 << 52);
        if m == 1 << 52 {
            break;
        }
        let e = ((bits >> 52) & 0x7ff) as i32 - 1075;
        let d = -e - k as i32;
        let (a, lo, hi) = if d >= 0 {
            (
                u128::from(w) << (d + 1),
                u128::from(2 * m - 1) * five,
                u128::from(2 * m + 1) * five,
            )
        } else {
            (
                u128::from(w) << 1,
                (u128::from(2 * m - 1) * five) << -d,
                (u128::from(2 * m + 1) * five) << -d,
            )
        };
        if a > lo && a < hi {
            return x;
        }
        let even = m & 1 == 0;
        if a == lo {
            return if even { x } else { f64::from_bits(bits - 1) };
        }
        if a == hi {
            return if even { x } else { f64::from_bits(bits + 1) };
        }
        x = f64::from_bits(if a < lo { bits - 1 } else { bits + 1 });
    }
    quotient(w, k)
}

/// The nearest `f64` to `w / 10^k` for `2^53 < w < 2^64` and `1 ≤ k ≤ 22`, by one
/// integer division.
fn quotient(w: u64, k: usize) -> f64 {
    let p = POW10_U128[k];
    let lz = w.leading_zeros();
    // n = w · 2^s. For 10^k < 2^64, s makes the quotient q = n / 10^k fall in
    // [2^62, 2^64), which one 128-by-64-bit hardware division gives; for larger 10^k, n
    // has its top bit at 127 and q ≥ 2^127 / 10^22 > 2^53. Either way q has more than the
    // 53 bits of the result, the rest rounds it.
    let s = if p >> 64 == 0 {
        (128 - p.leading_zeros()) + lz - 1
    } else {
        64 + lz
    };
    let n = u128::from(w) << s;
    let q = n / p;
    let inexact = n - q * p != 0;
    let bits = 128 - q.leading_zeros();
    let shift = bits - 53;
    let mut mantissa = (q >> shift) as u64;
    let rest = q & ((1u128 << shift) - 1);
    let half = 1u128 << (shift - 1);
    if rest > half || (rest == half && (inexact || mantissa & 1 == 1)) {
        // At most 2^53: still exact in f64.
        mantissa += 1;
    }
    // value = mantissa · 2^(shift − s), a normal number (|exponent| < 100).
    let exponent = shift as i32 - s as i32;
    let scale = f64::from_bits(((1023 + exponent) as u64) << 52);
    mantissa as f64 * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn same_f64(s: &str) {
        let expected: Option<f64> = s.parse().ok();
        if let Some(v) = fast_f64(s) {
            assert_eq!(
                Some(v.to_bits()),
                expected.map(f64::to_bits),
                "fast path of {s:?}"
            );
        }
    }

    fn same_i64(s: &str) {
        if let Some(v) = fast_i64(s) {
            assert_eq!(Some(v), s.parse::<i64>().ok(), "fast path of {s:?}");
        }
    }

    #[test]
    fn plain_decimals_take_the_fast_path_others_do_not() {
        for (s, v) in [
            ("45", 45.0f64),
            ("-45.25", -45.25),
            ("+0.5", 0.5),
            ("007.50", 7.5),
            ("-0", -0.0),
            ("127.89161892130942", 127.891_618_921_309_42),
            ("-37.45234603868078", -37.452_346_038_680_78),
            ("9007199254740993", 9_007_199_254_740_992.0),
            ("0.1", 0.1),
        ] {
            assert_eq!(fast_f64(s).map(f64::to_bits), Some(v.to_bits()), "{s}");
        }
        assert_eq!(fast_f64("-0").map(f64::is_sign_negative), Some(true));
        for s in [
            "",
            "-",
            "+",
            ".5",
            "5.",
            "1e3",
            "1E-3",
            "inf",
            "NaN",
            "1.2.3",
            "1,5",
            " 1",
            "1 ",
            "12345678901234567890",
            "0.12345678901234567890",
            "1.00000000000000000000001",
            "--1",
            "0x10",
            "١",
        ] {
            assert_eq!(fast_f64(s), None, "{s:?}");
            same_f64(s);
        }
        assert_eq!(fast_i64("-123"), Some(-123));
        assert_eq!(fast_i64("+7"), Some(7));
        assert_eq!(
            fast_i64("999999999999999999"),
            Some(999_999_999_999_999_999)
        );
        for s in [
            "",
            "-",
            "+",
            "1.0",
            "1e3",
            "9999999999999999999",
            " 1",
            "-+1",
            "0x1",
        ] {
            assert_eq!(fast_i64(s), None, "{s:?}");
            same_i64(s);
        }
    }

    #[test]
    fn halfway_decimals_round_to_even() {
        // (2m + 1) · 2^(e − 1) exactly halfway between two neighbouring f64s, written with
        // k decimals: only possible for small k within 19 digits.
        let mut found = 0;
        for k in 1..=4u32 {
            for m in [
                (1u64 << 52) + 1,
                (1 << 52) + 2,
                (1 << 53) - 1,
                (1 << 53) - 2,
                0x1_2345_6789_abcd,
            ] {
                for shift in 0..=12u32 {
                    // w = (2m + 1) · 5^k · 2^shift, value = w / 10^k.
                    let Some(w) = (2 * m + 1)
                        .checked_mul(5u64.pow(k))
                        .and_then(|x| x.checked_mul(1 << shift))
                    else {
                        continue;
                    };
                    if w >= 10u64.pow(19) {
                        continue;
                    }
                    let digits = w.to_string();
                    let (a, b) = digits.split_at(digits.len() - k as usize);
                    let s = format!("{a}.{b}");
                    assert!(fast_f64(&s).is_some(), "{s}");
                    same_f64(&s);
                    same_f64(&format!("-{s}"));
                    found += 1;
                }
            }
        }
        assert!(found > 50, "{found}");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        /// Shortest and fixed-precision writings of any finite f64 read back as the
        /// standard parser reads them.
        #[test]
        fn formatted_floats_match_the_standard_parser(bits in any::<u64>(), places in 0usize..25) {
            let x = f64::from_bits(bits);
            if x.is_finite() {
                same_f64(&format!("{x}"));
                same_f64(&format!("{x:.places$}"));
            }
            let y = (x.abs() % 1e4).copysign(x);
            if y.is_finite() {
                same_f64(&format!("{y}"));
                same_f64(&format!("{y:.places$}"));
            }
        }

        /// Arbitrary digit strings around the 19-digit and 2^53 limits.
        #[test]
        fn digit_strings_match_the_standard_parser(
            int in "[+-]?[0-9]{0,20}",
            frac in proptest::option::of("[0-9]{0,23}"),
        ) {
            let s = match &frac { Some(f) => format!("{int}.{f}"), None => int.clone() };
            same_f64(&s);
            same_i64(&int);
        }

        /// The checked candidate and the integer division agree.
        #[test]
        fn checked_quotient_equals_the_division(w in (1u64 << 53)..10_000_000_000_000_000_000, k in 1usize..23) {
            prop_assert_eq!(checked_quotient(w, k).to_bits(), quotient(w, k).to_bits());
        }

        /// Integers near the largest mantissas.
        #[test]
        fn large_mantissas_match(w in (1u64 << 53)..10_000_000_000_000_000_000, k in 0usize..20) {
            let digits = w.to_string();
            let k = k.min(digits.len() - 1);
            let (a, b) = digits.split_at(digits.len() - k);
            let s = if k == 0 { a.to_string() } else { format!("{a}.{b}") };
            prop_assert!(fast_f64(&s).is_some());
            same_f64(&s);
        }
    }
}
