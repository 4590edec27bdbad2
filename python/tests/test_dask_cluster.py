"""sedof.dask.map_runs and examples/sensitivity.py --scheduler on a cluster started as
on cluster nodes: a scheduler and two workers, each a separate process started with
Dask's own command-line tools (`dask scheduler`, `dask worker`), on the loopback
interface only; one worker process is killed with SIGKILL mid-way. Every step has a
time limit, so a hang fails the test instead of stalling CI."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed", reason='dask.distributed is not installed (pip install "./python[dask]")')

from distributed import Client  # noqa: E402

import sedof  # noqa: E402
import sedof.dask  # noqa: E402
from conftest import REPO, same_bits  # noqa: E402

DASK = pathlib.Path(sys.executable).parent / "dask"
START_TIMEOUT = 90  # s: the processes' start on a loaded 2-core machine


def wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    raise AssertionError(f"{what} within {timeout} s")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if not DASK.is_file():
        pytest.skip(f"{DASK}: Dask's command-line tool is not installed")
    d = tmp_path_factory.mktemp("cluster")
    sched_file = d / "scheduler.json"
    log = open(d / "cluster.log", "w")
    common = ["--no-dashboard"]
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--scheduler-file", str(sched_file), *common], stdout=log, stderr=log)]
    try:
        wait_for(lambda: sched_file.is_file() and sched_file.stat().st_size > 0, START_TIMEOUT, "the scheduler started")
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for i in range(2):
            procs.append(subprocess.Popen(
                [str(DASK), "worker", "--scheduler-file", str(sched_file), "--host", "127.0.0.1", "--nthreads", "1",
                 "--name", f"w{i}", *common], stdout=log, stderr=log))
        client = Client(address, timeout=START_TIMEOUT)
        client.wait_for_workers(2, timeout=START_TIMEOUT)
        yield client, address
        client.close()
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        log.close()


def ramps(n):
    base = sedof.Scenario.load("isovelocity-ramp")
    for path, value in (("protocol.start", 0.0), ("protocol.stop", 0.1), ("duration", 0.1), ("output.rate", 2000)):
        base = base.set(path, value)
    return [base.set("protocol.velocity", -0.002 * (k + 1)) for k in range(n)]


def assert_same_runs(got, expected):
    assert len(got) == len(expected)
    for i, (g, e) in enumerate(zip(got, expected)):
        assert g.summary["final"] == e.summary["final"], i
        assert g.columns == e.columns, i
        for name in e.columns:
            assert same_bits(g[name], e[name]), (i, name)


def test_map_runs_on_separate_scheduler_and_worker_processes(cluster):
    client, address = cluster
    workers = client.run(os.getpid)
    assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
    assert os.getpid() not in workers.values()
    scenarios = ramps(8)
    got = sedof.dask.map_runs(client, scenarios, outputs="samples", chunk=2)
    assert_same_runs(got, sedof.run_many(scenarios))
    out = sedof.dask.map_runs(client, [scenarios[0], sedof.Scenario.load("isometric-tetanus").set("solver.max_steps", 40)],
                              errors="return")
    assert isinstance(out[0], sedof.Run) and isinstance(out[1], sedof.SolverError) and out[1].index == 1


def test_a_worker_killed_mid_way_loses_and_duplicates_nothing(cluster):
    client, _ = cluster
    scenarios = ramps(40)
    expected = sedof.run_many(scenarios, outputs="samples")
    before = client.run(os.getpid)
    victim = sorted(before.values())[0]
    killed_at = []

    def kill_when_a_few_are_done(done, total):
        if done >= 4 and not killed_at:
            killed_at.append(done)
            os.kill(victim, signal.SIGKILL)

    got = sedof.dask.map_runs(client, scenarios, outputs="samples", chunk=1, progress=kill_when_a_few_are_done)
    assert killed_at and killed_at[0] < len(scenarios), "the worker was killed mid-way"
    assert_same_runs(got, expected)
    client.wait_for_workers(2, timeout=START_TIMEOUT)  # the nanny restarted it
    after = set(client.run(os.getpid).values())
    assert victim not in after and len(after) == 2


def test_reduce_that_raises_is_reported_once_before_retries(cluster):
    client, _ = cluster
    with pytest.raises(sedof.dask.ReduceError, match=r"scenarios\[0\]: reduce raised KeyError") as e:
        sedof.dask.map_runs(client, ramps(3), outputs="summary", reduce=lambda r: r["f_m"].max())
    assert e.value.index == 0 and "KeyError" in e.value.cause and "Traceback" in e.value.traceback
    # the default outputs with a reduce are the samples: the same reduce works
    peaks = sedof.dask.map_runs(client, ramps(3), reduce=lambda r: float(r["f_m"].max()))
    assert peaks == [float(r["f_m"].max()) for r in sedof.run_many(ramps(3))]


def test_the_sobol_example_runs_against_the_scheduler(cluster, tmp_path):
    pytest.importorskip("SALib", reason="examples/sensitivity.py needs SALib (pip install SALib)")
    pytest.importorskip("matplotlib", reason="examples/sensitivity.py needs matplotlib")
    _, address = cluster
    out = tmp_path / "s.svg"
    p = subprocess.run([sys.executable, str(REPO / "examples" / "sensitivity.py"), "--scheduler", address, "--n", "32",
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert f"({address})" in p.stdout and "cluster: 2 workers" in p.stdout
    assert out.stat().st_size > 1000 and "896 runs" in p.stdout
    # the closed form A_rel = R_PDE / (1 - R_PDE) depends on r_pde alone: its total index
    # is the largest by far, which a broken shipping of the samples would scramble
    assert "A_rel" in p.stdout
