//! Robustness of the CSV readers (issue 6): arbitrary bytes and mutations of valid files
//! never panic and always give `Ok` or `Error::Input`; writing then reading valid data gives
//! back identical values; in-memory columns give the values and messages (located by row)
//! of the same tables read from files.
//!
//! A few hundred cases run in `cargo test`; a longer run:
//! `PASSREG_FUZZ_CASES=100000 cargo test -p passreg --release --test fuzz_readers`.

use passreg::io::{
    Column, Columns, measurements_from_columns, parse_measurements, parse_sensors,
    parse_trajectory, sensors_from_columns, trajectory_from_columns, write_measurements,
    write_sensors, write_trajectory,
};
use passreg::{Error, Measurements, Record, Sensor, Trajectory, TrajectoryPoint};
use proptest::prelude::*;

fn cases(default: u32) -> u32 {
    std::env::var("PASSREG_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn config(default: u32) -> ProptestConfig {
    ProptestConfig {
        cases: cases(default),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

const SENSORS: &str =
    "id,x,y,sigma_deg,bias_deg\nA,0,0,0.2,-3.5\nB,1000,0,0.1,2\nC,500.5,800,0.15,\n";
const MEAS: &str = "scan,sensor,azimuth_deg,target\n1,A,45,t\n1,B,-45.25,t\n1,C,180,t\n2,A,44.5,u\n2,C,179.75,u\n3,B,1e-3,\n";
const TRAJ: &str = "scan,x,y,target\n1,500,500,t\n2,510.5,505,u\n";

fn sensors() -> Vec<Sensor> {
    parse_sensors(SENSORS.as_bytes(), "sensors.csv").unwrap()
}

/// Ok, or an input error naming the file: anything else (a panic, another variant) fails.
fn check<T>(r: passreg::Result<T>) -> Result<(), TestCaseError> {
    match r {
        Ok(_) => Ok(()),
        Err(e @ Error::Input { .. }) => {
            let s = e.to_string();
            prop_assert!(
                s.starts_with("f.csv"),
                "message does not name the file: {s}"
            );
            prop_assert!(!s.contains('\n'), "message is not one line: {s:?}");
            Ok(())
        }
        Err(e) => Err(TestCaseError::fail(format!("not an input error: {e:?}"))),
    }
}

fn all_parsers(bytes: &[u8]) -> Result<(), TestCaseError> {
    check(parse_sensors(bytes, "f.csv"))?;
    check(parse_measurements(bytes, "f.csv", &sensors()))?;
    check(parse_trajectory(bytes, "f.csv"))?;
    Ok(())
}

/// One edit of a file.
#[derive(Clone, Debug)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, &'static str),
    Delete(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let junk = prop::sample::select(vec![
        "\"",
        "\"\"",
        ",",
        "\n",
        "\r\n",
        "\r",
        "#",
        "NaN",
        "inf",
        "-inf",
        "1e999",
        "-1e308",
        "1e12",
        "9223372036854775808",
        "-",
        ".",
        "e",
        "\u{feff}",
        "\u{00e9}",
        "\0",
        " ",
        "\t",
        "A",
        "scan",
        ",,,,",
        "1.5",
        "0",
        "-0",
    ]);
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), junk).prop_map(|(i, s)| Mutation::Insert(i, s)),
        (any::<usize>(), 1usize..8).prop_map(|(i, n)| Mutation::Delete(i, n)),
    ]
}

fn apply(mut bytes: Vec<u8>, ms: &[Mutation]) -> Vec<u8> {
    for m in ms {
        let n = bytes.len();
        match *m {
            Mutation::Flip(i, b) if n > 0 => bytes[i % n] ^= b,
            Mutation::Truncate(i) => bytes.truncate(i % (n + 1)),
            Mutation::Insert(i, s) => {
                let at = i % (n + 1);
                bytes.splice(at..at, s.bytes());
            }
            Mutation::Delete(i, k) if n > 0 => {
                let at = i % n;
                bytes.drain(at..(at + k).min(n));
            }
            _ => {}
        }
    }
    bytes
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        all_parsers(&bytes)?;
    }

    #[test]
    fn arbitrary_text_rows_never_panic(
        header in prop::sample::select(vec![
            "id,x,y,sigma_deg,bias_deg", "scan,sensor,azimuth_deg,target", "scan,x,y,target",
        ]),
        rows in prop::collection::vec("[-+0-9a-zA-Z.e,\" #\t]{0,30}", 0..12),
    ) {
        let text = format!("{header}\n{}", rows.join("\n"));
        all_parsers(text.as_bytes())?;
    }

    #[test]
    fn mutated_valid_files_never_panic(
        which in 0usize..3,
        ms in prop::collection::vec(mutation(), 1..6),
    ) {
        let base = [SENSORS, MEAS, TRAJ][which];
        all_parsers(&apply(base.as_bytes().to_vec(), &ms))?;
    }
}

// ---- round trip ---------------------------------------------------------------------------

fn finite(max: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        -max..max,
        (-1e6f64..1e6),
        prop::sample::select(vec![0.0, -0.0, 1e-300, -5e-324, 0.1, 1.0 / 3.0]),
    ]
}

fn sensor_list() -> impl Strategy<Value = Vec<Sensor>> {
    prop::collection::vec(
        (
            finite(1e12),
            finite(1e12),
            1e-12f64..180.0,
            prop::option::of(finite(1e9)),
        ),
        1..7,
    )
    .prop_flat_map(|v| {
        let n = v.len();
        (
            Just(v),
            prop::collection::vec("[A-Za-z0-9_ ,\"#.-]{0,6}", n..=n),
        )
    })
    .prop_map(|(v, names)| {
        v.into_iter()
            .zip(names)
            .enumerate()
            // The index makes ids unique and never blank; the rest makes them awkward.
            .map(|(i, ((x, y, s, b), name))| Sensor::from_degrees(format!("{name}{i}"), x, y, s, b))
            .collect()
    })
}

/// Valid measurements: azimuths come from degree values, as every file's do.
fn measurements(n_sensors: usize) -> impl Strategy<Value = Measurements> {
    prop::collection::vec(
        (
            prop::sample::select(vec!["", "t", "a b", "x,y", "\"q\""]),
            -50i64..50,
            0..n_sensors,
            finite(1e9),
        ),
        1..60,
    )
    .prop_map(move |rows| {
        let mut records: Vec<Record> = Vec::new();
        for (t, scan, sensor, az_deg) in rows {
            if !records
                .iter()
                .any(|r| r.target == t && r.scan == scan && r.sensor == sensor)
            {
                records.push(Record {
                    target: t.to_owned(),
                    scan,
                    sensor,
                    azimuth_rad: az_deg.to_radians(),
                });
            }
        }
        Measurements::from_records(n_sensors, &records).unwrap()
    })
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn sensors_round_trip(s in sensor_list()) {
        let mut buf = Vec::new();
        write_sensors(&mut buf, &s).unwrap();
        prop_assert_eq!(parse_sensors(&buf, "s.csv").unwrap(), s);
    }

    #[test]
    fn measurements_round_trip(
        (s, m) in sensor_list().prop_flat_map(|s| { let n = s.len(); (Just(s), measurements(n)) })
    ) {
        let mut buf = Vec::new();
        write_measurements(&mut buf, &s, &m).unwrap();
        let back = parse_measurements(&buf, "m.csv", &s).unwrap();
        prop_assert_eq!(back, m);
    }

    #[test]
    fn trajectory_round_trip(
        pts in prop::collection::vec((prop::sample::select(vec!["", "b", "a"]), -30i64..30, finite(1e12), finite(1e12)), 1..40)
    ) {
        // Sorted by target (first appearance) and scan, one point per (target, scan).
        let mut order: Vec<&str> = Vec::new();
        for p in &pts { if !order.contains(&p.0) { order.push(p.0); } }
        let mut points: Vec<TrajectoryPoint> = Vec::new();
        for (t, k, x, y) in &pts {
            if !points.iter().any(|p| p.target == *t && p.scan == *k) {
                points.push(TrajectoryPoint { target: (*t).to_owned(), scan: *k, position: passreg::Point::new(*x, *y) });
            }
        }
        points.sort_by_key(|p| (order.iter().position(|t| *t == p.target), p.scan));
        let t = Trajectory { points };
        let mut buf = Vec::new();
        write_trajectory(&mut buf, &t).unwrap();
        prop_assert_eq!(parse_trajectory(&buf, "t.csv").unwrap(), t);
    }

    #[test]
    fn any_radian_value_reads_back_within_one_ulp(rad in -20f64..20.0) {
        let d = passreg::io::degrees_exact(rad);
        let back = d.to_radians();
        prop_assert!(back == rad || back.next_up() == rad || back.next_down() == rad);
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// Rows in any order, with or without repeats and with mixed named and unnamed targets,
    /// read exactly as `Measurements::from_records` groups the same records.
    #[test]
    fn reader_groups_like_from_records(
        rows in prop::collection::vec(
            (prop::sample::select(vec!["", "t", "u"]), -5i64..5, 0usize..3, -720f64..720.0),
            1..40,
        ),
        with_target in any::<bool>(),
    ) {
        let s = sensors();
        let mut text = String::from(if with_target { "scan,sensor,azimuth_deg,target\n" } else { "scan,sensor,azimuth_deg\n" });
        let mut records = Vec::new();
        for (t, scan, sensor, az) in &rows {
            let t = if with_target { *t } else { "" };
            text.push_str(&format!("{scan},{},{az}", s[*sensor].id));
            if with_target {
                text.push_str(&format!(",{t}"));
            }
            text.push('\n');
            records.push(Record { target: t.to_owned(), scan: *scan, sensor: *sensor, azimuth_rad: az.to_radians() });
        }
        let read = parse_measurements(text.as_bytes(), "m.csv", &s);
        match Measurements::from_records(s.len(), &records) {
            Ok(m) => prop_assert_eq!(read.unwrap(), m),
            Err(_) => {
                // Some repeated pair, named by its two lines (earlier one second).
                let e = read.unwrap_err().to_string();
                let line: usize = e["m.csv:".len()..].split(':').next().unwrap().parse().unwrap();
                let first: usize = e.split("repeats line ").nth(1).unwrap().split(':').next().unwrap().parse().unwrap();
                let (a, b) = (&records[first - 2], &records[line - 2]);
                prop_assert!(first < line, "{}", e);
                prop_assert!(a.target == b.target && a.scan == b.scan && a.sensor == b.sensor, "{}", e);
            }
        }
    }
}

// ---- in-memory columns against the CSV readers ----------------------------------------------

/// One generated cell: text, a real, an integer, or missing.
#[derive(Clone, Debug)]
enum Gen {
    T(String),
    F(f64),
    I(i64),
    Missing,
}

/// The text of a real as passreg writes it (the columns' rule for messages and ids).
fn real_text(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The CSV field whose value is the cell's (quoted when the text would not read back as
/// it is; a NaN in a text column is a missing cell).
fn csv_field(g: &Gen, text_field: bool) -> String {
    match g {
        Gen::T(s) => {
            let quote =
                s.contains([',', '"']) || s.starts_with('#') || s.trim_ascii().len() != s.len();
            if quote {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.clone()
            }
        }
        Gen::F(v) if text_field && v.is_nan() => String::new(),
        Gen::F(v) => real_text(*v),
        Gen::I(i) => i.to_string(),
        Gen::Missing => String::new(),
    }
}

/// Owned storage of one generated column, of one kind.
enum Store {
    Text(Vec<Option<String>>),
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
}

impl Store {
    fn of(cells: &[Gen]) -> Store {
        let kinds = [
            cells.iter().any(|g| matches!(g, Gen::T(_))),
            cells.iter().any(|g| matches!(g, Gen::F(_))),
            cells.iter().any(|g| matches!(g, Gen::I(_))),
        ];
        assert!(
            kinds.iter().filter(|&&k| k).count() <= 1,
            "one kind per column: {cells:?}"
        );
        if cells.iter().any(|g| matches!(g, Gen::F(_))) {
            Store::F64(
                cells
                    .iter()
                    .map(|g| if let Gen::F(v) = g { Some(*v) } else { None })
                    .collect(),
            )
        } else if cells.iter().any(|g| matches!(g, Gen::I(_))) {
            Store::I64(
                cells
                    .iter()
                    .map(|g| if let Gen::I(v) = g { Some(*v) } else { None })
                    .collect(),
            )
        } else {
            Store::Text(
                cells
                    .iter()
                    .map(|g| {
                        if let Gen::T(s) = g {
                            Some(s.clone())
                        } else {
                            None
                        }
                    })
                    .collect(),
            )
        }
    }

    /// The column: the plain variant when nothing is missing.
    fn column<'a>(
        &'a self,
        plain: &'a mut Vec<String>,
        reals: &'a mut Vec<f64>,
        ints: &'a mut Vec<i64>,
    ) -> Column<'a> {
        match self {
            Store::Text(v) if v.iter().all(Option::is_some) => {
                *plain = v.iter().flatten().cloned().collect();
                Column::Text(plain)
            }
            Store::Text(v) => Column::OptText(v),
            Store::F64(v) if v.iter().all(Option::is_some) => {
                *reals = v.iter().flatten().copied().collect();
                Column::F64(reals)
            }
            Store::F64(v) => Column::OptF64(v),
            Store::I64(v) if v.iter().all(Option::is_some) => {
                *ints = v.iter().flatten().copied().collect();
                Column::I64(ints)
            }
            Store::I64(v) => Column::OptI64(v),
        }
    }
}

/// A CSV message located as the columns' message would be: the file's line L (the header
/// at line 1, no blank lines) is the table's row L − 1.
fn as_rows(message: &str, file: &str, table: &str) -> String {
    let rest = &message[file.len()..];
    let mut out = match rest.strip_prefix(':').and_then(|r| r.split_once(':')) {
        Some((line, tail)) if line.parse::<u64>().is_ok() => {
            format!("{table} row {}:{tail}", line.parse::<u64>().unwrap() - 1)
        }
        _ => format!("{table}{rest}"),
    };
    // "line N" of another row.
    while let Some(at) = out.find("line ") {
        let digits: String = out[at + 5..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        let n: u64 = digits.parse().unwrap();
        out.replace_range(at..at + 5 + digits.len(), &format!("row {}", n - 1));
    }
    out.replace("a header and nothing else", "the table has no rows")
}

/// What a column holds, for generating mostly plausible cells of any kind.
#[derive(Clone, Copy, Debug)]
enum Field {
    /// Sensor ids (`id`, `sensor`).
    Id,
    /// Target labels.
    Label,
    /// `scan`.
    Int,
    /// A real number in `lo..hi`.
    Real(f64, f64),
}

fn texts(v: &[&'static str]) -> impl Strategy<Value = Gen> + use<> {
    prop::sample::select(v.to_vec()).prop_map(|s| Gen::T(s.to_string()))
}

/// Cells that a field accepts, as text, reals or integers (`kind` 0, 1, 2).
fn good_cell(field: Field, kind: u8) -> BoxedStrategy<Gen> {
    match (field, kind) {
        (Field::Id, 0) => texts(&["A", "B", "C"]).boxed(),
        (Field::Id | Field::Label, 1) => (0i64..3).prop_map(|i| Gen::F(i as f64)).boxed(),
        (Field::Label, 0) => texts(&["", "t", "u v", "x,y", "\"q\""]).boxed(),
        (Field::Id | Field::Label, _) => (0i64..3).prop_map(Gen::I).boxed(),
        (Field::Int, 0) => (-3i64..6).prop_map(|i| Gen::T(i.to_string())).boxed(),
        (Field::Int, 1) => (-3i64..6).prop_map(|i| Gen::F(i as f64)).boxed(),
        (Field::Int, _) => (-3i64..6).prop_map(Gen::I).boxed(),
        (Field::Real(lo, hi), 0) => (lo..hi).prop_map(|v| Gen::T(format!("{v}"))).boxed(),
        (Field::Real(lo, hi), 1) => (lo..hi).prop_map(Gen::F).boxed(),
        (Field::Real(lo, hi), _) => ((lo.ceil() as i64)
            ..(hi.floor() as i64).max(lo.ceil() as i64 + 1))
            .prop_map(Gen::I)
            .boxed(),
    }
}

/// Cells a field may refuse: bad numbers, blanks, quotes, unknown ids, extremes, missing.
fn awkward_cell(kind: u8) -> BoxedStrategy<Gen> {
    match kind {
        0 => texts(&[
            "",
            " ",
            "abc",
            "NaN",
            "inf",
            "1e400",
            "-2e9",
            "1e13",
            "1.5",
            "2.0",
            "+7",
            " 4 ",
            "1,5",
            "\"q\"",
            "#3",
            "Z",
            " A",
            "A,B",
            "0",
            "-0",
            "1e-20",
            "400",
            "99999999999999999999",
        ])
        .boxed(),
        1 => prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            2e9,
            1e13,
            1e19,
            2.5,
            -0.0,
            0.0,
            1e-300,
            1e-20,
            400.0,
        ])
        .prop_map(Gen::F)
        .boxed(),
        _ => prop::sample::select(vec![
            i64::MIN,
            i64::MAX,
            1_000_000_007_000,
            0,
            1_000_000_000_000,
        ])
        .prop_map(Gen::I)
        .boxed(),
    }
}

/// A column of `n` cells of one kind (text, reals or integers), with awkward cells at the
/// rate `bad` (in 1/100).
fn column_cells(field: Field, n: usize, bad: u32) -> impl Strategy<Value = Vec<Gen>> {
    (0u8..3).prop_flat_map(move |kind| {
        let cell = prop_oneof![
            (100 - bad) => good_cell(field, kind),
            bad => prop_oneof![3 => awkward_cell(kind), 1 => Just(Gen::Missing)],
        ];
        prop::collection::vec(cell, n..=n)
    })
}

/// A table of these fields (columns in this order) with `0..rows` rows, clean in about a
/// third of the cases.
fn table(fields: &'static [Field], rows: usize) -> impl Strategy<Value = Vec<Vec<Gen>>> {
    (0..rows, prop::sample::select(vec![0u32, 1, 10])).prop_flat_map(move |(n, bad)| {
        fields
            .iter()
            .map(|&f| column_cells(f, n, bad))
            .collect::<Vec<_>>()
    })
}

/// Reads one generated table both ways; the outcomes (values, or messages located by row)
/// must agree.
fn compare<T: PartialEq + std::fmt::Debug>(
    names: &[&str],
    cells: &[Vec<Gen>],
    text_fields: &[&str],
    table_name: &str,
    from_csv: impl Fn(&[u8]) -> passreg::Result<T>,
    from_columns: impl Fn(&Columns<'_>) -> passreg::Result<T>,
) -> Result<(), TestCaseError> {
    let rows = cells.first().map_or(0, Vec::len);
    let mut text = names.join(",");
    text.push('\n');
    for r in 0..rows {
        let fields: Vec<String> = names
            .iter()
            .zip(cells)
            .map(|(name, col)| csv_field(&col[r], text_fields.contains(name)))
            .collect();
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    let stores: Vec<Store> = cells.iter().map(|c| Store::of(c)).collect();
    let mut plain: Vec<Vec<String>> = vec![Vec::new(); names.len()];
    let mut reals: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut ints: Vec<Vec<i64>> = vec![Vec::new(); names.len()];
    let mut columns = Columns::new(table_name);
    for ((((name, store), p), f), i) in names
        .iter()
        .zip(&stores)
        .zip(&mut plain)
        .zip(&mut reals)
        .zip(&mut ints)
    {
        columns.push(name, store.column(p, f, i));
    }
    let file = "f.csv";
    let a = from_csv(text.as_bytes()).map_err(|e| as_rows(&e.to_string(), file, table_name));
    let b = from_columns(&columns).map_err(|e| e.to_string());
    prop_assert_eq!(a, b, "CSV:\n{}", text);
    Ok(())
}

const SENSOR_COLUMNS: &[&str] = &["id", "x", "y", "sigma_deg", "bias_deg"];
const SENSOR_FIELDS: &[Field] = &[
    Field::Id,
    Field::Real(-1e3, 1e3),
    Field::Real(-1e3, 1e3),
    Field::Real(0.01, 5.0),
    Field::Real(-10.0, 10.0),
];
const MEASUREMENT_COLUMNS: &[&str] = &["scan", "sensor", "azimuth_deg", "target"];
const MEASUREMENT_FIELDS: &[Field] = &[
    Field::Int,
    Field::Id,
    Field::Real(-720.0, 720.0),
    Field::Label,
];
const TRAJECTORY_COLUMNS: &[&str] = &["target", "scan", "x", "y"];
const TRAJECTORY_FIELDS: &[Field] = &[
    Field::Label,
    Field::Int,
    Field::Real(-1e3, 1e3),
    Field::Real(-1e3, 1e3),
];

proptest! {
    #![proptest_config(config(256))]

    /// Sensor tables of text, real and integer columns: the same sensors, or the same
    /// message at the same row, from a file and from columns.
    #[test]
    fn sensor_columns_read_like_the_file(cells in table(SENSOR_FIELDS, 6)) {
        compare(SENSOR_COLUMNS, &cells, &["id"], "sensors",
            |b| parse_sensors(b, "f.csv"), sensors_from_columns)?;
    }

    /// Measurement tables (repeats, unknown sensors, several targets, rows in any order).
    #[test]
    fn measurement_columns_read_like_the_file(cells in table(MEASUREMENT_FIELDS, 30)) {
        let s = sensors();
        compare(MEASUREMENT_COLUMNS, &cells, &["sensor", "target"], "measurements",
            |b| parse_measurements(b, "f.csv", &s), |c| measurements_from_columns(c, &s))?;
    }

    /// Trajectory tables.
    #[test]
    fn trajectory_columns_read_like_the_file(cells in table(TRAJECTORY_FIELDS, 12)) {
        compare(TRAJECTORY_COLUMNS, &cells, &["target"], "trajectory",
            |b| parse_trajectory(b, "f.csv"), trajectory_from_columns)?;
    }

    /// Valid measurement tables: typed columns of in-range values, mostly accepted.
    #[test]
    fn valid_measurement_columns_read_like_the_file(
        rows in prop::collection::vec((0i64..8, 0usize..3, -720f64..720.0, 0usize..3), 1..40),
    ) {
        let s = sensors();
        let cells = vec![
            rows.iter().map(|r| Gen::I(r.0)).collect::<Vec<_>>(),
            rows.iter().map(|r| Gen::T(s[r.1].id.clone())).collect(),
            rows.iter().map(|r| Gen::F(r.2)).collect(),
            rows.iter().map(|r| Gen::T(["", "t", "u v"][r.3].to_string())).collect(),
        ];
        compare(MEASUREMENT_COLUMNS, &cells, &["sensor", "target"], "measurements",
            |b| parse_measurements(b, "f.csv", &s), |c| measurements_from_columns(c, &s))?;
    }
}
