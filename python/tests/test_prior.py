"""The bias prior (math.md §15): the keyword ``bias_prior_std_deg`` of ``passreg.estimate``
and ``passreg.crlb`` gives the command line's report, the sensor columns are read from
tables too, and bad values raise ``passreg.InputError`` with the command line's message."""

import json

import pytest

import passreg
from conftest import flag_spelled, without_timings


def test_estimate_keyword_is_the_flag(cli, data):
    files = data["paper"]
    p = cli.run("estimate", "--sensors", files["sensors"], "--measurements",
                files["measurements"], "--bias-prior-std-deg", "2", "--format", "json")
    r = passreg.estimate(files["sensors"], files["measurements"], bias_prior_std_deg=2.0)
    assert flag_spelled(r) == without_timings(json.loads(p.stdout))
    d = r.to_dict()
    assert d["settings"]["bias_prior_std_deg"] == 2.0
    plain = passreg.estimate(files["sensors"], files["measurements"])
    for s in ("A", "B", "C"):
        assert r.std_deg[s] < plain.std_deg[s]


def test_mlr_ignores_the_keyword_with_a_warning(data):
    files = data["paper"]
    with pytest.warns(passreg.PassregWarning, match="bias_prior_std_deg does not apply"):
        r = passreg.estimate(files["sensors"], files["measurements"], "mlr",
                             bias_prior_std_deg=2.0)
    assert "bias_prior" not in r.to_dict()["settings"]


def test_crlb_keyword_is_the_bayesian_bound(cli, data):
    files = data["paper"]
    p = cli.json("crlb", "--sensors", files["sensors"], "--trajectory", files["trajectory"],
                 "--bias-prior-std-deg", "0.1")
    r = passreg.crlb(files["sensors"], files["trajectory"], bias_prior_std_deg=0.1)
    plain = passreg.crlb(files["sensors"], files["trajectory"])
    for i, s in enumerate(("A", "B", "C")):
        assert r.crlb_std_deg[s] == pytest.approx(p["sensors"][i]["crlb_std_deg"], rel=1e-12)
        assert r.crlb_std_deg[s] < plain.crlb_std_deg[s]


def test_prior_columns_of_a_table_and_their_errors(cli, tmp_path, data):
    files = data["paper"]
    sensors = {
        "id": ["A", "B", "C"], "x": [300.0, 80.0, 0.0], "y": [-200.0, 75.0, -200.0],
        "sigma_deg": [0.5, 1.0, 1.0], "bias_prior_std_deg": [0.001, None, None],
        "bias_prior_mean_deg": [-4.0, None, None],
    }
    r = passreg.estimate(sensors, files["measurements"])
    assert r.bias_deg["A"] == pytest.approx(-4.0, abs=2e-3)
    assert r.to_dict()["settings"]["bias_prior"] == [
        {"sensor": "A", "mean_deg": -4.0, "std_deg": 0.001}]
    bad = tmp_path / "sensors.csv"
    bad.write_text("id,x,y,sigma_deg,bias_prior_std_deg\nA,300,-200,0.5,1\n"
                   "B,80,75,1,-2\nC,0,-200,1,1\n")
    expected = cli.error("estimate", "--sensors", bad, "--measurements", files["measurements"])
    assert "bias_prior_std_deg -2 must be greater than 0" in expected
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(bad, files["measurements"])
    assert str(e.value) == expected
    with pytest.raises(passreg.InputError):
        passreg.estimate(files["sensors"], files["measurements"], bias_prior_std_deg=0.0)
