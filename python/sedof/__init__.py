"""sedof from Python: the three-element muscle model of Günther & Schmitt on the same
Rust core as the ``sedof`` command line.

>>> import sedof
>>> run = sedof.run(sedof.Scenario.load("quick-release"))
>>> bool(run["f_m"].max() > 20)  # a read-only float64 numpy array, one value per sample
True

Names follow the command line and the scenario format: ``Scenario.load`` reads what
``sedof run`` reads, ``Scenario.set`` is ``--set``, ``run(..., rate=, method=)`` are
``--rate`` and ``--set solver.method=``, ``Run.summary`` is ``sedof run --json``, and
``Run.write_mcap`` / ``Run.write_csv`` write the files ``sedof run -o/--csv`` writes, byte
for byte; ``run(..., sensitivities=[paths])`` returns the samples with their derivatives
with respect to those scenario paths (``Sensitivities``). The package also installs the
``sedof`` command. See docs/python.md.
"""

import functools as _functools

from . import _documents
from ._documents import Analytic, Fit, Hill, Validation
from ._sedof import (
    Run,
    Scenario,
    ScenarioError,
    Sensitivities,
    SolverError,
    __version__,
    read_mcap,
    run,
    run_many,
    scenarios,
)
from ._sedof import analytic as _analytic
from ._sedof import fit as _fit
from ._sedof import hill as _hill
from ._sedof import validate as _validate


def _returning(cls, f):
    """`f` with its result as `cls` (a dict with `to_pandas`); signature and docstring
    are f's (`inspect.signature` follows `__wrapped__`)."""

    @_functools.wraps(f)
    def wrapper(*args, **kwargs):
        return cls(f(*args, **kwargs))

    wrapper.__module__ = __name__
    return wrapper


analytic = _returning(_documents.Analytic, _analytic)
hill = _returning(_documents.Hill, _hill)
fit = _returning(_documents.Fit, _fit)
validate = _returning(_documents.Validation, _validate)

__all__ = [
    "Analytic",
    "Fit",
    "Hill",
    "Run",
    "Scenario",
    "ScenarioError",
    "Sensitivities",
    "SolverError",
    "Validation",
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
