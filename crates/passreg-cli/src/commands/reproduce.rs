//! `passreg reproduce`.

use crate::cli::ReproduceArgs;

/// Runs the command.
pub fn run(_args: ReproduceArgs) -> anyhow::Result<()> {
    anyhow::bail!("`passreg reproduce` is not built yet")
}
