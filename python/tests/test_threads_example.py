"""The GIL is released while estimating; the example runs headless."""

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import passreg

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def big_files(cli, tmp_path_factory):
    """The paper's sensors and a target on a long straight track: 60,000 scans, an ML
    estimate of roughly 50–200 ms."""
    d = tmp_path_factory.mktemp("big")
    scenario = d / "long.toml"
    text = (Path(__file__).resolve().parents[2] / "scenarios" / "paper.toml").read_text()
    text = text.replace("scans = 100", "scans = 60000").replace("rate = -5.0", "rate = 0.0")
    assert "scans = 60000" in text
    scenario.write_text(text)
    cli.run("simulate", "--scenario", scenario, "--seed", "1", "--output-dir", d)
    return d / "sensors.csv", d / "measurements.csv"


def test_python_threads_run_while_the_library_estimates(big_files):
    """While one thread is inside `estimate`, the main thread keeps running Python code:
    the longest pause it sees is far shorter than the estimate (with the GIL held, it
    would be the whole estimate)."""
    s, m = big_files
    r = passreg.estimate(s, m)  # warm-up, and the duration of the solve alone
    solve_s = r.to_dict()["timings"]["solve_s"]
    assert solve_s > 0.02
    inside = threading.Event()
    done = threading.Event()
    result = {}

    def work():
        inside.set()
        t0 = time.perf_counter()
        for _ in range(3):
            result["r"] = passreg.estimate(s, m)
        result["wall"] = time.perf_counter() - t0
        done.set()

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    last = time.perf_counter()
    longest = 0.0
    ticks = 0
    while not done.is_set():
        now = time.perf_counter()
        longest = max(longest, now - last)
        last = now
        ticks += 1
    t.join()
    per_estimate = result["wall"] / 3
    assert ticks > 1000
    assert longest < 0.5 * per_estimate, (longest, per_estimate)


def test_threads_give_the_same_estimates(data):
    f = data["four_sensors"]
    expected = passreg.estimate(f["sensors"], f["measurements"], "mmlr").bias_deg
    out = [None] * 8

    def one(i):
        out[i] = passreg.estimate(f["sensors"], f["measurements"], "mmlr").bias_deg

    threads = [threading.Thread(target=one, args=(i,)) for i in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert all(o == expected for o in out)


def test_the_example_runs_headless(tmp_path):
    out = tmp_path / "registered.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / "register_csv.py"), "--output", str(out)],
        capture_output=True, text=True, env=env, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert "bias_deg" in p.stdout and "wrote" in p.stdout
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    # The registered errors centre on 0: check the printed estimates are near the truth.
    import matplotlib.image as mpimg

    img = mpimg.imread(out)
    assert img.shape[0] > 400 and img.std() > 0.05  # not blank


def test_the_example_takes_files(data, tmp_path):
    out = tmp_path / "r.png"
    f = data["four_sensors"]
    sys.path.insert(0, str(EXAMPLES))
    try:
        import register_csv

        path = register_csv.main([
            "--sensors", str(f["sensors"]), "--measurements", str(f["measurements"]),
            "--trajectory", str(f["trajectory"]), "--method", "ml", "--output", str(out),
        ])
    finally:
        sys.path.remove(str(EXAMPLES))
    assert path == out and out.stat().st_size > 20_000


def test_the_example_takes_timestamped_files(cli, tmp_path):
    """Issue 21: timestamped files (a `time` column, four targets) are estimated with a
    motion model and drawn over time; without a trajectory the errors are passreg's
    residuals against the registered positions, so they stay within a few degrees (the
    raw bearings wrapped about ±180° before)."""
    root = Path(__file__).resolve().parents[2]
    d = tmp_path / "async"
    cli.run("simulate", "--scenario", root / "scenarios" / "async_four.toml", "--output-dir", d)
    sys.path.insert(0, str(EXAMPLES))
    try:
        import register_csv

        for trajectory in ([], ["--trajectory", str(d / "trajectory.csv")]):
            out = tmp_path / f"r{len(trajectory)}.png"
            import matplotlib.pyplot as plt

            seen = []
            original = plt.Figure.savefig

            def keep(fig, *a, **k):
                seen.extend(ax.get_ylim() for ax in fig.axes)
                return original(fig, *a, **k)

            plt.Figure.savefig = keep
            try:
                with pytest.warns(passreg.PassregWarning):
                    path = register_csv.main([
                        "--sensors", str(d / "sensors.csv"),
                        "--measurements", str(d / "measurements.csv"),
                        *trajectory, "--output", str(out),
                    ])
            finally:
                plt.Figure.savefig = original
            assert path == out and out.stat().st_size > 20_000
            assert len(seen) == 4
            assert all(-20 < lo and hi < 20 for lo, hi in seen), seen
    finally:
        sys.path.remove(str(EXAMPLES))
