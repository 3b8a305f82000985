use super::*;

const SENSORS: &str =
    "id,x,y,sigma_deg,bias_deg\nA,0,0,0.2,-3.5\nB,1000,0,0.1,2\nC,500.5,800,0.15,\n";
const MEAS: &str = "scan,sensor,azimuth_deg\n1,A,45\n1,B,-45.25\n1,C,180\n2,A,44.5\n2,C,179.75\n";
const TRAJ: &str = "scan,x,y\n1,500,500\n2,510.5,505\n";

fn sensors() -> Vec<Sensor> {
    parse_sensors(SENSORS.as_bytes(), "sensors.csv").unwrap()
}

fn s_err(text: &str) -> String {
    parse_sensors(text.as_bytes(), "sensors.csv")
        .unwrap_err()
        .to_string()
}

fn m_err(text: &str) -> String {
    parse_measurements(text.as_bytes(), "measurements.csv", &sensors())
        .unwrap_err()
        .to_string()
}

fn t_err(text: &str) -> String {
    parse_trajectory(text.as_bytes(), "trajectory.csv")
        .unwrap_err()
        .to_string()
}

#[test]
fn reads_clean_files_in_radians() {
    let s = sensors();
    assert_eq!(s.len(), 3);
    assert_eq!(s[1].id, "B");
    assert_eq!(s[1].position.x, 1000.0);
    assert_eq!(s[0].sigma_rad, 0.2f64.to_radians());
    assert_eq!(s[0].bias_rad, Some((-3.5f64).to_radians()));
    assert_eq!(s[2].bias_rad, None);
    let m = parse_measurements(MEAS.as_bytes(), "m.csv", &s).unwrap();
    assert_eq!(m.n_units(), 2);
    assert_eq!(m.len(), 5);
    assert_eq!(m.unit(0).azimuth_of(1), Some((-45.25f64).to_radians()));
    assert_eq!(m.unit(1).sensors, &[0, 2]);
    assert!(!m.has_named_targets());
    let t = parse_trajectory(TRAJ.as_bytes(), "t.csv").unwrap();
    assert_eq!(t.position("", 2), Some(crate::Point::new(510.5, 505.0)));
}

#[test]
fn awkward_but_valid_files_give_identical_values() {
    let s_awk = "\u{feff}# sensors\r\n  y , sigma_deg,extra, id ,x ,bias_deg\r\n\r\n0,0.2,zz,A,0,-3.5\r\n# B next\r\n0, 0.1 ,,\"B\",1000,2\r\n800,0.15,\"q,\"\"x\",C,500.5,\r\n";
    assert_eq!(parse_sensors(s_awk.as_bytes(), "s").unwrap(), sensors());
    let m_awk = "\u{feff}sensor;,azimuth_deg,scan\r\n".replace(";", "")
        + "A,45,1\r\n\t B , -45.25 , 1\r\n# comment\r\n\r\nC,180,1\r\nA,44.5,2\r\nC,179.75,2";
    let m_awk = m_awk.replace("sensor,", "sensor,note,");
    let m_awk = m_awk
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 || l.trim().is_empty() || l.starts_with('#') {
                l.to_owned()
            } else {
                let (a, b) = l.split_once(',').unwrap();
                format!("{a},x,{b}")
            }
        })
        .collect::<Vec<_>>()
        .join("\r\n");
    let clean = parse_measurements(MEAS.as_bytes(), "m", &sensors()).unwrap();
    assert_eq!(
        parse_measurements(m_awk.as_bytes(), "m", &sensors()).unwrap(),
        clean
    );
    // Rows in another order group into the same units.
    let shuffled = "scan,sensor,azimuth_deg\n2,C,179.75\n1,C,180\n1,A,45\n2,A,44.5\n1,B,-45.25\n";
    assert_eq!(
        parse_measurements(shuffled.as_bytes(), "m", &sensors()).unwrap(),
        clean
    );
    let t_awk = "# truth\r\nextra,y,x,scan\r\n,500,500,1\r\n q , 505 , 510.5 , 2 \r\n";
    assert_eq!(
        parse_trajectory(t_awk.as_bytes(), "t").unwrap(),
        parse_trajectory(TRAJ.as_bytes(), "t").unwrap()
    );
}

#[test]
fn sensor_errors_name_line_and_field() {
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,0,1\nB,1,1,1\nA,2,2,1\n"),
        "sensors.csv:4: id \"A\" repeats the sensor of line 2"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,zero,1\n"),
        "sensors.csv:2: y \"zero\" is not a number"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,0,0\n"),
        "sensors.csv:2: sigma_deg 0 must be greater than 0"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,0,-1\n"),
        "sensors.csv:2: sigma_deg -1 must be greater than 0"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,0,NaN\n"),
        "sensors.csv:2: sigma_deg \"NaN\" is not a finite number"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,inf,0,1\n"),
        "sensors.csv:2: x \"inf\" is not a finite number"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,1e400,0,1\n"),
        "sensors.csv:2: x \"1e400\" is not a finite number"
    );
    assert!(
        s_err("id,x,y,sigma_deg\nA,1e13,0,1\n")
            .starts_with("sensors.csv:2: x 1e13 is out of range: |x| must be at most 1e12")
    );
    assert!(
        s_err("id,x,y,sigma_deg\nA,0,0,1e-20\n")
            .starts_with("sensors.csv:2: sigma_deg 1e-20 is too small")
    );
    assert!(
        s_err("id,x,y,sigma_deg\nA,0,0,400\n")
            .starts_with("sensors.csv:2: sigma_deg 400 is too large")
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\n,0,0,1\n"),
        "sensors.csv:2: id is empty"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,,0,1\n"),
        "sensors.csv:2: x is empty"
    );
    assert_eq!(
        s_err("id,x,sigma_deg\nA,0,1\n"),
        "sensors.csv:1: y column is missing from the header (found: id, x, sigma_deg)"
    );
    assert_eq!(
        s_err("# only a header\nid,x,y,sigma_deg\n\n"),
        "sensors.csv: has no sensors: a header and nothing else"
    );
    assert_eq!(
        s_err("\n# nothing\n"),
        "sensors.csv: is empty: expected a header line with the column names"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg\nA,0,0,1,9\n"),
        "sensors.csv:2: row has 5 fields but the header (line 1) has 4"
    );
}

#[test]
fn measurement_errors_name_line_and_field() {
    let h = "scan,sensor,azimuth_deg\n";
    assert_eq!(
        m_err(&format!("{h}1,A,10\n1,B,abc\n")),
        "measurements.csv:3: azimuth_deg \"abc\" is not a number"
    );
    assert_eq!(
        m_err(&format!("{h}1,A,10\n1,Z,10\n")),
        "measurements.csv:3: sensor \"Z\" is not the id of a sensor in the sensor file"
    );
    assert_eq!(
        m_err(&format!("{h}1,A,10\n#\n1,A,11\n")),
        "measurements.csv:4: sensor \"A\" at scan 1 repeats line 2: at most one row per target, scan and sensor"
    );
    assert_eq!(
        m_err("target,scan,sensor,azimuth_deg\nt,1,A,10\nu,1,A,10\nt,1,A,11\n"),
        "measurements.csv:4: sensor \"A\" at target \"t\" scan 1 repeats line 2: at most one row per target, scan and sensor"
    );
    assert_eq!(
        m_err(&format!("{h}1.5,A,10\n")),
        "measurements.csv:2: scan \"1.5\" is not an integer"
    );
    assert_eq!(
        m_err(&format!("{h}one,A,10\n")),
        "measurements.csv:2: scan \"one\" is not an integer"
    );
    assert_eq!(
        m_err(&format!("{h}2.0,A,10\n")),
        "measurements.csv:2: scan \"2.0\" is not an integer: write it with digits only"
    );
    assert_eq!(
        m_err(&format!("{h}99999999999999999999,A,10\n")),
        "measurements.csv:2: scan \"99999999999999999999\" is out of range for an integer (at most 9223372036854775807 in size)"
    );
    assert_eq!(
        m_err(&format!("{h}1,A,nan\n")),
        "measurements.csv:2: azimuth_deg \"nan\" is not a finite number"
    );
    assert!(m_err(&format!("{h}1,A,-2e9\n")).starts_with(
        "measurements.csv:2: azimuth_deg -2e9 is out of range: |azimuth_deg| must be at most 1e9"
    ));
    assert_eq!(
        m_err(h),
        "measurements.csv: has no measurements: a header and nothing else"
    );
    assert_eq!(
        m_err("scan,sensor\n1,A\n"),
        "measurements.csv:1: azimuth_deg column is missing from the header (found: scan, sensor)"
    );
    assert_eq!(
        m_err(&format!("{h}1,A\n")),
        "measurements.csv:2: row has 2 fields but the header (line 1) has 3"
    );
    let mut bad = format!("{h}1,A,10\n").into_bytes();
    bad.extend_from_slice(b"1,B,1\xc3\x28\n");
    assert_eq!(
        parse_measurements(&bad, "measurements.csv", &sensors())
            .unwrap_err()
            .to_string(),
        "measurements.csv:3: azimuth_deg is not valid UTF-8 text (byte 6 of the line); save the file as UTF-8"
    );
}

#[test]
fn trajectory_errors_name_line_and_field() {
    assert_eq!(
        t_err("scan,x,y\n1,0,0\n2,0,0\n1,5,5\n"),
        "trajectory.csv:4: scan 1 repeats line 2: one position per target and scan"
    );
    assert_eq!(
        t_err("target,scan,x,y\na,1,0,0\nb,1,0,0\na,1,5,5\n"),
        "trajectory.csv:4: scan 1 of target \"a\" repeats line 2: one position per target and scan"
    );
    assert_eq!(
        t_err("scan,x,y\n1,0,x\n"),
        "trajectory.csv:2: y \"x\" is not a number"
    );
    assert_eq!(
        t_err("scan,x\n"),
        "trajectory.csv:1: y column is missing from the header (found: scan, x)"
    );
    assert_eq!(
        t_err("scan,x,y\n"),
        "trajectory.csv: has no trajectory points: a header and nothing else"
    );
}

#[test]
fn trajectory_is_sorted_by_target_then_scan() {
    let t = parse_trajectory(b"target,scan,x,y\nb,2,0,0\na,1,1,1\nb,1,2,2\n", "t").unwrap();
    let keys: Vec<_> = t
        .points
        .iter()
        .map(|p| (p.target.as_str(), p.scan))
        .collect();
    assert_eq!(keys, vec![("b", 1), ("b", 2), ("a", 1)]);
}

#[test]
fn missing_file_is_an_io_error() {
    let e = read_sensors(Path::new("/nonexistent/passreg/sensors.csv")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.is_input_error());
}

#[test]
fn writers_round_trip_exactly() {
    let s = sensors();
    let mut buf = Vec::new();
    write_sensors(&mut buf, &s).unwrap();
    assert_eq!(String::from_utf8(buf.clone()).unwrap(), SENSORS);
    assert_eq!(parse_sensors(&buf, "s").unwrap(), s);
    let m = parse_measurements(MEAS.as_bytes(), "m", &s).unwrap();
    let mut buf = Vec::new();
    write_measurements(&mut buf, &s, &m).unwrap();
    assert_eq!(String::from_utf8(buf.clone()).unwrap(), MEAS);
    let t = parse_trajectory(TRAJ.as_bytes(), "t").unwrap();
    let mut tb = Vec::new();
    write_trajectory(&mut tb, &t).unwrap();
    assert_eq!(String::from_utf8(tb).unwrap(), TRAJ);
}

#[test]
fn awkward_text_fields_are_quoted_by_the_writer() {
    let s = vec![
        Sensor::from_degrees("#1, \"odd\" ", 1e-7, -2.5e11, 1.0, None),
        Sensor::from_degrees("B", 0.0, 1.0, 1.0, Some(0.1)),
    ];
    let mut buf = Vec::new();
    write_sensors(&mut buf, &s).unwrap();
    assert_eq!(parse_sensors(&buf, "s").unwrap(), s);
    // The true clock offsets, as simulate writes them for asynchronous sensors.
    let mut clocked = s.clone();
    clocked[1].clock_offset_s = Some(-2.5);
    let mut buf = Vec::new();
    write_sensors(&mut buf, &clocked).unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(
        text.starts_with("id,x,y,sigma_deg,bias_deg,clock_offset_s\n"),
        "{text}"
    );
    assert!(
        text.ends_with("\nB,0,1,1,0.1,-2.5\n") && text.contains(",1,,\n"),
        "{text}"
    );
    assert_eq!(parse_sensors(&buf, "s").unwrap(), clocked);
    let err =
        parse_sensors(b"id,x,y,sigma_deg,clock_offset_s\nA,0,0,1,2e7\n", "s.csv").unwrap_err();
    assert!(err.to_string().contains("s.csv:2: clock_offset_s"), "{err}");
    let bad = vec![Sensor::from_degrees("a\nb", 0.0, 0.0, 1.0, None)];
    assert!(write_sensors(Vec::new(), &bad).is_err());
}

#[test]
fn degrees_exact_inverts_to_radians() {
    for d in [0.1, 33.3, -179.99999, 1e-9, 123456.789, 0.2, 359.0] {
        let r = f64::to_radians(d);
        assert_eq!(degrees_exact(r).to_radians(), r, "{d}");
    }
}

#[test]
fn unnamed_target_between_named_ones_is_one_target() {
    let text = "scan,sensor,azimuth_deg,target\n1,A,1,t\n1,A,2,\n2,A,3,t\n2,B,4,\n";
    let m = parse_measurements(text.as_bytes(), "m", &sensors()).unwrap();
    assert_eq!(m.targets(), &["t".to_string(), String::new()]);
    assert_eq!(m.n_units(), 4);
    assert_eq!(
        m.find_unit("", 2).map(|u| m.unit(u).sensors.to_vec()),
        Some(vec![1])
    );
    // Sorted and unsorted files take different paths to the same result.
    let sorted = "scan,sensor,azimuth_deg,target\n1,A,2,\n2,B,4,\n1,A,1,t\n2,A,3,t\n";
    let m2 = parse_measurements(sorted.as_bytes(), "m", &sensors()).unwrap();
    assert_eq!(m2.targets(), &[String::new(), "t".to_string()]);
    assert_eq!(m2.n_units(), 4);
}

/// `Ok` measurements or the error message, for comparing two readers.
fn outcome(r: Result<Measurements>) -> std::result::Result<Measurements, String> {
    r.map_err(|e| e.to_string())
}

/// The reader and the reference reader (whole rows sorted) agree on this text.
fn same_as_reference(text: &str) -> std::result::Result<Measurements, String> {
    same_as_reference_with(text, &sensors())
}

fn same_as_reference_with(text: &str, s: &[Sensor]) -> std::result::Result<Measurements, String> {
    let new = outcome(parse_measurements(text.as_bytes(), "m.csv", s));
    let old = outcome(super::reference::parse_measurements(
        text.as_bytes(),
        "m.csv",
        s,
    ));
    assert_eq!(new, old, "reader and reference differ on:\n{text}");
    new
}

/// A file of `scans` scans × sensors A, B, C (rows in order), with a target column when
/// `targets > 0` (the targets interleaved by scan).
fn ordered_file(scans: i64, first: i64, step: i64, targets: usize) -> Vec<String> {
    let mut rows = Vec::new();
    for k in 0..scans {
        for (i, id) in ["A", "B", "C"].iter().enumerate() {
            let az = (k * 7 + i as i64 * 13) % 360 - 180;
            let scan = first + k * step;
            if targets > 0 {
                rows.push(format!("{scan},{id},{az}.25,t{}", k as usize % targets));
            } else {
                rows.push(format!("{scan},{id},{az}.25"));
            }
        }
    }
    rows
}

fn file(header: &str, rows: &[String]) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

/// A fixed pseudo-random permutation.
fn shuffle<T>(v: &mut [T], mut state: u64) {
    for i in (1..v.len()).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        v.swap(i, (state >> 33) as usize % (i + 1));
    }
}

#[test]
fn shuffled_rows_give_the_ordered_measurements() {
    let h = "scan,sensor,azimuth_deg";
    // Dense scans (counting sort), sparse scans (key sort), negative and extreme scans.
    for (first, step) in [
        (1, 1),
        (-50, 1),
        (0, 3),
        (-4_000_000_000_000, 1_000_000_000_000),
    ] {
        let rows = ordered_file(200, first, step, 0);
        let ordered = same_as_reference(&file(h, &rows)).unwrap();
        assert_eq!(ordered.n_units(), 200);
        for seed in 1..4 {
            let mut r = rows.clone();
            shuffle(&mut r, seed);
            assert_eq!(same_as_reference(&file(h, &r)).unwrap(), ordered);
        }
        // Only the last row out of order.
        let mut r = rows.clone();
        r.swap(rows.len() - 1, rows.len() - 4);
        assert_eq!(same_as_reference(&file(h, &r)).unwrap(), ordered);
    }
    let extremes = format!(
        "{h}\n{},A,1\n{},B,2\n{},C,3\n",
        i64::MAX,
        i64::MIN,
        i64::MAX
    );
    let m = same_as_reference(&extremes).unwrap();
    assert_eq!(m.unit(0).key.scan, i64::MIN);
    assert_eq!(m.unit(1).sensors, &[0, 2]);
    // Two targets, each shuffled on its own and interleaved.
    let h2 = "scan,sensor,azimuth_deg,target";
    let rows = ordered_file(100, 1, 1, 2);
    let ordered = same_as_reference(&file(h2, &rows)).unwrap();
    let mut r = rows.clone();
    shuffle(&mut r, 9);
    assert_eq!(same_as_reference(&file(h2, &r)).unwrap().n_units(), 100);
    assert_eq!(
        same_as_reference(&file(h2, &r)).unwrap().len(),
        ordered.len()
    );
}

#[test]
fn many_sensors_few_per_scan_group_by_scan() {
    // 40 sensors, 3 of them per scan: too sparse a grid of scans × sensors for the cell
    // counting sort, dense enough in scans for the counting sort by scan.
    let sensors: Vec<Sensor> = (0..40)
        .map(|i| Sensor::from_degrees(format!("S{i}"), i as f64, 0.0, 0.1, None))
        .collect();
    let mut rows = Vec::new();
    for k in 0..400 {
        for j in [k % 40, (k * 7 + 3) % 40, (k * 13 + 5) % 40] {
            if !rows
                .iter()
                .any(|r: &String| r.starts_with(&format!("{k},S{j},")))
            {
                rows.push(format!("{k},S{j},{}.5", (k + j) % 360));
            }
        }
    }
    let h = "scan,sensor,azimuth_deg";
    let ordered = same_as_reference_with(&file(h, &rows), &sensors).unwrap();
    assert_eq!(ordered.n_units(), 400);
    let mut r = rows.clone();
    shuffle(&mut r, 77);
    assert_eq!(
        same_as_reference_with(&file(h, &r), &sensors).unwrap(),
        ordered
    );
    r.insert(5, rows[900].clone());
    assert!(
        same_as_reference_with(&file(h, &r), &sensors)
            .unwrap_err()
            .contains("repeats line")
    );
}

#[test]
fn repeats_in_shuffled_rows_name_the_right_lines() {
    let h = "scan,sensor,azimuth_deg";
    // Line 2 + row index = the row's line.
    let mut rows = ordered_file(50, 1, 1, 0);
    shuffle(&mut rows, 5);
    // Repeat scan 30 sensor B just after its first row, and scan 7 sensor C at the end:
    // the smallest repeated (scan, sensor) is reported, at its second line.
    rows.push("7,C,1".into());
    let b30 = rows.iter().position(|r| r.starts_with("30,B,")).unwrap();
    rows.insert(b30 + 1, "30,B,2".into());
    let lines: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].starts_with("7,C,"))
        .map(|i| i + 2)
        .collect();
    assert_eq!(lines.len(), 2);
    let e = same_as_reference(&file(h, &rows)).unwrap_err();
    assert_eq!(
        e,
        format!(
            "m.csv:{}: sensor \"C\" at scan 7 repeats line {}: at most one row per target, scan and sensor",
            lines[1], lines[0]
        )
    );
    // A triple repeat: the second row against the first.
    let t = format!("{h}\n2,A,1\n1,B,1\n# x\n1,B,2\n1,A,1\n1,B,3\n");
    assert_eq!(
        same_as_reference(&t).unwrap_err(),
        "m.csv:5: sensor \"B\" at scan 1 repeats line 3: at most one row per target, scan and sensor"
    );
    // Sparse scans take the other path to the same message.
    let t = format!("{h}\n9000000000000,A,1\n1,B,1\n1,B,2\n");
    assert!(
        same_as_reference(&t)
            .unwrap_err()
            .starts_with("m.csv:4: sensor \"B\" at scan 1 repeats line 3")
    );
    // A unit with more measurements than the insertion sort takes: B (sensor 1) before C.
    let mut many = String::from("scan,sensor,azimuth_deg\n2,A,0\n");
    for i in 0..40 {
        many.push_str(&format!("1,{},{i}\n", ["C", "B"][i % 2]));
    }
    assert!(
        same_as_reference(&many)
            .unwrap_err()
            .starts_with("m.csv:6: sensor \"B\" at scan 1 repeats line 4")
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 300,
        failure_persistence: None,
        ..proptest::prelude::ProptestConfig::default()
    })]

    /// Random files (rows in any order, repeats, comments, several targets, dense and
    /// sparse scans) give exactly the values or the message of the reference reader.
    #[test]
    fn reader_matches_the_reference(
        rows in proptest::collection::vec(
            (0usize..4, 0usize..20, 0usize..4, -2000i32..2000, 0usize..12),
            0..60,
        ),
        named in proptest::bool::ANY,
        sparse in proptest::bool::ANY,
        sort in 0usize..3,
    ) {
        let mut rows = rows;
        if sort == 0 {
            rows.sort_by_key(|r| (r.1, r.2));
        }
        let mut text = String::from(if named { "scan,sensor,azimuth_deg,target\n" } else { "scan,sensor,azimuth_deg\n" });
        for (target, scan, sensor, az, extra) in rows {
            let scan = if sparse { (scan as i64 - 10) * 1_000_000_007_000 } else { scan as i64 };
            let id = ["A", "B", "C", "A"][sensor];
            text.push_str(&format!("{scan},{id},{}", az as f64 / 8.0));
            if named {
                text.push_str(&format!(",{}", ["t", "u", "", "v"][target]));
            }
            text.push('\n');
            match extra {
                0 => text.push_str("# comment\n"),
                1 => text.push('\n'),
                _ => {}
            }
        }
        same_as_reference(&text).ok();
    }
}

#[test]
fn reading_a_file_equals_parsing_its_bytes() {
    // read_measurements frees the bytes before grouping: same values, same messages.
    let dir = std::env::temp_dir().join(format!("passreg-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let h = "scan,sensor,azimuth_deg";
    let mut rows = ordered_file(30, 1, 1, 0);
    shuffle(&mut rows, 3);
    let good = file(h, &rows);
    rows.insert(7, rows[20].clone());
    let bad = file(h, &rows);
    for (name, text) in [("good.csv", good), ("bad.csv", bad)] {
        let path = dir.join(name);
        std::fs::write(&path, &text).unwrap();
        let read = outcome(read_measurements(&path, &sensors()));
        let parsed = outcome(parse_measurements(
            text.as_bytes(),
            &path.display().to_string(),
            &sensors(),
        ));
        assert_eq!(read, parsed, "{name}");
        assert_eq!(read.is_ok(), name == "good.csv");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `time` with a tolerance: a unit is a target's first row and every later row within the
/// tolerance of it (not chained), in any row order; a repeat in a unit names both lines.
#[test]
fn time_tolerance_groups_from_the_first_row_of_a_unit() {
    let s = sensors();
    let opts = ReadOptions {
        time_tolerance_s: Some(0.002),
        ..Default::default()
    };
    // 0.000, 0.0015, 0.003 (not chained: two units), shuffled, two targets.
    let text = "time,sensor,azimuth_deg,target\n1765000000.003,C,3,p\n1765000000.000,A,1,p\n\
                1765000000.0015,B,2,p\n1765000000.001,A,4,q\n1765000000.0025,B,5,q\n";
    let m = parse_measurements_with(text.as_bytes(), "m.csv", &s, &opts).unwrap();
    assert_eq!(m.n_units(), 3);
    assert_eq!(m.unit(0).len(), 2);
    assert_eq!(m.unit(1).len(), 1);
    assert_eq!(
        m.unit_timestamp(1)
            .unwrap()
            .format(crate::time::TimeFormat::Seconds),
        "1765000000.003"
    );
    // q: 0.001 and 0.0025 are 1.5 ms apart: one unit.
    assert_eq!(m.unit(2).len(), 2);
    // Targets in order of first appearance, not of their earliest time.
    let late = "time,sensor,azimuth_deg,target\n9,A,1,q\n1,B,2,p\n5,A,3,q\n";
    let m = parse_measurements_with(late.as_bytes(), "m.csv", &s, &opts).unwrap();
    assert_eq!(m.targets(), ["q", "p"]);
    // Without the tolerance every time is its own unit.
    let exact = parse_measurements(text.as_bytes(), "m.csv", &s).unwrap();
    assert_eq!(exact.n_units(), 5);
    let dup = "time,sensor,azimuth_deg\n2026-12-15T10:00:00.000Z,A,1\n2026-12-15T10:00:00.001Z,B,2\n\
               2026-12-15T10:00:00.0015Z,A,3\n";
    let e = parse_measurements_with(dup.as_bytes(), "m.csv", &s, &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("m.csv:4: sensor \"A\" in the unit of from time 2026-12-15T10:00:00Z")
            && e.contains("repeats line 2"),
        "{e}"
    );
    let bad = ReadOptions {
        time_tolerance_s: Some(-1.0),
        ..Default::default()
    };
    assert!(parse_measurements_with(dup.as_bytes(), "m.csv", &s, &bad).is_err());
}

/// A trajectory with `time`: seconds or ISO, rebased on its earliest time; a repeat names
/// both lines in the file's format; written back the same.
#[test]
fn trajectory_with_a_time_column() {
    let text = "time,x,y\n2026-12-15T10:00:01.5Z,1,2\n2026-12-15T10:00:00Z,3,4\n";
    let (t, axis) = parse_trajectory_timed(text.as_bytes(), "t.csv").unwrap();
    let axis = axis.unwrap();
    assert_eq!(axis.format, crate::time::TimeFormat::Iso);
    assert_eq!(t.points[0].scan, 0);
    assert_eq!(t.points[1].scan, 1_500_000_000);
    let mut out = Vec::new();
    write_trajectory_timed(&mut out, &t, Some(axis)).unwrap();
    let out = String::from_utf8(out).unwrap();
    assert_eq!(
        out,
        "time,x,y\n2026-12-15T10:00:00Z,3,4\n2026-12-15T10:00:01.5Z,1,2\n"
    );
    let e = t_err("time,x,y\n5.25,1,2\n5.250,1,2\n");
    assert!(
        e.starts_with(
            "trajectory.csv:3: time 5.25 repeats line 2: one position per target and time"
        ),
        "{e}"
    );
    assert!(t_err("time,scan,x,y\n1,1,1,1\n").contains("one or the other"));
    assert!(t_err("time,x,y\nnoon,1,1\n").starts_with("trajectory.csv:2: time \"noon\""));
}

/// The bias prior's columns (math.md §15): read in radians, an empty cell is no value of
/// the column (the flag's, if any), and a bad value names the file, line and field.
#[test]
fn bias_prior_columns_are_read_and_checked() {
    let s = parse_sensors(
        b"id,x,y,sigma_deg,bias_prior_std_deg,bias_prior_mean_deg\nA,0,0,1,2,0.5\nB,1,0,1,,\nC,0,1,1,,-1\n",
        "sensors.csv",
    )
    .unwrap();
    assert_eq!(s[0].bias_prior_std_rad, Some(2f64.to_radians()));
    assert_eq!(s[0].bias_prior_mean_rad, Some(0.5f64.to_radians()));
    assert_eq!(s[1].bias_prior_std_rad, None);
    assert_eq!(s[1].bias_prior_mean_rad, None);
    assert_eq!(s[2].bias_prior_mean_rad, Some((-1f64).to_radians()));
    // The column overrides the flag; an empty cell takes it; a mean alone needs a std.
    let flag = Some(5f64.to_radians());
    assert_eq!(
        s[0].bias_prior_rad(flag),
        Some((0.5f64.to_radians(), 2f64.to_radians()))
    );
    assert_eq!(s[1].bias_prior_rad(flag), Some((0.0, 5f64.to_radians())));
    assert_eq!(s[1].bias_prior_rad(None), None);
    assert_eq!(s[2].bias_prior_rad(None), None);
    assert!(s[2].has_prior_columns() && !s[1].has_prior_columns());
    let h = "id,x,y,sigma_deg,bias_prior_std_deg\n";
    assert_eq!(
        s_err(&format!("{h}A,0,0,1,0\n")),
        "sensors.csv:2: bias_prior_std_deg 0 must be greater than 0"
    );
    assert_eq!(
        s_err(&format!("{h}A,0,0,1,1\nB,1,0,1,-2\n")),
        "sensors.csv:3: bias_prior_std_deg -2 must be greater than 0"
    );
    assert_eq!(
        s_err(&format!("{h}A,0,0,1,wide\n")),
        "sensors.csv:2: bias_prior_std_deg \"wide\" is not a number"
    );
    assert_eq!(
        s_err("id,x,y,sigma_deg,bias_prior_mean_deg\nA,0,0,1,NaN\n"),
        "sensors.csv:2: bias_prior_mean_deg \"NaN\" is not a finite number"
    );
}

/// Sensors on the Earth are written as lat, lon (with their heights) and read back to the
/// same points.
#[test]
fn geodetic_sensors_round_trip_as_lat_lon() {
    let text =
        b"id,lat,lon,sigma_deg,alt_m\nA,62.1,10.2,0.5,120\nB,62.4,10.9,1,\nC,61.9,11.3,1,5.5\n";
    let s = parse_sensors(text, "s.csv").unwrap();
    let mut buf = Vec::new();
    write_sensors(&mut buf, &s).unwrap();
    let written = String::from_utf8(buf.clone()).unwrap();
    assert!(
        written.starts_with("id,lat,lon,sigma_deg,alt_m\nA,62.1,10.2,0.5,120\nB,62.4,10.9,1,\n"),
        "{written}"
    );
    assert_eq!(parse_sensors(&buf, "s").unwrap(), s);
}

/// `relative_bearing_deg` with `heading_deg` (math.md §14.4): the absolute azimuth is their
/// sum, in the file's unit, without the bearing convention; a file has one kind of bearing;
/// the heading is required; both columns are read (not "unused").
#[test]
fn relative_bearings_add_the_heading() {
    use crate::convention::{AngleUnit, BearingConvention, Conventions};
    let s = sensors();
    let absolute = "scan,sensor,azimuth_deg\n1,A,45\n1,B,-45.25\n1,C,180\n";
    let relative = "scan,sensor,relative_bearing_deg,heading_deg\n\
                    1,A,-300,345\n1,B,10,-55.25\n1,C,90,90\n";
    let want = parse_measurements(absolute.as_bytes(), "a.csv", &s).unwrap();
    let got = parse_measurements(relative.as_bytes(), "r.csv", &s).unwrap();
    for (a, b) in want.azimuths_rad().iter().zip(got.azimuths_rad()) {
        assert!(crate::angle::wrap_pi(a - b).abs() < 1e-12, "{a} {b}");
    }
    // Radians apply to both columns; ccw-east applies to azimuth_deg only.
    let rad = format!(
        "scan,sensor,relative_bearing_deg,heading_deg\n1,A,{},{}\n",
        0.25,
        std::f64::consts::FRAC_PI_4 - 0.25
    );
    for bearing in [BearingConvention::CwNorth, BearingConvention::CcwEast] {
        let opts = ReadOptions {
            conventions: Conventions {
                angle_unit: AngleUnit::Rad,
                bearing,
                ..Default::default()
            },
            ..Default::default()
        };
        let m = parse_measurements_with(rad.as_bytes(), "r.csv", &s, &opts).unwrap();
        assert!((m.azimuths_rad()[0] - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }
    let both = "scan,sensor,azimuth_deg,relative_bearing_deg,heading_deg\n1,A,1,2,3\n";
    assert_eq!(
        m_err(both),
        "measurements.csv:1: relative_bearing_deg is given with azimuth_deg: a measurement \
         file has absolute azimuths (azimuth_deg) or bearings relative to the platform's \
         heading (relative_bearing_deg with heading_deg), not both"
    );
    let no_heading = "scan,sensor,relative_bearing_deg\n1,A,2\n";
    assert!(
        m_err(no_heading).starts_with("measurements.csv:1: heading_deg column is missing"),
        "{}",
        m_err(no_heading)
    );
    let bad = "scan,sensor,relative_bearing_deg,heading_deg\n1,A,2,\n";
    assert!(
        m_err(bad).starts_with("measurements.csv:2: heading_deg "),
        "{}",
        m_err(bad)
    );
    let mut rows = super::table::Table::new(relative.as_bytes(), "r.csv").unwrap();
    let read = super::read::measurement_rows(&mut rows, &s, &ReadOptions::default()).unwrap();
    assert!(read.notes.relative);
    assert!(read.notes.unused_columns.unused.is_empty());
    // A heading beside absolute azimuths is not read: named as position-like.
    let mut rows =
        super::table::Table::new(b"scan,sensor,azimuth_deg,heading_deg\n1,A,1,2\n", "a.csv")
            .unwrap();
    let read = super::read::measurement_rows(&mut rows, &s, &ReadOptions::default()).unwrap();
    assert!(!read.notes.relative);
    assert_eq!(read.notes.unused_columns.position_like, ["heading_deg"]);
}
