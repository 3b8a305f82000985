"""passreg.sweep on a Dask LocalCluster with two worker processes equals
passreg.montecarlo in one process, for one seed."""

import pytest

import passreg
from conftest import ROOT, without_timings

distributed = pytest.importorskip("distributed")


def noisier_paper(sigma_scale: float) -> passreg.Scenario:
    text = (ROOT / "scenarios" / "paper.toml").read_text()
    for s in ("0.5", "1.0"):
        text = text.replace(f"sigma_deg = {s}", f"sigma_deg = {float(s) * sigma_scale}")
    return passreg.Scenario.from_toml(text.replace('name = "paper"', f'name = "paper_x{sigma_scale}"'))


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        worker_dashboard_address=None,
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def test_sweep_on_two_worker_processes_equals_one_process(client):
    assert len(client.scheduler_info()["workers"]) == 2
    scenarios = {"paper": "paper", "noisy": noisier_paper(2.0), "four": "four_sensors"}
    with distributed.get_task_stream(client=client) as stream:
        got = passreg.sweep(scenarios, runs=23, seed=11, methods=["ml", "mmlr"], client=client,
                            chunk_runs=5, scan_step=40)
    assert list(got) == ["paper", "noisy", "four"]
    for label, sc in scenarios.items():
        one = passreg.montecarlo(sc, runs=23, seed=11, methods=["ml", "mmlr"], scan_step=40)
        assert without_timings(got[label]) == without_timings(one), label
    # 3 scenarios × 5 chunks (5+5+5+5+3 runs), spread over both worker processes.
    chunks = [t for t in stream.data if "passreg-sweep" in str(t["key"])]
    assert len(chunks) == 15
    assert len({t["worker"] for t in chunks}) == 2
    assert got["noisy"]["methods"]["ml"]["sensors"][0]["crlb_std_deg"] > got["paper"]["methods"]["ml"]["sensors"][0]["crlb_std_deg"]


def test_sweep_as_a_list_in_process_and_with_options(client):
    one = passreg.montecarlo("baseline_linger", runs=9, seed=3, methods="mmlr", epsilon_deg=0.01)
    swept = passreg.sweep(["baseline_linger"], 9, 3, "mmlr", client=client, epsilon_deg=0.01)
    assert [without_timings(r) for r in swept] == [without_timings(one)]


def test_sweep_without_dask_runs_in_process(monkeypatch):
    from passreg import _sweep

    monkeypatch.setattr(_sweep, "_default_client", lambda: None)
    one = passreg.montecarlo("paper", runs=7, seed=2, methods=["mlr"])
    (local,) = passreg.sweep(["paper"], 7, 2, ["mlr"], chunk_runs=3)
    assert without_timings(local) == without_timings(one)
    # robust reaches every chunk: the sweep is the robust experiment, not the plain one
    # (on four_sensors, seed 5, the robust estimation leaves a few units out).
    plain = passreg.montecarlo("four_sensors", runs=12, seed=5, methods=["ml"])
    robust = passreg.montecarlo("four_sensors", runs=12, seed=5, methods=["ml"], robust=True)
    assert without_timings(robust) != without_timings(plain)
    (local,) = passreg.sweep(["four_sensors"], 12, 5, ["ml"], chunk_runs=5, robust=True)
    assert without_timings(local) == without_timings(robust)
    # The summaries' warnings are issued, as by passreg.montecarlo.
    with pytest.warns(passreg.PassregWarning, match="^epsilon_deg applies to mlr and mmlr only"):
        passreg.sweep(["paper"], 2, 1, ["ml"], chunk_runs=1, epsilon_deg=0.01)


def test_sweep_checks_before_sending(client):
    with pytest.raises(passreg.InputError, match="^runs must be at least 1$"):
        passreg.sweep(["paper"], 0, client=client)
    with pytest.raises(passreg.InputError, match="epsilon_deg"):
        passreg.sweep(["paper"], 5, client=client, epsilon_deg=-1.0)
    with pytest.raises(TypeError):
        passreg.sweep(["paper"], 5, client=client, bogus=1)
