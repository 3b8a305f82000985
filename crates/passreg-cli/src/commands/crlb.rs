//! `passreg crlb`.

use crate::cli::CrlbArgs;

/// Runs the command.
pub fn run(_args: CrlbArgs) -> anyhow::Result<()> {
    anyhow::bail!("`passreg crlb` is not built yet")
}
