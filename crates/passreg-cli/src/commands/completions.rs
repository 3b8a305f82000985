//! `passreg completions bash|zsh|fish|powershell`: the shell completion script on standard output
//! (clap_complete, generated from the same argument definitions as `--help`).

use clap::CommandFactory;

use crate::cli::{Cli, CompletionsArgs, Format, Shell};
use crate::output::emit;

/// Runs the command; returns the exit status.
pub fn run(args: CompletionsArgs) -> anyhow::Result<i32> {
    let mut cmd = Cli::command();
    let mut script = Vec::new();
    let shell = match args.shell {
        Shell::Bash => clap_complete::Shell::Bash,
        Shell::Zsh => clap_complete::Shell::Zsh,
        Shell::Fish => clap_complete::Shell::Fish,
        Shell::Powershell => clap_complete::Shell::PowerShell,
    };
    clap_complete::generate(shell, &mut cmd, "passreg", &mut script);
    let script = String::from_utf8(script)?;
    let report = match args.report.format {
        Format::Text => script,
        Format::Json => {
            let v = serde_json::json!({
                "shell": shell.to_string(),
                "script": script,
            });
            serde_json::to_string_pretty(&v)? + "\n"
        }
    };
    emit(&report, args.report.output.as_deref())?;
    Ok(0)
}
