//! In-memory columns: the values of the CSV readers for the same tables, and their
//! messages located by row.

use super::*;

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

const SENSORS: &str =
    "id,x,y,sigma_deg,bias_deg\nA,0,0,0.2,-3.5\nB,1000,0,0.1,2\nC,500.5,800,0.15,\n";

fn sensors() -> Vec<Sensor> {
    parse_sensors(SENSORS.as_bytes(), "sensors.csv").unwrap()
}

fn measurements_err(table: &Columns<'_>) -> String {
    measurements_from_columns(table, &sensors())
        .unwrap_err()
        .to_string()
}

#[test]
fn typed_and_text_columns_give_the_values_of_the_csv_readers() {
    let ids = strings(&["A", "B", "C"]);
    let typed = Columns::new("sensors")
        .with("id", Column::Text(&ids))
        .with("x", Column::F64(&[0.0, 1000.0, 500.5]))
        .with("y", Column::I64(&[0, 0, 800]))
        .with("sigma_deg", Column::F64(&[0.2, 0.1, 0.15]))
        .with("bias_deg", Column::OptF64(&[Some(-3.5), Some(2.0), None]))
        .with("note", Column::Str(&["ignored", "", "x"]));
    assert_eq!(sensors_from_columns(&typed).unwrap(), sensors());
    let as_text = [
        strings(&["0", "1000", "500.5"]),
        strings(&["0", "0", "800"]),
        strings(&["0.2", "0.1", "0.15"]),
    ];
    let bias = [Some("-3.5".into()), Some("2".into()), Some(String::new())];
    let text = Columns::new("sensors")
        .with("sigma_deg", Column::Text(&as_text[2]))
        .with("id", Column::Str(&["A", "B", "C"]))
        .with("y", Column::Text(&as_text[1]))
        .with("x", Column::Text(&as_text[0]))
        .with("bias_deg", Column::OptText(&bias));
    assert_eq!(sensors_from_columns(&text).unwrap(), sensors());

    // Rows in any order, several targets (an empty label is the unnamed target).
    let csv = "scan,sensor,azimuth_deg,target\n2,C,179.75,t\n1,A,45,\n1,C,180,t\n2,A,44.5,\n1,B,-45.25,t\n";
    let from_file = parse_measurements(csv.as_bytes(), "m.csv", &sensors()).unwrap();
    let who = strings(&["C", "A", "C", "A", "B"]);
    let target = [
        Some("t".to_string()),
        None,
        Some("t".into()),
        Some(String::new()),
        Some("t".into()),
    ];
    let table = Columns::new("measurements")
        .with("scan", Column::I64(&[2, 1, 1, 2, 1]))
        .with("sensor", Column::Text(&who))
        .with(
            "azimuth_deg",
            Column::F64(&[179.75, 45.0, 180.0, 44.5, -45.25]),
        )
        .with("target", Column::OptText(&target));
    assert_eq!(
        measurements_from_columns(&table, &sensors()).unwrap(),
        from_file
    );

    let t_csv = "target,scan,x,y\nb,2,0,0\na,1,1,1\nb,1,2,2\n";
    let labels = strings(&["b", "a", "b"]);
    let t = Columns::new("trajectory")
        .with("target", Column::Text(&labels))
        .with("scan", Column::F64(&[2.0, 1.0, 1.0]))
        .with("x", Column::I64(&[0, 1, 2]))
        .with("y", Column::F64(&[0.0, 1.0, 2.0]));
    assert_eq!(
        trajectory_from_columns(&t).unwrap(),
        parse_trajectory(t_csv.as_bytes(), "t.csv").unwrap()
    );
}

#[test]
fn numeric_ids_read_as_their_text() {
    let s = Columns::new("sensors")
        .with("id", Column::I64(&[7, 8, 9]))
        .with("x", Column::F64(&[0.0, 1000.0, 0.0]))
        .with("y", Column::F64(&[0.0, 0.0, 1000.0]))
        .with("sigma_deg", Column::F64(&[0.1; 3]));
    let sensors = sensors_from_columns(&s).unwrap();
    assert_eq!(sensors[2].id, "9");
    // The same ids as reals (a column of integers with a gap, as pandas stores it).
    let m = Columns::new("measurements")
        .with("scan", Column::I64(&[1, 1, 1]))
        .with("sensor", Column::F64(&[9.0, 7.0, 8.0]))
        .with("azimuth_deg", Column::F64(&[1.0, 2.0, 3.0]));
    let m = measurements_from_columns(&m, &sensors).unwrap();
    assert_eq!(m.unit(0).sensors, &[0, 1, 2]);
    assert_eq!(m.unit(0).azimuth_of(2), Some(1f64.to_radians()));
    let gap = Columns::new("measurements")
        .with("scan", Column::I64(&[1, 1]))
        .with("sensor", Column::F64(&[9.0, f64::NAN]))
        .with("azimuth_deg", Column::F64(&[1.0, 2.0]));
    assert_eq!(
        measurements_from_columns(&gap, &sensors)
            .unwrap_err()
            .to_string(),
        "measurements row 2: sensor is empty"
    );
}

#[test]
fn measurement_errors_name_the_row_and_field() {
    let ids = strings(&["A", "B", "A", "C"]);
    let base = |az: &'static [f64]| {
        Columns::new("measurements")
            .with("scan", Column::I64(&[1, 1, 2, 2]))
            .with("sensor", Column::Text(&ids))
            .with("azimuth_deg", Column::F64(az))
    };
    assert_eq!(
        measurements_err(&base(&[1.0, 2.0, f64::NAN, 4.0])),
        "measurements row 3: azimuth_deg \"NaN\" is not a finite number"
    );
    assert_eq!(
        measurements_err(&base(&[1.0, 2.0, 3.0, -2e9])),
        "measurements row 4: azimuth_deg -2000000000 is out of range: |azimuth_deg| must be at most 1e9 (an angle this large in degrees has lost its fractional precision)"
    );
    let unknown = strings(&["A", "Z"]);
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&[1, 1]))
                .with("sensor", Column::Text(&unknown))
                .with("azimuth_deg", Column::F64(&[1.0, 2.0]))
        ),
        "measurements row 2: sensor \"Z\" is not the id of a sensor in the sensor file"
    );
    // Repeats name both rows, in order and shuffled (the grouping's two paths).
    let repeated = strings(&["A", "B", "C", "B"]);
    for scans in [[1i64, 1, 2, 1], [2, 1, 2, 1]] {
        let e = measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&scans))
                .with("sensor", Column::Text(&repeated))
                .with("azimuth_deg", Column::F64(&[1.0; 4])),
        );
        assert_eq!(
            e,
            "measurements row 4: sensor \"B\" at scan 1 repeats row 2: at most one row per target, scan and sensor"
        );
    }
    // Wrong types: text where a number is expected, a real that is not an integer.
    let abc = strings(&["10", "abc"]);
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::F64(&[1.0, 2.5]))
                .with("sensor", Column::Str(&["A", "B"]))
                .with("azimuth_deg", Column::Text(&abc))
        ),
        "measurements row 2: scan \"2.5\" is not an integer"
    );
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::OptI64(&[Some(1), Some(2)]))
                .with("sensor", Column::Str(&["A", "B"]))
                .with("azimuth_deg", Column::Text(&abc))
        ),
        "measurements row 2: azimuth_deg \"abc\" is not a number"
    );
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::OptI64(&[Some(1), None]))
                .with("sensor", Column::Str(&["A", "B"]))
                .with("azimuth_deg", Column::F64(&[1.0, 2.0]))
        ),
        "measurements row 2: scan is empty"
    );
    // The table itself.
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&[]))
                .with("sensor", Column::Str(&[]))
                .with("azimuth_deg", Column::F64(&[]))
        ),
        "measurements: has no measurements: the table has no rows"
    );
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&[1]))
                .with("sensor", Column::Str(&["A"]))
        ),
        "measurements: azimuth_deg column is missing from the table (found: scan, sensor)"
    );
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&[1, 2]))
                .with("sensor", Column::Str(&["A"]))
                .with("azimuth_deg", Column::F64(&[1.0, 2.0]))
        ),
        "measurements: sensor column has 1 rows but scan has 2: the columns of a table have one length"
    );
    assert_eq!(
        measurements_err(
            &Columns::new("measurements")
                .with("scan", Column::I64(&[1]))
                .with("sensor", Column::Str(&["A"]))
                .with("scan", Column::I64(&[1]))
        ),
        "measurements: scan column appears twice in the table (columns 1 and 3)"
    );
    assert_eq!(
        measurements_err(&Columns::new("measurements")),
        "measurements: scan column is missing from the table (found: )"
    );
}

#[test]
fn sensor_and_trajectory_errors_name_the_row_and_field() {
    let s_err = |t: &Columns<'_>| sensors_from_columns(t).unwrap_err().to_string();
    let ids = strings(&["A", "B", "A"]);
    assert_eq!(
        s_err(
            &Columns::new("sensors")
                .with("id", Column::Text(&ids))
                .with("x", Column::F64(&[0.0; 3]))
                .with("y", Column::F64(&[0.0; 3]))
                .with("sigma_deg", Column::F64(&[1.0; 3]))
        ),
        "sensors row 3: id \"A\" repeats the sensor of row 1"
    );
    assert_eq!(
        s_err(
            &Columns::new("sensors")
                .with("id", Column::Str(&["A", "B"]))
                .with("x", Column::F64(&[0.0, 1e13]))
                .with("y", Column::F64(&[0.0; 2]))
                .with("sigma_deg", Column::F64(&[1.0, 0.0]))
        ),
        "sensors row 2: x 10000000000000 is out of range: |x| must be at most 1e12 (a coordinate this large leaves no precision for the geometry)"
    );
    assert_eq!(
        s_err(
            &Columns::new("sensors")
                .with("id", Column::Str(&["A", "B"]))
                .with("x", Column::F64(&[0.0; 2]))
                .with("y", Column::F64(&[0.0; 2]))
                .with("sigma_deg", Column::F64(&[1.0, 0.0]))
        ),
        "sensors row 2: sigma_deg 0 must be greater than 0"
    );
    assert_eq!(
        s_err(
            &Columns::new("sensors")
                .with("id", Column::Str(&["A", " "]))
                .with("x", Column::F64(&[0.0; 2]))
                .with("y", Column::F64(&[0.0; 2]))
                .with("sigma_deg", Column::F64(&[1.0; 2]))
        ),
        "sensors row 2: id is blank"
    );
    assert_eq!(
        s_err(
            &Columns::new("sensors")
                .with("id", Column::Str(&[]))
                .with("x", Column::F64(&[]))
                .with("y", Column::F64(&[]))
                .with("sigma_deg", Column::F64(&[]))
        ),
        "sensors: has no sensors: the table has no rows"
    );
    let t_err = |t: &Columns<'_>| trajectory_from_columns(t).unwrap_err().to_string();
    assert_eq!(
        t_err(
            &Columns::new("trajectory")
                .with("scan", Column::I64(&[1, 2, 1]))
                .with("x", Column::F64(&[0.0; 3]))
                .with("y", Column::F64(&[0.0; 3]))
        ),
        "trajectory row 3: scan 1 repeats row 1: one position per target and scan"
    );
    assert_eq!(
        t_err(
            &Columns::new("trajectory")
                .with("scan", Column::I64(&[1]))
                .with("x", Column::F64(&[0.0]))
                .with("y", Column::F64(&[f64::INFINITY]))
        ),
        "trajectory row 1: y \"inf\" is not a finite number"
    );
}

/// `lat`, `lon` columns (Python's tables) give the sensors of the CSV reader, placed in
/// their field's frame; both kinds of position, or half of one, are refused by name.
#[test]
fn geodetic_columns_give_the_sensors_of_the_csv_reader() {
    let ids = strings(&["A", "B", "C"]);
    let cols = Columns::new("sensors")
        .with("id", Column::Text(&ids))
        .with("lat", Column::F64(&[45.0, 45.5, 44.8]))
        .with("lon", Column::F64(&[7.0, 8.1, 9.0]))
        .with("sigma_deg", Column::F64(&[0.5, 1.0, 1.0]));
    let csv = "id,lat,lon,sigma_deg\nA,45,7,0.5\nB,45.5,8.1,1\nC,44.8,9,1\n";
    let from_csv = parse_sensors(csv.as_bytes(), "s.csv").unwrap();
    let got = sensors_from_columns(&cols).unwrap();
    assert_eq!(got, from_csv);
    let g = got[0].geodetic.unwrap();
    assert_eq!((g.point.lat_deg, g.point.lon_deg), (45.0, 7.0));
    assert!(got[0].position.norm() > 50.0, "km from the centre");
    let both = cols.clone().with("x", Column::F64(&[0.0, 1.0, 2.0]));
    let e = sensors_from_columns(&both).unwrap_err().to_string();
    assert!(e.contains("x") && e.contains("lat"), "{e}");
    let half = Columns::new("sensors")
        .with("id", Column::Text(&ids))
        .with("lat", Column::F64(&[45.0, 45.5, 44.8]))
        .with("sigma_deg", Column::F64(&[0.5, 1.0, 1.0]));
    let e = sensors_from_columns(&half).unwrap_err().to_string();
    assert!(e.contains("lon") && e.contains("missing"), "{e}");
}
