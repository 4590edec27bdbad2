"""Sobol global sensitivity of the median piglet muscle (seed paper, Section 3.1) to six
parameters, with the runs on a Dask cluster (sedof.dask.map_runs).

Outputs, each a function of the six parameters:
  v_peak   peak shortening velocity after a quick release against a hanging mass (m/s),
           from the samples of a run (inertial protocol, activation 1)
  t_half   isometric rise time to half force: from the excitation's onset to the first
           time F_M reaches F_AE,max / 2 (s; linear between samples), from a run with
           first-order activation dynamics
  A_rel    Hill's A_rel = R_PDE / (1 - R_PDE), and
  v_max    l_M,max = F_AE,max / (D_PDE,max R_PDE) (m/s): sedof.analytic (equilibrium
           closure, Eq. C.1)

Parameters, uniform on +-20 % around the shipped scenarios' values (the ranges are
printed with the results; see docs/python.md, "Beyond one machine").

    python examples/sensitivity.py                    # N = 1024: 14 336 samples, 28 672 runs
    python examples/sensitivity.py --n 32 --out s.svg
    python examples/sensitivity.py --scheduler tcp://scheduler:8786   # a running cluster

Needs: pip install "./python[dask]" SALib matplotlib.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time

import numpy as np

import sedof
import sedof.dask

# name, scenario path, shipped value, unit (a path a scenario lacks is left out of it)
PARAMETERS = [
    ("f_ae_max", "muscle.f_ae_max", 30.0, "N"),
    ("d_pde_max", "muscle.d_pde_max", 1000.0, "N*s/m"),
    ("r_pde", "muscle.r_pde", 0.2, "1"),
    ("k_se", "muscle.serial.stiffness", 30000.0, "N/m"),
    ("tau_act", "activation_dynamics.tau_act", 0.01, "s"),
    ("mass", "protocol.mass", 0.5, "kg"),
]
SPREAD = 0.2
OUTPUTS = [
    ("v_peak", "quick release: peak shortening velocity", "m/s"),
    ("t_half", "isometric: rise time to half force", "s"),
    ("A_rel", "analytic: A_rel", "1"),
    ("v_max", "analytic: l_M,max", "m/s"),
]

MUSCLE = {
    "f_ae_max": 30.0,
    "d_pde_max": 1000.0,
    "r_pde": 0.2,
    "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
}
RELEASE = 0.01
"""The quick release: held at 60 mm (the run starts in isometric equilibrium at full
activation) and released at 10 ms; the peak comes within about 10 ms of the release, so
60 ms of run cover it with room for the slowest parameters."""
QUICK_RELEASE = {
    "name": "sensitivity-quick-release",
    "duration": 0.06,
    "muscle": MUSCLE,
    "activation": 1.0,
    "protocol": {"type": "inertial", "length": 0.06, "release": RELEASE, "mass": 0.5},
}
ONSET = 0.01
"""The isometric twitch: excitation 1 from 10 ms through first-order activation
dynamics (tau_deact and q_min as shipped); half force comes about 20 ms later, 150 ms of
run leave room for the slowest parameters (a run that never reaches it is an error)."""
ISOMETRIC = {
    "name": "sensitivity-isometric",
    "duration": 0.15,
    "muscle": MUSCLE,
    "excitation": {"type": "steps", "points": [[0.0, 0.0], [ONSET, 1.0]]},
    "activation_dynamics": {"type": "first_order", "tau_act": 0.01, "tau_deact": 0.04, "q_min": 0.01},
    "protocol": {"type": "isometric", "length": 0.06},
}


def problem() -> dict:
    """The SALib problem: six parameters, uniform on +-SPREAD around the shipped values."""
    return {
        "num_vars": len(PARAMETERS),
        "names": [p[0] for p in PARAMETERS],
        "bounds": [[v * (1 - SPREAD), v * (1 + SPREAD)] for _, _, v, _ in PARAMETERS],
    }


def with_values(base: dict, row) -> dict:
    """`base` with the parameters of one sample row set (those its protocol has)."""
    d = copy.deepcopy(base)
    for (_, path, _, _), value in zip(PARAMETERS, row):
        *parents, leaf = path.split(".")
        node = d
        for key in parents:
            node = node.get(key)
            if node is None:
                break
        if node is not None and leaf in node:
            node[leaf] = float(value)
    return d


def peak_shortening_velocity(run: sedof.Run) -> float:
    """The largest shortening velocity (m/s, positive) after the release."""
    after = run.t >= RELEASE
    return float(-np.min(run["v_m"][after]))


def half_force_time(run: sedof.Run) -> float:
    """Time from the excitation's onset until F_M first reaches F_AE,max / 2 (s; linear
    between the two samples around it)."""
    f, t = run["f_m"], run.t
    target = 0.5 * f_ae_max_of(run)
    above = np.nonzero(f >= target)[0]
    if len(above) == 0 or above[0] == 0:
        raise ValueError(f"the force never crossed {target} N after t = 0 (max {f.max()} N)")
    i = above[0]
    t_cross = t[i - 1] + (target - f[i - 1]) * (t[i] - t[i - 1]) / (f[i] - f[i - 1])
    return float(t_cross - ONSET)


def f_ae_max_of(run: sedof.Run) -> float:
    """F_AE,max of the run's muscle, read from the run: on the plateau force-length law
    (the default) the AE force is the activation times F_AE,max, so f_ae / q of the last
    sample (q near 1 there)."""
    return float(run["f_ae"][-1] / run["q"][-1])


def scenarios(samples: np.ndarray) -> tuple[list[dict], list[dict]]:
    """The quick-release and the isometric scenario of every sample row (the mass only
    exists in the first, tau_act only in the second)."""
    return [with_values(QUICK_RELEASE, r) for r in samples], [with_values(ISOMETRIC, r) for r in samples]


def closed_forms(quick: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """A_rel and l_M,max of every sample's muscle from sedof.analytic (the closed forms
    of the equilibrium closure, Eq. C.1, at the scenario's operating point; microseconds
    each, so computed here, not shipped)."""
    forms = [sedof.analytic(sedof.Scenario(d)) for d in quick]
    return np.array([f["a_rel"] for f in forms]), np.array([f["v_max"] for f in forms])


def connect(scheduler: str | None, workers: int):
    """A Client of the cluster at `scheduler`, or of a new LocalCluster (processes)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    return Client(cluster), cluster


def chart(results: dict, names: list[str], path: str) -> None:
    """First-order and total indices of every output as bars with their confidence
    intervals, one panel per output."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(OUTPUTS), figsize=(3.2 * len(OUTPUTS), 3.4), sharey=True)
    x = np.arange(len(names))
    for ax, (key, title, _) in zip(axes, OUTPUTS):
        si = results[key]
        ax.bar(x - 0.2, si["S1"], 0.4, yerr=si["S1_conf"], capsize=2, label="first order $S_1$")
        ax.bar(x + 0.2, si["ST"], 0.4, yerr=si["ST_conf"], capsize=2, label="total $S_T$")
        ax.set_xticks(x, names, rotation=60, fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.axhline(0.0, color="black", linewidth=0.5)
    axes[0].set_ylabel("Sobol index")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, format=os.path.splitext(path)[1].lstrip(".") or "svg")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=1024, help="Sobol base samples N (a power of 2; N * 14 samples)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster worker processes")
    ap.add_argument("--out", default="sensitivity.svg", help="bar chart (.svg or .png)")
    ap.add_argument("--seed", type=int, default=20071, help="seed of the scrambled Sobol sequence")
    args = ap.parse_args(argv)
    if args.n < 2 or args.n & (args.n - 1):
        ap.error(f"--n {args.n}: must be a power of 2 of at least 2 (Sobol sequences balance on powers of 2)")

    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample

    prob = problem()
    samples = sample.sample(prob, args.n, calc_second_order=True, seed=args.seed)
    print(f"{len(samples)} parameter samples (N = {args.n}, {prob['num_vars']} parameters, second order on)")
    for (name, path, value, unit), (lo, hi) in zip(PARAMETERS, prob["bounds"]):
        print(f"  {name:10s} {path:30s} {lo:g} .. {hi:g} {unit} (shipped {value:g})")

    started = time.perf_counter()
    client, cluster = connect(args.scheduler, args.workers)
    try:
        quick, iso = scenarios(samples)
        threads = sum(client.nthreads().values())
        print(f"cluster: {len(client.nthreads())} workers, {threads} threads ({client.scheduler.address})")
        t0 = time.perf_counter()
        v_peak = np.array(sedof.dask.map_runs(client, quick, outputs="samples", reduce=peak_shortening_velocity))
        t_half = np.array(sedof.dask.map_runs(client, iso, outputs="samples", reduce=half_force_time))
        ran = time.perf_counter() - t0
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    a_rel, v_max = closed_forms(quick)
    print(f"{2 * len(samples)} runs in {ran:.1f} s on the cluster ({time.perf_counter() - started:.1f} s in all)")

    values = {"v_peak": v_peak, "t_half": t_half, "A_rel": a_rel, "v_max": v_max}
    results = {}
    names = prob["names"]
    for key, title, unit in OUTPUTS:
        y = values[key]
        results[key] = analyze.analyze(prob, y, calc_second_order=True, seed=args.seed)
        si = results[key]
        print(f"\n{title} [{unit}]: mean {y.mean():.6g}, sd {y.std():.3g}, range {y.min():.6g} .. {y.max():.6g}")
        print(f"  {'parameter':10s} {'S1':>8s} {'+-95%':>7s} {'ST':>8s} {'+-95%':>7s}")
        for j, n in enumerate(names):
            print(f"  {n:10s} {si['S1'][j]:8.3f} {si['S1_conf'][j]:7.3f} {si['ST'][j]:8.3f} {si['ST_conf'][j]:7.3f}")
    chart(results, names, args.out)
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
