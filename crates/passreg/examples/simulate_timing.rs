//! Times the simulation of one Monte Carlo run of a scenario (single thread):
//! `cargo run --release -p passreg --example simulate_timing -- [scenario] [runs]`.

use std::time::Instant;

use passreg::scenario::load_scenario;
use passreg::simulation::{run_rng, simulate_measurements};

fn main() -> passreg::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper".into());
    let runs: u64 = args.next().and_then(|r| r.parse().ok()).unwrap_or(10_000);
    let scenario = load_scenario(&name)?;
    let t0 = Instant::now();
    let mut checksum = 0.0;
    for r in 0..runs {
        let m = simulate_measurements(&scenario, &mut run_rng(1, r));
        checksum += m.azimuths_rad()[0];
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{name}: {runs} simulations in {dt:.3} s, {:.2} us per run (checksum {checksum:.6})",
        dt / runs as f64 * 1e6
    );
    Ok(())
}
