"""passreg.estimate against `passreg estimate --format json`, key for key."""

import json

import numpy as np
import pytest

import passreg
from conftest import without_timings

METHODS = ["ml", "mlr", "mmlr"]


def cli_estimate(cli, files, method, *flags):
    return cli.json(
        "estimate", "--sensors", files["sensors"], "--measurements", files["measurements"],
        "--method", method, *flags,
    )


@pytest.mark.parametrize("scenario", ["paper", "four_sensors", "baseline_linger"])
@pytest.mark.parametrize("method", METHODS)
def test_to_dict_is_the_cli_json_for_paths(cli, data, scenario, method):
    files = data[scenario]
    r = passreg.estimate(files["sensors"], str(files["measurements"]), method=method)
    expected = cli_estimate(cli, files, method)
    got = r.to_dict()
    assert set(got) == set(expected)
    assert set(got["timings"]) == set(expected["timings"]) == {"read_s", "solve_s"}
    assert without_timings(got) == without_timings(expected)


@pytest.mark.parametrize(
    "options, flags",
    [
        ({"epsilon_deg": 0.0107}, ["--epsilon-deg", "0.0107"]),
        ({"max_iterations": 3}, ["--max-iterations", "3"]),
        ({"min_crossing_deg": 25.0}, ["--min-crossing-deg", "25"]),
        ({"primary": ["B", "C"]}, ["--primary", "B,C"]),
        ({"primary": "A,C", "epsilon_deg": 1e-4}, ["--primary", "A,C", "--epsilon-deg", "1e-4"]),
        ({"epsilon_deg": None, "primary": None}, []),
    ],
)
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")
def test_every_cli_option_is_a_keyword(cli, data, method, options, flags):
    """The same report as the command line, or the same refusal (the MLRs refuse some of
    these settings on the blind-spot case: `biases not observable: …`)."""
    files = data["baseline_linger"]
    p = cli.run("estimate", "--sensors", files["sensors"], "--measurements", files["measurements"],
                "--method", method, *flags, "--format", "json", check=False)
    if p.returncode == 2:
        with pytest.raises(passreg.InputError) as e:
            passreg.estimate(files["sensors"], files["measurements"], method, **options)
        assert "passreg: error: " + str(e.value) == p.stderr.strip().splitlines()[-1]
        return
    assert p.returncode == 0, p.stderr
    r = passreg.estimate(files["sensors"], files["measurements"], method, **options)
    assert without_timings(r.to_dict()) == without_timings(json.loads(p.stdout))


def test_the_keywords_are_the_cli_options():
    assert passreg.ESTIMATOR_OPTIONS == ("epsilon_deg", "max_iterations", "min_crossing_deg", "primary")


def test_accessors_agree_with_the_report(data):
    files = data["four_sensors"]
    r = passreg.estimate(files["sensors"], files["measurements"], "mmlr")
    d = r.to_dict()
    ids = [s["id"] for s in d["sensors"]]
    assert list(r.bias_deg) == ids == ["A", "B", "C", "D"]
    assert r.bias_deg == {s["id"]: s["bias_deg"] for s in d["sensors"]}
    assert r.std_deg == {s["id"]: s["std_deg"] for s in d["sensors"]}
    cov = r.covariance_deg2
    assert isinstance(cov, np.ndarray) and cov.shape == (4, 4) and cov.dtype == np.float64
    assert np.array_equal(cov, np.array(d["covariance_deg2"]))
    assert np.allclose(np.sqrt(np.diag(cov)), [s["std_deg"] for s in d["sensors"]], rtol=1e-12)
    assert r.method == "mmlr" and r.converged is True and r.iterations == d["iterations"]
    assert r.warnings == []
    assert isinstance(d["substituted_scans"], list) and isinstance(d["skipped_scans"], list)
    if d["substituted_scans"]:
        assert set(d["substituted_scans"][0]) == {"target", "scan"}
    assert "mmlr" in repr(r)
    assert r.to_dict() is not r.to_dict()  # a fresh copy each time


def test_to_frame_has_one_row_per_sensor(data):
    pd = pytest.importorskip("pandas")
    files = data["paper"]
    r = passreg.estimate(files["sensors"], files["measurements"])
    f = r.to_frame()
    assert isinstance(f, pd.DataFrame)
    assert list(f.index) == ["A", "B", "C"] and f.index.name == "id"
    assert list(f.columns) == ["bias_deg", "std_deg", "true_bias_deg", "error_deg"]
    assert f.loc["B", "bias_deg"] == r.bias_deg["B"]
    assert f.loc["C", "true_bias_deg"] == -7.0


def test_not_converged_warns_and_matches_the_cli(cli, data):
    files = data["paper"]
    with pytest.warns(passreg.PassregWarning, match="did not converge after 2 iterations"):
        r = passreg.estimate(files["sensors"], files["measurements"], "mlr", max_iterations=2)
    assert r.converged is False and len(r.warnings) == 1
    expected = cli_estimate(cli, files, "mlr", "--max-iterations", "2")
    assert expected["converged"] is False
    assert without_timings(r.to_dict()) == without_timings(expected)


def test_timings_are_measured(data):
    files = data["paper"]
    t = passreg.estimate(files["sensors"], files["measurements"]).to_dict()["timings"]
    assert 0 < t["solve_s"] < 5 and 0 < t["read_s"] < 5


def test_path_like_and_str_paths_agree(data):
    files = data["paper"]
    a = passreg.estimate(files["sensors"], files["measurements"]).to_dict()
    b = passreg.estimate(str(files["sensors"]), str(files["measurements"])).to_dict()
    assert without_timings(a) == without_timings(b)
