"""passreg: registration of passive, bearing-only sensors.

passreg estimates the constant azimuth biases of passive sensors from their bearings of
common targets (exact maximum likelihood, the MLR of Okello and Ristic, and the modified
MLR of Qi, Jing and Hu), computes the Cramér–Rao bound, simulates scenarios and runs Monte
Carlo experiments. This package is a thin layer over the Rust library ``passreg``: the same
numbers, the same checks and the same reports as the ``passreg`` command line.

Conventions: azimuths are **degrees clockwise from north** (+y); a sensor with bias β
reports ``z = true azimuth + β + noise``, and the registered azimuth is ``z − β̂``. Tables
have the columns of the CSV files: sensors ``id, x, y, sigma_deg[, bias_deg]``,
measurements ``scan, sensor, azimuth_deg[, target]``, trajectories ``scan, x, y[, target]``;
measurements and trajectories may have ``time`` in place of ``scan`` (seconds as numbers
or text, ISO 8601 UTC text such as ``2026-12-15T10:00:00.125Z``, or datetimes), known
tracks ``target, scan|time, x, y[, std_x, std_y]``.

Functions: :func:`estimate`, :func:`crlb`, :func:`map`, :func:`simulate`, :func:`montecarlo`,
:func:`sweep` (Dask), :func:`read_sensors`, :func:`read_measurements`,
:func:`read_trajectory`; the Stone Soup converter is :mod:`passreg.stonesoup`.
"""

from __future__ import annotations

import json
import os
import warnings as _warnings
from typing import Any, Dict, NamedTuple, Optional, Sequence, Union

from . import _passreg, _tables
from ._passreg import InputError, Scenario
from ._results import CrlbResult, EstimateResult, MapResult

__version__ = "0.1.0"

__all__ = [
    "InputError",
    "PassregWarning",
    "Scenario",
    "EstimateResult",
    "CrlbResult",
    "MapResult",
    "Simulation",
    "estimate",
    "crlb",
    "map",
    "simulate",
    "montecarlo",
    "sweep",
    "read_sensors",
    "read_measurements",
    "read_trajectory",
    "read",
    "ESTIMATOR_OPTIONS",
    "ESTIMATOR_SETTINGS",
    "MOTION_OPTIONS",
    "BUILT_IN_SCENARIOS",
]

#: The keyword options of :func:`estimate` (the options of ``passreg estimate``).
ESTIMATOR_OPTIONS = tuple(_passreg.estimator_options())
#: The keyword options of :func:`montecarlo` and :func:`sweep` (the estimator settings and
#: the motion options).
ESTIMATOR_SETTINGS = tuple(_passreg.estimator_settings())
#: The keyword options of :func:`crlb` (the motion options and ``bias_prior_std_deg``, as
#: ``passreg crlb`` has them).
MOTION_OPTIONS = tuple(_passreg.motion_options())
#: The names of the built-in scenarios.
BUILT_IN_SCENARIOS = tuple(_passreg.BUILT_IN_SCENARIOS)

Table = Any  # a path, a pandas DataFrame, or a mapping of column name to sequence
ScenarioLike = Union[Scenario, str, "os.PathLike[str]"]

_table_in = _tables.table_in


class PassregWarning(UserWarning):
    """A warning of passreg (an estimate that did not converge, an ignored option, …).

    ``str(w)`` is the message, in words; :attr:`code` is its stable code (lower snake case,
    e.g. ``"chi2_high"``, ``"option_not_applicable"``; the table is docs/warnings.md).
    Match the code, not the message, which may be reworded."""

    def __init__(self, message: str, code: Optional[str] = None) -> None:
        super().__init__(message)
        #: The warning's stable code (``None`` only for a warning raised by hand).
        self.code = code


def _warn(
    messages: Sequence[str], codes: Sequence[Optional[str]], stacklevel: int = 3
) -> None:
    """Issues each message with its code as a :class:`PassregWarning`, pointing at the
    caller of the public function (``stacklevel`` counts this function and the public
    one)."""
    for m, c in zip(messages, codes):
        _warnings.warn(PassregWarning(m, c), stacklevel=stacklevel)


def estimate(
    sensors: Table, measurements: Table, method: str = "ml", **options: Any
) -> EstimateResult:
    """Estimates the sensor biases, as ``passreg estimate``.

    ``sensors`` and ``measurements`` are paths, DataFrames or mappings of columns.
    ``method`` is ``"ml"`` (exact maximum likelihood, the default), ``"mlr"`` or
    ``"mmlr"`` (the modified MLR). ``options`` are the command line's options as
    keywords (see :data:`ESTIMATOR_OPTIONS`; ``None`` keeps a default):

    - ``epsilon_deg``: the MLRs' stopping threshold ε (default 1e-3);
    - ``max_iterations``: the iteration limit;
    - ``min_crossing_deg``: the modified MLR's γ_min (default 10);
    - ``primary``: the MLRs' primary pair, two sensor ids (``["A", "B"]`` or ``"A,B"``);
    - ``motion``: the target motion model of exact ML: ``"none"`` (the default, a free
      position per unit), ``"cv"`` (constant velocity, four unknowns per target) or
      ``"ncv"`` (near-constant velocity, needs ``process_noise``); ``method="ml"`` only;
    - ``process_noise``: the ``ncv`` white-acceleration spectral density q,
      length²/time³ in the units of the tables (km²/s³ for positions in km);
    - ``scan_period``: with a ``scan`` column and a motion model, seconds per scan
      (default 1);
    - ``estimate_time_offsets``: also estimate each sensor's clock offset (``motion="cv"``
      or ``"ncv"``, or known tracks; the report's ``time_offset_s``, ``time_offset_std_s``);
    - ``time_reference``: with ``estimate_time_offsets``, the sensor whose clock is the
      reference (default the first);
    - ``time_tolerance``: without a motion model, rows of one target within this many
      seconds of a unit's first row form that unit (a ``time`` column; default: equal
      times only);
    - ``known_tracks``: targets with known positions, a table (path, DataFrame or
      mapping) ``target, scan|time, x, y[, std_x, std_y]`` or, with sensors given by
      latitude and longitude, ``target, scan|time, lat, lon[, alt_m, std_m]`` (``std_m``
      in metres, the same on both axes); ``method="ml"`` only;
    - ``beacons``: fixed transmitters at known places, a table ``id, x, y[, std]`` or
      ``id, lat, lon[, alt_m, std_m]`` (the sensors' kind); the measurements' rows whose
      ``target`` is a beacon's id calibrate the sensors that took them, even a single one
      (math.md §18; the result's ``to_dict()["beacons"]`` gives their fit); ``method="ml"``
      uses them, the MLRs ignore them with a warning;
    - ``platforms``: moving sensors, a table ``sensor, time|scan, x, y`` or ``lat, lon[,
      alt_m]`` (the sensors' kind) with optional ``heading_deg`` (``angle_unit`` applies):
      each measurement of a sensor in it is taken from the sensor's position interpolated
      at the row's time (and, for ``relative_bearing_deg`` rows without a heading of their
      own, the platform's heading); a measurement row's own ``sensor_x``, ``sensor_y`` or
      ``sensor_lat``, ``sensor_lon`` are read without it (math.md §19; a sensor's
      position in the sensor table may then be empty);
    - ``estimate_sigma``: also estimate each sensor's noise from the residuals (not with
      a motion model or known tracks);
    - ``robust``: outlier-resistant estimation, any method (units whose bearings do not
      fit are left out, or their worst bearing, and the estimate is made again; not with
      a motion model or known tracks);
    - ``strict``: a sensor without usable data is an error (default: a warning);
    - ``bias_prior_std_deg``: exact ML: a Gaussian prior N(0, S²) on every bias, degrees
      (a MAP estimate, its std the posterior one; the sensors' columns
      ``bias_prior_std_deg``, ``bias_prior_mean_deg`` override it per sensor; the MLRs
      ignore it with a warning);
    - ``angle_unit``: ``"deg"`` (the default) or ``"rad"``, the unit of the measurements'
      ``azimuth_deg`` (``sigma_deg`` stays degrees);
    - ``bearing_convention``: ``"cw-north"`` (the default) or ``"ccw-east"``, how the
      absolute azimuths are measured (the report stays clockwise from north);
    - ``north``: ``"true"`` (the default) or ``"magnetic"``: the World Magnetic Model's
      declination at each sensor (``lat``, ``lon`` sensors only) and each measurement's
      date is added; the report's sensors give ``declination_deg``;
    - ``date``: with ``north="magnetic"`` and a ``scan`` column, the date of the
      declination, ``"YYYY-MM-DD"`` (2020–2029).

    A keyword that ``method`` does not use, or that does not apply to the data, is
    ignored with the command line's warning (``epsilon_deg does not apply to method "ml"
    (exact ML); ignored``, ``process_noise applies to motion ncv only (not motion cv);
    ignored``); the combinations the command line refuses raise :class:`InputError`
    (``motion``/``known_tracks`` with another method than ``"ml"``, ``motion="ncv"``
    without ``process_noise``, ``estimate_time_offsets`` without a motion model or known tracks). With a motion
    model or known tracks the result's :meth:`EstimateResult.tracks` are the smoothed
    tracks (``--tracks``) and :meth:`EstimateResult.positions` is refused, as
    ``--positions`` is.

    Raises :class:`InputError` (a ``ValueError``) for bad input, with the command line's
    message (an option named by its keyword; ``error.option`` is the keyword of the option
    at fault, ``None`` when none is); an unknown keyword is a ``TypeError``. Every
    warning of the estimate (what the command line prints on standard error, e.g. an
    estimate that did not converge) is issued as a :class:`PassregWarning` and kept in
    :attr:`EstimateResult.warnings`. The GIL is released while the library estimates.
    """
    for table in ("known_tracks", "beacons", "platforms"):
        if options.get(table) is not None:
            options[table] = _table_in(options[table], table)
    native = _passreg.estimate(
        _table_in(sensors, "sensors"),
        _table_in(measurements, "measurements"),
        method,
        options or None,
    )
    _warn(native.warnings, native.warning_codes)
    return EstimateResult(native)


def crlb(
    sensors: Table, trajectory: Table, measurements: Optional[Table] = None, **options: Any
) -> CrlbResult:
    """The Cramér–Rao lower bound of the biases for a true trajectory, as ``passreg crlb``;
    with ``measurements``, only the (unit, sensor) pairs that were measured count (the
    trajectory and the measurements both have scans or both times).

    ``options`` are the motion keywords of :func:`estimate` (:data:`MOTION_OPTIONS`:
    ``motion``, ``process_noise``, ``scan_period``, ``estimate_time_offsets``,
    ``time_reference``) and ``bias_prior_std_deg`` (the Bayesian bound ``(J + P⁻¹)⁻¹``
    of a Gaussian prior N(0, S²) on every bias; the sensors' prior columns too) and
    ``beacons`` (as :func:`estimate`'s, with ``measurements``: the bearings of each beacon
    add their information to the biases of the sensors that took them) and ``platforms``
    (as :func:`estimate`'s, with ``measurements``): with ``motion="cv"`` or ``"ncv"`` the
    bound of that motion model
    (over the trajectory's times, or its scans times ``scan_period``), with
    ``estimate_time_offsets`` also the bound of each clock offset
    (:attr:`CrlbResult.time_offset_crlb_std_s`). Warnings (keywords that do not apply, a
    geometry that barely determines the biases) are issued as :class:`PassregWarning`."""
    for table in ("beacons", "platforms"):
        if options.get(table) is not None:
            options[table] = _table_in(options[table], table)
    native = _passreg.crlb(
        _table_in(sensors, "sensors"),
        _table_in(trajectory, "trajectory"),
        None if measurements is None else _table_in(measurements, "measurements"),
        options or None,
    )
    _warn(native.warnings, native.warning_codes)
    return CrlbResult(native)


def map(  # noqa: A001 - the command's name
    sensors: Table,
    trajectory: Optional[Table] = None,
    *,
    area: Optional[Sequence[float]] = None,
    grid: Optional[int] = None,
    sigma_deg: Optional[float] = None,
    bias_prior_std_deg: Optional[float] = None,
    min_crossing_deg: Optional[float] = None,
    primary: Optional[Union[str, Sequence[str]]] = None,
) -> MapResult:
    """Maps of a sensor field before any data, as ``passreg map`` (docs/spec/math.md §16),
    the layers as arrays over a ``grid × grid`` grid of ``area`` (``xmin, xmax, ymin,
    ymax``; default: the square framing the sensors and the trajectory with a margin):

    - ``widest_crossing_deg``, ``primary_crossing_deg``, ``blind_spot`` (1 where the primary
      pair, default the first two sensors, crosses below ``min_crossing_deg``);
    - ``semi_major_known`` (and ``semi_major_with_prior`` with ``bias_prior_std_deg`` or the
      sensors' prior columns): the 1σ semi-major axis of a target seen once by every sensor;
    - with a ``trajectory``: ``gain_per_deg2``, what one more unit there adds to the
      smallest eigenvalue of the bias information, and ``worst_bias_crlb_std_deg``, the worst
      √CRLB of the sensors' biases with one more sensor of noise ``sigma_deg`` (default:
      the sensors' median σ) there; :attr:`MapResult.best_placement` is its best point.

    Warnings are issued as :class:`PassregWarning`; bad input raises :class:`InputError`."""
    if isinstance(primary, str):
        primary = primary.split(",")
    x, y, layers, summary = _passreg.map(
        _table_in(sensors, "sensors"),
        None if trajectory is None else _table_in(trajectory, "trajectory"),
        None if area is None else [float(v) for v in area],
        grid,
        sigma_deg,
        bias_prior_std_deg,
        min_crossing_deg,
        None if primary is None else list(primary),
    )
    result = MapResult(x, y, dict(layers), summary)
    d = result.to_dict()
    _warn(d["warnings"], d["warning_codes"])
    return result


class Simulation(NamedTuple):
    """The three tables of :func:`simulate` (as ``passreg simulate`` writes them)."""

    sensors: Any
    measurements: Any
    trajectory: Any


def simulate(
    scenario: ScenarioLike = "paper",
    seed: int = 1,
    frame: Optional[bool] = None,
    time_format: str = "seconds",
) -> Simulation:
    """One simulated data set of ``scenario`` (a :class:`Scenario`, a built-in name or a
    TOML file) with ``seed``: the data of ``passreg simulate --seed`` (and of Monte Carlo
    run 0 of that seed). Tables are DataFrames when pandas is installed (``frame``
    ``None``), else dicts of NumPy arrays; ``frame=False`` forces dicts.

    A scenario in continuous time (asynchronous sensors, e.g. ``scenarios/async_four.toml``)
    gives measurements and a trajectory with a ``time`` column instead of ``scan``: text
    written as ``passreg simulate --time-format`` writes it, ``time_format="seconds"``
    (the default, ``"1797328797.475620235"``) or ``"iso"``
    (``"2026-12-15T09:59:57.475620235Z"``), so that no time is rounded (``df.time.astype(float)`` or ``pandas.to_datetime(df.time)``
    convert it). The command line's warnings (``time_format`` for a scenario of scans, a
    target at a sensor's own position) are issued as :class:`PassregWarning`."""
    s, m, t, warnings = _passreg.simulate(_scenario(scenario), seed, time_format)
    _warn([m for _, m in warnings], [c for c, _ in warnings])
    return Simulation(
        _tables.table_out(s, frame), _tables.table_out(m, frame), _tables.table_out(t, frame)
    )


def montecarlo(
    scenario: ScenarioLike = "paper",
    runs: int = 100,
    seed: int = 1,
    methods: Sequence[str] = ("ml", "mlr", "mmlr"),
    scan_step: int = 0,
    **options: Any,
) -> Dict[str, Any]:
    """Monte Carlo runs of a scenario with several estimators, as ``passreg montecarlo``:
    the same summary as its JSON (per method and sensor ``mean_error_deg``, ``std_deg``,
    ``rmse_deg``, ``crlb_std_deg``, efficiency, NEES, convergence; ``settings``; timings
    apart under ``timings``; the warnings under ``warnings``). Run ``r`` uses ChaCha8
    stream ``r`` of ``seed``. ``options`` are the estimator keywords of :func:`estimate`
    (:data:`ESTIMATOR_SETTINGS`: ``epsilon_deg``, ``max_iterations``,
    ``min_crossing_deg``, ``primary``, ``robust`` and the motion keywords ``motion``,
    ``process_noise``, ``scan_period``, ``estimate_time_offsets``, ``time_reference``,
    which set exact ML's motion model and the bound's, as ``passreg montecarlo
    --motion``); ``epsilon_deg`` defaults to the scenario's (the paper's 0.0107),
    ``robust=True`` is ``passreg montecarlo --robust``. A keyword that does not apply is
    ignored with a warning (``min_crossing_deg applies to mmlr only, which methods leaves
    out; ignored``, ``motion ncv applies to ml only; …``); the
    summary's warnings (what the command line prints on standard error, failed runs and
    estimates that did not converge among them) are issued as :class:`PassregWarning`.
    ``scan_step`` > 0 adds the curves over the number of scans."""
    if isinstance(methods, str):
        methods = methods.split(",")
    text = _passreg.montecarlo(
        _scenario(scenario), runs, seed, list(methods), scan_step, options or None
    )
    report = json.loads(text)
    _warn(report["warnings"], report["warning_codes"])
    return report


def read_sensors(sensors: Table, frame: Optional[bool] = None) -> Any:
    """A sensor table (a CSV file, DataFrame or mapping), checked by the library."""
    return _tables.table_out(_passreg.read_sensors(_table_in(sensors, "sensors")), frame)


def read_measurements(measurements: Table, sensors: Table, frame: Optional[bool] = None) -> Any:
    """A measurement table checked against the sensors. Rows come out unit by unit
    (targets in order of first appearance, scans ascending), sensors in sensor order."""
    cols = _passreg.read_measurements(
        _table_in(measurements, "measurements"), _table_in(sensors, "sensors")
    )
    return _tables.table_out(cols, frame)


def read_trajectory(trajectory: Table, frame: Optional[bool] = None) -> Any:
    """A trajectory table, checked by the library, sorted by target and scan."""
    return _tables.table_out(_passreg.read_trajectory(_table_in(trajectory, "trajectory")), frame)


#: The text columns of the tables :func:`read` gives (the others are numbers).
_TEXT_COLUMNS = {"id", "sensor", "target", "time"}


def read(
    format: str,
    *paths: "os.PathLike[str] | str",
    sigma_deg: Union[None, float, str, Sequence[str]] = None,
    station: Union[None, str, Sequence[str]] = None,
    frequency: Optional[float] = None,
    target: Optional[str] = None,
    platform_track: Optional[str] = None,
    frame: Optional[bool] = None,
) -> Dict[str, Any]:
    """The files of a direction-finding system as passreg's tables, as ``passreg import``
    writes them: ``format`` is ``"krakensdr"``, ``"debrief-rep"``, ``"brt"``,
    ``"df-aggregator"``, ``"ais"`` or ``"adsb"``, ``paths`` its files.

    The keywords are the command's options: ``sigma_deg`` (``S``, or ``"ID=S"`` entries per
    station; required where there are bearings), ``station`` (``"ID=LAT,LON"`` entries for
    fixed stations without GPS), ``frequency`` (Hz: which of several to read), ``target``
    (the target's name instead of the frequency), ``platform_track`` (``"FILE:NAME"``, brt:
    the replay file and the track that carries the sensor). Returns a dict with the tables
    the format gives, ``"sensors"``, ``"measurements"``, ``"platforms"``,
    ``"known_tracks"`` (DataFrames when
    pandas is installed, ``frame`` as in :func:`read_sensors`; ``id``, ``sensor``,
    ``target`` and ``time`` are text, the other columns numbers, empty cells NaN), and
    ``"summary"``, the ``import.json`` of the command (what was read, skipped and assumed).
    Bad input raises :class:`InputError` naming the file, the line (or SQLite row id) and
    the field. The tables are what :func:`estimate` reads: ``estimate(r["sensors"],
    r["measurements"])``."""
    import csv  # noqa: PLC0415
    import io  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415

    def entries(v: Any) -> list:
        if v is None:
            return []
        if isinstance(v, (str, int, float)):
            return [str(v)]
        return [str(x) for x in v]

    files, summary = _passreg.read_format(
        format, [os.fspath(p) for p in paths], entries(sigma_deg), entries(station),
        frequency, target, platform_track)
    out: Dict[str, Any] = {}
    for name, text in files:
        rows = list(csv.reader(io.StringIO(text)))
        header, body = rows[0], rows[1:]
        columns: Dict[str, Any] = {}
        for k, col in enumerate(header):
            cells = [r[k] for r in body]
            if col in _TEXT_COLUMNS:
                columns[col] = cells
            else:
                columns[col] = np.array(
                    [float(c) if c != "" else np.nan for c in cells], dtype=np.float64)
        out[name.removesuffix(".csv")] = _tables.table_out(columns, frame)
    out["summary"] = json.loads(summary)
    return out


def _scenario(s: Any) -> Any:
    if isinstance(s, Scenario):
        return s
    if isinstance(s, (str, os.PathLike)):
        return Scenario.load(os.fspath(s))
    raise TypeError(f"scenario: expected a passreg.Scenario, a built-in name or a path, got {type(s).__name__}")


def sweep(*args: Any, **kwargs: Any) -> Any:
    """Monte Carlo sweeps on Dask; see the module passreg._sweep."""
    from ._sweep import sweep as _sweep  # noqa: PLC0415 (imports dask)

    return _sweep(*args, **kwargs)
