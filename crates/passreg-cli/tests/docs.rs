//! The command-line examples of the docs, run as they are written.
//!
//! Every ```` ```console ```` block of `README.md`, `docs/guide.md` and `docs/bad-input.md`
//! is a trycmd case: each `$ passreg …` line runs the binary built by this package, and the
//! lines after it are its standard output and standard error as the docs show them (`[..]`
//! stands for the parts that vary from run to run: timings and the number of threads). The
//! docs are reached through the symbolic links in `tests/cmd/` (`readme.md` → `README.md`,
//! …); the `NAME.out/` beside a link makes trycmd run that file's commands in one fresh
//! sandbox directory, so the example data are made by the `passreg simulate` commands of
//! the example itself; a `NAME.in/` holds the input files a page ships (the bad files of
//! `docs/bad-input.md`, the DF systems' files of the README's "From your DF system"). A block that must not run is marked `console,ignore`; blocks in
//! other languages (`sh`, `text`, …) are not run.
//!
//! After a deliberate change of the output: `TRYCMD=overwrite cargo test -p passreg-cli
//! --test docs` rewrites the docs' blocks in place.

use std::path::PathBuf;

/// The programs besides `passreg` that the examples run, found on `PATH` (a case with a
/// program not found is skipped by trycmd, so a machine without them still tests the rest).
const TOOLS: [&str; 3] = ["grep", "head", "sed"];

fn on_path(tool: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(tool))
        .find(|candidate| candidate.is_file())
}

#[test]
fn docs_examples() {
    let cases = trycmd::TestCases::new();
    cases.register_bin("passreg", trycmd::cargo::cargo_bin!("passreg"));
    for tool in TOOLS {
        if let Some(path) = on_path(tool) {
            cases.register_bin(tool, path);
        }
    }
    cases.case("tests/cmd/*.md");
}
