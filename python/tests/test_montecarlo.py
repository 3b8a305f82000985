"""passreg.montecarlo against `passreg montecarlo --format json`."""

import pytest

import passreg
from conftest import without_timings


@pytest.mark.parametrize(
    "scenario, kwargs, flags",
    [
        ("paper", {}, []),
        ("four_sensors", {"methods": ["mmlr", "ml"], "epsilon_deg": 0.01}, ["--methods", "mmlr,ml", "--epsilon-deg", "0.01"]),
        ("paper", {"methods": "ml,mlr", "scan_step": 25, "min_crossing_deg": 12.5},
         ["--methods", "ml,mlr", "--scan-step", "25", "--min-crossing-deg", "12.5"]),
    ],
)
def test_montecarlo_is_the_cli_summary(cli, scenario, kwargs, flags):
    got = passreg.montecarlo(scenario, runs=12, seed=5, **kwargs)
    expected = cli.json("montecarlo", "--scenario", scenario, "--runs", "12", "--seed", "5", *flags)
    assert set(got) == set(expected)
    assert without_timings(got) == without_timings(expected)
    assert got["runs"] == 12 and got["seed"] == 5


def test_montecarlo_of_a_scenario_file(cli):
    from conftest import ROOT

    path = ROOT / "scenarios" / "baseline_linger.toml"
    got = passreg.montecarlo(path, runs=6, seed=2, methods=["mmlr"])
    expected = cli.json("montecarlo", "--scenario", path, "--runs", "6", "--seed", "2", "--methods", "mmlr")
    assert without_timings(got) == without_timings(expected)
