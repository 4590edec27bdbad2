"""run_many: the GIL released, Rust threads, results in input order and identical to
one-by-one runs."""

import threading
import time

import sedof
from conftest import same_bits


def ramps(n):
    base = sedof.Scenario.load("isovelocity-ramp")
    return [base.set("protocol.velocity", -0.01 - 0.002 * i) for i in range(n)]


def without_wall(summary):
    s = dict(summary)
    s.pop("wall_time_s")
    return s


def test_results_are_in_input_order_and_equal_to_one_by_one_runs():
    scs = ramps(9)
    alone = [sedof.run(s) for s in scs]
    for threads in (1, 2, 4):
        many = sedof.run_many(scs, threads=threads)
        assert len(many) == len(scs)
        for a, b in zip(alone, many):
            assert without_wall(a.summary) == without_wall(b.summary)
            for c in a.columns:
                assert same_bits(a[c], b[c]), c
    finals = [r.summary["final"]["l_m"] for r in alone]
    assert len(set(finals)) == len(finals), "each scenario has its own result"


def test_summary_outputs_match_sample_runs():
    scs = ramps(5)
    short = sedof.run_many(scs, outputs="summary", threads=2)
    full = sedof.run_many(scs, threads=2)
    assert [r.summary["final"] for r in short] == [r.summary["final"] for r in full]
    assert all(len(r) == 0 for r in short)


def test_paths_and_names_are_accepted():
    runs = sedof.run_many(["quick-release", "isometric-tetanus"], outputs="summary")
    assert [r.summary["scenario"] for r in runs] == ["quick-release", "isometric-tetanus"]


def test_the_gil_is_released_while_runs_go_on():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    started = time.perf_counter()
    # Long enough to see on a fast machine too: repeat the batch for at least 0.2 s.
    while time.perf_counter() - started < 0.2:
        sedof.run_many(ramps(40), threads=2)
        sedof.run("cycles-1s" if "cycles-1s" in sedof.scenarios() else "isometric-tetanus")
    ended = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if started < x < ended]
    # A Python thread that held no GIL for the run's length would tick about once a ms.
    assert len(during) > 0.3 * (ended - started) / 0.001, (len(during), ended - started)
