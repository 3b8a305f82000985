"""passreg.montecarlo against `passreg montecarlo --format json`."""

import warnings

import pytest

import passreg
from conftest import montecarlo_flag_spelled, without_timings


@pytest.mark.parametrize(
    "scenario, kwargs, flags",
    [
        ("paper", {}, []),
        ("four_sensors", {"methods": ["mmlr", "ml"], "epsilon_deg": 0.01}, ["--methods", "mmlr,ml", "--epsilon-deg", "0.01"]),
        ("paper", {"methods": "ml,mlr", "scan_step": 25, "min_crossing_deg": 12.5},
         ["--methods", "ml,mlr", "--scan-step", "25", "--min-crossing-deg", "12.5"]),
        ("paper", {"methods": ["ml"], "epsilon_deg": 0.01, "min_crossing_deg": 12.5},
         ["--methods", "ml", "--epsilon-deg", "0.01", "--min-crossing-deg", "12.5"]),
        ("four_sensors", {"methods": ["ml", "mmlr"], "robust": True}, ["--methods", "ml,mmlr", "--robust"]),
    ],
)
def test_montecarlo_is_the_cli_summary(cli, scenario, kwargs, flags):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = passreg.montecarlo(scenario, runs=12, seed=5, **kwargs)
    # The summary's warnings, what the command line prints on standard error, are issued.
    ours = [w.message for w in caught if w.category is passreg.PassregWarning]
    assert [str(w) for w in ours] == got["warnings"]
    assert [w.code for w in ours] == got["warning_codes"]
    expected = cli.json("montecarlo", "--scenario", scenario, "--runs", "12", "--seed", "5", *flags)
    assert set(got) == set(expected)
    k = dict(kwargs)
    flagged = montecarlo_flag_spelled(scenario, 12, 5, k.pop("methods", ["ml", "mlr", "mmlr"]),
                                      k.pop("scan_step", 0), **k)
    assert flagged == without_timings(expected)
    # Python's summary is the same but for the keywords named in its warnings.
    assert len(got["warnings"]) == len(expected["warnings"])
    assert {k: v for k, v in without_timings(got).items() if k != "warnings"} == {
        k: v for k, v in flagged.items() if k != "warnings"}
    assert got["runs"] == 12 and got["seed"] == 5


def test_montecarlo_of_a_scenario_file(cli):
    from conftest import ROOT

    path = ROOT / "scenarios" / "baseline_linger.toml"
    got = passreg.montecarlo(path, runs=6, seed=2, methods=["mmlr"])
    expected = cli.json("montecarlo", "--scenario", path, "--runs", "6", "--seed", "2", "--methods", "mmlr")
    assert without_timings(got) == without_timings(expected)  # no warning to word


def test_robust_changes_the_experiment():
    """robust=True reaches the estimators (the same as `--robust` is checked above): on
    four_sensors with seed 5 the robust estimation leaves a few units out."""
    plain = passreg.montecarlo("four_sensors", runs=12, seed=5, methods=["ml", "mmlr"])
    robust = passreg.montecarlo("four_sensors", runs=12, seed=5, methods=["ml", "mmlr"], robust=True)
    for m in ("ml", "mmlr"):
        assert robust["methods"][m] != plain["methods"][m], m


def test_ignored_keywords_are_named_in_the_warnings():
    with pytest.warns(passreg.PassregWarning) as caught:
        got = passreg.montecarlo("paper", runs=2, seed=1, methods=["ml"], min_crossing_deg=12.5,
                                 primary="A,B", epsilon_deg=0.01)
    assert [str(w.message) for w in caught if w.category is passreg.PassregWarning] == got["warnings"]
    assert got["warnings"][:3] == [
        "epsilon_deg applies to mlr and mmlr only, which methods leaves out; ignored",
        "primary applies to mlr and mmlr only, which methods leaves out; ignored",
        "min_crossing_deg applies to mmlr only, which methods leaves out; ignored",
    ]
