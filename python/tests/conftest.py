"""Shared fixtures: the release `passreg` binary the results are compared with, and data
files written by it."""

import copy
import json
import os
import re
import subprocess
from pathlib import Path

import pytest

import passreg

ROOT = Path(__file__).resolve().parents[2]


def _binary() -> Path:
    b = Path(os.environ.get("PASSREG_BIN", ROOT / "target" / "release" / "passreg"))
    if not b.exists():
        pytest.exit(f"{b} not found: run `cargo build --release` (scripts/test-python does)", 2)
    return b


class Cli:
    """Runs the `passreg` command line."""

    def __init__(self, binary: Path) -> None:
        self.binary = binary

    def run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run(
            [str(self.binary), *map(str, args)], capture_output=True, text=True, check=False
        )
        if check and p.returncode != 0:
            raise AssertionError(f"passreg {' '.join(map(str, args))}: {p.returncode}\n{p.stderr}")
        return p

    def json(self, *args: str) -> dict:
        return json.loads(self.run(*args, "--format", "json").stdout)

    def error(self, *args: str) -> str:
        """The one-line error message of a failing command (after `passreg: error: `)."""
        p = self.run(*args, check=False)
        assert p.returncode == 2, (p.returncode, p.stderr)
        line = p.stderr.strip().splitlines()[-1]
        prefix = "passreg: error: "
        assert line.startswith(prefix), line
        return line[len(prefix):]


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(_binary())


@pytest.fixture(scope="session")
def data(cli: Cli, tmp_path_factory) -> dict:
    """`passreg simulate` output of the paper scenario (seed 7) and of `four_sensors`
    (seed 3: two named targets, a sensor that misses scans)."""
    out = {}
    for name, seed in [("paper", 7), ("four_sensors", 3), ("baseline_linger", 5)]:
        d = tmp_path_factory.mktemp(name)
        cli.run("simulate", "--scenario", name, "--seed", seed, "--output-dir", d)
        out[name] = {
            "dir": d,
            "sensors": d / "sensors.csv",
            "measurements": d / "measurements.csv",
            "trajectory": d / "trajectory.csv",
            "seed": seed,
        }
    return out


def without_timings(d: dict) -> dict:
    d = dict(d)
    d.pop("timings", None)
    return d


# The command line's flags that Python takes as keywords of the same name (`--epsilon-deg`
# is `epsilon_deg`): the options of estimate, montecarlo and sweep, and `--methods`.
# `--method ml` is `method "ml"`. Any other flag is left as it is, so that a message
# naming it differs from Python's.
_KEYWORD_FLAGS = sorted(
    {*passreg.ESTIMATOR_OPTIONS, *passreg.ESTIMATOR_SETTINGS, "methods", "time_format"}, key=len, reverse=True
)
_FLAG = re.compile(
    r"--method ([a-z]+)\b|--(" + "|".join(k.replace("_", "-") for k in _KEYWORD_FLAGS) + r")(?![\w-])"
)


def python_names(message: str) -> str:
    """A message of the command line (a warning, an error) with its flags named as the
    Python package names them: `--epsilon-deg does not apply to --method ml (exact ML);
    ignored` is `epsilon_deg does not apply to method "ml" (exact ML); ignored`."""
    return _FLAG.sub(
        lambda m: f'method "{m.group(1)}"' if m.group(1) else m.group(2).replace("-", "_"), message
    )


def as_python(report: dict) -> dict:
    """A JSON report of the command line as the Python package gives it: timings left out
    (measured in each process) and the flags in its warnings (`diagnostics.warnings` of
    estimate, `warnings` of montecarlo) named as keywords (:func:`python_names`). Nothing
    else changes, so that a comparison with it is key for key."""
    r = copy.deepcopy(without_timings(report))
    if isinstance(r.get("warnings"), list):
        r["warnings"] = [python_names(w) for w in r["warnings"]]
    diagnostics = r.get("diagnostics")
    if isinstance(diagnostics, dict) and isinstance(diagnostics.get("warnings"), list):
        diagnostics["warnings"] = [python_names(w) for w in diagnostics["warnings"]]
    return r
