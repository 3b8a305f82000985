//! Issue 19 through the binary: `passreg import --from FORMAT FILE… --output-dir DIR` on
//! fixtures written from the formats' sources (each names where its field list comes
//! from), the bad-input contract (file, line or SQLite row id, field; exit 2), the counts
//! of `import.json`, and round trips import → estimate.

mod util;

use std::fmt::Write as _;
use std::path::Path;

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use util::{
    biases, estimate, format_fixture as fixture, import, json, json_of, read_imported as read,
    stderr_of, write,
};

#[test]
fn krakensdr_fixture_gives_relative_bearings_and_counts_the_rows_without_a_fix() {
    let d = tempfile::tempdir().unwrap();
    let a = import(
        d.path(),
        &[
            "--from",
            "krakensdr",
            "--sigma-deg",
            "2",
            "--sigma-deg",
            "KRAKEN2=3",
        ],
        &[&fixture("krakensdr_mydata.csv")],
    )
    .success();
    let text = util::stdout_of(&a);
    assert!(
        text.starts_with("krakensdr: read 5 rows, used 4, skipped 1 (no_gps_fix 1)\n"),
        "{text}"
    );
    let j = json(read(d.path(), "import.json").as_bytes());
    assert_eq!(j["counts"]["read"], 5);
    assert_eq!(j["counts"]["used"], 4);
    assert_eq!(j["counts"]["skipped"]["no_gps_fix"], 1);
    assert_eq!(j["sigma_deg"], 2.0);
    assert_eq!(j["stations"][1]["sigma_deg"], 3.0);
    assert_eq!(j["stations"][0]["moving"], true);
    assert_eq!(j["targets"][0], "433920000");
    assert!(
        j["ambiguities"][0].as_str().unwrap().contains("KRAKEN2"),
        "{j}"
    );
    let m = read(d.path(), "measurements.csv");
    let lines: Vec<&str> = m.lines().collect();
    assert_eq!(
        lines[0],
        "time,sensor,target,relative_bearing_deg,heading_deg,sensor_lat,sensor_lon"
    );
    // The confidence 131.4 (above the documented 0–99) is kept: the row is read.
    assert_eq!(
        lines[1],
        "1765000000.125,KRAKEN1,433920000,271,45.5,48.137154,11.576124"
    );
    assert_eq!(lines.len(), 5);
    let s = read(d.path(), "sensors.csv");
    assert_eq!(
        s,
        "id,lat,lon,sigma_deg\nKRAKEN1,48.137154,11.576124,2\nKRAKEN2,48.15,11.6,3\n"
    );
}

#[test]
fn krakensdr_fixed_station_frequency_and_target_options() {
    let d = tempfile::tempdir().unwrap();
    let a = import(
        d.path(),
        &[
            "--from",
            "krakensdr",
            "--sigma-deg",
            "1",
            "--station",
            "KRAKEN1=48.1,11.5",
            "--target",
            "beacon",
            "--format",
            "json",
        ],
        &[&fixture("krakensdr_mydata.csv")],
    )
    .success();
    let j = json_of(&a);
    assert_eq!(j["counts"]["used"], 5);
    assert_eq!(j["stations"][0]["position"], "option");
    assert_eq!(j["stations"][0]["moving"], false);
    assert_eq!(j["targets"][0], "beacon");
    // Another frequency: every row skipped and counted, and nothing written.
    let a = import(
        d.path(),
        &[
            "--from",
            "krakensdr",
            "--sigma-deg",
            "1",
            "--frequency",
            "1e6",
        ],
        &[&fixture("krakensdr_mydata.csv")],
    )
    .code(2);
    assert!(stderr_of(&a).contains("no usable rows (5 read, 5 skipped)"));
}

#[test]
fn bad_input_names_file_line_or_row_id_and_field_with_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let k = fixture("krakensdr_mydata.csv");
    // No noise: no format gives one.
    let a = import(d.path(), &["--from", "krakensdr"], &[&k]).code(2);
    assert!(stderr_of(&a).contains("--sigma-deg"), "{}", stderr_of(&a));
    // A bad bearing on line 6.
    let text = std::fs::read_to_string(&k).unwrap();
    let bad = write(d.path(), "bad.csv", text.replacen(", 271, ", ", x, ", 1));
    let a = import(
        d.path(),
        &["--from", "krakensdr", "--sigma-deg", "1"],
        &[&bad],
    )
    .code(2);
    assert!(
        stderr_of(&a).contains("bad.csv:6: bearing \"x\" is not a number"),
        "{}",
        stderr_of(&a)
    );
    // A --station of no station in the file.
    let a = import(
        d.path(),
        &[
            "--from",
            "krakensdr",
            "--sigma-deg",
            "1",
            "--station",
            "ZZ=1,2",
        ],
        &[&k],
    )
    .code(2);
    assert!(
        stderr_of(&a).contains("ZZ: no station"),
        "{}",
        stderr_of(&a)
    );
    // A df-aggregator row with a NULL lob names its row id.
    let db = d.path().join("df.db");
    let c = df_database(&db);
    c.execute(
        "INSERT INTO lobs (time, station_id, latitude, longitude, confidence, lob) \
         VALUES (1000, 'A', 48.0, 11.0, 5, NULL)",
        [],
    )
    .unwrap();
    drop(c);
    let a = import(
        d.path(),
        &["--from", "df-aggregator", "--sigma-deg", "1"],
        &[&db],
    )
    .code(2);
    assert!(
        stderr_of(&a).contains("df.db: lobs row id 1: lob NULL is not a number"),
        "{}",
        stderr_of(&a)
    );
    // Not a database.
    let a = import(
        d.path(),
        &["--from", "df-aggregator", "--sigma-deg", "1"],
        &[&k],
    )
    .code(2);
    assert!(
        stderr_of(&a).contains("krakensdr_mydata.csv"),
        "{}",
        stderr_of(&a)
    );
}

/// A df-aggregator database at `path` with df-aggregator's own `lobs` table (the DDL of
/// `_SCHEMA_DDL` in database.py of ckoval7/df-aggregator).
fn df_database(path: &Path) -> rusqlite::Connection {
    let c = rusqlite::Connection::open(path).unwrap();
    c.execute_batch(
        "CREATE TABLE IF NOT EXISTS lobs (
            id INTEGER PRIMARY KEY AUTOINCREMENT,
            time INTEGER,
            station_id TEXT,
            latitude REAL,
            longitude REAL,
            confidence INTEGER,
            power REAL,
            frequency REAL,
            lob REAL)",
    )
    .unwrap();
    c
}

/// Three fixed stations about (48°, 11°), their biases (°), noise (°).
const STATIONS: [(&str, f64, f64, f64); 3] = [
    ("north", 48.30, 11.00, 1.5),
    ("east", 48.00, 11.40, -2.0),
    ("west", 47.95, 10.70, 0.5),
];

/// The target at scan `k`: once round a circle of 12 km inside the field (lat, lon).
fn target(g: &Geodesic, k: i64) -> (f64, f64) {
    g.direct(48.08, 11.05, 6.0 * k as f64, 12_000.0)
}

/// Simulated bearings of the three stations at 60 times: (epoch ms, station, azimuth °):
/// the geodesic azimuth, the bias and a small deterministic error.
fn simulated() -> Vec<(i64, usize, f64)> {
    let g = Geodesic::wgs84();
    let mut rows = Vec::new();
    for k in 0..60 {
        let t = target(&g, k);
        for (i, (_, lat, lon, bias)) in STATIONS.iter().enumerate() {
            let (azi, _, _): (f64, f64, f64) = g.inverse(*lat, *lon, t.0, t.1);
            let e = 0.05 * ((k * 7 + i as i64 * 3) as f64).sin();
            rows.push((
                1_765_000_000_000 + 1000 * k,
                i,
                (azi + bias + e).rem_euclid(360.0),
            ));
        }
    }
    rows
}

#[test]
fn df_aggregator_round_trip_gives_the_biases_of_the_direct_path() {
    let d = tempfile::tempdir().unwrap();
    let db = d.path().join("df.db");
    let c = df_database(&db);
    let rows = simulated();
    for &(ms, i, lob) in &rows {
        let (id, lat, lon, _) = STATIONS[i];
        c.execute(
            "INSERT INTO lobs (time, station_id, latitude, longitude, confidence, power, \
             frequency, lob) VALUES (?1, ?2, ?3, ?4, 7, -40.5, 433920000.0, ?5)",
            rusqlite::params![ms, id, lat, lon, lob],
        )
        .unwrap();
    }
    // A receiver without a GPS fix: skipped and counted.
    c.execute(
        "INSERT INTO lobs (time, station_id, latitude, longitude, confidence, lob, frequency) \
         VALUES (1765000000000, 'north', 0, 0, 3, 10.0, 433920000.0)",
        [],
    )
    .unwrap();
    drop(c);
    let a = import(
        d.path(),
        &[
            "--from",
            "df-aggregator",
            "--sigma-deg",
            "0.1",
            "--format",
            "json",
        ],
        &[&db],
    )
    .success();
    let j = json_of(&a);
    assert_eq!(j["counts"]["read"], rows.len() as u64 + 1);
    assert_eq!(j["counts"]["skipped"]["no_gps_fix"], 1);
    let m = read(d.path(), "measurements.csv");
    assert!(m.starts_with("time,sensor,target,azimuth_deg\n"), "{m}");

    // The direct path: the same values in passreg's own files.
    let mut s = String::from("id,lat,lon,sigma_deg\n");
    for (id, lat, lon, _) in STATIONS {
        let _ = writeln!(s, "{id},{lat},{lon},0.1");
    }
    let mut direct = String::from("time,sensor,azimuth_deg\n");
    for &(ms, i, lob) in &rows {
        let _ = writeln!(
            direct,
            "{}.{:03},{},{lob}",
            ms / 1000,
            ms % 1000,
            STATIONS[i].0
        );
    }
    let ds = write(d.path(), "sensors.csv", s);
    let dm = write(d.path(), "measurements.csv", direct);
    let want = biases(&json_of(
        &estimate(&ds, &dm, &["--format", "json"]).success(),
    ));
    let out = d.path().join("out");
    let got = biases(&json_of(
        &estimate(
            &out.join("sensors.csv"),
            &out.join("measurements.csv"),
            &["--format", "json"],
        )
        .success(),
    ));
    for ((g, w), (id, _, _, b)) in got.iter().zip(&want).zip(STATIONS) {
        assert!((g - w).abs() < 1e-9, "{id}: {g} vs {w}");
        assert!((g - b).abs() < 0.2, "{id}: {g} vs the true {b}");
    }
    // --measurements FORMAT:FILE reads the database directly, with the same result; a path
    // with a colon whose prefix is no format name is a path.
    let prefixed = format!("df-aggregator:{}", db.display());
    let direct = biases(&json_of(
        &estimate(&ds, Path::new(&prefixed), &["--format", "json"]).success(),
    ));
    assert_eq!(direct, got);
    // --biases-out: one line per sensor with the correction in the system's convention.
    let out_b = d.path().join("biases.csv");
    estimate(
        &ds,
        Path::new(&prefixed),
        &["--biases-out", out_b.to_str().unwrap()],
    )
    .success();
    let table = std::fs::read_to_string(&out_b).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "sensor,bias_deg,std_deg,correction_deg,applies_to"
    );
    assert_eq!(lines.len(), 4);
    for (line, (id, b)) in lines[1..].iter().zip(STATIONS.iter().map(|s| (s.0, s.3))) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], id);
        let (bias, corr): (f64, f64) = (f[1].parse().unwrap(), f[3].parse().unwrap());
        assert_eq!(corr, -bias);
        assert!((bias - b).abs() < 0.2, "{line}");
        assert_eq!(f[4], "lob (clockwise from north)");
    }
    let colon = d.path().join("run:1.csv");
    std::fs::copy(&dm, &colon).unwrap();
    let same = biases(&json_of(
        &estimate(&ds, &colon, &["--format", "json"]).success(),
    ));
    assert_eq!(same, want);
}

#[test]
fn ais_and_adsb_fixtures_give_known_tracks() {
    let d = tempfile::tempdir().unwrap();
    let a = import(
        d.path(),
        &["--from", "ais", "--format", "json"],
        &[&fixture("ais_marine_cadastre.csv")],
    )
    .success();
    let j = json_of(&a);
    assert_eq!(j["counts"]["read"], 4);
    assert_eq!(j["counts"]["skipped"]["position_not_available"], 1);
    assert_eq!(
        read(d.path(), "known_tracks.csv"),
        "target,time,lat,lon\n367000001,1672531201,40.61234,-74.03456\n\
         367000001,1672531211,40.6124,-74.0339\n367000002,1672531215,40.70001,-74.01002\n"
    );
    let d = tempfile::tempdir().unwrap();
    let a = import(
        d.path(),
        &["--from", "adsb", "--format", "json"],
        &[&fixture("aircraft_1.json"), &fixture("aircraft_2.json")],
    )
    .success();
    let j = json_of(&a);
    assert_eq!(j["counts"]["read"], 4);
    assert_eq!(j["counts"]["used"], 2);
    assert_eq!(j["counts"]["skipped"]["no_position"], 1);
    assert_eq!(j["counts"]["skipped"]["repeated"], 1);
    assert_eq!(
        read(d.path(), "known_tracks.csv"),
        "target,time,lat,lon\n3c6444,1700000010,52.301245,4.755112\n\
         484506,1700000011.3,52.402,4.9001\n"
    );
}

#[test]
fn krakensdr_round_trip_of_fixed_stations_gives_the_biases_of_the_direct_path() {
    // Each station's array points at a fixed heading; the CSV bearing is the software's
    // int(360 − θ), relative to the array, clockwise: the format's digits are whole degrees
    // for the bearing and tenths for the heading.
    let headings = [30.0, 123.4, 250.0];
    let d = tempfile::tempdir().unwrap();
    let mut csv = String::new();
    let mut direct = String::from("time,sensor,target,relative_bearing_deg,heading_deg\n");
    for &(ms, i, azimuth) in &simulated() {
        let (id, lat, lon, _) = STATIONS[i];
        let mut rel = (azimuth - headings[i]).rem_euclid(360.0).round();
        if rel == 0.0 {
            rel = 360.0;
        }
        let _ = writeln!(
            csv,
            "{}",
            passreg::io::formats::krakensdr::format_line(
                ms,
                rel,
                433920000.0,
                "UCA",
                id,
                lat,
                lon,
                headings[i]
            )
        );
        let _ = writeln!(
            direct,
            "{}.{:03},{id},433920000,{rel},{}",
            ms / 1000,
            ms % 1000,
            headings[i]
        );
    }
    let k = write(d.path(), "mydata.csv", csv);
    import(
        d.path(),
        &["--from", "krakensdr", "--sigma-deg", "0.3"],
        &[&k],
    )
    .success();
    let out = d.path().join("out");
    assert!(
        read(d.path(), "measurements.csv")
            .starts_with("time,sensor,target,relative_bearing_deg,heading_deg\n")
    );
    let mut s = String::from("id,lat,lon,sigma_deg\n");
    for (id, lat, lon, _) in STATIONS {
        let _ = writeln!(s, "{id},{lat},{lon},0.3");
    }
    let ds = write(d.path(), "sensors.csv", s);
    let dm = write(d.path(), "measurements.csv", direct);
    let want = biases(&json_of(
        &estimate(&ds, &dm, &["--format", "json"]).success(),
    ));
    let got = biases(&json_of(
        &estimate(
            &out.join("sensors.csv"),
            &out.join("measurements.csv"),
            &["--format", "json"],
        )
        .success(),
    ));
    for ((g, w), (id, _, _, b)) in got.iter().zip(&want).zip(STATIONS) {
        assert!((g - w).abs() < 1e-9, "{id}: {g} vs {w}");
        assert!((g - b).abs() < 0.3, "{id}: {g} vs the true {b}");
    }
}

/// AIS and ADS-B as known tracks end to end (issue 19 with issue 18's geodetic known
/// tracks): a ship reports its position every 10 s (Marine Cadastre CSV; the same fixes as
/// readsb `aircraft.json` snapshots) while two lat/lon DF stations take bearings of it at
/// their own times; `import --from ais` (and `adsb`) writes `known_tracks.csv`, and
/// `estimate --known-tracks` registers each station on the ship alone: the biases are the
/// truth within 3.5 of their standard deviations, no warning fires (the clock test of
/// math.md §11 included), and they are the direct path's (a known-track file of the same
/// digits) to 1e-9°.
#[test]
fn ais_known_tracks_register_lat_lon_stations() {
    let d = tempfile::tempdir().unwrap();
    let g = Geodesic::wgs84();
    let start = (40.62, -74.05);
    // 8 m/s on a course of 60°, reported from 00:00:00 to 00:20:00.
    let ship = |t: f64| -> (f64, f64) { g.direct(start.0, start.1, 60.0, 8.0 * t) };
    let mut ais = String::from(
        "MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName,IMO,CallSign,VesselType,Status,\
         Length,Width,Draft,Cargo,TransceiverClass\n",
    );
    // 2023-01-01T00:00:00Z.
    let epoch = 1_672_531_200;
    let mut direct = String::from("target,time,lat,lon\n");
    let mut snapshots = Vec::new();
    for k in 0..=120 {
        let t = 10.0 * k as f64;
        let (lat, lon) = ship(t);
        let (lat, lon) = (format!("{lat:.7}"), format!("{lon:.7}"));
        let _ = writeln!(
            ais,
            "367000001,2023-01-01T00:{:02}:{:02},{lat},{lon},15.6,60.0,60,TEST,,,70,0,100,20,5,70,A",
            k * 10 / 60,
            k * 10 % 60
        );
        let _ = writeln!(direct, "367000001,{},{lat},{lon}", epoch + 10 * k);
        // A readsb snapshot 0.5 s after the fix, which it reports as `seen_pos` 0.5.
        let json = format!(
            r#"{{"now": {}.5, "aircraft": [{{"hex": "367000001", "lat": {lat}, "lon": {lon}, "seen_pos": 0.5}}]}}"#,
            epoch + 10 * k
        );
        snapshots.push(write(d.path(), &format!("aircraft_{k}.json"), json));
    }
    let ais = write(d.path(), "ais.csv", ais);
    let direct = write(d.path(), "direct.csv", direct);
    import(d.path(), &["--from", "ais"], &[&ais]).success();
    let known = d.path().join("out").join("known_tracks.csv");
    let adsb_dir = d.path().join("adsb");
    std::fs::create_dir_all(&adsb_dir).unwrap();
    let snapshots: Vec<&Path> = snapshots.iter().map(|p| p.as_path()).collect();
    import(&adsb_dir, &["--from", "adsb"], &snapshots).success();
    let adsb = adsb_dir.join("out").join("known_tracks.csv");
    // Two stations, biases +3° and −2°, σ 0.5°, bearings every 7 s and 9 s.
    let stations = [
        ("HOOK", 40.55, -74.00, 3.0, 7.0),
        ("BAY", 40.70, -74.12, -2.0, 9.0),
    ];
    let mut sensors = String::from("id,lat,lon,sigma_deg\n");
    let mut meas = String::from("time,sensor,target,azimuth_deg\n");
    // Gaussian noise of σ 0.5° by Box–Muller on a xorshift generator (fixed seed).
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut gauss = || {
        let (u, v) = (uniform().max(1e-300), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    for (id, lat, lon, bias, period) in stations {
        let _ = writeln!(sensors, "{id},{lat},{lon},0.5");
        let mut t = 3.0;
        while t < 1195.0 {
            let p = ship(t);
            let (azi, _, _): (f64, f64, f64) = g.inverse(lat, lon, p.0, p.1);
            let _ = writeln!(
                meas,
                "2023-01-01T00:{:02}:{:06.3}Z,{id},367000001,{:.5}",
                (t / 60.0) as i64,
                t % 60.0,
                azi + bias + 0.5 * gauss()
            );
            t += period;
        }
    }
    let s = write(d.path(), "sensors.csv", sensors);
    let m = write(d.path(), "measurements.csv", meas);
    let with = |k: &Path| {
        let args = ["--format", "json", "--known-tracks", k.to_str().unwrap()];
        json_of(&estimate(&s, &m, &args).success())
    };
    let v = with(&known);
    let (b_direct, b_adsb) = (biases(&with(&direct)), biases(&with(&adsb)));
    for (a, (b, c)) in biases(&v).iter().zip(b_direct.iter().zip(&b_adsb)) {
        assert!((a - b).abs() < 1e-9 && (a - c).abs() < 1e-9, "{a} {b} {c}");
    }
    assert_eq!(v["converged"], true, "{v}");
    assert_eq!(
        v["diagnostics"]["warning_codes"],
        serde_json::json!([]),
        "{v}"
    );
    for (i, want) in [3.0, -2.0].into_iter().enumerate() {
        let b = v["sensors"][i]["bias_deg"].as_f64().unwrap();
        let std = v["sensors"][i]["std_deg"].as_f64().unwrap();
        println!("{}: {b:.4} ± {std:.4}° (truth {want})", stations[i].0);
        assert!(
            (b - want).abs() < 3.5 * std.max(0.01),
            "{b} ± {std} against {want}"
        );
    }
}
