"""Monte Carlo sweeps on Dask: many scenarios × many runs × methods, chunked by run.

Each chunk (a range of runs of one scenario) runs on a Dask worker, in the library
(:func:`passreg.montecarlo`'s engine, with the GIL released), and comes back as the
runs' results; the client reduces every scenario's runs, in run order, into the same
summary as :func:`passreg.montecarlo` — identical for one seed, timings aside — whatever
the chunking and whichever workers ran the chunks.
"""

from __future__ import annotations

import json
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from . import _passreg


def _chunk(scenario: Any, runs: int, seed: int, methods: List[str], scan_step: int,
           start: int, end: int, options: Optional[Dict[str, Any]]) -> str:
    """Runs ``start..end`` of one experiment (on a worker)."""
    return _passreg.montecarlo_runs(scenario, runs, seed, methods, scan_step, start, end, options)


def _default_client() -> Any:
    try:
        from distributed import get_client  # noqa: PLC0415
    except ImportError:
        return None
    try:
        return get_client()
    except ValueError:  # no client running
        return None


def sweep(
    scenarios: Union[Sequence[Any], Mapping[str, Any]],
    runs: int,
    seed: int = 1,
    methods: Sequence[str] = ("ml", "mlr", "mmlr"),
    client: Any = None,
    *,
    chunk_runs: Optional[int] = None,
    scan_step: int = 0,
    **options: Any,
) -> Union[List[Dict[str, Any]], Dict[str, Dict[str, Any]]]:
    """Monte Carlo runs of many scenarios on a Dask cluster.

    ``scenarios`` is a sequence of :class:`passreg.Scenario` (or built-in names, or TOML
    paths), or a mapping of label → scenario; the result is, in the same shape, one
    summary per scenario, each equal (``timings`` aside) to
    ``passreg.montecarlo(scenario, runs, seed, methods, scan_step=..., **options)``.
    Every scenario runs ``runs`` runs with ``seed`` (run ``r`` uses ChaCha8 stream ``r``).

    ``client`` is a ``distributed.Client``; ``None`` uses the current Dask client if there
    is one, else runs the chunks in this process. ``chunk_runs`` is the number of runs per
    task (default: the runs spread over about four tasks per worker thread, at most 1000
    runs a task). ``options`` are the estimator keywords of :func:`passreg.montecarlo`
    (:data:`passreg.ESTIMATOR_SETTINGS`, ``robust`` and the motion keywords among them),
    the same for every scenario. Every summary's warnings are issued as
    :class:`passreg.PassregWarning`, as by :func:`passreg.montecarlo`.
    """
    from . import _scenario, _warn  # noqa: PLC0415

    labels = None
    if isinstance(scenarios, Mapping):
        labels = list(scenarios)
        items = [_scenario(scenarios[k]) for k in labels]
    else:
        items = [_scenario(s) for s in scenarios]
    if isinstance(methods, str):
        methods = methods.split(",")
    methods = list(methods)
    opts = options or None
    # Check every experiment here, before any task is sent: a bad option or scenario fails
    # at once, with the message of passreg.montecarlo.
    for s in items:
        _passreg.montecarlo_check(s, runs, seed, methods, scan_step, opts)
    if client is None:
        client = _default_client()
    if chunk_runs is None:
        threads = 1
        if client is not None:
            threads = max(1, sum(client.nthreads().values()))
        chunk_runs = max(1, min(1000, -(-runs * len(items) // (4 * threads))))
    if chunk_runs < 1:
        raise ValueError("chunk_runs must be at least 1")

    chunks = [(i, a, min(a + chunk_runs, runs)) for i in range(len(items)) for a in range(0, runs, chunk_runs)]
    if client is None:
        parts = [_chunk(items[i], runs, seed, methods, scan_step, a, b, opts) for i, a, b in chunks]
    else:
        futures = [
            client.submit(_chunk, items[i], runs, seed, methods, scan_step, a, b, opts,
                          pure=False, key=f"passreg-sweep-{i}-{a}-{b}-{id(chunks)}")
            for i, a, b in chunks
        ]
        parts = client.gather(futures)
    per: List[List[str]] = [[] for _ in items]
    for (i, _, _), p in zip(chunks, parts):
        per[i].append(p)
    reports = [
        json.loads(_passreg.montecarlo_reduce(s, runs, seed, methods, scan_step, per[i], opts))
        for i, s in enumerate(items)
    ]
    for r in reports:
        _warn(r["warnings"], r["warning_codes"], stacklevel=4)  # _warn, this sweep, passreg.sweep
    if labels is not None:
        return dict(zip(labels, reports))
    return reports
