//! The `passreg` command line: turns arguments and files into library calls, and results
//! into reports. All the mathematics lives in the `passreg` library crate.
//!
//! Exit status (docs/exit-status.md): 0 success (also when standard output is closed by
//! its reader, e.g. `passreg … | head`), 1 a failure that is not the input's fault, 2 bad
//! input, a bad flag or biases the data cannot determine, 3 with `--fail-on-warning` a
//! result that did not converge or carries a warning.

mod cli;
mod commands;
mod output;
mod plots;
mod request;

use clap::{CommandFactory, FromArgMatches};

fn main() {
    let matches = cli::Cli::command().get_matches();
    let cli = cli::Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // Clap requires a subcommand: these are its arguments.
    let sub = matches.subcommand().map_or(&matches, |(_, m)| m);
    let ui = output::Ui {
        quiet: cli.quiet,
        verbose: cli.verbose,
    };
    let result = match cli.command {
        cli::Command::Simulate(args) => commands::simulate::run(args, &ui),
        cli::Command::Estimate(args) => commands::estimate::run(args, &ui, sub),
        cli::Command::Crlb(args) => commands::crlb::run(args, &ui),
        cli::Command::Montecarlo(args) => commands::montecarlo::run(args, &ui, sub),
        cli::Command::Reproduce(args) => commands::reproduce::run(args, &ui),
        cli::Command::Plot(args) => commands::plot::run(args, &ui, sub),
        cli::Command::Map(args) => commands::map::run(args, &ui),
        cli::Command::Import(args) => commands::import::run(args, &ui),
        cli::Command::Completions(args) => commands::completions::run(args),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(err) if output::is_broken_pipe(&err) => std::process::exit(0),
        Err(err) => {
            eprintln!("passreg: error: {}", output::describe(&err));
            std::process::exit(output::exit_code(&err));
        }
    }
}
