"""Register passive sensors from CSV files and plot raw against registered bearings.

    python examples/register_csv.py [--sensors S.csv --measurements M.csv]
                                    [--trajectory T.csv] [--method ml|mlr|mmlr]
                                    [--output registered.png]

Estimates the biases from the sensor and measurement files with passreg, reads the
files with pandas for the plot, and draws, for each sensor, its bearings before and after registration (z and z − β̂)
over the scans. With a trajectory file (the truth, as ``passreg simulate`` writes it) it
draws the bearing errors instead (z − true azimuth), which centre on β before
registration and on 0 after. Without files it simulates the paper's scenario (seed 7)
into a temporary folder first. Runs headless (matplotlib's Agg backend).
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


def main(argv=None) -> Path:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sensors", type=Path)
    p.add_argument("--measurements", type=Path)
    p.add_argument("--trajectory", type=Path)
    p.add_argument("--method", default="mmlr")
    p.add_argument("--output", type=Path, default=Path("registered.png"))
    args = p.parse_args(argv)

    tmp = None
    if args.sensors is None or args.measurements is None:
        tmp = tempfile.TemporaryDirectory()
        files = simulated_files(Path(tmp.name))
        args.sensors, args.measurements = files["sensors"], files["measurements"]
        args.trajectory = args.trajectory or files["trajectory"]

    result = passreg.estimate(args.sensors, args.measurements, method=args.method)
    sensors = pd.read_csv(args.sensors)
    measurements = pd.read_csv(args.measurements)
    print(result.to_frame().to_string(float_format=lambda v: f"{v:.4f}"))

    bias = result.bias_deg
    m = measurements.assign(
        registered_deg=lambda d: wrap_deg(d["azimuth_deg"] - d["sensor"].map(bias))
    )
    truth = None
    if args.trajectory is not None:
        t = pd.read_csv(args.trajectory)
        on = ["scan"] + (["target"] if "target" in t.columns and "target" in m.columns else [])
        m = m.merge(t.rename(columns={"x": "tx", "y": "ty"}), on=on, how="left")
        s = sensors.set_index("id")
        dx = m["tx"] - m["sensor"].map(s["x"])
        dy = m["ty"] - m["sensor"].map(s["y"])
        truth = np.degrees(np.arctan2(dx, dy))  # clockwise from north

    ids = list(sensors["id"])
    fig, axes = plt.subplots(len(ids), 1, sharex=True, figsize=(8, 2.4 * len(ids)), squeeze=False)
    for ax, sid in zip(axes[:, 0], ids):
        rows = m["sensor"] == sid
        raw, reg = m.loc[rows, "azimuth_deg"], m.loc[rows, "registered_deg"]
        label = "bearing (deg)"
        if truth is not None:
            raw, reg = wrap_deg(raw - truth[rows]), wrap_deg(reg - truth[rows])
            label = "bearing error (deg)"
            ax.axhline(0.0, color="0.6", lw=0.8)
        ax.plot(m.loc[rows, "scan"], raw, ".", ms=3, label="raw z")
        ax.plot(m.loc[rows, "scan"], reg, ".", ms=3, label=f"registered z − β̂ (β̂ = {bias[sid]:.3f}°)")
        ax.set_ylabel(label)
        ax.set_title(f"sensor {sid}", fontsize=10)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("scan")
    fig.suptitle(f"passreg {result.method}: raw against registered bearings")
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)
    plt.close(fig)
    print(f"wrote {args.output}")
    if tmp is not None:
        tmp.cleanup()
    return args.output


if __name__ == "__main__":
    main()
