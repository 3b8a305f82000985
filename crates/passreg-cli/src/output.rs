//! Writing reports: standard output or an atomically written file, and exit codes.

use std::io::Write;
use std::path::Path;

use anyhow::Context;

/// A problem with the command line or the user's input that the library did not see
/// (a bad flag value, an output path that cannot be written): exit status 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Exit status for an error: 2 when the input is at fault, 1 otherwise.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if cause.downcast_ref::<UsageError>().is_some() {
            return 2;
        }
        if let Some(e) = cause.downcast_ref::<passreg::Error>() {
            return if e.is_input_error() { 2 } else { 1 };
        }
    }
    1
}

/// The command-line flag of a library configuration field (the library names fields, the
/// command line its flags): `epsilon_rad` is `--epsilon-deg`, and so on.
pub fn flag_of(field: &str) -> String {
    match field {
        "epsilon_rad" => "--epsilon-deg".into(),
        "min_crossing_rad" => "--min-crossing-deg".into(),
        other => format!("--{}", other.replace('_', "-")),
    }
}

/// One line describing the error and its causes; a library parameter error names the
/// flag ([`flag_of`]) rather than the configuration field.
pub fn describe(err: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in err.chain() {
        let s = match cause.downcast_ref::<passreg::Error>() {
            Some(passreg::Error::InvalidParameter { name, message }) => {
                format!("invalid parameter {}: {message}", flag_of(name))
            }
            _ => cause.to_string(),
        };
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}

/// Writes `contents` to `path` atomically: a temporary file in the same directory, then a
/// rename, so that a failed run never leaves a partial file behind.
pub fn write_atomic(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| UsageError(format!("{}: not a file name", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(UsageError(format!("{}: cannot write: {e}", path.display())).into());
    }
    Ok(())
}

/// Emits a finished report: to `--output FILE` atomically, else to standard output.
pub fn emit(report: &str, output: Option<&Path>) -> anyhow::Result<()> {
    match output {
        Some(p) => write_atomic(p, report.as_bytes()),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(report.as_bytes())
                .context("writing standard output")?;
            out.flush().context("writing standard output")
        }
    }
}
