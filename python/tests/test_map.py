"""map against the command line's map.json and CSV grids."""

import csv
import json
import warnings

import numpy as np
import pytest

import passreg


def _without_timings_and_files(d):
    d = {k: v for k, v in d.items() if k not in ("timings", "files")}
    return d


def test_map_is_the_cli_map_json_and_csv(cli, data, tmp_path):
    f = data["paper"]
    out = tmp_path / "map"
    cli.run(
        "map", "--sensors", f["sensors"], "--trajectory", f["trajectory"], "--grid", "9",
        "--bias-prior-std-deg", "2", "--output-dir", out,
    )
    expected = json.loads((out / "map.json").read_text())
    r = passreg.map(f["sensors"], f["trajectory"], grid=9, bias_prior_std_deg=2)
    assert _without_timings_and_files(r.to_dict()) == _without_timings_and_files(expected)
    assert r.best_placement == expected["best_placement"]
    assert r.x.shape == (9,) and r.y.shape == (9,)
    with open(out / "placement.csv") as fh:
        rows = list(csv.DictReader(fh))
    worst = np.array([float(row["worst_bias_crlb_std_deg"]) for row in rows]).reshape(9, 9)
    assert np.array_equal(r.layers["worst_bias_crlb_std_deg"], worst)
    assert np.array_equal(r.x, np.array([float(row["x"]) for row in rows[:9]]))
    assert set(r.layers) == {
        "widest_crossing_deg", "primary_crossing_deg", "blind_spot", "semi_major_known",
        "semi_major_with_prior", "gain_per_deg2", "worst_bias_crlb_std_deg",
    }
    assert "MapResult(9 × 9 points" in repr(r)


def test_map_without_trajectory_and_its_errors(data):
    f = data["paper"]
    r = passreg.map(f["sensors"], grid=5, primary="A,C", area=[-300, 500, -600, 200])
    assert r.layers["semi_major_known"].shape == (5, 5)
    assert "worst_bias_crlb_std_deg" not in r.layers and r.best_placement is None
    assert r.to_dict()["settings"]["primary"] == ["A", "C"]
    with pytest.raises(passreg.InputError, match="area") as e:
        passreg.map(f["sensors"], area=[0, 1, 2])
    assert e.value.option == "area"
    with pytest.raises(passreg.InputError, match="grid"):
        passreg.map(f["sensors"], grid=1)
    with pytest.raises(passreg.InputError, match="primary"):
        passreg.map(f["sensors"], primary=["A", "Z"])
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        passreg.map(f["sensors"], grid=3, sigma_deg=1.0)
    assert any("sigma_deg applies with trajectory" in str(x.message) for x in w)
