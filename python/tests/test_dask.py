"""sedof.dask.map_runs on a LocalCluster of two worker processes: the runs of a local
run_many, bit for bit and in input order; a worker killed mid-way loses and duplicates
nothing; bad scenarios are refused, by index, before anything is shipped."""

import os
import pathlib

import pytest

pytest.importorskip("distributed", reason='dask.distributed is not installed (pip install "./python[dask]")')

from distributed import Client, LocalCluster  # noqa: E402

import sedof  # noqa: E402
import sedof.dask  # noqa: E402
from conftest import same_bits  # noqa: E402


def new_client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    return Client(cluster), cluster


@pytest.fixture(scope="module")
def client():
    c, cluster = new_client()
    yield c
    c.close()
    cluster.close()


def ramps(n):
    """n short isovelocity ramps at different velocities (0.05 s each)."""
    base = sedof.Scenario.load("isovelocity-ramp")
    for path, value in (("protocol.start", 0.0), ("protocol.stop", 0.05), ("duration", 0.05), ("output.rate", 2000)):
        base = base.set(path, value)
    return [base.set("protocol.velocity", -0.002 * (k + 1)) for k in range(n)]


def without_wall_time(summary):
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def assert_same_runs(got, expected):
    assert len(got) == len(expected)
    for i, (g, e) in enumerate(zip(got, expected)):
        assert without_wall_time(g.summary) == without_wall_time(e.summary), i
        assert g.events == e.events, i
        assert g.columns == e.columns, i
        for name in e.columns:
            assert same_bits(g[name], e[name]), (i, name)


def test_summaries_and_samples_equal_a_local_run_many(client):
    scenarios = ramps(14) + [sedof.Scenario.load("quick-release").set("protocol.mass", m) for m in (0.3, 0.4)]
    for outputs in ("summary", "samples"):
        expected = sedof.run_many(scenarios, outputs=outputs, threads=2)
        got = sedof.dask.map_runs(client, scenarios, outputs=outputs)
        assert_same_runs(got, expected)
    assert len(got[0]) == 101 and got[-1].events[0]["kind"] == "release"
    # distinct velocities give distinct final forces: a result in the wrong place would show
    forces = [r.summary["final"]["f_m"] for r in got[:14]]
    assert len(set(forces)) == 14


def test_default_chunks_are_about_four_per_worker_thread_and_any_chunk_gives_the_same(client):
    assert sedof.dask.default_chunk(client, 80) == 10
    assert sedof.dask.default_chunk(client, 3) == 1
    scenarios = ramps(7)
    expected = sedof.run_many(scenarios, outputs="summary")
    for chunk in (1, 3, 7, 100):
        assert_same_runs(sedof.dask.map_runs(client, scenarios, chunk=chunk), expected)


def test_dicts_paths_and_names_travel_as_checked_json(client):
    qr = sedof.Scenario.load("quick-release")
    path = pathlib.Path(__file__).parents[2] / "scenarios" / "quick-release.json"
    inputs = [qr.to_dict(), "quick-release", str(path), path]
    got = sedof.dask.map_runs(client, inputs)
    expected = sedof.run(qr, outputs="summary")
    for g in got:
        assert without_wall_time(g.summary) == without_wall_time(expected.summary)


def test_reduce_runs_on_the_workers_and_returns_its_values(client):
    scenarios = ramps(6)
    peak = sedof.dask.map_runs(client, scenarios, outputs="samples", reduce=lambda r: float(r["f_m"].max()))
    assert peak == [float(r["f_m"].max()) for r in sedof.run_many(scenarios)]
    assert sedof.dask.map_runs(client, []) == []


def test_a_failed_run_raises_the_first_failure_with_its_index_in_the_input(client):
    scenarios = ramps(9)
    scenarios[5] = sedof.Scenario.load("isometric-tetanus").set("solver.max_steps", 40)
    scenarios[7] = scenarios[5]
    with pytest.raises(sedof.SolverError, match=r"scenarios\[5\]") as e:
        sedof.dask.map_runs(client, scenarios, outputs="samples", chunk=2)
    assert e.value.index == 5 and e.value.kind == "step_budget" and e.value.time > 0.09
    assert e.value.partial.summary["status"] == "failed" and len(e.value.partial) == 956
    assert e.value.partial.t[-1] < e.value.time
    # with reduce, a chunk runs REDUCE_BATCH at a time: the index still counts the whole input
    many = ramps(80)
    many[70] = scenarios[5]
    with pytest.raises(sedof.SolverError, match=r"scenarios\[70\]") as e:
        sedof.dask.map_runs(client, many, outputs="samples", chunk=80, reduce=len)
    assert e.value.index == 70 and sedof.dask.REDUCE_BATCH < 70


def test_a_scenario_without_an_initial_state_is_named_by_index(client):
    good = sedof.Scenario.load("quick-release")
    bad = good.set("muscle.serial.stiffness", 100.0)
    with pytest.raises(sedof.ScenarioError, match=r"(?s)scenarios\[4\].*no isometric equilibrium") as e:
        sedof.dask.map_runs(client, [good] * 4 + [bad], chunk=3)
    assert e.value.index == 4 and e.value.problems == []


class NoShipping:
    """A client that fails the test if anything is submitted."""

    def nthreads(self):
        return {"w": 1}

    def submit(self, *args, **kwargs):
        raise AssertionError("a task was submitted")


def test_bad_scenarios_are_refused_before_anything_is_shipped():
    good = sedof.Scenario.load("quick-release").to_dict()
    bad = dict(good, muscle=dict(good["muscle"], r_pde=-3.0))
    with pytest.raises(sedof.ScenarioError, match=r"(?s)scenarios\[2\]: .*muscle\.r_pde") as e:
        sedof.dask.map_runs(NoShipping(), [good, good, bad, good])
    assert e.value.index == 2
    assert [p[0] for p in e.value.problems] == ["muscle.r_pde"] and e.value.problems[0][1] == "-3.0"
    with pytest.raises(sedof.ScenarioError, match=r"(?s)scenarios\[1\]: .*setx") as e:
        sedof.dask.map_runs(NoShipping(), [good, dict(good, setx=1)])
    assert e.value.index == 1
    with pytest.raises(FileNotFoundError, match=r"scenarios\[1\]: .*no-such-scenario"):
        sedof.dask.map_runs(NoShipping(), [good, "no-such-scenario.json"])
    with pytest.raises(TypeError, match=r"scenarios\[0\]: expected a sedof.Scenario.*int"):
        sedof.dask.map_runs(NoShipping(), [42])
    with pytest.raises(ValueError, match="outputs"):
        sedof.dask.map_runs(NoShipping(), [good], outputs="all")
    with pytest.raises(ValueError, match="chunk"):
        sedof.dask.map_runs(NoShipping(), [good], chunk=0)


def install_fault(marker_dir):
    """On a worker: the third chunk run anywhere in the cluster kills its worker process
    (os._exit, as a crash or the OOM killer would)."""
    import sedof.dask as sd

    inner = sd._run_chunk

    def faulty(texts, outputs, reduce=None):
        d = pathlib.Path(marker_dir)
        (d / f"ran-{os.getpid()}-{os.urandom(6).hex()}").touch()
        if len(list(d.glob("ran-*"))) >= 3:
            try:
                fd = os.open(d / "killed", os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pass
            else:
                os.write(fd, str(os.getpid()).encode())
                os.close(fd)
                os._exit(1)
        return inner(texts, outputs, reduce)

    faulty.inner = inner
    sd._run_chunk = faulty
    return os.getpid()


def remove_fault():
    import sedof.dask as sd

    sd._run_chunk = getattr(sd._run_chunk, "inner", sd._run_chunk)


def test_a_worker_killed_mid_way_loses_and_duplicates_nothing(client, tmp_path):
    scenarios = ramps(24)
    expected = sedof.run_many(scenarios, outputs="samples")
    pids = set(client.run(install_fault, str(tmp_path)).values())
    try:
        got = sedof.dask.map_runs(client, scenarios, outputs="samples", chunk=2)
        after = set(client.run(os.getpid).values())
    finally:
        client.run(remove_fault)
        client.wait_for_workers(2, timeout=60)  # the nanny's new worker, for the tests after this
    killed = int((tmp_path / "killed").read_text())
    assert len(pids) == 2 and killed in pids and killed not in after  # it fired; its worker is gone
    assert_same_runs(got, expected)
