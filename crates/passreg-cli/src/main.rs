//! The `passreg` command line: turns arguments and files into library calls, and results
//! into reports. All the mathematics lives in the `passreg` library crate.

mod cli;
mod commands;
mod output;
mod plots;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Simulate(args) => commands::simulate::run(args),
        cli::Command::Estimate(args) => commands::estimate::run(args),
        cli::Command::Crlb(args) => commands::crlb::run(args),
        cli::Command::Montecarlo(args) => commands::montecarlo::run(args),
        cli::Command::Reproduce(args) => commands::reproduce::run(args),
    };
    if let Err(err) = result {
        eprintln!("passreg: error: {}", output::describe(&err));
        std::process::exit(output::exit_code(&err));
    }
}
