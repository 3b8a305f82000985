//! Tests of the scenario reader: the built-ins, the motions, and the errors of bad files.

use super::*;
use crate::geometry::Point;

const PAPER_TOML: &str = include_str!("../../../../scenarios/paper.toml");

fn parse(text: &str) -> Result<Scenario> {
    Scenario::from_toml_str(text, "t.toml", "t")
}

fn input_line(e: &Error) -> (Option<u64>, Option<String>, String) {
    match e {
        Error::Input { location, message } => {
            (location.line, location.field.clone(), message.clone())
        }
        other => panic!("not an input error: {other}"),
    }
}

#[test]
fn paper_file_equals_built_in() {
    let file = Scenario::from_toml_str(PAPER_TOML, "scenarios/paper.toml", "paper").unwrap();
    assert_eq!(file, Scenario::paper());
    // The formula of math.md §8 at k = 1 and k = 100.
    let p = &Scenario::paper().targets[0];
    assert_eq!(p.scans(), 1..101);
    assert!((p.positions[0].x - (130.0 + 150.0 * 0.06f64.sin())).abs() < 1e-12);
    assert!((p.positions[99].y - (30.0 - 500.0)).abs() < 1e-12);
    assert_eq!(load_scenario("paper").unwrap(), Scenario::paper());
}

#[test]
fn built_in_examples_load() {
    let four = load_scenario("four_sensors").unwrap();
    assert!(four.sensors.len() >= 4);
    let linger = load_scenario("baseline_linger").unwrap();
    assert_eq!(linger.sensors, Scenario::paper().sensors);
    for name in BUILT_IN {
        let s = load_scenario(name).unwrap();
        assert_eq!(s.name, name);
        assert!(!s.description.is_empty());
    }
}

#[test]
fn baseline_linger_is_in_the_a_b_blind_spot_for_many_scans() {
    use crate::geometry::{azimuth, classify_pair};
    let s = load_scenario("baseline_linger").unwrap();
    let (a, b) = (&s.sensors[0], &s.sensors[1]);
    let gamma_min = 10f64.to_radians();
    let mut blind_true = 0;
    let mut blind_biased = 0;
    for p in &s.targets[0].positions {
        let (ta, tb) = (azimuth(&a.position, p), azimuth(&b.position, p));
        if classify_pair(&a.position, ta, &b.position, tb, gamma_min).is_err() {
            blind_true += 1;
        }
        let (za, zb) = (ta + a.bias_rad.unwrap(), tb + b.bias_rad.unwrap());
        if classify_pair(&a.position, za, &b.position, zb, gamma_min).is_err() {
            blind_biased += 1;
        }
    }
    assert!(
        blind_true >= 30,
        "A-B in the blind spot at {blind_true} scans"
    );
    assert!(
        blind_biased >= 30,
        "biased A-B blind at {blind_biased} scans"
    );
    // The partner C sees the target well from A where A-B is blind.
    let c = &s.sensors[2];
    let usable_ac = s.targets[0]
        .positions
        .iter()
        .filter(|p| {
            let (ta, tc) = (azimuth(&a.position, p), azimuth(&c.position, p));
            classify_pair(&a.position, ta, &c.position, tc, gamma_min).is_ok()
        })
        .count();
    assert!(usable_ac >= 30, "A-C usable at {usable_ac} scans");
}

#[test]
fn waypoints_move_at_constant_speed() {
    let w = [
        Point::new(0.0, 0.0),
        Point::new(10.0, 0.0),
        Point::new(10.0, 10.0),
    ];
    let p = Motion::sample_waypoints(&w, 4.0, None).unwrap();
    assert_eq!(p.len(), 6); // arc lengths 0, 4, …, 20
    assert_eq!(p[2], Point::new(8.0, 0.0));
    assert!((p[3] - Point::new(10.0, 2.0)).norm() < 1e-12);
    assert!((p[5] - Point::new(10.0, 10.0)).norm() < 1e-12);
    for q in p.windows(2).take(2) {
        assert!(((q[1] - q[0]).norm() - 4.0).abs() < 1e-12);
    }
    assert!(Motion::sample_waypoints(&w, 4.0, Some(7)).is_err());
    assert_eq!(Motion::sample_waypoints(&w, 4.0, Some(3)).unwrap().len(), 3);
    assert!(Motion::sample_waypoints(&w, 1e-9, None).is_err());
}

proptest::proptest! {
    /// Positions along waypoints: one per `speed` of arc length, on the path, ending
    /// within one step of the last waypoint; consecutive positions are never farther
    /// apart than `speed` (exactly `speed` within one segment).
    #[test]
    fn waypoint_samples_walk_the_path_at_constant_speed(
        pts in proptest::collection::vec((-100.0f64..100.0, -100.0f64..100.0), 2..6),
        speed in 0.5f64..20.0,
    ) {
        let w: Vec<Point> = pts.iter().map(|&(x, y)| Point::new(x, y)).collect();
        let length: f64 = w.windows(2).map(|s| (s[1] - s[0]).norm()).sum();
        let p = Motion::sample_waypoints(&w, speed, None).unwrap();
        proptest::prop_assert_eq!(p.len(), (length / speed * (1.0 + 1e-12)).floor() as usize + 1);
        proptest::prop_assert_eq!(p[0], w[0]);
        proptest::prop_assert!((p[p.len() - 1] - w[w.len() - 1]).norm() <= speed + 1e-9);
        for q in p.windows(2) {
            proptest::prop_assert!((q[1] - q[0]).norm() <= speed * (1.0 + 1e-9) + 1e-9);
        }
        // Every sample lies on some segment of the path.
        for q in &p {
            let on = w.windows(2).any(|s| {
                let d = s[1] - s[0];
                let l2 = d.norm_squared();
                let t = if l2 > 0.0 { ((q - s[0]).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
                (s[0] + d * t - q).norm() < 1e-7
            });
            proptest::prop_assert!(on, "{q:?} is off the path");
        }
        proptest::prop_assert!(Motion::sample_waypoints(&w, speed, Some(p.len() + 1)).is_err());
    }
}

const SENSORS: &str = r#"
[[sensors]]
id = "A"
x = 0.0
y = 0.0
sigma_deg = 1.0
[[sensors]]
id = "B"
x = 10.0
y = 0.0
sigma_deg = 1.0
bias_deg = 2.0
detection_probability = 0.5
"#;

#[test]
fn table_and_several_targets() {
    let text = format!(
        "{SENSORS}
[[targets]]
id = \"p\"
kind = \"table\"
first_scan = 5
positions = [[1.0, 2.0], [3.0, 4.0]]
[[targets]]
id = \"q\"
kind = \"waypoints\"
speed = 1.0
waypoints = [[0.0, 5.0], [3.0, 5.0]]
"
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.targets[0].scans(), 5..7);
    assert_eq!(s.targets[1].positions.len(), 4);
    assert_eq!(s.detection_probability, vec![1.0, 0.5]);
    assert_eq!(s.sensors[0].bias_rad, Some(0.0));
    let truth = s.truth();
    assert_eq!(truth.len(), 6);
    assert_eq!(truth.position("q", 4), Some(Point::new(3.0, 5.0)));
    assert_eq!(s.name, "t");
}

#[test]
fn errors_name_line_and_key() {
    let target = "\n[[targets]]\nkind = \"table\"\npositions = [[1.0, 2.0]]\n";
    // Syntax error.
    let e = parse("name = \n").unwrap_err();
    assert_eq!(input_line(&e).0, Some(1));
    assert!(e.to_string().starts_with("t.toml:1:"), "{e}");
    // Wrong type: the key is named.
    let text = SENSORS.replace("sigma_deg = 1.0\n[[", "sigma_deg = \"a\"\n[[") + target;
    let e = parse(&text).unwrap_err();
    let (line, key, _) = input_line(&e);
    assert_eq!(line, Some(6));
    assert_eq!(key.as_deref(), Some("sigma_deg"));
    // sigma <= 0.
    let text = SENSORS.replace("sigma_deg = 1.0\n[[", "sigma_deg = 0.0\n[[") + target;
    let e = parse(&text).unwrap_err();
    assert_eq!(input_line(&e).0, Some(6));
    assert!(e.to_string().contains("sigma_deg must be > 0"), "{e}");
    // Non-finite.
    let text = SENSORS.replace("x = 10.0", "x = nan") + target;
    let e = parse(&text).unwrap_err();
    assert_eq!(input_line(&e).0, Some(9));
    assert!(
        e.to_string().contains("x NaN is not a finite number"),
        "{e}"
    );
    // Duplicate ids.
    let text = SENSORS.replace("id = \"B\"", "id = \"A\"") + target;
    let e = parse(&text).unwrap_err();
    assert_eq!(input_line(&e).0, Some(8));
    assert!(e.to_string().contains("repeats sensor 1"), "{e}");
    // Unknown key.
    let text = SENSORS.replace("bias_deg", "bias_degrees") + target;
    let e = parse(&text).unwrap_err();
    assert_eq!(input_line(&e).0, Some(12));
    assert!(e.to_string().contains("bias_degrees"), "{e}");
    // Fewer than one scan.
    let text = format!(
        "{SENSORS}\n[[targets]]\nkind = \"parametric\"\nscans = 0\nx = {{ offset = 1.0 }}\ny = {{ rate = 1.0 }}\n"
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(input_line(&e).1.as_deref(), Some("scans"));
    assert_eq!(input_line(&e).0, Some(17));
    // Wrong kind and misplaced keys.
    let e = parse(&(SENSORS.to_owned() + &target.replace("table", "spiral"))).unwrap_err();
    assert!(e.to_string().contains("\"spiral\" is not one of"), "{e}");
    let e = parse(&(SENSORS.to_owned() + target + "speed = 3.0\n")).unwrap_err();
    assert!(e.to_string().contains("speed is not a key of kind"), "{e}");
    // No targets / no sensors.
    assert!(parse(SENSORS).unwrap_err().to_string().contains("targets"));
    assert!(parse(target).unwrap_err().to_string().contains("sensors"));
    // Scan numbers out of range.
    let e =
        parse(&(SENSORS.to_owned() + target + "first_scan = 9223372036854775807\n")).unwrap_err();
    assert!(e.to_string().contains("first_scan"), "{e}");
    // Detection probability out of range.
    let text = SENSORS.replace("= 0.5", "= 1.5") + target;
    assert!(parse(&text).unwrap_err().to_string().contains("[0, 1]"));
}

#[test]
fn unknown_built_in_or_missing_file_is_an_input_error() {
    let e = load_scenario("papr").unwrap_err();
    assert!(e.is_input_error());
    assert!(e.to_string().contains("built-in"), "{e}");
    let e = load_scenario("/nonexistent/x.toml").unwrap_err();
    assert!(e.is_input_error());
}

#[test]
fn asynchronous_scenarios_are_read_and_checked() {
    let s = load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap();
    let clocks = s.clocks.as_ref().unwrap();
    assert_eq!(clocks.len(), 4);
    assert_eq!(clocks[2].clock_offset_s, -3.0);
    assert_eq!(
        s.start_time,
        crate::time::Timestamp::parse("2026-12-15T10:00:00Z")
            .unwrap()
            .0
    );
    let t1 = &s.targets[0];
    assert!(t1.is_timed());
    assert_eq!(t1.position_at(10.0), Some(Point::new(23.0, -27.5)));
    assert_eq!(t1.position_at(301.0), None);
    let t4 = &s.targets[3];
    let (a, b) = t4.time_span().unwrap();
    assert_eq!(a, 0.0);
    assert!((b - (75f64.powi(2) + 90f64.powi(2)).sqrt() / 0.25).abs() < 1e-9);
    assert_eq!(t4.position_at(0.0), Some(Point::new(-20.0, 120.0)));

    let sensor = "[[sensors]]\nid = \"A\"\nx = 0.0\ny = 0.0\nsigma_deg = 1.0\n";
    let clocked = "[[sensors]]\nid = \"B\"\nx = 1.0\ny = 0.0\nsigma_deg = 1.0\nperiod_s = 1.0\n";
    let timed = "[[targets]]\nkind = \"parametric\"\nend_s = 10.0\nx = { rate = 1.0 }\ny = { offset = 5.0 }\n";
    let scanned = "[[targets]]\nkind = \"parametric\"\nscans = 10\nx = { rate = 1.0 }\ny = { offset = 5.0 }\n";
    // A period on one sensor only.
    let e = parse(&format!("{sensor}{clocked}{timed}")).unwrap_err();
    assert!(
        e.to_string()
            .contains("period_s is required on every sensor"),
        "{e}"
    );
    // A target in continuous time with per-scan sensors, and the other way round.
    let e = parse(&format!("{sensor}{timed}")).unwrap_err();
    assert!(e.to_string().contains("every sensor needs period_s"), "{e}");
    let e = parse(&format!("{clocked}{scanned}")).unwrap_err();
    assert!(e.to_string().contains("moves per scan"), "{e}");
    // Clock keys without a period; a bad period; a per-scan key on a timed target.
    let e = parse(&format!("{}clock_offset_s = 1.0\n{scanned}", sensor)).unwrap_err();
    assert!(e.to_string().contains("needs period_s"), "{e}");
    let e = parse(&format!("{}{timed}", clocked.replace("1.0\n", "0.0\n"))).unwrap_err();
    assert!(e.to_string().contains("must be > 0"), "{e}");
    let e = parse(&format!("{clocked}{timed}scans = 3\n")).unwrap_err();
    assert!(e.to_string().contains("per-scan key"), "{e}");
    let e = parse(&format!("start_time = \"yesterday\"\n{clocked}{timed}")).unwrap_err();
    assert!(e.to_string().contains("start_time"), "{e}");
    assert!(parse(&format!("{clocked}{timed}")).is_ok());
}

#[test]
fn a_centre_places_the_sensors_on_the_earth_and_is_checked() {
    let s = load_scenario("paper_62n").unwrap();
    let paper = Scenario::paper();
    for (g, p) in s.sensors.iter().zip(&paper.sensors) {
        let geo = g.geodetic.expect("placed on the Earth");
        assert!((g.position - p.position).norm() < 1e-6, "{:?}", g.position);
        assert!((geo.point.lat_deg - 62.0).abs() < 3.0);
    }
    assert_eq!(s.targets, paper.targets);
    let bad = "centre = { lat = 95.0, lon = 0.0 }\n[[sensors]]\nid = \"A\"\nx = 0.0\ny = 0.0\nsigma_deg = 1.0\n\
               [[targets]]\nscans = 3\nkind = \"parametric\"\nx = { offset = 1.0 }\ny = { offset = 2.0 }\n";
    let err = Scenario::from_toml_str(bad, "bad.toml", "bad")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("bad.toml:1: centre"), "{err}");
    let unknown = bad.replace("lat = 95.0", "lat = 10.0, alt = 3.0");
    assert!(Scenario::from_toml_str(&unknown, "bad.toml", "bad").is_err());
}
