"""The Stone Soup converter, against the real `stonesoup` package (the `stonesoup`
extra): detections of Cartesian2DToBearing models (counter-clockwise from +x, in the
sensor's frame) to passreg's tables and back."""

import datetime
import math

import numpy as np
import pytest

stonesoup = pytest.importorskip("stonesoup")

from stonesoup.models.measurement.linear import LinearGaussian  # noqa: E402
from stonesoup.models.measurement.nonlinear import Cartesian2DToBearing  # noqa: E402
from stonesoup.types.detection import Detection, TrueDetection  # noqa: E402
from stonesoup.types.groundtruth import GroundTruthPath, GroundTruthState  # noqa: E402

import passreg  # noqa: E402
from passreg import stonesoup as ss  # noqa: E402

START = datetime.datetime(2026, 12, 15, 10, 0, 0)
# The paper's sensors: position (km), σ (deg), and the error of each one's north
# reference (deg, counter-clockwise): the passreg bias it causes is +error.
SENSORS = {"A": ((300.0, -200.0), 0.5, -4.0), "B": ((80.0, 75.0), 1.0, 7.0), "C": ((0.0, -200.0), 1.0, -7.0)}
YAW_NOMINAL = {"A": 0.0, "B": 0.3, "C": -1.2}  # the sensors' known mounting (rad)


def model(sid, yaw):
    (x, y), sigma_deg, _ = SENSORS[sid]
    return Cartesian2DToBearing(
        ndim_state=4, mapping=(0, 2), noise_covar=np.array([[math.radians(sigma_deg) ** 2]]),
        translation_offset=np.array([[x], [y]]), rotation_offset=np.array([[0.0], [0.0], [yaw]]),
    )


def truth(scans=100):
    """The paper's target, x(k) = 130 + 150 sin(0.06k), y(k) = 30 − 5k, one state a second."""
    path = GroundTruthPath(id="T1")
    for k in range(1, scans + 1):
        path.append(GroundTruthState(
            [130 + 150 * math.sin(0.06 * k), 0.0, 30 - 5 * k, 0.0],
            timestamp=START + datetime.timedelta(seconds=k),
        ))
    return path


def detections(path, noise, seed=1, true_detections=False):
    """Each sensor measures through its *actual* frame (nominal yaw + its north error) and
    reports with its nominal model, as a sensor with a wrong north reference does."""
    rng = np.random.default_rng(seed)
    out = {}
    for sid in SENSORS:
        actual = model(sid, YAW_NOMINAL[sid] + math.radians(SENSORS[sid][2]))
        nominal = model(sid, YAW_NOMINAL[sid])
        dets = []
        for state in path:
            phi = actual.function(state, noise=False)
            if noise:
                phi = phi + rng.normal(0.0, math.radians(SENSORS[sid][1]))
            if true_detections:
                dets.append(TrueDetection(phi, timestamp=state.timestamp, measurement_model=nominal,
                                          groundtruth_path=path, metadata={"sensor": sid}))
            else:
                dets.append(Detection(phi, timestamp=state.timestamp, measurement_model=nominal,
                                      metadata={"sensor": sid}))
        out[sid] = dets
    return out


def passreg_azimuth_deg(sid, state):
    (sx, sy), _, _ = SENSORS[sid]
    return math.degrees(math.atan2(state.state_vector[0, 0] - sx, state.state_vector[2, 0] - sy))


def test_tables_follow_passreg_conventions():
    path = truth(20)
    t = ss.tables_from_detections(detections(path, noise=False), frame=False)
    assert list(t.sensors["id"]) == ["A", "B", "C"]
    assert t.sensors["x"].tolist() == [300.0, 80.0, 0.0] and t.sensors["y"].tolist() == [-200.0, 75.0, -200.0]
    assert np.allclose(t.sensors["sigma_deg"], [0.5, 1.0, 1.0], rtol=1e-12)
    m = t.measurements
    assert "target" not in m and m["scan"].dtype == np.int64
    assert sorted(set(m["scan"].tolist())) == list(range(1, 21))
    assert t.scan_times[1] == START + datetime.timedelta(seconds=1)
    for scan, sid, az in zip(m["scan"], m["sensor"], m["azimuth_deg"]):
        # Clockwise from north, and the north error appears as the passreg bias β = +error.
        expected = passreg_azimuth_deg(sid, path[int(scan) - 1]) + SENSORS[sid][2]
        assert abs((az - expected + 180) % 360 - 180) < 1e-9
        assert -180 < az <= 180


def test_registration_recovers_the_north_errors_and_corrects_the_detections():
    path = truth()
    dets = detections(path, noise=False)
    result, corrected = ss.estimate_detections(dets, "ml")
    for sid, (_, _, err) in SENSORS.items():
        assert abs(result.bias_deg[sid] - err) < 1e-7
    for sid, fixed in corrected.items():
        nominal = model(sid, YAW_NOMINAL[sid])
        assert len(fixed) == len(dets[sid])
        for d, orig, state in zip(fixed, dets[sid], path):
            assert d.timestamp == orig.timestamp and d.measurement_model is orig.measurement_model
            assert d.metadata == {"sensor": sid} and d is not orig
            # What the nominal model would have measured without the north error.
            ideal = float(nominal.function(state, noise=False)[0, 0])
            assert abs((float(d.state_vector[0, 0]) - ideal + math.pi) % (2 * math.pi) - math.pi) < 1e-8
            assert type(d.state_vector[0, 0]).__name__ == "Bearing"


def test_noisy_detections_give_the_estimate_of_their_tables():
    path = truth()
    dets = detections(path, noise=True, seed=4, true_detections=True)
    t = ss.tables_from_detections(dets, frame=False)
    assert set(t.measurements["target"]) == {"T1"}  # from the ground-truth path
    direct = passreg.estimate(t.sensors, t.measurements, "mmlr")
    result, _ = ss.estimate_detections(dets, "mmlr")
    assert result.to_dict()["sensors"] == direct.to_dict()["sensors"]
    for sid, (_, _, err) in SENSORS.items():
        assert abs(result.bias_deg[sid] - err) < 5 * result.std_deg[sid]


def test_scan_and_target_rules():
    path = truth(10)
    dets = detections(path, noise=False)
    t = ss.tables_from_detections(dets, scan_of=lambda d: int(d.timestamp.timestamp()) // 2,
                                  target_of=lambda d: "plane", frame=False)
    assert set(t.measurements["target"]) == {"plane"}
    assert len(set(t.measurements["scan"].tolist())) == 6


def test_bad_detections_are_refused():
    path = truth(5)
    dets = detections(path, noise=False)
    other = Detection(dets["A"][0].state_vector, timestamp=START,
                      measurement_model=LinearGaussian(ndim_state=4, mapping=(0,), noise_covar=np.eye(1)))
    with pytest.raises(ValueError, match="not Cartesian2DToBearing"):
        ss.tables_from_detections({"A": [other]})
    moved = Detection(dets["A"][0].state_vector, timestamp=START, measurement_model=model("B", 0.0))
    with pytest.raises(ValueError, match="different measurement-model geometries"):
        ss.tables_from_detections({"A": dets["A"] + [moved]})
    rolled = Cartesian2DToBearing(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(1),
                                  rotation_offset=np.array([[0.1], [0.0], [0.0]]))
    with pytest.raises(ValueError, match="roll"):
        ss.tables_from_detections({"A": [Detection(dets["A"][0].state_vector, timestamp=START,
                                                   measurement_model=rolled)]})
    with pytest.raises(ValueError, match="no detections"):
        ss.tables_from_detections({"A": []})
    with pytest.raises(KeyError, match="no bias for sensor 'C'"):
        ss.corrected_detections(dets, {"A": 1.0, "B": 2.0})
