"""The conventions of the measurements (issue 18, deliver 3): the keywords ``angle_unit``,
``bearing_convention``, ``north``, ``date`` read as the command line's flags do, and the
warnings for data that look like another convention."""

import csv
import math

import pytest

import passreg
from conftest import flag_spelled, without_timings


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _columns(rows, azimuth):
    return {
        "scan": [int(r["scan"]) for r in rows],
        "sensor": [r["sensor"] for r in rows],
        "azimuth_deg": [azimuth(float(r["azimuth_deg"])) for r in rows],
    }


def _write(path, columns):
    names = list(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*(columns[n] for n in names)):
            w.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return path


@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")
def test_radians_and_ccw_east_give_the_canonical_estimate_and_the_cli_json(cli, data, tmp_path):
    files = data["paper"]
    rows = _rows(files["measurements"])
    canonical = passreg.estimate(files["sensors"], files["measurements"])
    cases = [
        ({"angle_unit": "rad"}, ["--angle-unit", "rad"], math.radians),
        ({"bearing_convention": "ccw-east"}, ["--bearing-convention", "ccw-east"],
         lambda a: 90.0 - a),
        ({"angle_unit": "rad", "bearing_convention": "ccw-east"},
         ["--angle-unit", "rad", "--bearing-convention", "ccw-east"],
         lambda a: math.pi / 2 - math.radians(a)),
    ]
    for keywords, flags, convert in cases:
        columns = _columns(rows, convert)
        r = passreg.estimate(files["sensors"], columns, **keywords)
        for got, want in zip(r.to_dict()["sensors"], canonical.to_dict()["sensors"]):
            assert abs(got["bias_deg"] - want["bias_deg"]) < 1e-9, keywords
        assert r.warnings == canonical.warnings
        path = _write(tmp_path / "m.csv", columns)
        expected = cli.json("estimate", "--sensors", files["sensors"], "--measurements", path,
                            *flags)
        assert flag_spelled(r) == without_timings(expected)


def test_radians_read_as_degrees_are_warned_about(data):
    files = data["paper"]
    columns = _columns(_rows(files["measurements"]), math.radians)
    with pytest.warns(passreg.PassregWarning) as caught:
        r = passreg.estimate(files["sensors"], columns)
    assert any("these look like radians: see angle_unit" in str(w.message) for w in caught)
    assert "looks_like_radians" in r.warning_codes
    assert "chi2_low" in r.warning_codes


def test_ccw_east_read_as_cw_north_is_warned_about(data):
    # Read clockwise, the paper's bearings of seed 7 turned counter-clockwise fit only at the
    # sensors (math.md §17): the estimate is refused, and the refusal says why.
    files = data["paper"]
    columns = _columns(_rows(files["measurements"]), lambda a: 90.0 - a)
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], columns)
    assert "own sensor" in str(e.value) and "see --bearing-convention" in str(e.value)
    assert "Python bearing_convention" in str(e.value)
    # Read as what they are, they register.
    r = passreg.estimate(files["sensors"], columns, bearing_convention="ccw-east")
    assert r.converged and "other_bearing_convention" not in r.warning_codes


def test_magnetic_north_and_bad_values_raise_input_error(data):
    files = data["paper"]
    # A planar sensor file has no magnetic north.
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], files["measurements"], north="magnetic",
                         date="2026-01-01")
    assert e.value.option == "north"
    assert "lat, lon" in str(e.value)
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], files["measurements"], angle_unit="grad")
    assert e.value.option == "angle_unit"
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], files["measurements"], bearing_convention="cw-east")
    assert e.value.option == "bearing_convention"


@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")
def test_magnetic_north_on_lat_lon_sensors_reports_the_declination(cli, tmp_path):
    # Three stations in the Netherlands, a target moving among them; azimuths written
    # against magnetic north need the declination (about +2.5° there in 2026) added.
    sensors = {"id": ["A", "B", "C"], "lat": [52.0, 52.3, 51.8], "lon": [4.5, 5.2, 5.6],
               "sigma_deg": [0.5, 0.5, 0.5]}
    spath = _write(tmp_path / "s.csv", sensors)
    # Roughly planar azimuths (the mismatch goes into the biases and the residuals).
    rows = {"scan": [], "sensor": [], "azimuth_deg": []}
    for k in range(1, 41):
        lat, lon = 51.9 + 0.01 * k, 4.8 + 0.015 * k
        for i, s in enumerate(sensors["id"]):
            dy = (lat - sensors["lat"][i]) * 111.2
            dx = (lon - sensors["lon"][i]) * 111.2 * math.cos(math.radians(52.0))
            rows["scan"].append(k)
            rows["sensor"].append(s)
            rows["azimuth_deg"].append(math.degrees(math.atan2(dx, dy)) + [1.0, -2.0, 0.5][i]
                                       + 0.3 * math.sin(7.0 * k + i))
    mpath = _write(tmp_path / "m.csv", rows)
    r = passreg.estimate(spath, mpath, north="magnetic", date="2026-06-01")
    d = r.to_dict()
    for s in d["sensors"]:
        assert 1.0 < s["declination_deg"] < 4.0
    expected = cli.json("estimate", "--sensors", spath, "--measurements", mpath,
                        "--north", "magnetic", "--date", "2026-06-01")
    assert flag_spelled(r) == without_timings(expected)
    # Outside the model's years: an error naming the keyword.
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(spath, mpath, north="magnetic", date="2031-01-01")
    assert e.value.option == "date"



def test_relative_bearings_with_headings_give_the_absolute_estimate(cli, data, tmp_path):
    """Issue 18, deliver 2: ``relative_bearing_deg`` with ``heading_deg`` columns (absolute =
    heading + relative; math.md §14.4), in degrees or with ``angle_unit="rad"``, give the
    absolute file's estimate, and ``to_dict()`` equals the CLI's JSON of the same file."""
    files = data["paper"]
    rows = _rows(files["measurements"])
    canonical = passreg.estimate(files["sensors"], files["measurements"])
    headings = [(37.0 * k) % 360.0 - 90.0 for k in range(len(rows))]
    for keywords, flags, unit in [({}, [], lambda a: a),
                                  ({"angle_unit": "rad"}, ["--angle-unit", "rad"], math.radians)]:
        columns = {
            "scan": [int(r["scan"]) for r in rows],
            "sensor": [r["sensor"] for r in rows],
            "relative_bearing_deg": [unit(float(r["azimuth_deg"]) - h)
                                     for r, h in zip(rows, headings)],
            "heading_deg": [unit(h) for h in headings],
        }
        r = passreg.estimate(files["sensors"], columns, **keywords)
        for got, want in zip(r.to_dict()["sensors"], canonical.to_dict()["sensors"]):
            assert abs(got["bias_deg"] - want["bias_deg"]) < 1e-9, keywords
        assert r.warnings == canonical.warnings
        path = _write(tmp_path / "rel.csv", columns)
        expected = cli.json("estimate", "--sensors", files["sensors"], "--measurements", path,
                            *flags)
        assert flag_spelled(r) == without_timings(expected)
