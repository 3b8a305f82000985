"""Shared fixtures: the release `passreg` binary the results are compared with, and data
files written by it."""

import json
import os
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


#: Tests of in-memory tables: they need the library's columnar reader (passreg::io::Columns).
needs_columns = pytest.mark.skipif(
    not passreg._passreg.COLUMNAR,
    reason="in-memory tables wait for the library's columnar reader (reader branch, not on main yet)",
)
#: Tests of the Dask sweep: they need the split Monte Carlo (passreg::montecarlo::run_range).
needs_sweep = pytest.mark.skipif(
    not hasattr(passreg._passreg, "montecarlo_runs"),
    reason="the sweep waits for the library's run_range/reduce (tidy branch, not on main yet)",
)
