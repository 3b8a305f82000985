//! Memory of exact ML beyond its input: reads a sensor and a measurement file, then runs
//! one estimate and reports the process's resident memory (Linux `/proc/self/status`).
//!
//! ```text
//! cargo run --release -p passreg --example ml_speed -- 200000 --write /tmp/ml_big
//! cargo run --release -p passreg --example ml_memory -- /tmp/ml_big
//! ```

use passreg::Estimator;
use passreg::ml::MlEstimator;

/// `VmRSS` and `VmHWM` (peak) in kB.
fn rss_kb() -> (u64, u64) {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        s.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).expect("directory"));
    let sensors = passreg::io::read_sensors(&dir.join("sensors.csv")).unwrap();
    let m = passreg::io::read_measurements(&dir.join("measurements.csv"), &sensors).unwrap();
    let (rss_read, hwm_read) = rss_kb();
    // Reset the peak to the current resident size where the kernel allows it.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let (_, hwm_reset) = rss_kb();
    let e = MlEstimator::new().estimate(&sensors, &m).unwrap();
    let (rss_after, hwm_after) = rss_kb();
    let extra_kb = hwm_after.saturating_sub(rss_read);
    println!(
        "{} measurements: RSS after reading {} kB (peak while reading {} kB, peak reset to {} kB); \
         peak during the estimate {} kB, after {} kB",
        m.len(),
        rss_read,
        hwm_read,
        hwm_reset,
        hwm_after,
        rss_after
    );
    println!(
        "memory of the estimate beyond its input: {} kB = {:.1} bytes per measurement ({} iterations)",
        extra_kb,
        extra_kb as f64 * 1024.0 / m.len() as f64,
        e.iterations
    );
}
