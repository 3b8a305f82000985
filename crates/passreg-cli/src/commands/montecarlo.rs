//! `passreg montecarlo`.

use crate::cli::MontecarloArgs;

/// Runs the command.
pub fn run(_args: MontecarloArgs) -> anyhow::Result<()> {
    anyhow::bail!("`passreg montecarlo` is not built yet")
}
