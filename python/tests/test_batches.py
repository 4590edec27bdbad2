"""Batches that keep their good runs (errors="return"), show their progress, and a
worker pool that survives fork."""

import multiprocessing
import sys
import types

import pytest

import sedof
from conftest import same_bits


def ramps(n):
    base = sedof.Scenario.load("isovelocity-ramp")
    return [base.set("protocol.velocity", -0.01 - 0.002 * i) for i in range(n)]


def failing():
    return sedof.Scenario.load("isometric-tetanus").set("solver.max_steps", 40)


def test_errors_return_keeps_every_good_run_and_puts_the_failures_in_place():
    good = ramps(4)
    mixed = [good[0], failing(), good[1], good[2], failing(), good[3]]
    out = sedof.run_many(mixed, threads=2, errors="return")
    assert [type(x).__name__ for x in out] == ["Run", "SolverError", "Run", "Run", "SolverError", "Run"]
    assert [e.index for e in (out[1], out[4])] == [1, 4]
    assert out[1].kind == "step_budget" and len(out[1].partial) > 0
    assert str(out[4]).startswith("scenarios[4] (isometric-tetanus): step budget")
    alone = sedof.run_many(good)
    for got, expected in zip([out[0], out[2], out[3], out[5]], alone):
        assert same_bits(got["f_m"], expected["f_m"])
    # the default still raises the first failure
    with pytest.raises(sedof.SolverError) as e:
        sedof.run_many(mixed, threads=2)
    assert e.value.index == 1


def test_a_scenario_without_an_initial_state_is_returned_in_place_too():
    bad = sedof.Scenario.load("quick-release").set("muscle.serial.stiffness", 100.0)
    out = sedof.run_many(["quick-release", bad], outputs="summary", errors="return")
    assert isinstance(out[0], sedof.Run)
    assert isinstance(out[1], sedof.ScenarioError) and out[1].index == 1
    assert "no isometric equilibrium" in str(out[1])


def test_a_progress_function_sees_every_run_finish():
    seen = []
    runs = sedof.run_many(ramps(6), threads=2, outputs="summary", progress=lambda done, total: seen.append((done, total)))
    assert len(runs) == 6
    assert seen[0] == (0, 6) and seen[-1] == (6, 6)
    assert all(t == 6 for _, t in seen) and [d for d, _ in seen] == sorted({d for d, _ in seen})


def test_progress_true_without_tqdm_writes_one_line_on_stderr(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # as if tqdm were not installed
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    sedof.run_many(ramps(3), outputs="summary", progress=True)
    err = capsys.readouterr().err
    assert err.endswith("run_many: 3/3 runs\n") and "\r" in err


def test_progress_true_uses_tqdm_where_installed(monkeypatch):
    bars = []

    class Bar:
        def __init__(self, total, desc, unit):
            self.total, self.desc, self.unit, self.n, self.closed = total, desc, unit, 0, False
            bars.append(self)

        def update(self, k):
            self.n += k

        def close(self):
            self.closed = True

    auto = types.ModuleType("tqdm.auto")
    auto.tqdm = Bar
    monkeypatch.setitem(sys.modules, "tqdm", types.ModuleType("tqdm"))
    monkeypatch.setitem(sys.modules, "tqdm.auto", auto)
    sedof.run_many(ramps(4), outputs="summary", progress=True)
    (bar,) = bars
    assert (bar.total, bar.desc, bar.unit, bar.n, bar.closed) == (4, "run_many", "run", 4, True)


def test_a_progress_function_that_raises_stops_the_batch():
    def stop(done, total):
        if done > 0:
            raise RuntimeError("enough")

    long = [sedof.Scenario.load("isometric-tetanus").set("duration", 20.0)] * 8
    with pytest.raises(RuntimeError, match="enough"):
        sedof.run_many(long, threads=1, outputs="summary", progress=stop)
    with pytest.raises(TypeError, match="progress = 3"):
        sedof.run_many(ramps(1), progress=3)


def child_runs(queue):
    queue.put(sedof.run("quick-release", outputs="summary").summary["status"])
    queue.put(len(sedof.run_many(ramps(3), threads=2, outputs="summary")))


def test_runs_work_in_a_child_forked_after_runs():
    # The parent's pool has workers now; a forked child has none of those threads.
    sedof.run_many(ramps(4), threads=2, outputs="summary")
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=child_runs, args=(queue,))
    child.start()
    child.join(timeout=60)
    alive = child.is_alive()
    if alive:
        child.kill()
    assert not alive, "the forked child's runs waited forever"
    assert child.exitcode == 0
    assert queue.get(timeout=5) == "completed" and queue.get(timeout=5) == 3
    # and the parent's pool still works
    assert len(sedof.run_many(ramps(2), threads=2, outputs="summary")) == 2
