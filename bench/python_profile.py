#!/usr/bin/env python3
"""A driver for instruction-count profiles of run_many (docs/benchmarks.md, "Python
package (issue 20)"): N of bench/python_bench.py's 0.3 s ramps, outputs="summary", on
one thread. Instruction counts do not depend on the machine's load, unlike times.

    valgrind --tool=callgrind --callgrind-out-file=cg.out python3 bench/python_profile.py 200
    callgrind_annotate --inclusive=yes cg.out | grep -E "sedof|ode_solvers|summary"

The extension keeps its symbols (function names; no line tables), which is enough to
split the cost between the core's driver, the integrator, the problem set-up, the
summary and the binding.
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import python_bench  # noqa: E402

import sedof  # noqa: E402


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    base = python_bench.ramp_scenario()
    scenarios = [base.set("protocol.velocity", v) for v in python_bench.velocities(n)]
    runs = sedof.run_many(scenarios, threads=1, outputs="summary")
    steps = sum(r.summary["solver"]["steps"] for r in runs)
    evals = sum(r.summary["solver"]["rhs_evals"] for r in runs)
    print(f"{n} ramps: {steps / n:.1f} accepted steps and {evals / n:.1f} RHS evaluations per ramp")


if __name__ == "__main__":
    main()
