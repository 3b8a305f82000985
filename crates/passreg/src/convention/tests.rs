//! The conversions of the conventions: the unit, the bearing convention (its own inverse),
//! the names of the options' values.

use super::*;
use proptest::prelude::*;

/// `a − b` wrapped to (−π, π].
fn wrapped(a: f64, b: f64) -> f64 {
    crate::angle::wrap_pi(a - b)
}

#[test]
fn defaults_read_degrees_value_for_value() {
    let c = Conventions::default();
    assert!(c.is_default());
    for v in [0.0, 1.0, -179.5, 359.999, 12345.678] {
        assert_eq!(c.azimuth_rad(v).to_bits(), v.to_radians().to_bits());
    }
}

#[test]
fn ccw_east_turns_into_cw_north() {
    let c = Conventions {
        bearing: BearingConvention::CcwEast,
        ..Default::default()
    };
    // East (0° ccw) is 90° cw; north (90° ccw) is 0°; west (180°) is 270° (−90°); south
    // (270°) is 180°.
    for (ccw, cw) in [
        (0.0, 90.0),
        (90.0, 0.0),
        (180.0, -90.0),
        (270.0, 180.0),
        (45.0, 45.0),
    ] {
        let got: f64 = c.azimuth_rad(ccw);
        assert!(
            wrapped(got, f64::to_radians(cw)).abs() < 1e-12,
            "{ccw} → {got}"
        );
    }
    // Radians: π/2 ccw is north.
    let r = Conventions {
        angle_unit: AngleUnit::Rad,
        bearing: BearingConvention::CcwEast,
        ..Default::default()
    };
    assert!(r.azimuth_rad(std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    // A relative angle takes the unit only.
    assert_eq!(r.angle_rad(0.5), 0.5);
}

#[test]
fn values_parse_and_print_and_a_wrong_one_names_the_choices() {
    for u in AngleUnit::ALL {
        assert_eq!(u.name().parse::<AngleUnit>(), Ok(*u));
    }
    for b in BearingConvention::ALL {
        assert_eq!(b.to_string().parse::<BearingConvention>(), Ok(*b));
    }
    assert_eq!("Magnetic".parse::<North>(), Ok(North::Magnetic));
    assert_eq!(
        "grad".parse::<AngleUnit>().unwrap_err(),
        "unknown angle unit \"grad\" (expected deg or rad)"
    );
    assert_eq!(
        "cw-east".parse::<BearingConvention>().unwrap_err(),
        "unknown bearing convention \"cw-east\" (expected cw-north or ccw-east)"
    );
}

proptest! {
    /// ccw-east → cw-north applied twice gives the bearing back, in either unit.
    #[test]
    fn the_convention_map_is_its_own_inverse(a in -720.0f64..720.0) {
        let b = BearingConvention::CcwEast;
        let r = a.to_radians();
        prop_assert!(wrapped(b.to_cw_north(b.to_cw_north(r)), r).abs() < 1e-12);
        // Twice round: cw → ccw → cw → ccw → cw.
        let four = b.to_cw_north(b.to_cw_north(b.to_cw_north(b.to_cw_north(r))));
        prop_assert!(wrapped(four, r).abs() < 1e-12);
        prop_assert_eq!(b.other().other(), b);
    }

    /// Degrees and radians of one angle give one azimuth.
    #[test]
    fn degrees_and_radians_agree(a in -720.0f64..720.0, ccw in any::<bool>()) {
        let bearing = if ccw { BearingConvention::CcwEast } else { BearingConvention::CwNorth };
        let deg = Conventions { bearing, ..Default::default() };
        let rad = Conventions { angle_unit: AngleUnit::Rad, bearing, ..Default::default() };
        prop_assert!(wrapped(deg.azimuth_rad(a), rad.azimuth_rad(a.to_radians())).abs() < 1e-12);
    }
}
