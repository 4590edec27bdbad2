"""Batches of runs on a Dask cluster (``pip install "./python[dask]"``): a laptop's
processes (``LocalCluster``), a Slurm allocation (dask-jobqueue) or a Kubernetes
cluster (dask-kubernetes, dask-gateway), with the same call.

>>> from dask.distributed import Client, LocalCluster
>>> import sedof, sedof.dask
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
>>> base = sedof.Scenario.load("isovelocity-ramp")
>>> runs = sedof.dask.map_runs(client, [base.set("protocol.velocity", -v / 100) for v in range(1, 9)])

What travels: every scenario is checked here first (a bad one raises before anything is
shipped, naming its index), then goes to the workers as the JSON text of its resolved
form (``Scenario.to_dict()``), which the worker checks again; Rust objects are never
pickled. Each chunk of scenarios is one ``sedof.run_many`` on a worker (one Rust thread
per chunk: Dask runs one chunk per worker thread). What comes back is a list of
``sedof.Run`` in input order, each the run a local ``run_many`` gives (only the summary's
``wall_time_s`` differs); a Run crosses processes as plain data (its columns, units,
summary and events), so it holds its columns, not the run: its ``write_mcap`` and
``write_csv`` raise ``ValueError`` (run that scenario locally to write files).

A worker that dies while it holds chunks (their results, or the runs in progress) is
replaced by the scheduler, which runs those chunks again elsewhere (Dask's
``distributed.scheduler.allowed-failures``, 3 by default); a chunk whose task raised is
retried ``retries`` times. Each chunk's result is one value taken once per chunk, so no
run is lost or counted twice. See docs/python.md, "Beyond one machine".
"""

from __future__ import annotations

import json
import math
import os
import uuid
from typing import Any, Callable, Iterable, Literal, Optional

try:
    import distributed  # noqa: F401  (the workers need it; fail early and clearly here)
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError(
        'sedof.dask needs dask.distributed: pip install "./python[dask]" (or pip install "dask[distributed]")'
    ) from e

from . import Run, Scenario, ScenarioError, SolverError, run_many

__all__ = ["map_runs", "default_chunk"]

CHUNKS_PER_THREAD = 4
"""Default number of chunks per worker thread: enough for the scheduler to balance
uneven runs and to lose little when a worker dies, few enough that each task carries
many runs (a task costs the scheduler about a millisecond)."""


REDUCE_BATCH = 64
"""With `reduce`, a worker makes a chunk's runs this many at a time and keeps only their
reduced values, so it holds the samples of at most this many runs at once (a 10 kHz run
of 0.35 s is about 1.1 MB of columns)."""


def _checked(i: int, item: Any) -> Scenario:
    """Item `i` of the input as a checked scenario, or the error naming index `i`."""
    try:
        if isinstance(item, Scenario):
            return item
        if isinstance(item, dict):
            return Scenario(item)
        if isinstance(item, (str, os.PathLike)):
            return Scenario.load(item)
    except ScenarioError as e:
        err = ScenarioError(f"scenarios[{i}]: {e}")
        err.problems = list(getattr(e, "problems", []))
        err.index = i
        raise err from e
    except OSError as e:
        raise type(e)(f"scenarios[{i}]: {e}") from e
    raise TypeError(
        f"scenarios[{i}]: expected a sedof.Scenario, a dict in the scenario format, a path or a shipped "
        f"scenario's name, not {type(item).__name__}"
    )


def _wire_text(s: Scenario) -> str:
    """The text a scenario travels as: its resolved form (defaults filled in, every
    `set` applied) as JSON; floats are written as their shortest round-trip text, so
    the worker reads the same doubles back."""
    return json.dumps(s.to_dict(), allow_nan=False, separators=(",", ":"))


def _run_chunk(texts: list[str], outputs: str, reduce: Optional[Callable[[Run], Any]] = None) -> tuple:
    """On a worker: checks the chunk's scenarios again and runs them with one
    `run_many` (with a `reduce`: one per REDUCE_BATCH scenarios, each reduced before the
    next). Returns ``("ok", runs)`` (``("ok", [reduce(run), ...])``), or the first
    failure as plain data (``("scenario", index, message, problems)`` or ``("solver",
    index, message, kind, time, partial)``, index within the chunk), so that a run's own
    failure is reported, not retried."""
    scenarios = []
    for i, text in enumerate(texts):
        try:
            scenarios.append(Scenario(json.loads(text)))
        except ScenarioError as e:
            return ("scenario", i, f"on the worker: {e}", list(getattr(e, "problems", [])))
    step = max(1, len(scenarios)) if reduce is None else REDUCE_BATCH
    values: list[Any] = []
    for start in range(0, len(scenarios), step):
        try:
            runs = run_many(scenarios[start : start + step], threads=1, outputs=outputs)
        except ScenarioError as e:
            return ("scenario", start + e.index, str(e), list(getattr(e, "problems", [])))
        except SolverError as e:
            return ("solver", start + e.index, str(e), e.kind, e.time, e.partial)
        values.extend(runs if reduce is None else (reduce(r) for r in runs))
    return ("ok", values)


def _raise_failure(result: tuple, start: int) -> None:
    """Raises a chunk's failure as the exception `run_many` raises, its index counted in
    the whole input."""
    index = start + result[1]
    if result[0] == "scenario":
        err = ScenarioError(f"scenarios[{index}]: {result[2]}")
        err.problems = result[3]
    else:
        err = SolverError(f"scenarios[{index}]: {result[2]}")
        err.kind, err.time, err.partial = result[3], result[4], result[5]
    err.index = index
    raise err


def default_chunk(client: Any, n: int) -> int:
    """The chunk size `map_runs` uses for `n` scenarios when `chunk=None`: about four
    chunks per worker thread the cluster has now (one worker thread when it has none
    yet, as an adaptive cluster may)."""
    threads = sum(client.nthreads().values()) or 1
    return max(1, math.ceil(n / (CHUNKS_PER_THREAD * threads)))


def map_runs(
    client: Any,
    scenarios: Iterable[Any],
    *,
    outputs: Literal["samples", "summary"] = "summary",
    chunk: Optional[int] = None,
    retries: int = 3,
    reduce: Optional[Callable[[Run], Any]] = None,
) -> list[Any]:
    """Runs scenarios on the Dask cluster of `client`; the runs come back in input
    order, each as a local ``sedof.run_many`` gives it.

    scenarios: ``sedof.Scenario`` objects, dicts in the scenario format, paths or shipped
    names, all checked here before anything is shipped (``ScenarioError``,
    ``FileNotFoundError`` or ``TypeError`` naming the index). outputs: ``"summary"``
    (default: final state and statistics, no samples) or ``"samples"`` (every column).
    chunk: scenarios per task (default: :func:`default_chunk`). retries: how often Dask
    runs a chunk again whose task raised (a dead worker's chunks are rerun by the
    scheduler in any case). reduce: a function of a ``Run`` applied on the worker to
    each run, whose results come back instead of the runs (a peak, a time, a few
    numbers: what a study of 10^5 runs keeps of each; it must be picklable, as a
    function of an importable module or one cloudpickle sends by value).

    A run that stops early raises ``SolverError`` (the first in input order; ``.index``,
    ``.kind``, ``.time``, ``.partial`` as in ``run_many``), a scenario without an initial
    state ``ScenarioError`` with its ``.index``.
    """
    if outputs not in ("samples", "summary"):
        raise ValueError(f'outputs = {outputs!r}: must be "samples" or "summary"')
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk = {chunk!r}: must be a whole number of at least 1 (or None)")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries = {retries!r}: must be a whole number of at least 0")
    texts = [_wire_text(_checked(i, s)) for i, s in enumerate(scenarios)]
    if not texts:
        return []
    size = chunk or default_chunk(client, len(texts))
    starts = range(0, len(texts), size)
    batch = uuid.uuid4().hex[:12]
    futures = [
        client.submit(
            _run_chunk,
            texts[a : a + size],
            outputs,
            reduce,
            key=f"sedof-run_many-{batch}-{a}",
            pure=False,
            retries=retries,
        )
        for a in starts
    ]
    try:
        results = client.gather(futures)
    finally:
        client.cancel(futures)
    runs: list[Any] = []
    for a, result in zip(starts, results):
        if result[0] != "ok":
            _raise_failure(result, a)
        runs.extend(result[1])
    return runs
