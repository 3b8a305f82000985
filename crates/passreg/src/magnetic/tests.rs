//! The declination against NOAA's published WMM2025 test values (WMM2025_TestValues.txt of
//! the WMM2025 release: decimal year, height km, latitude, longitude, declination to 0.01°),
//! and the dates the model covers.

use super::*;

/// The date of a decimal year of the test values (`2025.5` is the 183rd day of 2025).
fn date_of(year: f64) -> Date {
    let y = year.floor() as i16;
    let days = if y % 4 == 0 { 366.0 } else { 365.0 };
    let first = jiff::civil::Date::new(y, 1, 1).unwrap();
    let d = first
        .checked_add(jiff::Span::new().days(((year - year.floor()) * days).round() as i64))
        .unwrap();
    Date(d)
}

#[test]
fn declinations_match_noaas_wmm2025_test_values() {
    // (decimal year, height km, lat, lon, declination °), from the WMM2025 test values,
    // every year of the model and both hemispheres (away from the magnetic poles, where the
    // declination changes by degrees over a day's rounding of the date).
    let values = [
        (2025.0, 65.0, 43.0, 93.0, 0.50),
        (2025.0, 51.0, -33.0, 109.0, -5.49),
        (2025.0, 39.0, -59.0, -8.0, -15.75),
        (2025.0, 3.0, -50.0, -103.0, 27.96),
        (2025.5, 63.0, 26.0, 81.0, 0.51),
        (2025.5, 44.0, 33.0, -118.0, 11.10),
        (2026.0, 69.0, 23.0, 63.0, 1.17),
        (2026.0, 33.0, -3.0, -147.0, 9.71),
        (2026.5, 14.0, 0.0, 80.0, -3.10),
        (2027.0, 44.0, 22.0, 174.0, 6.46),
        (2027.5, 0.0, -13.0, -59.0, -17.49),
        (2028.0, 71.0, 5.0, -13.0, -6.47),
        (2028.5, 11.0, 34.0, 0.0, 1.57),
        (2029.0, 41.0, 42.0, -19.0, -4.13),
        (2029.5, 33.0, 17.0, 5.0, 0.89),
    ];
    for (year, km, lat, lon, want) in values {
        let p = GeoPoint {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: Some(km * 1000.0),
        };
        let got = declination_deg(&p, date_of(year)).unwrap();
        // Published to 0.01° (rounding: 0.005°), the model in f32.
        assert!(
            (got - want).abs() <= 0.0075,
            "{year} {lat},{lon} at {km} km: {got:.4}° against NOAA's {want}°"
        );
    }
}

#[test]
fn dates_outside_the_model_are_errors_and_dates_parse() {
    let p = GeoPoint::new(52.0, 5.0);
    assert_eq!(
        declination_deg(&p, "2030-01-01".parse().unwrap()).unwrap_err(),
        "2030-01-01 is outside the dates of the World Magnetic Model (2020-01-01 to 2029-12-31)"
    );
    assert!(declination_deg(&p, "2019-12-31".parse().unwrap()).is_err());
    assert!(declination_deg(&p, "2020-01-01".parse().unwrap()).is_ok());
    assert!(declination_deg(&p, "2029-12-31".parse().unwrap()).is_ok());
    assert!("2026-13-01".parse::<Date>().is_err());
    assert!("26-01-01".parse::<Date>().is_err());
    assert_eq!(
        "2026-02-30".parse::<Date>().unwrap_err(),
        "\"2026-02-30\" is not a date YYYY-MM-DD"
    );
    // 1765000000 s is 2025-12-06 (UTC).
    let d = Date::of(Timestamp(1_765_000_000 * 1_000_000_000)).unwrap();
    assert_eq!(d.to_string(), "2025-12-06");
}

#[test]
fn one_evaluation_per_sensor_and_day_and_the_summary() {
    let p = GeoPoint::new(52.0, 5.0);
    let q = GeoPoint::new(-33.0, 151.0);
    let mut d = Declinations::new(3);
    let a: Date = "2026-03-01".parse().unwrap();
    let b: Date = "2029-03-01".parse().unwrap();
    let da = d.at(0, &p, a).unwrap();
    assert_eq!(d.at(0, &p, a).unwrap(), da);
    let db = d.at(0, &p, b).unwrap();
    let dq = d.at(1, &q, a).unwrap();
    let s = d.summaries();
    let s0 = s[0].unwrap();
    assert_eq!(s0.measurements, 3);
    assert!((s0.mean_deg - (2.0 * da + db) / 3.0).abs() < 1e-12);
    assert_eq!((s0.min_deg, s0.max_deg), (da.min(db), da.max(db)));
    // Three years move the declination in the Netherlands by more than 0.01°.
    assert!(s0.varies());
    assert_eq!(s[1].unwrap().mean_deg, dq);
    assert!(!s[1].unwrap().varies());
    assert!(s[2].is_none());
}
