"""Motion models (issue 11) from Python against the command line: `estimate --motion`,
its keywords, `tracks()` (`--tracks`), known tracks, `time` columns, `crlb --motion`,
`montecarlo --motion` and `simulate --time-format`, key for key and row for row."""

import csv
import json
import warnings

import numpy as np
import pandas as pd
import pytest

import passreg
from conftest import ROOT, flag_spelled, montecarlo_flag_spelled, refused_alike, without_timings

ASYNC = ROOT / "scenarios" / "async_four.toml"


@pytest.fixture(scope="session")
def async_four(cli, tmp_path_factory):
    """`passreg simulate` of scenarios/async_four.toml (seed 1) with times in seconds and
    in ISO 8601: four asynchronous sensors with clock offsets (B +2 s, C −3 s, D +4.5 s)."""
    out = {}
    for fmt in ["seconds", "iso"]:
        d = tmp_path_factory.mktemp(f"async_{fmt}")
        cli.run("simulate", "--scenario", ASYNC, "--seed", 1, "--output-dir", d, "--time-format", fmt)
        out[fmt] = {k: d / f"{k}.csv" for k in ["sensors", "measurements", "trajectory"]}
        out[fmt]["dir"] = d
    return out


def cli_estimate(cli, files, *flags):
    return cli.json("estimate", "--sensors", files["sensors"], "--measurements", files["measurements"], *flags)


def same_report(r, expected):
    assert flag_spelled(r) == without_timings(expected)


def csv_columns(path):
    """A CSV file as columns of text."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}


def same_table(frame, path):
    """A table of the package equals the command line's CSV file: text columns as text,
    numbers as the numbers the file holds (empty fields NaN, booleans as `true`/`false`)."""
    expected = csv_columns(path)
    assert list(frame.columns) == list(expected)
    for name, want in expected.items():
        got = frame[name].tolist()
        if frame[name].dtype == object or str(frame[name].dtype) in ("str", "string"):
            assert got == want, name
        elif frame[name].dtype == bool:
            assert got == [w == "true" for w in want], name
        else:
            w = np.array([float(v) if v else np.nan for v in want])
            np.testing.assert_array_equal(np.asarray(got, dtype=float), w, err_msg=name)


# ---- estimate: the motion keywords, key for key ------------------------------------------


@pytest.mark.parametrize("fmt", ["seconds", "iso"])
@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")  # cv without offsets fits badly
def test_cv_with_clock_offsets_is_the_cli_json_and_tracks(cli, async_four, fmt, tmp_path):
    files = async_four[fmt]
    tracks = tmp_path / "tracks.csv"
    expected = cli_estimate(cli, files, "--motion", "cv", "--estimate-time-offsets", "--tracks", tracks)
    sim = passreg.simulate(ASYNC, seed=1, time_format=fmt)
    for sensors, measurements in [
        (files["sensors"], files["measurements"]),            # paths
        (sim.sensors, sim.measurements),                      # DataFrames, text times
        (sim.sensors, {k: sim.measurements[k].tolist() for k in sim.measurements}),  # dict
    ]:
        r = passreg.estimate(sensors, measurements, motion="cv", estimate_time_offsets=True)
        same_report(r, expected)
        same_table(r.tracks(), tracks)
    assert r.to_dict()["settings"]["motion"] == {
        "model": "cv", "estimate_time_offsets": True, "time_reference": "A"}
    off, std = r.time_offset_s, r.time_offset_std_s
    assert off["A"] == std["A"] == 0.0
    for sensor, truth in {"B": 2.0, "C": -3.0, "D": 4.5}.items():
        assert abs(off[sensor] - truth) < 4 * std[sensor]
    # The registered rows of timestamped data carry their time as the file writes it.
    registered = tmp_path / "registered.csv"
    cli_estimate(cli, files, "--motion", "cv", "--registered", registered)
    same_table(passreg.estimate(sim.sensors, sim.measurements, motion="cv").registered(), registered)


def test_robust_and_the_noise_estimate_with_a_motion_model_are_the_cli_json(cli, async_four, tmp_path):
    """Issue 20, Deliver 6: ``robust`` and ``estimate_sigma`` with a motion model, on
    async_four with every 50th azimuth moved by 137°."""
    files = async_four["iso"]
    m = pd.read_csv(files["measurements"])
    m.loc[m.index[49::50], "azimuth_deg"] = (m.azimuth_deg[49::50] + 137.0 + 180.0) % 360.0 - 180.0
    wild = tmp_path / "wild.csv"
    m.to_csv(wild, index=False)
    flags = ["--motion", "cv", "--estimate-time-offsets", "--robust", "--estimate-sigma"]
    expected = cli.json("estimate", "--sensors", files["sensors"], "--measurements", wild, *flags)
    r = passreg.estimate(files["sensors"], wild, motion="cv", estimate_time_offsets=True, robust=True,
                         estimate_sigma=True)
    same_report(r, expected)
    left_out = [o for o in r.to_dict()["diagnostics"]["outliers"] if o["weight"] == 0.0]
    assert len(left_out) >= len(m) // 50


def test_ncv_with_clock_offsets_is_the_cli_json_and_tracks(cli, async_four, tmp_path):
    """Issue 20, Deliver 2: NCV estimates the clock offsets too (math.md §11, "Clock offsets
    with NCV"), with the command line's numbers, and its tracks on the rows given."""
    files = async_four["iso"]
    tracks = tmp_path / "tracks.csv"
    flags = ["--motion", "ncv", "--process-noise", "1", "--estimate-time-offsets", "--tracks", tracks]
    expected = cli_estimate(cli, files, *flags)
    r = passreg.estimate(files["sensors"], files["measurements"], motion="ncv", process_noise=1.0,
                         estimate_time_offsets=True)
    same_report(r, expected)
    same_table(r.tracks(), tracks)
    off, std = r.time_offset_s, r.time_offset_std_s
    assert off["A"] == std["A"] == 0.0
    for sensor, truth in {"B": 2.0, "C": -3.0, "D": 4.5}.items():
        assert abs(off[sensor] - truth) < 4 * std[sensor]
    assert "clock_offset" not in r.to_dict()["diagnostics"]["warning_codes"]


def test_time_reference_is_the_cli_json(cli, async_four):
    files = async_four["iso"]
    expected = cli_estimate(cli, files, "--motion", "cv", "--estimate-time-offsets", "--time-reference", "B")
    r = passreg.estimate(files["sensors"], files["measurements"], motion="cv",
                         estimate_time_offsets=True, time_reference="B")
    same_report(r, expected)
    assert r.time_offset_s["B"] == 0.0


def test_ncv_on_scans_with_a_scan_period_is_the_cli_json_and_tracks(cli, data, tmp_path):
    files = data["paper"]
    tracks = tmp_path / "tracks.csv"
    expected = cli_estimate(cli, files, "--motion", "ncv", "--process-noise", "0.125",
                            "--scan-period", "2", "--tracks", tracks)
    sim = passreg.simulate("paper", seed=files["seed"])
    r = passreg.estimate(sim.sensors, sim.measurements, motion="ncv", process_noise=0.125, scan_period=2)
    same_report(r, expected)
    assert r.to_dict()["settings"]["motion"] == {
        "model": "ncv", "process_noise": 0.125, "scan_period_s": 2.0, "estimate_time_offsets": False}
    t = r.tracks()
    same_table(t, tracks)
    assert t.time.tolist()[:2] == ["2", "4"]  # scan · scan_period seconds, as the file writes it


@pytest.mark.parametrize(
    "options, flags",
    [
        ({"motion": "cv", "process_noise": 2.0}, ["--motion", "cv", "--process-noise", "2"]),
        ({"scan_period": 2.0}, ["--scan-period", "2"]),
        ({"time_reference": "B"}, ["--time-reference", "B"]),
        ({"method": "mlr", "process_noise": 2.0, "time_reference": "B"},
         ["--method", "mlr", "--process-noise", "2", "--time-reference", "B"]),
        ({"time_tolerance": 0.5}, ["--time-tolerance", "0.5"]),
        ({"motion": "cv", "time_tolerance": 0.5}, ["--motion", "cv", "--time-tolerance", "0.5"]),
    ],
)
def test_keywords_that_do_not_apply_warn_as_the_cli(cli, data, options, flags):
    files = data["paper"]
    expected = cli_estimate(cli, files, *flags)
    assert expected["diagnostics"]["warnings"], "each case warns"
    with pytest.warns(passreg.PassregWarning):
        r = passreg.estimate(files["sensors"], files["measurements"], **options)
    same_report(r, expected)


def test_motion_none_is_todays_estimator(cli, data):
    files = data["paper"]
    expected = cli_estimate(cli, files)
    assert without_timings(cli_estimate(cli, files, "--motion", "none")) == without_timings(expected)
    r = passreg.estimate(files["sensors"], files["measurements"], motion="none",
                         estimate_time_offsets=False, process_noise=None)
    same_report(r, expected)
    assert "motion" not in r.to_dict()["settings"] and r.time_offset_s == {s: None for s in "ABC"}


def test_scan_period_on_times_and_time_tolerance_with_a_motion_model_warn(cli, async_four):
    files = async_four["seconds"]
    flags = ["--motion", "cv", "--scan-period", "2", "--time-tolerance", "0.01"]
    expected = cli_estimate(cli, files, *flags)
    assert len(expected["diagnostics"]["warnings"]) >= 2
    with pytest.warns(passreg.PassregWarning):
        r = passreg.estimate(files["sensors"], files["measurements"], motion="cv",
                             scan_period=2, time_tolerance=0.01)
    same_report(r, expected)


def paper_with_times(files, tmp_path):
    """The paper's measurements with a `time` column: scan k of sensor i at
    1765000000 + k + 0.001·i seconds (three times per scan, within 5 ms)."""
    m = pd.read_csv(files["measurements"], dtype={"azimuth_deg": str})
    ms = m.sensor.map({"A": 0, "B": 1, "C": 2})
    text = [f"{1_765_000_000 + k}.00{i}" for k, i in zip(m.pop("scan"), ms)]
    path = tmp_path / "m_timed.csv"
    m.insert(0, "time", text)
    m.to_csv(path, index=False)
    # Floats whose shortest text is the file's: the same times.
    m["time"] = [float(t) for t in text]
    m["azimuth_deg"] = m.azimuth_deg.astype(float)
    return m, path


def test_time_tolerance_groups_a_float_time_column_as_the_cli(cli, data, tmp_path):
    files = data["paper"]
    frame, path = paper_with_times(files, tmp_path)
    assert frame.time.dtype == np.float64
    timed = {"sensors": files["sensors"], "measurements": path}
    positions = tmp_path / "positions.csv"
    expected = cli_estimate(cli, timed, "--time-tolerance", "0.005", "--positions", positions)
    for m in [frame, path, {k: frame[k].to_numpy() for k in frame}]:
        r = passreg.estimate(files["sensors"], m, time_tolerance=0.005)
        same_report(r, expected)
        same_table(r.positions(), positions)
    d = r.to_dict()
    assert d["settings"]["time_tolerance_s"] == 0.005 and d["units_used"] == 100
    # The same biases as the scans, the units named by their first time.
    scans = passreg.estimate(files["sensors"], files["measurements"])
    assert r.bias_deg == pytest.approx(scans.bias_deg, abs=1e-9)
    assert r.registered().time[0] == "1765000001"
    # Without the tolerance the rows of a scan are three units of one bearing each.
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], frame)
    refused_alike(e.value, cli.error("estimate", "--sensors", files["sensors"], "--measurements", path), None)


@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")  # cv without offsets fits badly
def test_time_columns_of_every_kind_give_the_same_estimate(async_four):
    """ISO text, seconds text, datetime64 and time-zone-aware datetimes: the same instants,
    the same estimate (float seconds round epoch-sized times to about 0.2 µs, close)."""
    iso = passreg.simulate(ASYNC, seed=1, time_format="iso")
    sec = passreg.simulate(ASYNC, seed=1)
    assert iso.measurements.time[0].endswith("Z") and "T" in iso.measurements.time[0]
    base = passreg.estimate(iso.sensors, iso.measurements, motion="cv").bias_deg
    m = sec.measurements.copy()
    assert passreg.estimate(sec.sensors, m, motion="cv").bias_deg == base
    m["time"] = pd.to_datetime(iso.measurements.time)   # datetime64[ns, UTC]
    assert passreg.estimate(sec.sensors, m, motion="cv").bias_deg == base
    m["time"] = m.time.dt.tz_localize(None)              # naive datetime64[ns]: UTC
    assert passreg.estimate(sec.sensors, m, motion="cv").bias_deg == base
    m["time"] = sec.measurements.time.astype(float)
    close = passreg.estimate(sec.sensors, m, motion="cv").bias_deg
    assert close == pytest.approx(base, abs=1e-6) and close != base


# ---- errors: what the command line refuses ------------------------------------------------


@pytest.mark.parametrize(
    "options, flags, option",
    [
        ({"motion": "ncv"}, ["--motion", "ncv"], "process_noise"),
        ({"motion": "ncv", "process_noise": 0.0}, ["--motion", "ncv", "--process-noise", "0"], "process_noise"),
        ({"motion": "cv", "scan_period": 0.0}, ["--motion", "cv", "--scan-period", "0"], "scan_period"),
        ({"estimate_time_offsets": True}, ["--estimate-time-offsets"], "estimate_time_offsets"),
        ({"motion": "cv", "method": "mmlr"}, ["--motion", "cv", "--method", "mmlr"], "motion"),
        ({"motion": "cv", "estimate_time_offsets": True, "time_reference": "Z"},
         ["--motion", "cv", "--estimate-time-offsets", "--time-reference", "Z"], "time_reference"),
        ({"time_tolerance": -1.0}, ["--time-tolerance=-1"], "time_tolerance"),
    ],
)
def test_refused_combinations_are_input_errors_about_the_same_option(cli, data, options, flags, option):
    files = data["paper"]
    message = cli.error("estimate", "--sensors", files["sensors"], "--measurements", files["measurements"], *flags)
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(files["sensors"], files["measurements"], **options)
    refused_alike(e.value, message, option)


def test_a_refusal_is_worded_for_python():
    """The library words the refusal for each front end: Python names its keywords."""
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(ROOT / "no.csv", ROOT / "no.csv", "mmlr", motion="cv")
    assert str(e.value) == ('motion cv is implemented for method "ml" only (exact ML over the tracks), '
                            'not method "mmlr"')
    assert e.value.option == "motion"


@pytest.mark.filterwarnings("ignore::passreg.PassregWarning")  # the paper's target is not cv
def test_tracks_and_positions_are_refused_as_the_cli_refuses_their_files(data):
    files = data["paper"]
    plain = passreg.estimate(files["sensors"], files["measurements"])
    with pytest.raises(passreg.InputError, match="tracks.. needs a motion model"):
        plain.tracks()
    with pytest.raises(passreg.InputError, match="the positions are the tracks: use tracks"):
        passreg.estimate(files["sensors"], files["measurements"], motion="cv").positions()
    with pytest.raises(passreg.InputError, match='unknown motion model "fast"'):
        passreg.estimate(files["sensors"], files["measurements"], motion="fast")
    with pytest.raises(TypeError, match="time_tolerance"):
        passreg.crlb(files["sensors"], files["trajectory"], time_tolerance=1.0)


# ---- known tracks -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    """One sensor and a calibration target on a known straight track (exact and with
    std 0.01), measured at every other second (the command line's test)."""
    d = tmp_path_factory.mktemp("known")
    (d / "s.csv").write_text("id,x,y,sigma_deg,bias_deg\nA,300,-200,0.5,-4\n")
    known, meas = [], []
    for k in range(41):
        p = (100.0 + 2.0 * k, 50.0 - 3.0 * k)
        t = f"2026-12-15T10:00:{k:02d}Z"
        known.append(("cal", t, p[0], p[1]))
        if k % 2:
            az = np.degrees(np.arctan2(p[0] - 300.0, p[1] + 200.0)) - 4.0
            meas.append(f"{t},A,{float(az)!r},cal")
    (d / "m.csv").write_text("time,sensor,azimuth_deg,target\n" + "\n".join(meas) + "\n")
    frame = pd.DataFrame(known, columns=["target", "time", "x", "y"])
    frame.to_csv(d / "known.csv", index=False)
    uncertain = frame.assign(std_x=0.01, std_y=0.01)
    uncertain.to_csv(d / "known_std.csv", index=False)
    return {"dir": d, "sensors": d / "s.csv", "measurements": d / "m.csv",
            "known": frame, "known_std": uncertain}


@pytest.mark.parametrize("which", ["known", "known_std"])
def test_known_tracks_are_the_cli_json_for_paths_frames_and_dicts(cli, calibration, which, tmp_path):
    c = calibration
    path = c["dir"] / f"{which}.csv"
    tracks = tmp_path / "tracks.csv"
    expected = cli_estimate(cli, c, "--known-tracks", path, "--tracks", tracks)
    frame = c[which]
    for known in [path, str(path), frame, {k: frame[k].tolist() for k in frame}]:
        r = passreg.estimate(c["sensors"], c["measurements"], known_tracks=known)
        same_report(r, expected)
        same_table(r.tracks(), tracks)
    d = r.to_dict()
    assert d["settings"]["motion"]["known_targets"] == 1
    assert abs(d["sensors"][0]["bias_deg"] + 4.0) < 1e-6


def test_bad_known_tracks_name_the_row_or_the_file(cli, calibration, tmp_path):
    c = calibration
    bad = c["known_std"].copy()
    bad.loc[2, "std_x"] = 0.0
    bad.to_csv(tmp_path / "bad.csv", index=False)
    message = cli.error("estimate", "--sensors", c["sensors"], "--measurements", c["measurements"],
                        "--known-tracks", tmp_path / "bad.csv")
    assert message.startswith(f"{tmp_path / 'bad.csv'}:4: std_x 0")
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(c["sensors"], c["measurements"], known_tracks=tmp_path / "bad.csv")
    assert str(e.value) == message
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(c["sensors"], c["measurements"], known_tracks=bad)
    assert str(e.value) == message.replace(f"{tmp_path / 'bad.csv'}:4:", "known_tracks row 3:")
    repeated = pd.concat([c["known"], c["known"].iloc[[1]]], ignore_index=True)
    with pytest.raises(passreg.InputError, match=r'^known_tracks row 42: time repeats the point of target "cal" of row 2$'):
        passreg.estimate(c["sensors"], c["measurements"], known_tracks=repeated)
    with pytest.raises(passreg.InputError, match="std_x is a column but std_y is not"):
        passreg.estimate(c["sensors"], c["measurements"], known_tracks=c["known"].assign(std_x=1.0))
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(c["sensors"], c["measurements"], method="mlr", known_tracks=c["known"])
    refused_alike(e.value, cli.error(
        "estimate", "--sensors", c["sensors"], "--measurements", c["measurements"], "--method", "mlr",
        "--known-tracks", c["dir"] / "known.csv"), "known_tracks")


def test_lat_lon_known_tracks_are_read_in_the_sensors_kind(cli, tmp_path):
    """Issue 18: with sensors given by lat, lon, known tracks are ``lat``, ``lon`` (optional
    ``std_m``, metres), read by the library's reader, as the CLI reads its files."""
    sim = passreg.simulate("paper_62n", seed=1)
    sensors, measurements = sim.sensors, sim.measurements
    known = sim.trajectory[["scan", "lat", "lon"]]
    cases = [
        (known.assign(lat="abc"), 'known_tracks row 1: lat "abc" is not a number'),
        (known.assign(std_m=[5.0, 0.0] + [5.0] * (len(known) - 2)), "known_tracks row 2: std_m 0 must be > 0"),
        (known.assign(std_x=1.0, std_y=1.0), "known_tracks: std_x is not the standard deviation of lat, lon"),
        (passreg.simulate("paper", seed=1).trajectory,
         "known_tracks: x is a planar position but the sensors are given by lat, lon"),
    ]
    for bad, message in cases:
        for table in [bad, {k: bad[k].tolist() for k in bad}]:
            with pytest.raises(passreg.InputError) as e:
                passreg.estimate(sensors, measurements, known_tracks=table)
            assert str(e.value).startswith(message), str(e.value)
    # A file: the CLI's message, file and line.
    sensors.to_csv(tmp_path / "sensors.csv", index=False)
    measurements.to_csv(tmp_path / "measurements.csv", index=False)
    cases[1][0].to_csv(tmp_path / "bad.csv", index=False)
    message = cli.error("estimate", "--sensors", tmp_path / "sensors.csv", "--measurements",
                        tmp_path / "measurements.csv", "--known-tracks", tmp_path / "bad.csv")
    assert message.startswith(f"{tmp_path / 'bad.csv'}:3: std_m 0 must be > 0"), message
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(sensors, measurements, known_tracks=tmp_path / "bad.csv")
    assert str(e.value) == message


def test_motion_and_known_tracks_on_a_geodetic_field_are_the_cli_json(cli, tmp_path):
    """Issue 18: on lat/lon sensors the motion models and lat/lon known tracks estimate as
    the CLI does; the tracks carry each point's ``lat``, ``lon`` (math.md §13)."""
    sim = passreg.simulate("paper_62n", seed=2)
    files = {"sensors": tmp_path / "sensors.csv", "measurements": tmp_path / "measurements.csv"}
    sim.sensors.to_csv(files["sensors"], index=False)
    sim.measurements.to_csv(files["measurements"], index=False)
    tracks = tmp_path / "tracks.csv"
    expected = cli_estimate(cli, files, "--motion", "ncv", "--process-noise", "1", "--tracks", tracks)
    r = passreg.estimate(sim.sensors, sim.measurements, motion="ncv", process_noise=1.0)
    same_report(r, expected)
    t = r.tracks()
    same_table(t, tracks)
    assert list(t.columns)[-2:] == ["lat", "lon"]
    assert abs(t.lat.iloc[0] - sim.trajectory.lat.iloc[0]) < 0.05
    known = sim.trajectory[["scan", "lat", "lon"]]
    known.to_csv(tmp_path / "known.csv", index=False)
    expected = cli_estimate(cli, files, "--known-tracks", tmp_path / "known.csv")
    r = passreg.estimate(sim.sensors, sim.measurements, known_tracks=known)
    same_report(r, expected)
    assert r.converged


# ---- crlb, montecarlo, sweep, simulate ----------------------------------------------------


def test_crlb_with_a_motion_model_is_the_cli_json(cli, data, async_four):
    paper = data["paper"]
    expected = cli.json("crlb", "--sensors", paper["sensors"], "--trajectory", paper["trajectory"],
                        "--motion", "ncv", "--process-noise", "1")
    b = passreg.crlb(paper["sensors"], paper["trajectory"], motion="ncv", process_noise=1.0)
    assert flag_spelled(b) == expected
    assert list(b.crlb_std_deg.values()) == pytest.approx([0.1830, 0.1570, 0.2536], abs=5e-5)
    files = async_four["iso"]
    expected = cli.json("crlb", "--sensors", files["sensors"], "--trajectory", files["trajectory"],
                        "--motion", "cv", "--estimate-time-offsets")
    sim = passreg.simulate(ASYNC, seed=1, time_format="iso")
    b = passreg.crlb(sim.sensors, sim.trajectory, motion="cv", estimate_time_offsets=True)
    assert flag_spelled(b) == expected
    offsets = b.time_offset_crlb_std_s
    assert offsets["A"] == 0.0 and all(0.0 < offsets[s] < 1.0 for s in "BCD")


def test_crlb_refuses_as_the_cli(cli, data, async_four):
    paper, timed = data["paper"], async_four["seconds"]
    cases = [
        ([paper["sensors"], paper["trajectory"]], {"motion": "ncv"}, ["--motion", "ncv"], "process_noise"),
        ([paper["sensors"], paper["trajectory"]], {"estimate_time_offsets": True}, ["--estimate-time-offsets"],
         "estimate_time_offsets"),
        ([timed["sensors"], timed["trajectory"]], {"motion": "cv", "scan_period": 2.0},
         ["--motion", "cv", "--scan-period", "2"], None),
    ]
    for args, options, flags, option in cases[:2]:
        message = cli.error("crlb", "--sensors", args[0], "--trajectory", args[1], *flags)
        with pytest.raises(passreg.InputError) as e:
            passreg.crlb(*args, **options)
        refused_alike(e.value, message, option)
    # A trajectory with times and measurements with scans.
    message = cli.error("crlb", "--sensors", timed["sensors"], "--trajectory", timed["trajectory"],
                        "--measurements", paper["measurements"])
    with pytest.raises(passreg.InputError) as e:
        passreg.crlb(timed["sensors"], timed["trajectory"], paper["measurements"])
    assert str(e.value) == message
    # A keyword that does not apply: the command line's warning.
    args, options, flags, _ = cases[2]
    expected = cli.json("crlb", "--sensors", args[0], "--trajectory", args[1], *flags)
    with pytest.warns(passreg.PassregWarning, match="scan_period") as caught:
        b = passreg.crlb(*args, **options)
    assert caught[0].message.code == "option_not_applicable"
    assert b.warning_codes[0] == "option_not_applicable"
    assert flag_spelled(b) == expected


@pytest.mark.parametrize(
    "scenario, kwargs, flags",
    [
        ("paper", {"methods": ["ml", "mlr"], "motion": "ncv", "process_noise": 1.0},
         ["--methods", "ml,mlr", "--motion", "ncv", "--process-noise", "1"]),
        (str(ASYNC), {"methods": ["ml"], "motion": "cv", "estimate_time_offsets": True, "scan_period": 2.0},
         ["--methods", "ml", "--motion", "cv", "--estimate-time-offsets", "--scan-period", "2"]),
    ],
)
def test_montecarlo_and_sweep_with_a_motion_model_are_the_cli_summary(cli, scenario, kwargs, flags):
    expected = cli.json("montecarlo", "--scenario", scenario, "--runs", 3, "--seed", 5, *flags)
    assert expected["settings"]["motion"]["model"] == kwargs["motion"]
    assert expected["warnings"], "each case warns (motion for mlr, scan_period on times)"
    with pytest.warns(passreg.PassregWarning):
        got = passreg.montecarlo(scenario, runs=3, seed=5, **kwargs)
    k = dict(kwargs)
    assert montecarlo_flag_spelled(scenario, 3, 5, k.pop("methods"), **k) == without_timings(expected)
    assert len(got["warnings"]) == len(expected["warnings"])
    with pytest.warns(passreg.PassregWarning):
        swept = passreg.sweep({"s": scenario}, runs=3, seed=5, chunk_runs=2, **kwargs)
    assert without_timings(swept["s"]) == without_timings(got)


def test_montecarlo_refuses_offsets_without_a_motion_model(cli):
    message = cli.error("montecarlo", "--runs", 1, "--estimate-time-offsets")
    with pytest.raises(passreg.InputError) as e:
        passreg.montecarlo("paper", runs=1, estimate_time_offsets=True)
    refused_alike(e.value, message, "estimate_time_offsets")


@pytest.mark.parametrize("fmt", ["seconds", "iso"])
def test_simulate_writes_times_as_passreg_simulate(async_four, fmt):
    files = async_four[fmt]
    sim = passreg.simulate(ASYNC, seed=1, time_format=fmt)
    same_table(sim.measurements, files["measurements"])
    same_table(sim.trajectory, files["trajectory"])
    # read_* give the file's times back, and a table read back is the same table.
    same_table(passreg.read_measurements(files["measurements"], files["sensors"]), files["measurements"])
    same_table(passreg.read_trajectory(sim.trajectory), files["trajectory"])


def test_simulate_time_format_of_a_scenario_of_scans_warns_as_the_cli(cli, tmp_path):
    p = cli.run("simulate", "--time-format", "iso", "--output-dir", tmp_path)
    warning = p.stderr.strip().removeprefix("passreg: warning: ")
    with pytest.warns(passreg.PassregWarning) as caught:
        sim = passreg.simulate("paper", time_format="iso")
    assert warning == "--time-format applies to scenarios in continuous time; scenario paper has scans; ignored"
    assert [str(w.message) for w in caught] == [
        "time_format applies to scenarios in continuous time; scenario paper has scans; ignored"]
    assert [w.message.code for w in caught] == ["option_not_applicable"]
    assert "scan" in sim.measurements
    with pytest.raises(passreg.InputError, match="time_format"):
        passreg.simulate("paper", time_format="hours")


def test_the_true_trajectory_as_known_tracks_of_scans_is_the_cli_json(cli, data):
    files = data["paper"]
    expected = cli_estimate(cli, files, "--known-tracks", files["trajectory"])
    sim = passreg.simulate("paper", seed=files["seed"])
    for known in [files["trajectory"], sim.trajectory]:
        same_report(passreg.estimate(sim.sensors, sim.measurements, known_tracks=known), expected)
    for bad, message in [
        (sim.trajectory.iloc[:0], "known_tracks: has no known track points: the table has no rows"),
        (sim.trajectory.drop(columns="x"), "known_tracks: x column is missing from the table (found: scan, y)"),
        (sim.trajectory.assign(x="abc"), 'known_tracks row 1: x "abc" is not a number'),
    ]:
        with pytest.raises(passreg.InputError) as e:
            passreg.estimate(sim.sensors, sim.measurements, known_tracks=bad)
        assert str(e.value) == message


@pytest.mark.parametrize("model", [{"motion": "cv"}, {"motion": "ncv", "process_noise": 1.0}, "known"])
def test_a_sensor_without_data_is_left_out_with_a_motion_model(cli, async_four, tmp_path, model):
    """Issue 20, deliver 7: a listed sensor without rows is left out with a motion model or
    known tracks as the command line leaves it out: the same report, a warning naming what
    it lacks, no bias, the others those of the sensor file without it; `strict` refuses."""
    files = async_four["seconds"]
    if model == "known":
        model = {"known_tracks": files["trajectory"]}
    flags = [f for k, v in model.items() for f in (f"--{k.replace('_', '-')}", str(v))]
    sensors = tmp_path / "sensors.csv"
    sensors.write_text(files["sensors"].read_text() + "E,20,-50,1,1,0\n")
    expected = cli.json("estimate", "--sensors", sensors, "--measurements", files["measurements"], *flags)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = passreg.estimate(sensors, files["measurements"], **model)
    same_report(r, expected)
    left_out = [w.message for w in caught if getattr(w.message, "code", None) == "sensor_without_data"]
    assert len(left_out) == 1 and "E: no rows" in str(left_out[0])
    assert r.sensors_without_data == ["E"]
    assert r.to_dict()["sensors"][4]["bias_deg"] is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = passreg.estimate(files["sensors"], files["measurements"], **model).bias_deg
    for s, b in plain.items():
        assert abs(r.bias_deg[s] - b) < 1e-9, s
    message = cli.error("estimate", "--sensors", sensors, "--measurements", files["measurements"], *flags,
                        "--strict")
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(sensors, files["measurements"], strict=True, **model)
    assert "E: no rows" in str(e.value) and "E: no rows" in message
