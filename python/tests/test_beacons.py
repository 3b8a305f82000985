"""Beacons (issue 18, deliver 4; math.md §18): the ``beacons`` keyword of
``passreg.estimate`` reads the command line's beacon files and tables, registers a single
station from a transmitter at a known place, and ``to_dict()`` equals the CLI's JSON."""

from pathlib import Path

import pytest

import passreg
from conftest import flag_spelled, without_timings

GUIDE = Path(__file__).resolve().parents[2] / "crates/passreg-cli/tests/cmd/guide.in/beacon"


def test_a_beacon_registers_a_station_as_the_command_line_does(cli):
    station, bearings, tx = GUIDE / "station.csv", GUIDE / "bearings.csv", GUIDE / "tx.csv"
    r = passreg.estimate(station, bearings, beacons=tx)
    expected = cli.json("estimate", "--sensors", station, "--measurements", bearings,
                        "--beacons", tx)
    assert flag_spelled(r) == without_timings(expected)
    d = r.to_dict()
    assert d["beacons"][0]["id"] == "TX" and d["beacons"][0]["rows"] == 12
    assert r.warnings == []
    # The same beacon as columns.
    c = passreg.estimate(station, bearings,
                         beacons={"id": ["TX"], "lat": [52.1], "lon": [5.15], "std_m": [30.0]})
    assert c.to_dict()["sensors"] == d["sensors"]
    # The registered table lists the beacon's bearings, noted.
    reg = r.registered()
    assert list(reg["note"]) == ["beacon"] * 12


def test_bad_beacons_raise_input_error():
    station, bearings = GUIDE / "station.csv", GUIDE / "bearings.csv"
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(station, bearings, beacons={"id": ["TX"], "x": [1.0], "y": [2.0]})
    assert "beacons" in str(e.value) and "lat, lon" in str(e.value)
