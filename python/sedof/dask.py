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
import re
import traceback as _traceback
import uuid
from typing import Any, Callable, Iterable, Literal, Optional

try:
    import distributed  # noqa: F401  (the workers need it; fail early and clearly here)
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError(
        'sedof.dask needs dask.distributed: pip install "./python[dask]" (or pip install "dask[distributed]")'
    ) from e

from . import Run, Scenario, ScenarioError, run_many
from ._progress import reporter as _reporter

__all__ = ["map_runs", "default_chunk", "ReduceError"]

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


class ReduceError(RuntimeError):
    """``reduce`` raised on a worker for one run.

    Raised on the caller once (not retried: the same run would raise again), or, with
    ``errors="return"``, in the run's place.

    Attributes
    ----------
    index : int
        The run's position in the input.
    cause : str
        The exception ``reduce`` raised, as ``TypeName: message``.
    traceback : str
        Its traceback on the worker.
    """

    index = None
    cause = ""
    traceback = ""


def _run_chunk(texts: list[str], outputs: str, reduce: Optional[Callable[[Run], Any]] = None) -> tuple:
    """On a worker: checks the chunk's scenarios again and runs them with one
    `run_many(errors="return")` (with a `reduce`: one per REDUCE_BATCH scenarios, each
    reduced before the next). Returns ``("ok", values)``: per scenario its run (or
    ``reduce(run)``), or, for a run that failed, its exception (``SolverError``,
    ``ScenarioError``, ``MemoryError``, ``ReduceError``; they pickle with their
    attributes), with ``.index`` within the chunk. A run's own failure is data, so Dask
    does not retry it."""
    scenarios: list[Any] = []
    for i, text in enumerate(texts):
        try:
            scenarios.append(Scenario(json.loads(text)))
        except ScenarioError as e:
            err = ScenarioError(f"scenarios[{i}]: on the worker: {e}")
            err.problems = list(e.problems)
            err.index = i
            scenarios.append(err)
    good = [k for k, s in enumerate(scenarios) if isinstance(s, Scenario)]
    values: list[Any] = list(scenarios)
    step = max(1, len(good)) if reduce is None else REDUCE_BATCH
    for start in range(0, len(good), step):
        batch = good[start : start + step]
        runs = run_many([scenarios[k] for k in batch], threads=1, outputs=outputs, errors="return")
        for k, r in zip(batch, runs):
            if isinstance(r, BaseException):
                r.index = k
                values[k] = r
            elif reduce is None:
                values[k] = r
            else:
                try:
                    values[k] = reduce(r)
                except Exception as e:  # noqa: BLE001 - reported to the caller, once
                    err = ReduceError(f"scenarios[{k}]: reduce raised {type(e).__name__}: {e}")
                    err.index, err.cause, err.traceback = k, f"{type(e).__name__}: {e}", _traceback.format_exc()
                    values[k] = err
    return ("ok", values)


def _reindexed(e: BaseException, index: int) -> BaseException:
    """A chunk's failure with its index (and the message's `scenarios[i]`) counted in
    the whole input; the same type and attributes."""
    m = re.match(r"scenarios\[\d+\](.*)\Z", str(e), re.S)
    rest = m.group(1) if m else f": {e}"
    again = type(e)(f"scenarios[{index}]{rest}")
    again.__dict__.update(e.__dict__)
    again.index = index
    return again


def default_chunk(client: Any, n: int) -> int:
    """The chunk size ``map_runs`` uses for ``n`` scenarios when ``chunk=None``.

    Parameters
    ----------
    client : distributed.Client
        The cluster's client (its worker threads are counted now).
    n : int
        The number of scenarios.

    Returns
    -------
    int
        About four chunks per worker thread (one thread when the cluster has none yet,
        as an adaptive cluster may), at least one scenario each.

    Examples
    --------
    >>> sedof.dask.default_chunk(client, 80)   # two worker threads
    10
    """
    threads = sum(client.nthreads().values()) or 1
    return max(1, math.ceil(n / (CHUNKS_PER_THREAD * threads)))


def map_runs(
    client: Any,
    scenarios: Iterable[Any],
    *,
    outputs: Optional[Literal["samples", "summary"]] = None,
    chunk: Optional[int] = None,
    retries: int = 3,
    reduce: Optional[Callable[[Run], Any]] = None,
    errors: Literal["raise", "return"] = "raise",
    progress: Any = None,
) -> list[Any]:
    """Runs scenarios on the Dask cluster of `client`; the runs come back in input
    order, each as a local ``sedof.run_many`` gives it.

    Parameters
    ----------
    client : distributed.Client
        A client of any Dask cluster (``LocalCluster``, ``dask scheduler`` and
        ``dask worker`` on cluster nodes, Slurm, Kubernetes).
    scenarios : iterable of Scenario, dict, str or os.PathLike
        Each checked here before anything is shipped (``ScenarioError``,
        ``FileNotFoundError`` or ``TypeError`` naming its index).
    outputs : {"summary", "samples"}, optional
        ``"summary"`` (final state and statistics, no samples) or ``"samples"`` (every
        column). Default: ``"summary"``, or ``"samples"`` when ``reduce`` is given (a
        reduce of a run without samples could only read its summary).
    chunk : int, optional
        Scenarios per task (default: :func:`default_chunk`).
    retries : int
        How often Dask runs a chunk again whose task raised (a dead worker's chunks are
        rerun by the scheduler in any case).
    reduce : callable, optional
        A function of a ``Run`` applied on the worker to each run, whose results come
        back instead of the runs (a peak, a time: what a study of 10^5 runs keeps of
        each). It must be picklable (a function of an importable module, or one
        cloudpickle sends by value: a lambda, a script's function). An exception it
        raises is reported once as ``ReduceError`` (not retried).
    errors : {"raise", "return"}
        ``"raise"``: the first failed run in input order raises (``SolverError`` with
        ``.index``, ``.kind``, ``.time``, ``.partial``; ``ScenarioError``;
        ``ReduceError``). ``"return"``: failed runs' places hold those exceptions, and
        every good run is returned.
    progress : bool or callable, optional
        ``True``: a progress bar (tqdm where installed, else a line on stderr) moved as
        chunks finish; a function ``f(done, total)``: called with the count of finished
        runs.

    Returns
    -------
    list
        Per scenario, in input order: its ``Run`` (or ``reduce(run)``), or with
        ``errors="return"`` the exception of a failed run.

    Raises
    ------
    ScenarioError, FileNotFoundError, TypeError
        A scenario cannot be checked (before anything is shipped).
    SolverError, ReduceError
        With ``errors="raise"``: the first failure in input order, after every chunk
        has finished.
    ValueError
        An argument of the wrong value.

    Examples
    --------
    >>> from dask.distributed import Client, LocalCluster
    >>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    >>> base = sedof.Scenario.load("isovelocity-ramp")
    >>> runs = sedof.dask.map_runs(client, [base.set("protocol.velocity", -v / 100) for v in (1, 2)])
    >>> [r.summary["status"] for r in runs]
    ['completed', 'completed']
    """
    if outputs is None:
        outputs = "summary" if reduce is None else "samples"
    if outputs not in ("samples", "summary"):
        raise ValueError(f'outputs = {outputs!r}: must be "samples" or "summary"')
    if errors not in ("raise", "return"):
        raise ValueError(f'errors = {errors!r}: must be "raise" or "return"')
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk = {chunk!r}: must be a whole number of at least 1 (or None)")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries = {retries!r}: must be a whole number of at least 0")
    if reduce is not None and not callable(reduce):
        raise TypeError(f"reduce = {reduce!r}: must be a function of a Run")
    if isinstance(scenarios, (str, os.PathLike, dict)):
        raise TypeError(
            f"scenarios: must be a list of scenarios, not one {type(scenarios).__name__} (write [scenario] for one)"
        )
    texts = [_wire_text(_checked(i, s)) for i, s in enumerate(scenarios)]
    if not texts:
        return []
    report = _reporter(progress, len(texts), "map_runs")
    size = chunk or default_chunk(client, len(texts))
    starts = list(range(0, len(texts), size))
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
        if report is None:
            results = client.gather(futures)
        else:
            results = _gather_with_progress(futures, starts, len(texts), report)
    finally:
        client.cancel(futures)
        if report is not None:
            report.close()
    values: list[Any] = []
    first: Optional[BaseException] = None
    for a, result in zip(starts, results):
        for k, v in enumerate(result[1]):
            if isinstance(v, BaseException):
                v = _reindexed(v, a + k)
                if first is None:
                    first = v
            values.append(v)
    if first is not None and errors == "raise":
        raise first
    return values


def _gather_with_progress(futures: list, starts: list, total: int, report: Any) -> list:
    """The chunks' results in order, reporting the finished runs as chunks complete."""
    from distributed import as_completed

    ends = starts[1:] + [total]
    sizes = {f.key: end - start for f, start, end in zip(futures, starts, ends)}
    done = 0
    report(0, total)
    for f in as_completed(futures):
        done += sizes[f.key]
        report(done, total)
    return [f.result() for f in futures]
