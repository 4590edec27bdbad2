#!/usr/bin/env python3
"""The three speed figures of the Python package (issue 20; docs/benchmarks.md).

Usage (needs the package and scipy: pip install ./python scipy; not run in CI):
    python3 bench/python_bench.py [--runs 10000] [--scipy-runs 1000] [--only overhead|many|numpy]

1. overhead: sedof.run(scenario, outputs="summary") on a short scenario, per call, minus
   the Rust side alone doing the same work (sedof._sedof._core_seconds).
2. many: run_many(..., outputs="summary") of N 0.3 s isovelocity ramps at N velocities,
   one thread and two; and a scipy solve_ivp loop in this process computing the same
   final states (Eq. C.1 of bench/peers/scipy_c1.py, same rtol/atol, no dense output, no
   sample grid), with the largest difference of the final forces.
3. numpy: a 1 s, 10 kHz run until its columns are numpy arrays, against the whole CLI
   process `sedof run bench/scenarios/tetanus-1s.json --no-output`.
Every figure is the best of several sittings (the machine is shared).
"""
import argparse
import os
import pathlib
import subprocess
import sys
import time

import sedof

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench" / "peers"))


def best(f, sittings):
    out = []
    for _ in range(sittings):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)


def best_with_cpu(f, sittings):
    """The sitting with the least wall time: (wall s, CPU s of the whole process in it).
    CPU time counts every thread of this process and no other process, so unlike wall
    time it does not grow when the shared machine is busy (apart from cache effects)."""
    out = []
    for _ in range(sittings):
        c = time.process_time()
        t = time.perf_counter()
        f()
        out.append((time.perf_counter() - t, time.process_time() - c))
    return min(out)


def ramp_scenario():
    """The scipy peer's muscle (R_PDE = 0.01, linear SE, plateau law), fully active at
    60 mm, shortened from t = 0 for 0.3 s; one output sample per 0.1 s."""
    return sedof.Scenario({
        "name": "ramp-0.3s",
        "duration": 0.3,
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.01,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
        "activation": 1.0,
        "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.0, "velocity": -0.01},
        "solver": {"rtol": 1e-8, "atol": 1e-12},
        "output": {"rate": 10},
    })


def velocities(n):
    v_max = 0.144  # l_M,max at R_PDE = 0.01 (Eq. 15, kappa = 0), as in scipy_c1.py
    return [-v_max * (k + 0.5) / n * 0.95 for k in range(n)]


def overhead(calls):
    """Call by call: one sedof.run(summary), then the Rust side alone for the same
    scenario (one run inside _core_seconds, which times itself), `calls` times; the
    overhead is the median of the per-call differences (the machine is shared: pairs
    close in time, and medians)."""
    import statistics

    sc = ramp_scenario()
    for _ in range(200):
        sedof.run(sc, outputs="summary")
    py_t, core_t, diffs, dict_diffs = [], [], [], []
    clock = time.perf_counter
    for _ in range(calls):
        t = clock()
        sedof.run(sc, outputs="summary")
        py = clock() - t
        core = sedof._sedof._core_seconds(sc, 1)
        t = clock()
        sedof.run(sc, outputs="summary").summary
        with_dict = clock() - t
        py_t.append(py)
        core_t.append(core)
        diffs.append(py - core)
        dict_diffs.append(with_dict - core)
    med = statistics.median
    print(f"overhead: sedof.run(summary) {med(py_t) * 1e6:.1f} us per call (median of {calls}),"
          f" Rust side alone {med(core_t) * 1e6:.1f} us: {med(diffs) * 1e6:.1f} us of Python overhead"
          f" (median of the per-call differences; {med(dict_diffs) * 1e6:.1f} us with the summary dict read)")


def many(n, scipy_n):
    import numpy as np
    import scipy_c1

    base = ramp_scenario()
    vs = velocities(n)
    scs = [base.set("protocol.velocity", v) for v in vs]
    load = os.getloadavg()
    one, one_cpu = best_with_cpu(lambda: sedof.run_many(scs, threads=1, outputs="summary"), 3)
    two, two_cpu = best_with_cpu(lambda: sedof.run_many(scs, threads=2, outputs="summary"), 3)
    runs = sedof.run_many(scs, threads=2, outputs="summary")
    print(f"run_many: {n} ramps, 1 thread {one:.3f} s, 2 threads {two:.3f} s: {one / two:.2f}x"
          f" (load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {os.cpu_count()} cores)")
    print(f"run_many CPU time per ramp (all threads of this process): 1 thread {one_cpu / n * 1e6:.1f} us,"
          f" 2 threads {two_cpu / n * 1e6:.1f} us; wall per ramp: {one / n * 1e6:.1f} us, {two / n * 1e6:.1f} us")

    def final_force(v):
        y0 = [scipy_c1.l_se_equilibrium(1.0)]
        sol = scipy_c1.solve_ivp(scipy_c1.c1(lambda t: v, lambda t: 1.0), (0.0, 0.3), y0, method="LSODA",
                                 rtol=scipy_c1.RTOL, atol=scipy_c1.ATOL)
        return scipy_c1.f_se(sol.y[0, -1])

    step = max(1, n // scipy_n)
    picked = list(range(0, n, step))[:scipy_n]
    c = time.process_time()
    t = time.perf_counter()
    forces = [final_force(vs[i]) for i in picked]
    scipy_s = time.perf_counter() - t
    scipy_cpu = (time.process_time() - c) / len(picked)
    scipy_per_run = scipy_s / len(picked)
    diff = max(abs(forces[j] - runs[i].summary["final"]["f_m"]) for j, i in enumerate(picked))
    print(f"scipy LSODA loop: {len(picked)} ramps {scipy_s:.2f} s = {scipy_per_run * 1e3:.3f} ms per ramp;"
          f" sedof 2 threads {two / n * 1e6:.1f} us per ramp: {scipy_per_run / (two / n):.0f}x;"
          f" 1 thread: {scipy_per_run / (one / n):.0f}x; largest |F_M difference| {diff:.2e} N"
          f" (of {np.max(forces):.2f} N)")
    print(f"CPU time per ramp: scipy {scipy_cpu * 1e3:.3f} ms, sedof {one_cpu / n * 1e6:.1f} us (1 thread),"
          f" {two_cpu / n * 1e6:.1f} us (2 threads): {scipy_cpu / (one_cpu / n):.0f}x, {scipy_cpu / (two_cpu / n):.0f}x"
          f" (load average now: {os.getloadavg()[0]:.2f})")


def numpy_figure():
    sc = sedof.Scenario.load(REPO / "bench" / "scenarios" / "tetanus-1s.json")
    sedof.run(sc)
    py = best(lambda: sedof.run(sc)["f_m"], 7)
    exe = REPO / "target" / "release" / "sedof"
    cmd = [str(exe), "run", str(REPO / "bench" / "scenarios" / "tetanus-1s.json"), "--no-output", "-q"]
    subprocess.run(cmd, check=True)
    cli = best(lambda: subprocess.run(cmd, check=True), 7)
    print(f"numpy: 1 s at 10 kHz into numpy {py * 1e3:.1f} ms; CLI --no-output process {cli * 1e3:.1f} ms:"
          f" {py / cli:.2f}x")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--scipy-runs", type=int, default=1000)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--only", choices=["overhead", "many", "numpy"])
    a = ap.parse_args()
    if a.only in (None, "overhead"):
        overhead(a.calls)
    if a.only in (None, "many"):
        many(a.runs, a.scipy_runs)
    if a.only in (None, "numpy"):
        numpy_figure()


if __name__ == "__main__":
    main()
