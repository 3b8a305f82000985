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


def flag_spelled(result) -> dict:
    """The report of a result (`passreg.estimate`, `passreg.crlb`) with the options in its
    warnings named as the command line names them, timings left out: the library words the
    warnings for either front end, so this is the command line's JSON for the same data."""
    return without_timings(json.loads(result._native.json("flag")))


def montecarlo_flag_spelled(scenario, runs: int, seed: int, methods, scan_step: int = 0, **options) -> dict:
    """`passreg.montecarlo`'s summary with its warnings worded for the command line (see
    :func:`flag_spelled`), timings left out."""
    if isinstance(methods, str):
        methods = methods.split(",")
    text = passreg._passreg.montecarlo(str(scenario), runs, seed, list(methods), scan_step,
                                       options or None, spelling="flag")
    return without_timings(json.loads(text))


def refused_alike(error, cli_message: str, option) -> None:
    """Python refused what the command line refused (`cli_message`, exit status 2), for the
    same option: `error.option` is its keyword (named in the message), or `None` and the
    message is the command line's to the letter."""
    assert error.option == option, (error.option, str(error))
    if option is None:
        assert str(error) == cli_message
    else:
        assert option in str(error) and cli_message
