"""Stone Soup interoperability: detections with a ``Cartesian2DToBearing`` measurement
model to passreg's tables, and passreg's biases back to corrected detections.

Install with ``pip install passreg[stonesoup]``.

**Conventions.** Stone Soup's :class:`~stonesoup.models.measurement.nonlinear.Cartesian2DToBearing`
measures the bearing φ **counter-clockwise from +x**, in radians, in the sensor's frame,
which its ``rotation_offset`` (roll, pitch, yaw) turns by ``yaw`` about z: in the world,
the line of sight is at ``φ + yaw`` counter-clockwise from +x. passreg's azimuth is
**degrees clockwise from north** (+y), so::

    azimuth_deg = 90 − degrees(φ + yaw)        (wrapped to (−180°, 180°])

A passreg bias β (``z = true azimuth + β + noise``) is therefore an offset of −β on φ,
and the registered bearing, ``z − β̂`` in passreg, is ``φ + radians(β̂)`` in Stone Soup.
The sensor's position is the model's ``translation_offset`` (x, y), its noise σ the
square root of ``noise_covar`` (radians²).

Detections are grouped into passreg's units by time: by default every distinct timestamp
is a scan (numbered 1, 2, … in time order), so detections of one target by several
sensors must share a timestamp; pass ``scan_of`` for other rules (e.g. rounding to a scan
period). With several targets, ``target_of`` names the target of a detection (by default,
a ``TrueDetection``'s ground-truth path id, else a single target).
"""

from __future__ import annotations

import copy
import math
from typing import Any, Callable, Dict, Hashable, Iterable, List, Mapping, NamedTuple, Optional

from . import _tables


class DetectionTables(NamedTuple):
    """The passreg tables of a set of detections (see :func:`tables_from_detections`)."""

    sensors: Any
    """``id, x, y, sigma_deg`` per sensor."""
    measurements: Any
    """``scan, sensor, azimuth_deg[, target]`` per detection, in input order."""
    scan_times: Dict[int, Any]
    """Scan number → the timestamp it stands for (the first seen, with ``scan_of``)."""


def _model(det: Any, sensor: str) -> Any:
    from stonesoup.models.measurement.nonlinear import Cartesian2DToBearing  # noqa: PLC0415

    m = det.measurement_model
    if not isinstance(m, Cartesian2DToBearing):
        raise ValueError(
            f"sensor {sensor}: a detection's measurement model is "
            f"{type(m).__name__}, not Cartesian2DToBearing"
        )
    return m


def _yaw(model: Any, sensor: str) -> float:
    r = getattr(model, "rotation_offset", None)
    if r is None:
        return 0.0
    roll, pitch, yaw = (float(v) for v in r.ravel()[:3])
    if roll != 0.0 or pitch != 0.0:
        raise ValueError(
            f"sensor {sensor}: rotation_offset has roll {roll} and pitch {pitch}; only a yaw "
            "(a rotation about z) keeps the bearing in the plane"
        )
    return yaw


def _geometry(model: Any, sensor: str) -> tuple:
    t = model.translation_offset
    return (float(t[0, 0]), float(t[1, 0]), math.sqrt(float(model.covar()[0, 0])), _yaw(model, sensor))


def _wrap_deg(a: float) -> float:
    """``a`` wrapped to (−180°, 180°]."""
    w = math.fmod(a, 360.0)
    if w > 180.0:
        w -= 360.0
    elif w <= -180.0:
        w += 360.0
    return w


def _default_target(det: Any) -> Optional[str]:
    path = getattr(det, "groundtruth_path", None)
    return None if path is None else str(path.id)


def tables_from_detections(
    detections: Mapping[str, Iterable[Any]],
    *,
    scan_of: Optional[Callable[[Any], int]] = None,
    target_of: Optional[Callable[[Any], Optional[Hashable]]] = None,
    frame: Optional[bool] = None,
) -> DetectionTables:
    """passreg's sensor and measurement tables from Stone Soup detections.

    ``detections`` maps a sensor id to that sensor's detections, each with a
    ``Cartesian2DToBearing`` measurement model: the sensor's position and σ come from the
    model (one model geometry per sensor). ``scan_of(detection)`` gives a detection's scan
    number (default: the rank of its timestamp among all distinct timestamps, from 1);
    ``target_of(detection)`` its target label (default: a ``TrueDetection``'s ground-truth
    path id; a single target when no detection has one). Tables are DataFrames when pandas
    is installed (``frame=None``), else dicts of arrays. Values are checked by passreg when
    the tables are used (:func:`passreg.estimate`).
    """
    ids: List[str] = []
    xs: List[float] = []
    ys: List[float] = []
    sigmas: List[float] = []
    rows = []  # (detection, sensor id, azimuth_deg)
    for sid, dets in detections.items():
        sid = str(sid)
        geometry = None
        for det in dets:
            g = _geometry(_model(det, sid), sid)
            if geometry is None:
                geometry = g
            elif g != geometry:
                raise ValueError(
                    f"sensor {sid}: its detections have different measurement-model "
                    f"geometries {geometry} and {g} (x, y, sigma_rad, yaw): one sensor, one model"
                )
            phi = float(det.state_vector[0, 0])
            rows.append((det, sid, _wrap_deg(90.0 - math.degrees(phi + g[3]))))
        if geometry is None:
            raise ValueError(f"sensor {sid}: no detections (its position comes from them)")
        ids.append(sid)
        xs.append(geometry[0])
        ys.append(geometry[1])
        sigmas.append(math.degrees(geometry[2]))

    scan_times: Dict[int, Any] = {}
    if scan_of is None:
        times = sorted({det.timestamp for det, _, _ in rows})
        rank = {t: k + 1 for k, t in enumerate(times)}
        scans = [rank[det.timestamp] for det, _, _ in rows]
    else:
        scans = [int(scan_of(det)) for det, _, _ in rows]
    for (det, _, _), k in zip(rows, scans):
        scan_times.setdefault(k, det.timestamp)

    target_fn = target_of or _default_target
    targets = [target_fn(det) for det, _, _ in rows]
    measurements: Dict[str, Any] = {
        "scan": scans,
        "sensor": [sid for _, sid, _ in rows],
        "azimuth_deg": [a for _, _, a in rows],
    }
    if any(t is not None for t in targets):
        measurements["target"] = ["" if t is None else str(t) for t in targets]
    import numpy as np  # noqa: PLC0415

    sensors = {"id": ids, "x": np.array(xs), "y": np.array(ys), "sigma_deg": np.array(sigmas)}
    measurements["scan"] = np.array(measurements["scan"], dtype=np.int64)
    measurements["azimuth_deg"] = np.array(measurements["azimuth_deg"], dtype=np.float64)
    return DetectionTables(
        _tables.table_out(sensors, frame), _tables.table_out(measurements, frame), scan_times
    )


def corrected_detections(
    detections: Mapping[str, Iterable[Any]], bias_deg: Mapping[str, float]
) -> Dict[str, List[Any]]:
    """The detections with passreg's biases removed: each a copy with bearing
    ``φ + radians(β̂)`` (the registered azimuth ``z − β̂``), the same timestamp,
    measurement model and metadata. ``bias_deg`` maps sensor id → β̂ in degrees (e.g.
    ``passreg.estimate(...).bias_deg``); a sensor without a bias is an error."""
    from stonesoup.types.angle import Bearing  # noqa: PLC0415
    from stonesoup.types.array import StateVector  # noqa: PLC0415

    out: Dict[str, List[Any]] = {}
    for sid, dets in detections.items():
        if str(sid) not in bias_deg:
            raise KeyError(f"no bias for sensor {sid!r} (the biases are for {sorted(bias_deg)})")
        b = math.radians(bias_deg[str(sid)])
        fixed = []
        for det in dets:
            _model(det, str(sid))
            new = copy.copy(det)
            new.state_vector = StateVector([[Bearing(float(det.state_vector[0, 0]) + b)]])
            new.metadata = dict(det.metadata or {})
            fixed.append(new)
        out[sid] = fixed
    return out


def estimate_detections(
    detections: Mapping[str, Iterable[Any]],
    method: str = "ml",
    *,
    scan_of: Optional[Callable[[Any], int]] = None,
    target_of: Optional[Callable[[Any], Optional[Hashable]]] = None,
    **options: Any,
) -> tuple:
    """Registers Stone Soup detections: :func:`tables_from_detections`, then
    :func:`passreg.estimate` (``method`` and ``options`` as there), then
    :func:`corrected_detections`. Returns ``(result, corrected)``."""
    from . import estimate  # noqa: PLC0415

    detections = {k: list(v) for k, v in detections.items()}
    t = tables_from_detections(detections, scan_of=scan_of, target_of=target_of, frame=False)
    result = estimate(t.sensors, t.measurements, method, **options)
    return result, corrected_detections(detections, result.bias_deg)
