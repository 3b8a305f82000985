"""The results of :func:`passreg.estimate` and :func:`passreg.crlb`."""

from __future__ import annotations

import json
from typing import Any, Dict, List, Optional

import numpy as np

from . import _tables


class EstimateResult:
    """The result of :func:`passreg.estimate`.

    ``to_dict()`` is the JSON of ``passreg estimate --format json`` for the same data, key
    for key (``timings`` measured in this process: ``read_s`` the conversion or reading of
    the inputs, ``solve_s`` the estimation alone).
    """

    __slots__ = ("_native", "_dict")

    def __init__(self, native: Any) -> None:
        self._native = native
        self._dict: Any = None

    def _d(self) -> Dict[str, Any]:
        if self._dict is None:
            self._dict = json.loads(self._native.json())
        return self._dict

    def to_dict(self) -> Dict[str, Any]:
        """The report as a dict: the command line's JSON (a new copy on every call)."""
        return json.loads(self._native.json())

    def to_json(self) -> str:
        """The report as JSON text."""
        return self._native.json()

    @property
    def bias_deg(self) -> Dict[str, float]:
        """Sensor id → estimated bias β̂ in degrees (the registered azimuth is z − β̂)."""
        return self._native.bias_deg()

    @property
    def std_deg(self) -> Dict[str, float]:
        """Sensor id → standard deviation of β̂, degrees."""
        return self._native.std_deg()

    @property
    def covariance_deg2(self) -> np.ndarray:
        """Covariance of β̂, degrees², n × n in sensor order."""
        return self._native.covariance_deg2()

    @property
    def time_offset_s(self) -> Dict[str, Optional[float]]:
        """Sensor id → estimated clock offset δ̂ in seconds (0 for the reference sensor),
        with ``estimate_time_offsets``; ``None`` when not estimated (the report's
        ``time_offset_s``)."""
        return {s["id"]: s.get("time_offset_s") for s in self._d()["sensors"]}

    @property
    def time_offset_std_s(self) -> Dict[str, Optional[float]]:
        """Sensor id → standard deviation of δ̂, seconds (0 for the reference; ``None``
        when not estimated)."""
        return {s["id"]: s.get("time_offset_std_s") for s in self._d()["sensors"]}

    @property
    def converged(self) -> bool:
        """Whether the estimator's stopping rule was met."""
        return self._native.converged

    @property
    def method(self) -> str:
        """The method (``ml``, ``mlr``, ``mmlr``)."""
        return self._native.method

    @property
    def iterations(self) -> int:
        """Iterations performed."""
        return self._native.iterations

    @property
    def warnings(self) -> List[str]:
        """The warnings of the estimate, what the command line prints on standard error
        (the report's ``diagnostics.warnings``; also issued as
        :class:`passreg.PassregWarning`)."""
        return self._native.warnings

    @property
    def warning_codes(self) -> List[str]:
        """The stable codes of :attr:`warnings`, in the same order (the report's
        ``diagnostics.warning_codes``; docs/warnings.md)."""
        return self._native.warning_codes

    @property
    def sensors_without_data(self) -> List[str]:
        """The ids of the sensors without usable data (their biases are NaN here and
        ``null`` in the report), in sensor order."""
        return self._native.sensors_without_data

    def registered(self, frame: Optional[bool] = None) -> Any:
        """Every measurement with its registration: the table of the command line's
        ``--registered`` (``target`` first when the measurements name targets, then
        ``scan, sensor, azimuth_deg, azimuth_registered_deg, residual_deg,
        normalized_residual, used, note``; NaN where the file has an empty field; ``time``
        in place of ``scan`` for timestamped measurements, as text in the file's format),
        as a DataFrame when pandas is installed (``frame`` ``None``), else a dict of
        arrays."""
        return _tables.table_out(self._native.registered_columns(), frame)

    def positions(self, frame: Optional[bool] = None) -> Any:
        """Every unit's position at the estimate and its covariance: the table of the
        command line's ``--positions`` (``target, scan, x, y, var_x, cov_xy, var_y,
        measurements, used``; NaN where the file has an empty field; ``time`` as in
        :meth:`registered`), as for :meth:`registered`. With a motion model or known tracks
        the positions are the tracks (:meth:`tracks`): :class:`passreg.InputError`, as
        ``--positions`` is then at the command line."""
        return _tables.table_out(self._native.position_columns(), frame)

    def tracks(self, frame: Optional[bool] = None) -> Any:
        """The smoothed tracks of an estimate with a motion model or known tracks: the
        table of the command line's ``--tracks`` (``target, time, x, y, vx, vy, std_x,
        std_y, std_vx, std_vy``, one row per target and time; ``time`` as text in the
        measurements' format, for scans ``scan · scan_period`` seconds; the standard
        deviations include the biases' and offsets' uncertainty), as for
        :meth:`registered`. Without a motion model or known tracks
        :class:`passreg.InputError`, as ``--tracks`` is then at the command line."""
        return _tables.table_out(self._native.track_columns(), frame)

    def to_frame(self) -> Any:
        """The sensors as a pandas DataFrame, one row per sensor (index ``id``): columns
        ``bias_deg``, ``std_deg`` and, when the sensors carry true biases,
        ``true_bias_deg`` and ``error_deg``."""
        pd = _tables.pandas()
        if pd is None:
            raise ImportError("to_frame() needs pandas: pip install pandas")
        return pd.DataFrame(self._d()["sensors"]).set_index("id")

    def __repr__(self) -> str:
        d = self._d()
        state = "converged" if d["converged"] else "NOT converged"
        biases = ", ".join(f"{s['id']}: {s['bias_deg']:.4f}" for s in d["sensors"])
        return f"<passreg.EstimateResult {d['method']}, {state}, {d['iterations']} iterations; bias_deg {{{biases}}}>"


class CrlbResult:
    """The result of :func:`passreg.crlb`; ``to_dict()`` is the JSON of
    ``passreg crlb --format json`` for the same data."""

    __slots__ = ("_native",)

    def __init__(self, native: Any) -> None:
        self._native = native

    def to_dict(self) -> Dict[str, Any]:
        """The report as a dict: the command line's JSON."""
        return json.loads(self._native.json())

    def to_json(self) -> str:
        """The report as JSON text."""
        return self._native.json()

    @property
    def crlb_std_deg(self) -> Dict[str, float]:
        """Sensor id → √CRLB of its bias, degrees."""
        return self._native.crlb_std_deg()

    @property
    def covariance_deg2(self) -> np.ndarray:
        """The bound, degrees², n × n in sensor order."""
        return self._native.covariance_deg2()

    @property
    def time_offset_crlb_std_s(self) -> Dict[str, Optional[float]]:
        """Sensor id → the bound of the standard deviation of its clock offset, seconds
        (0 for the reference), with ``estimate_time_offsets``; ``None`` without (the
        report's ``time_offset_crlb_std_s``)."""
        return self._native.time_offset_crlb_std_s()

    @property
    def condition_number(self) -> Optional[float]:
        """The scaled condition number of the bias information (the report's
        ``condition_number``; ``None`` when it cannot be formed)."""
        return self._native.condition_number

    @property
    def warnings(self) -> List[str]:
        """The warnings of the bound (the report's ``warnings``; also issued as
        :class:`passreg.PassregWarning`)."""
        return self._native.warnings

    @property
    def warning_codes(self) -> List[str]:
        """The stable codes of :attr:`warnings`, in the same order (the report's
        ``warning_codes``; docs/warnings.md)."""
        return self._native.warning_codes

    def to_frame(self) -> Any:
        """The sensors as a pandas DataFrame (index ``id``, column ``crlb_std_deg``)."""
        pd = _tables.pandas()
        if pd is None:
            raise ImportError("to_frame() needs pandas: pip install pandas")
        return pd.DataFrame(self.to_dict()["sensors"]).set_index("id")

    def __repr__(self) -> str:
        b = ", ".join(f"{k}: {v:.4f}" for k, v in self.crlb_std_deg.items())
        return f"<passreg.CrlbResult crlb_std_deg {{{b}}}>"


class MapResult:
    """The result of :func:`passreg.map`: the grid's cell centres :attr:`x` and :attr:`y`,
    its :attr:`layers` (name → ``len(y) × len(x)`` array, row ``i`` at ``y[i]``; NaN where
    a layer has no value) and ``to_dict()``, the ``map.json`` of ``passreg map`` for the
    same data (without its ``files``)."""

    __slots__ = ("x", "y", "layers", "_summary")

    def __init__(self, x: np.ndarray, y: np.ndarray, layers: Dict[str, np.ndarray], summary: str) -> None:
        self.x = x
        self.y = y
        self.layers = layers
        self._summary = summary

    def to_dict(self) -> Dict[str, Any]:
        """The summary as a dict: the command line's ``map.json`` without ``files``."""
        return json.loads(self._summary)

    @property
    def best_placement(self) -> Optional[Dict[str, Any]]:
        """The best point of the placement layer (``x``, ``y``, and ``lat``, ``lon`` for
        geodetic sensors, with the √CRLB there), or ``None`` without a trajectory."""
        return self.to_dict().get("best_placement")

    def __repr__(self) -> str:
        return f"MapResult({len(self.x)} × {len(self.y)} points, layers {sorted(self.layers)})"
