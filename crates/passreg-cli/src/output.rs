//! Writing reports (standard output, `-`, or an atomically written file), warnings, the
//! reading of `-` as standard input, and exit codes.

use std::io::{Read, Write};
use std::path::Path;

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

/// Standard output was closed by its reader (`passreg … | head`): the command ends quietly
/// with status 0.
#[derive(Debug)]
pub struct BrokenPipe;

impl std::fmt::Display for BrokenPipe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output closed")
    }
}

impl std::error::Error for BrokenPipe {}

/// Exit status for a successful command whose result carries a warning, with
/// `--fail-on-warning`.
pub const EXIT_WARNING: i32 = 3;

/// Exit status for an error: 0 for a closed standard output, 2 when the input is at
/// fault, 1 otherwise.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if cause.downcast_ref::<BrokenPipe>().is_some() {
            return 0;
        }
        if cause.downcast_ref::<UsageError>().is_some() {
            return 2;
        }
        if let Some(e) = cause.downcast_ref::<passreg::Error>() {
            return if e.is_input_error() { 2 } else { 1 };
        }
        if let Some(e) = cause.downcast_ref::<std::io::Error>()
            && e.kind() == std::io::ErrorKind::BrokenPipe
        {
            return 0;
        }
    }
    1
}

/// Whether `err` is a closed standard output (nothing is printed then).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<BrokenPipe>().is_some()
            || c.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// One line describing the error and its causes; a library parameter error names the
/// flag rather than the configuration field ([`passreg::request::describe`]).
pub fn describe(err: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in err.chain() {
        let s = match cause.downcast_ref::<passreg::Error>() {
            Some(e) => passreg::request::describe(e, crate::request::SPELLING),
            None => cause.to_string(),
        };
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}

/// How much the command prints on standard error besides errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ui {
    /// `--quiet`: no warnings, no progress.
    pub quiet: bool,
    /// `--verbose`: also what is being done.
    pub verbose: bool,
}

impl Ui {
    /// Prints `passreg: warning: {message}` unless quiet.
    pub fn warn(&self, message: &str) {
        if !self.quiet {
            let _ = writeln!(std::io::stderr(), "passreg: warning: {message}");
        }
    }

    /// Prints `passreg: {message}` with `--verbose`.
    pub fn info(&self, message: &str) {
        if self.verbose {
            let _ = writeln!(std::io::stderr(), "passreg: {message}");
        }
    }

    /// Whether progress bars may be shown (standard error is a terminal, not quiet).
    pub fn progress(&self) -> bool {
        use std::io::IsTerminal;
        !self.quiet && std::io::stderr().is_terminal()
    }
}

/// Whether `path` means standard input or output.
pub fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The name of an input in messages: the path as given, or `<stdin>`.
pub fn input_name(path: &Path) -> String {
    if is_dash(path) {
        "<stdin>".into()
    } else {
        path.display().to_string()
    }
}

/// The bytes of an input file, or of standard input for `-`.
pub fn read_input(path: &Path) -> anyhow::Result<Vec<u8>> {
    if is_dash(path) {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut buf)
            .map_err(|e| UsageError(format!("<stdin>: cannot read: {e}")))?;
        Ok(buf)
    } else {
        std::fs::read(path).map_err(|source| {
            passreg::Error::Io {
                path: path.to_path_buf(),
                source,
            }
            .into()
        })
    }
}

/// At most one of `paths` (the flag's name, its path) may be `-`.
pub fn at_most_one_dash<'a>(
    what: &str,
    paths: impl IntoIterator<Item = (&'a str, Option<&'a Path>)>,
) -> anyhow::Result<()> {
    let dashes: Vec<&str> = paths
        .into_iter()
        .filter(|(_, p)| p.is_some_and(is_dash))
        .map(|(f, _)| f)
        .collect();
    if dashes.len() > 1 {
        return Err(UsageError(format!(
            "{} are `-`: at most one {what} may be standard {}",
            dashes.join(" and "),
            if what == "input" { "input" } else { "output" }
        ))
        .into());
    }
    Ok(())
}

/// A temporary file beside `path` (same directory, so that the rename is atomic), named
/// `.NAME.XXXXXX.EXT` (the extension kept last: the PNG encoder infers the format from it),
/// with the permissions a plain `File::create` would give (0o666 less the umask, where
/// `tempfile` alone gives 0o600). [`tempfile::NamedTempFile::persist`] moves it onto `path`;
/// dropped before, it is removed.
pub fn temporary_sibling(path: &Path) -> anyhow::Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let stem = path
        .file_stem()
        .ok_or_else(|| UsageError(format!("{}: not a file name", path.display())))?;
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let prefix = format!(".{}.", stem.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(&suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder
        .tempfile_in(&dir)
        .map_err(|e| UsageError(format!("{}: cannot write: {e}", path.display())).into())
}

/// Writes `contents` to `path` atomically: a temporary file in the same directory
/// ([`temporary_sibling`]), then a rename, so that a failed run never leaves a partial
/// file behind.
pub fn write_atomic(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    let mut tmp = temporary_sibling(path)?;
    let result = tmp
        .write_all(contents)
        .and_then(|()| tmp.as_file().sync_all())
        .and_then(|()| tmp.persist(path).map(drop).map_err(|e| e.error));
    result.map_err(|e| UsageError(format!("{}: cannot write: {e}", path.display())).into())
}

/// Writes `bytes` to standard output; a closed pipe is [`BrokenPipe`].
pub fn write_stdout(bytes: &[u8]) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(BrokenPipe.into()),
        Err(e) => Err(anyhow::Error::new(e).context("writing standard output")),
    }
}

/// Writes `bytes` to standard error (the text report when a table goes to standard
/// output); errors are ignored, as for warnings.
pub fn write_stderr(bytes: &[u8]) {
    let _ = std::io::stderr().lock().write_all(bytes);
}

/// Emits a finished report: to `--output FILE` atomically, else (no `--output`, or `-`)
/// to standard output.
pub fn emit(report: &str, output: Option<&Path>) -> anyhow::Result<()> {
    match output {
        Some(p) if !is_dash(p) => write_atomic(p, report.as_bytes()),
        _ => write_stdout(report.as_bytes()),
    }
}
