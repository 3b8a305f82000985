"""The per-estimate overhead of the Python binding on the paper scenario.

    python python/benchmarks/overhead.py [--calls 5000] [--repeats 7]

Inputs are the paper scenario's tables as a dict of NumPy arrays (`passreg.simulate(...,
frame=False)`, seed 1: 100 scans × 3 sensors). It times a Python loop of
`passreg.estimate(sensors, measurements)` (exact ML) and reports, per call, the wall time,
the library's own estimation time measured inside the same calls (`solve_s`), and their
difference: the binding's overhead (taking the columns through the library's checks,
building the report, crossing into and out of Rust). Compare the per-call time with the
library's criterion figure: `cargo bench -p passreg --bench ml -- ml/paper`. The best of
`--repeats` loops is reported (the least disturbed by other work on the machine).

For instruction counts, which other work on the machine does not disturb:

    valgrind --tool=callgrind python python/benchmarks/overhead.py --only 50

runs 50 estimates and nothing else; compare the inclusive cost of
`_passreg::__pyfunction_estimate` with the library's `Estimator>::estimate` in
`callgrind_annotate --inclusive=yes callgrind.out.*`.
"""

import argparse
import statistics
import time

import numpy as np

import passreg


def loop(sensors, measurements, calls, to_dict=False):
    solve = 0.0
    read = 0.0
    t0 = time.perf_counter()
    for _ in range(calls):
        r = passreg.estimate(sensors, measurements)
        if to_dict:
            r.to_dict()
        rs, ss = r._native.timings
        read += rs
        solve += ss
    wall = time.perf_counter() - t0
    return wall / calls * 1e6, solve / calls * 1e6, read / calls * 1e6


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=5000)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--only", type=int, metavar="N", help="run N estimates, time nothing (for callgrind)")
    p.add_argument("--to-dict", action="store_true", help="each call also takes the report as a dict (to_dict())")
    args = p.parse_args()
    sim = passreg.simulate("paper", seed=1, frame=False)
    sensors, measurements = sim.sensors, sim.measurements
    if args.only:
        for _ in range(args.only):
            passreg.estimate(sensors, measurements)
        return
    assert all(isinstance(v, np.ndarray) for v in measurements.values())
    variants = {"dict of NumPy arrays (object sensor column)": (sensors, measurements)}
    m_u = dict(measurements, sensor=measurements["sensor"].astype("U"))
    variants["dict of NumPy arrays (unicode sensor column)"] = (sensors, m_u)
    paths = None
    try:
        import tempfile, os  # noqa: E401

        d = tempfile.mkdtemp()
        paths = (os.path.join(d, "s.csv"), os.path.join(d, "m.csv"))
        import pandas as pd

        pd.DataFrame(sensors).to_csv(paths[0], index=False)
        pd.DataFrame(measurements).to_csv(paths[1], index=False)
        variants["pandas DataFrames"] = (pd.DataFrame(sensors), pd.DataFrame(measurements))
        variants["CSV paths (files read every call)"] = paths
    except ImportError:
        pass
    r = passreg.estimate(sensors, measurements)
    print(f"paper scenario, seed 1: {r.to_dict()['measurements_used']} measurements, "
          f"{r.iterations} iterations, bias_deg {r.bias_deg}")
    for name, (s, m) in variants.items():
        loop(s, m, max(100, args.calls // 10), args.to_dict)  # warm-up
        runs = [loop(s, m, args.calls, args.to_dict) for _ in range(args.repeats)]
        best = min(runs, key=lambda x: x[0])
        over = [w - sv for w, sv, _ in runs]
        print(f"{name}{' + to_dict()' if args.to_dict else ''}:")
        print(f"  per call {best[0]:.2f} µs (best of {args.repeats} × {args.calls}; median "
              f"{statistics.median(x[0] for x in runs):.2f}), library solve_s {best[1]:.2f} µs, "
              f"inputs (read_s) {best[2]:.2f} µs")
        print(f"  overhead (per call − solve_s): best {min(over):.2f} µs, median {statistics.median(over):.2f} µs")


if __name__ == "__main__":
    main()
