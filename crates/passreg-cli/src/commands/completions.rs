//! `passreg completions bash|zsh|fish`: the shell completion script on standard output
//! (clap_complete, generated from the same argument definitions as `--help`).

use clap::CommandFactory;

use crate::cli::{Cli, CompletionsArgs, Shell};
use crate::output::write_stdout;

/// Runs the command; returns the exit status.
pub fn run(args: CompletionsArgs) -> anyhow::Result<i32> {
    let mut cmd = Cli::command();
    let mut script = Vec::new();
    let shell = match args.shell {
        Shell::Bash => clap_complete::Shell::Bash,
        Shell::Zsh => clap_complete::Shell::Zsh,
        Shell::Fish => clap_complete::Shell::Fish,
    };
    clap_complete::generate(shell, &mut cmd, "passreg", &mut script);
    write_stdout(&script)?;
    Ok(0)
}
