"""In-memory tables (DataFrames, dicts of lists or NumPy arrays) give the results of the
same data in files, and bad values raise InputError naming the row."""

import numpy as np
import pytest

import passreg
from conftest import without_timings


def files_json(cli, f, method, *flags):
    return without_timings(cli.json("estimate", "--sensors", f["sensors"], "--measurements",
                                    f["measurements"], "--method", method, *flags))


def as_lists(table):
    if hasattr(table, "columns"):
        return {c: table[c].tolist() for c in table.columns}
    return {c: list(v) for c, v in table.items()}


@pytest.mark.parametrize("scenario", ["paper", "four_sensors"])
@pytest.mark.parametrize("method", ["ml", "mlr", "mmlr"])
def test_simulated_tables_estimate_as_the_cli_files(cli, data, scenario, method):
    f = data[scenario]
    sim = passreg.simulate(scenario, seed=f["seed"])
    got = passreg.estimate(sim.sensors, sim.measurements, method)
    assert without_timings(got.to_dict()) == files_json(cli, f, method)
    nd = passreg.simulate(scenario, seed=f["seed"], frame=False)
    got = passreg.estimate(nd.sensors, nd.measurements, method)
    assert without_timings(got.to_dict()) == files_json(cli, f, method)


@pytest.mark.parametrize(
    "form",
    ["lists", "tuples", "object arrays", "unicode arrays", "bytes arrays", "float32 scan", "pandas csv",
     "int32 scan", "reordered columns", "extra column", "strided arrays"],
)
def test_every_form_of_table_gives_the_same_estimate(cli, data, form):
    f = data["four_sensors"]
    expected = files_json(cli, f, "mmlr")
    s = as_lists(passreg.read_sensors(f["sensors"], frame=False))
    m = as_lists(passreg.read_measurements(f["measurements"], f["sensors"], frame=False))
    if form == "tuples":
        s, m = ({k: tuple(v) for k, v in t.items()} for t in (s, m))
    elif form == "object arrays":
        s, m = ({k: np.array(v, dtype=object) for k, v in t.items()} for t in (s, m))
    elif form == "unicode arrays":
        s = dict(s, id=np.array(s["id"]))
        m = dict(m, sensor=np.array(m["sensor"]), target=np.array(m["target"]))
        assert m["sensor"].dtype.kind == "U"
    elif form == "bytes arrays":
        m = dict(m, sensor=np.array(m["sensor"], dtype="S"))
    elif form == "float32 scan":
        m = dict(m, scan=np.array(m["scan"], dtype=np.float32))
    elif form == "int32 scan":
        m = dict(m, scan=np.array(m["scan"], dtype=np.int32))
    elif form == "pandas csv":
        pd = pytest.importorskip("pandas")
        exact = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
        s, m = pd.read_csv(f["sensors"], **exact), pd.read_csv(f["measurements"], **exact)
    elif form == "reordered columns":
        s, m = dict(reversed(list(s.items()))), dict(reversed(list(m.items())))
    elif form == "strided arrays":
        m = {k: np.repeat(np.array(v, dtype=object if k in ("sensor", "target") else None), 2)[::2] for k, v in m.items()}
        assert not m["azimuth_deg"].flags.c_contiguous and m["scan"].dtype == np.int64
    elif form == "extra column":
        m = dict(m, note=["x"] * len(m["scan"]))
    got = passreg.estimate(s, m, "mmlr")
    assert without_timings(got.to_dict()) == expected


def test_crlb_and_read_from_tables(cli, data):
    f = data["four_sensors"]
    sim = passreg.simulate("four_sensors", seed=f["seed"])
    expected = cli.json("crlb", "--sensors", f["sensors"], "--trajectory", f["trajectory"],
                        "--measurements", f["measurements"])
    assert passreg.crlb(sim.sensors, sim.trajectory, sim.measurements).to_dict() == expected
    back = passreg.read_measurements(sim.measurements, sim.sensors, frame=False)
    from_file = passreg.read_measurements(f["measurements"], f["sensors"], frame=False)
    assert as_lists(back) == as_lists(from_file)
    assert as_lists(passreg.read_trajectory(sim.trajectory, frame=False)) == as_lists(
        passreg.read_trajectory(f["trajectory"], frame=False))


def test_numeric_sensor_ids(cli, tmp_path):
    s = {"id": [1, 2, 3], "x": [300.0, 80.0, 0.0], "y": [-200.0, 75.0, -200.0], "sigma_deg": [0.5, 1, 1]}
    sim = passreg.simulate("paper", 7, frame=False)
    ids = {"A": 1, "B": 2, "C": 3}
    m = dict(sim.measurements, sensor=[ids[v] for v in sim.measurements["sensor"]])
    r = passreg.estimate(s, m)
    assert list(r.bias_deg) == ["1", "2", "3"]
    named = passreg.estimate(dict(s, id=["A", "B", "C"]), sim.measurements)
    assert list(r.bias_deg.values()) == list(named.bias_deg.values())


PAPER = {"id": ["A", "B", "C"], "x": [300.0, 80.0, 0.0], "y": [-200.0, 75.0, -200.0], "sigma_deg": [0.5, 1.0, 1.0]}


def meas(**cols):
    base = {"scan": [1, 1, 1, 2, 2, 2], "sensor": ["A", "B", "C"] * 2,
            "azimuth_deg": [-39.7, 135.9, 40.3, -37.1, 134.0, 41.0]}
    base.update(cols)
    return base


@pytest.mark.parametrize(
    "sensors, measurements, message",
    [
        (PAPER, meas(azimuth_deg=[1.0, 2.0, float("nan"), 4, 5, 6]), 'measurements row 3: azimuth_deg "NaN" is not a finite number'),
        (PAPER, meas(azimuth_deg=np.array([1.0, 2.0, 3.0, np.inf, 5, 6])), "measurements row 4: azimuth_deg"),
        (PAPER, meas(scan=[1, 1, 2.5, 2, 2, 2]), 'measurements row 3: scan "2.5" is not an integer'),
        (PAPER, meas(sensor=["A", "B", "Z", "A", "B", "C"]), 'measurements row 3: sensor "Z" is not the id of a sensor'),
        (PAPER, meas(sensor=["A", "B", "C", "A", "A", "C"]), "measurements row 5: sensor \"A\" at scan 2 repeats row 4"),
        (PAPER, meas(azimuth_deg=[1, 2, None, 4, 5, 6]), "measurements row 3: azimuth_deg"),
        (PAPER, meas(azimuth_deg=["1", "2", "abc", "4", "5", "6"]), 'measurements row 3: azimuth_deg "abc" is not a number'),
        (PAPER, meas(azimuth_deg=[True, 2, 3, 4, 5, 6]), "measurements row 1: azimuth_deg"),
        (PAPER, {"scan": [1], "sensor": ["A"]}, "azimuth_deg"),
        (PAPER, meas(scan=[1, 2]), "measurements"),
        (dict(PAPER, sigma_deg=[0.5, 0.0, 1.0]), meas(), "sensors row 2: sigma_deg"),
        (dict(PAPER, id=["A", "A", "C"]), meas(), "sensors row 2: id"),
        (dict(PAPER, x=[1e15, 0, 0]), meas(), "sensors row 1: x"),
        ({k: [] for k in PAPER}, meas(), "sensors"),
        (PAPER, meas(scan=[2**70, 1, 1, 2, 2, 2]), "measurements row 1: scan"),
        (PAPER, meas(scan=np.array([2**64 - 1, 1, 1, 2, 2, 2], dtype=np.uint64)), "measurements row 1: scan"),
    ],
)
def test_bad_values_name_the_row(sensors, measurements, message):
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(sensors, measurements)
    assert message in str(e.value)


def test_pandas_missing_values_are_empty_cells():
    pd = pytest.importorskip("pandas")
    s = pd.DataFrame(dict(PAPER, bias_deg=pd.array([-4.0, None, -7.0], dtype="Float64")))
    back = passreg.read_sensors(s, frame=False)
    assert np.isnan(back["bias_deg"][1]) and back["bias_deg"][0] == -4.0
    m = pd.DataFrame(meas())
    m["scan"] = m["scan"].astype("Int64")
    m.loc[4, "scan"] = pd.NA
    with pytest.raises(passreg.InputError, match="measurements row 5: scan"):
        passreg.estimate(s, m)


def test_columns_of_the_wrong_kind():
    with pytest.raises(passreg.InputError, match="single string"):
        passreg.estimate(dict(PAPER, id="ABC"), meas())
    with pytest.raises(passreg.InputError, match="expected a sequence"):
        passreg.estimate(dict(PAPER, x=3.0), meas())
    with pytest.raises(passreg.InputError, match="column names must be text"):
        passreg.estimate({**PAPER, 7: [1, 2, 3]}, meas())

