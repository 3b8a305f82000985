//! `passreg simulate`.

use crate::cli::SimulateArgs;

/// Runs the command.
pub fn run(_args: SimulateArgs) -> anyhow::Result<()> {
    anyhow::bail!("`passreg simulate` is not built yet")
}
