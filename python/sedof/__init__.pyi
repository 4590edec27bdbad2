"""Type stubs of the sedof package (the native module sedof._sedof); see docs/python.md.
python/tests/test_api.py checks that they name what the module has, with the same
parameters and defaults."""

import os
from typing import Any, Callable, Iterable, Literal, Mapping, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
ScenarioLike = Union["Scenario", dict[str, Any], PathLike]
Progress = Union[bool, Callable[[int, int], Any], None]

class ScenarioError(ValueError):
    """The scenario could not be read, checked, edited or set up."""

    problems: list[tuple[str, str, str]]
    """(path, value, rule) of every problem, in the order `sedof run` lists them."""
    index: Optional[int]
    """In run_many and map_runs: the position of the scenario in the input."""

class SolverError(RuntimeError):
    """A run stopped before its duration."""

    kind: str
    """The core's name of the run error: step_size_underflow, length_collapse,
    negative_se_length, pushing_force, non_finite_state, hatze_range, step_budget,
    wall_time_budget, solver_failure."""
    time: Optional[float]
    """Simulation time in s at which the run stopped."""
    partial: Optional["Run"]
    """The run up to the failure (its samples and summary); None for sensitivities."""
    index: Optional[int]
    """In run_many only: the position of the failed scenario in the input."""

class Scenario:
    """A checked scenario (the format `sedof schema` prints)."""

    def __init__(self, data: dict[str, Any]) -> None:
        """Checks a dict in the scenario format; raises ScenarioError."""
    def __eq__(self, other: object) -> bool:
        """Equal resolved forms (to_dict())."""
    def __hash__(self) -> int: ...
    @staticmethod
    def load(path: PathLike) -> "Scenario":
        """Reads a scenario file, or a shipped scenario by name (`"quick-release"`)."""
    def set(self, path: str, value: Any) -> "Scenario":
        """A new checked scenario with the dotted field set (`--set PATH=VALUE`)."""
    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario (defaults filled in)."""
    @property
    def name(self) -> str: ...
    @property
    def duration(self) -> float:
        """Duration in s."""
    @property
    def warnings(self) -> list[str]: ...

class Run:
    """What one run produced: columns as float64 arrays, summary, events."""

    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        """The column `name` (CSV column names: "t", "f_m", ...), NaN where undefined."""
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int:
        """Number of samples (0 for outputs="summary")."""
    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Time in s."""
    @property
    def columns(self) -> list[str]: ...
    @property
    def units(self) -> list[tuple[str, str]]:
        """(column, SI unit) pairs in column order."""
    @property
    def summary(self) -> dict[str, Any]:
        """What `sedof run --json` prints (for a file read back: its metadata)."""
    @property
    def events(self) -> list[dict[str, Any]]:
        """Events: kind, t, jump, work, loss."""
    def to_pandas(self) -> Any:
        """The columns as a pandas.DataFrame indexed by t, units in df.attrs["units"]."""
    def write_mcap(
        self,
        path: PathLike,
        *,
        encoding: Literal["protobuf", "json"] = "protobuf",
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        record_timing: bool = False,
    ) -> None:
        """The MCAP file `sedof run -o` writes, byte for byte."""
    def write_csv(self, path: PathLike) -> None:
        """The CSV `sedof run --csv` writes, byte for byte."""

class Sensitivities:
    """A run's samples and their derivatives with respect to scenario paths
    (`sedof.run(..., sensitivities=[...])`)."""

    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Sample times in s, shape (samples,)."""
    @property
    def columns(self) -> list[str]:
        """Column names: the last axis of values and derivatives."""
    @property
    def directions(self) -> list[str]:
        """The scenario paths: the first axis of derivatives."""
    @property
    def values(self) -> npt.NDArray[np.float64]:
        """The samples, shape (samples, columns)."""
    @property
    def derivatives(self) -> npt.NDArray[np.float64]:
        """d column / d path, shape (directions, samples, columns)."""
    @property
    def steps(self) -> int:
        """Accepted steps of the integration."""
    @property
    def headers(self) -> list[str]:
        """The derivative columns `sedof run --sensitivity` writes,
        `d(column)/d(path) [unit]`, path by path, then column by column."""
    def __getitem__(self, column: str) -> npt.NDArray[np.float64]:
        """A column of values over the samples."""
    def __contains__(self, column: str) -> bool: ...
    def __len__(self) -> int:
        """Number of samples."""
    def derivative(self, path: str, column: str) -> npt.NDArray[np.float64]:
        """d column / d path over the samples."""
    def to_pandas(self) -> dict[str, Any]:
        """{"value": DataFrame of the samples, path: DataFrame of its derivatives, ...}
        (each indexed by t; needs pandas)."""

@overload
def run(
    scenario: ScenarioLike,
    *,
    outputs: Literal["samples", "summary"] = "samples",
    rate: Optional[float] = None,
    method: Optional[str] = None,
    sensitivities: None = None,
) -> Run:
    """Runs a scenario; raises ScenarioError, SolverError, KeyboardInterrupt. With
    sensitivities (scenario paths), returns the run with forward sensitivities; a path
    that cannot be differentiated raises ValueError naming it and why."""
@overload
def run(
    scenario: ScenarioLike,
    *,
    outputs: Literal["samples"] = "samples",
    rate: Optional[float] = None,
    method: Optional[str] = None,
    sensitivities: Sequence[str],
) -> Sensitivities: ...

def run_many(
    scenarios: Iterable[ScenarioLike],
    *,
    threads: Optional[int] = None,
    outputs: Literal["samples", "summary"] = "samples",
    errors: Literal["raise", "return"] = "raise",
    progress: Progress = None,
) -> list[Union[Run, BaseException]]:
    """Runs scenarios in parallel on Rust threads; results in input order (with
    errors="return", a failed run's exception in its place)."""

class Analytic(dict[str, Any]):
    """sedof analytic --json, with to_pandas()."""
    def to_pandas(self) -> Any: ...

class Hill(dict[str, Any]):
    """sedof hill --json, with to_pandas()."""
    def to_pandas(self) -> Any: ...

class Fit(dict[str, Any]):
    """sedof fit --json, with to_pandas()."""
    def to_pandas(self, table: Literal["params", "records"] = "params") -> Any: ...

class Validation(dict[str, Any]):
    """sedof validate --json, with to_pandas()."""
    def to_pandas(self) -> Any: ...

def scenarios() -> list[str]:
    """The names of the scenarios compiled into sedof."""

def analytic(
    scenario: Optional[ScenarioLike] = None,
    *,
    kappa: Optional[float] = None,
    f_ae_max: Optional[float] = None,
    d_pde_max: Optional[float] = None,
    r_pde: Optional[float] = None,
    f_m0: Optional[float] = None,
    c_h0: Optional[float] = None,
) -> Analytic:
    """The closed forms (Eqs. 13-15, 22-25) as `sedof analytic --json` prints them."""

def hill(
    scenario: ScenarioLike,
    *,
    mode: Literal["isotonic", "isovelocity", "both"] = "both",
    points: int = 12,
    paper_kappa: Optional[float] = None,
    settle_window: Optional[float] = None,
    settle_rtol: Optional[float] = None,
    max_duration: Optional[float] = None,
    threads: Optional[int] = None,
) -> Hill:
    """Steady-state sweeps and Hill's fit as `sedof hill --json` prints them."""

def fit(
    scenario: PathLike,
    data: Sequence[PathLike],
    params: Sequence[str],
    *,
    bounds: Optional[Mapping[str, tuple[float, float]]] = None,
    sets: Optional[Sequence[str]] = None,
    lift_off: bool = False,
    max_iterations: int = 30,
    threads: Optional[int] = None,
    weights: Literal["noise", "equal"] = "noise",
    profile: bool = False,
    profile_points: int = 9,
    uncertainty: Literal["wald", "block-bootstrap"] = "wald",
    replicates: int = 200,
    seed: int = 1,
) -> Fit:
    """Fits scenario parameters to measured records as `sedof fit --json` prints it
    (`profiles` added when `profile` is true); bad input raises ScenarioError."""

def validate() -> Validation:
    """The validation suite's table as `sedof validate --json` prints it."""

def read_mcap(path: PathLike) -> Run:
    """A file `sedof run` wrote (MCAP in either encoding, or its CSV), every value as
    written; `summary` holds the source, encoding and the MCAP metadata."""
