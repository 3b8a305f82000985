//! `passreg estimate`.

use crate::cli::EstimateArgs;

/// Runs the command.
pub fn run(_args: EstimateArgs) -> anyhow::Result<()> {
    anyhow::bail!("`passreg estimate` is not built yet")
}
