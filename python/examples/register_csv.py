"""Register passive sensors from CSV files and plot raw against registered bearings.

    python examples/register_csv.py [--sensors S.csv --measurements M.csv]
                                    [--trajectory T.csv] [--method ml|mlr|mmlr]
                                    [--motion none|cv|ncv] [--time-tolerance S]
                                    [--output registered.png]

Estimates the biases from the sensor and measurement files with passreg and draws, for
each sensor, its bearing errors before and after registration over the scans, or over the
time for timestamped files (a ``time`` column; they are estimated with ``--motion cv``
unless ``--motion`` or ``--time-tolerance`` says otherwise). The errors are measured
against the registered positions (passreg's residuals: z − β̂ − h(x̂) after registration,
that plus β̂ before), so they centre on β̂ and on 0 rather than wrapping about ±180°. With a
trajectory file (the truth, as ``passreg simulate`` writes it) they are measured against
the true azimuths instead (interpolated at each row's time for timestamped files), and
centre on β before registration and on 0 after. Without files it simulates the paper's
scenario (seed 7) into a temporary folder first. Runs headless (matplotlib's Agg backend).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import passreg  # noqa: E402


def wrap_deg(a):
    """Angles wrapped to (−180°, 180°]."""
    return 180.0 - np.mod(180.0 - np.asarray(a), 360.0)


def simulated_files(folder: Path) -> dict:
    """The paper's scenario (seed 7) written as CSV files, as `passreg simulate` does."""
    sim = passreg.simulate("paper", seed=7)
    files = {}
    for name, table in zip(["sensors", "measurements", "trajectory"], sim):
        files[name] = folder / f"{name}.csv"
        table.to_csv(files[name], index=False, float_format="%.17g")
    return files


def seconds(column) -> np.ndarray:
    """A ``scan`` or ``time`` column as numbers: scans as they are; times (seconds as
    numbers, or ISO 8601 UTC text) as seconds since the Unix epoch."""
    numbers = pd.to_numeric(column, errors="coerce")
    if not numbers.isna().any():
        return numbers.to_numpy(dtype=float)
    t = pd.to_datetime(column, utc=True)
    return (t - pd.Timestamp(0, tz="UTC")).dt.total_seconds().to_numpy()


def true_azimuths(m, trajectory: Path, sensors, axis: str) -> np.ndarray:
    """The azimuth (clockwise from north) of the true position of each row's target seen
    from its sensor; for timestamped rows the truth is interpolated at the row's time."""
    t = pd.read_csv(trajectory)
    by_target = "target" in t.columns and "target" in m.columns
    tx = np.full(len(m), np.nan)
    ty = np.full(len(m), np.nan)
    t_at = seconds(t[axis])
    m_at = seconds(m[axis])
    for name in (m["target"].unique() if by_target else [None]):
        rows = (m["target"] == name).to_numpy() if by_target else np.ones(len(m), bool)
        of = (t["target"] == name).to_numpy() if by_target else np.ones(len(t), bool)
        order = np.argsort(t_at[of])
        tx[rows] = np.interp(m_at[rows], t_at[of][order], t["x"].to_numpy()[of][order])
        ty[rows] = np.interp(m_at[rows], t_at[of][order], t["y"].to_numpy()[of][order])
    s = sensors.set_index("id")
    dx = tx - m["sensor"].map(s["x"]).to_numpy()
    dy = ty - m["sensor"].map(s["y"]).to_numpy()
    return np.degrees(np.arctan2(dx, dy))


def main(argv=None) -> Path:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sensors", type=Path)
    p.add_argument("--measurements", type=Path)
    p.add_argument("--trajectory", type=Path)
    p.add_argument("--method", default="mmlr")
    p.add_argument("--motion", default=None)
    p.add_argument("--time-tolerance", type=float, default=None)
    p.add_argument("--output", type=Path, default=Path("registered.png"))
    args = p.parse_args(argv)

    tmp = None
    if args.sensors is None or args.measurements is None:
        tmp = tempfile.TemporaryDirectory()
        files = simulated_files(Path(tmp.name))
        args.sensors, args.measurements = files["sensors"], files["measurements"]
        args.trajectory = args.trajectory or files["trajectory"]

    sensors = pd.read_csv(args.sensors)
    header = pd.read_csv(args.measurements, nrows=0, comment="#").columns
    axis = "time" if "time" in header else "scan"
    options = {}
    if args.time_tolerance is not None:
        options["time_tolerance"] = args.time_tolerance
    if args.motion is not None:
        options["motion"] = args.motion
    elif axis == "time" and args.time_tolerance is None:
        # Timestamped rows are units of one time each: a motion model ties them together.
        options["motion"] = "cv"
    method = "ml" if options.get("motion", "none") != "none" else args.method
    result = passreg.estimate(args.sensors, args.measurements, method=method, **options)
    print(result.to_frame().to_string(float_format=lambda v: f"{v:.4f}"))

    bias = result.bias_deg
    # passreg's residuals against the registered positions (NaN where a row is not used).
    m = result.registered(frame=True)
    registered = np.where(m["used"], m["residual_deg"], np.nan)
    raw = registered + m["sensor"].map(bias).to_numpy()
    against = "the registered positions"
    if args.trajectory is not None:
        truth = true_azimuths(m, args.trajectory, sensors, axis)
        raw = wrap_deg(m["azimuth_deg"].to_numpy() - truth)
        registered = wrap_deg(m["azimuth_registered_deg"].to_numpy() - truth)
        against = "the true positions"
    x = seconds(m[axis])
    if axis == "time":
        x = x - np.nanmin(x)

    ids = list(sensors["id"])
    fig, axes = plt.subplots(len(ids), 1, sharex=True, figsize=(8, 2.4 * len(ids)), squeeze=False)
    for ax, sid in zip(axes[:, 0], ids):
        rows = (m["sensor"] == sid).to_numpy()
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.plot(x[rows], raw[rows], ".", ms=3, label="raw z")
        ax.plot(x[rows], registered[rows], ".", ms=3,
                label=f"registered z − β̂ (β̂ = {bias[sid]:.3f}°)")
        ax.set_ylabel("bearing error (deg)")
        ax.set_title(f"sensor {sid}", fontsize=10)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time since the first row (s)" if axis == "time" else "scan")
    fig.suptitle(f"passreg {result.method}: raw against registered bearings, errors against {against}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)
    plt.close(fig)
    print(f"wrote {args.output}")
    if tmp is not None:
        tmp.cleanup()
    return args.output


if __name__ == "__main__":
    main()
