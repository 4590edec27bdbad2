"""sedof from Python: the three-element muscle model of Günther & Schmitt on the same
Rust core as the ``sedof`` command line.

>>> import sedof
>>> run = sedof.run(sedof.Scenario.load("quick-release"))
>>> run["f_m"].max()  # a float64 numpy array, one value per output sample

Names follow the command line and the scenario format: ``Scenario.load`` reads what
``sedof run`` reads, ``Scenario.set`` is ``--set``, ``run(..., rate=, method=)`` are
``--rate`` and ``--set solver.method=``, ``Run.summary`` is ``sedof run --json``, and
``Run.write_mcap`` / ``Run.write_csv`` write the files ``sedof run -o/--csv`` writes, byte
for byte; ``run(..., sensitivities=[paths])`` returns the samples with their derivatives
with respect to those scenario paths (``Sensitivities``). See docs/python.md.
"""

from ._sedof import (
    Run,
    Scenario,
    ScenarioError,
    Sensitivities,
    SolverError,
    __version__,
    analytic,
    fit,
    hill,
    read_mcap,
    run,
    run_many,
    scenarios,
    validate,
)

__all__ = [
    "Run",
    "Scenario",
    "ScenarioError",
    "Sensitivities",
    "SolverError",
    "__version__",
    "analytic",
    "fit",
    "hill",
    "read_mcap",
    "run",
    "run_many",
    "scenarios",
    "validate",
]
