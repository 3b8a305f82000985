//! Import speed (issue 19): KrakenSDR CSV in MB/s (the issue's floor: 100 MB/s) and the
//! time to read 10⁶ rows of a df-aggregator `lobs` table (the floor: under 2 s). Prints
//! the fastest of `REPS` runs of each.
//!
//! ```text
//! cargo run --release -p passreg --example import_speed -- [LINES] [REPS] [DB_ROWS]
//! ```
//!
//! Measured on the 2-core machine at load 5.3 (other builds running), `import_speed 100000
//! 3 1000000`: KrakenSDR 227.0 MB in 0.377 s, 603 MB/s; df-aggregator 10⁶ rows in 1.291 s.
//! During a release build of the workspace (load about 7) the same run gave 217 MB/s and
//! 4.33 s.

use std::hint::black_box;
use std::time::Instant;

use passreg::io::formats::{Format, ImportOptions, import, krakensdr, parse};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let lines: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let reps: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let db_rows: i64 = args
        .get(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let mut o = ImportOptions::default();
    o.add_sigma("1").unwrap();

    // KrakenSDR: four moving stations, one frequency, as the software writes them.
    let mut text = String::with_capacity(lines * 2400);
    for i in 0..lines {
        let st = ["K1", "K2", "K3", "K4"][i % 4];
        text.push_str(&krakensdr::format_line(
            1_765_000_000_000 + i as i64 * 250,
            (i % 360) as f64 + 1.0,
            433_920_000.0,
            "UCA",
            st,
            48.1 + i as f64 * 1e-6,
            11.5 + i as f64 * 1e-6,
            (i % 3600) as f64 / 10.0,
        ));
        text.push('\n');
    }
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        let im = parse(Format::KrakenSdr, &[("k.csv", text.as_bytes())], &o).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        black_box(im);
    }
    println!(
        "krakensdr: {lines} lines, {:.1} MB in {:.4} s: {:.0} MB/s",
        text.len() as f64 / 1e6,
        best,
        text.len() as f64 / 1e6 / best
    );

    // df-aggregator: db_rows rows of its own schema.
    let path = std::env::temp_dir().join(format!("import_speed_{}.db", std::process::id()));
    let _ = std::fs::remove_file(&path);
    {
        let mut c = rusqlite::Connection::open(&path).unwrap();
        c.execute_batch(
            "CREATE TABLE lobs (id INTEGER PRIMARY KEY AUTOINCREMENT, time INTEGER, \
             station_id TEXT, latitude REAL, longitude REAL, confidence INTEGER, power REAL, \
             frequency REAL, lob REAL)",
        )
        .unwrap();
        let tx = c.transaction().unwrap();
        {
            let mut st = tx
                .prepare(
                    "INSERT INTO lobs (time, station_id, latitude, longitude, confidence, \
                     power, frequency, lob) VALUES (?1, ?2, ?3, ?4, 5, -40.0, 433920000.0, ?5)",
                )
                .unwrap();
            for i in 0..db_rows {
                let s = ["A", "B", "C"][(i % 3) as usize];
                st.execute(rusqlite::params![
                    1_765_000_000_000 + i / 3 * 1000,
                    s,
                    48.0 + (i % 3) as f64 * 0.1,
                    11.0,
                    (i % 360) as f64
                ])
                .unwrap();
            }
        }
        tx.commit().unwrap();
    }
    let mut best = f64::INFINITY;
    for _ in 0..reps.min(3) {
        let t = Instant::now();
        let im = import(Format::DfAggregator, &[path.as_path()], &o).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        assert_eq!(im.measurements.len() as i64, db_rows);
        black_box(im);
    }
    println!("df-aggregator: {db_rows} rows in {best:.3} s");
    let _ = std::fs::remove_file(&path);
}
