"""SolverError: every run error kind a scenario can reach, with the CLI's kind and time,
and the partial run holding every sample before the failure (as the CLI's CSV does)."""

import numpy as np
import pytest

import sedof
from conftest import cli, cli_json, read_csv, same_bits

STEP_PAST_SLACK = {
    "name": "step-past-slack",
    "duration": 0.5,
    "muscle": {
        "f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
        "force_length": {"law": "bell", "l_opt": 0.05,
                         "ascending": {"width": 0.35, "exponent": 3.0},
                         "descending": {"width": 0.35, "exponent": 1.5}},
        "serial": {"law": "toe_linear", "slack_length": 0.01, "du_nll": 0.0425, "du_l": 0.017, "df0": 10.0},
    },
    "activation": {"type": "ramps", "points": [[0.0, 0.0], [0.1, 1.0]]},
    "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.3, -0.02]]},
    "output": {"rate": 1000},
}

# (kind, shipped scenario, --set overrides): each reaches its kind on any machine (the
# runs are deterministic: no kind here depends on timing).
CASES = [
    ("step_budget", "isometric-tetanus", {"solver.max_steps": 40}),
    ("length_collapse", "quick-release", {"duration": 1}),
    ("pushing_force", "quick-release", {"muscle.serial_damping": {"d_se_max": 0.1, "r_se": 0.01}}),
    # atol = 1e-30 on states of order 1e-2 m and 1 J: the tolerance asks for more digits
    # than double precision holds, and at the release (t = 0.2 s) dopri5's step falls
    # below what t resolves.
    ("step_size_underflow", "quick-release",
     {"solver.method": "dopri5", "solver.rtol": 1e-14, "solver.atol": 1e-30, "output.rate": 1000}),
    # Hatze's rho has its pole at l_AE / l_opt = k = 2.9: stretching the tetanised muscle
    # at 50 mm/s carries l_AE from 49 mm past k * l_opt = 145 mm (at t = 2.87 s).
    ("hatze_range", "isometric-tetanus-hatze",
     {"duration": 3.0, "output.rate": 1000,
      "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.1, "velocity": 0.05}}),
    # A subnormal R_PDE (1e-310), which the checker accepts: c_h0 = A_rel^2 (Eqs. 23-25)
    # underflows to 0 and l_M,max (Eq. 15, growing as 1/R_PDE) overflows to infinity, so
    # the maintenance heat rate in the state derivative (Eq. 22) is 0 * inf = NaN, and
    # BDF's Newton iterations fail on the first step (t = 0; the partial run holds the
    # initial sample).
    ("solver_failure", "quick-release", {"solver.method": "bdf", "muscle.r_pde": 1e-310, "output.rate": 1000}),
]


def same_cells(column, csv_column):
    """A Run column against the CLI's CSV column: the finite values bit for bit, and NaN
    exactly where the CSV has an empty cell (the CSV cannot carry a NaN's bits: the
    solver_failure case computes its maintenance heat rate as 0 * inf, a NaN with the
    sign bit set, which the CSV writes as an empty cell like any other)."""
    nan = np.isnan(column)
    return bool(np.array_equal(nan, np.isnan(csv_column))) and same_bits(column[~nan], csv_column[~nan])


def scenario_with(name, sets):
    sc = sedof.Scenario.load(name)
    for path, value in sets.items():
        sc = sc.set(path, value)
    return sc


def set_args(sets):
    import json

    return [a for p, v in sets.items() for a in ("--set", f"{p}={json.dumps(v)}")]


@pytest.mark.parametrize("kind,name,sets", CASES, ids=[c[0] for c in CASES])
def test_a_failed_run_raises_the_cli_kind_with_time_and_partial_run(tmp_path, kind, name, sets):
    with pytest.raises(sedof.SolverError) as e:
        sedof.run(scenario_with(name, sets))
    err = e.value
    assert err.kind == kind
    out = tmp_path / "partial.csv"
    theirs = cli_json("run", name, *set_args(sets), "--no-output", "--csv", str(out), "-q", code=3)
    assert theirs["error"]["kind"] == kind
    assert err.time == theirs["error"]["t"]
    assert err.partial.summary["status"] == "failed"
    assert err.partial.summary["error"] == theirs["error"]
    csv = read_csv(out)
    assert 0 < len(err.partial) == len(csv["t"]) < err.partial.summary["expected_samples"]
    # Every sample of the partial run lies at or before the failure, on the output grid.
    assert err.partial.t[-1] <= err.time
    for col, values in csv.items():
        assert same_cells(err.partial[col], values), col
    assert isinstance(err, RuntimeError) and "t = " in str(err)
    # The partial run writes the CLI's partial CSV, byte for byte.
    err.partial.write_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == out.read_bytes()


def test_negative_se_length_from_a_dict():
    with pytest.raises(sedof.SolverError) as e:
        sedof.run(sedof.Scenario(STEP_PAST_SLACK))
    assert e.value.kind == "negative_se_length"
    assert e.value.time == 0.3
    assert abs(e.value.partial.t[-1] - 0.299) < 1e-9


def test_wall_time_budget():
    sc = sedof.Scenario.load("isometric-tetanus").set("solver.max_wall_time", 1e-7)
    with pytest.raises(sedof.SolverError) as e:
        sedof.run(sc)
    assert e.value.kind == "wall_time_budget"
    assert e.value.time is not None and e.value.time >= 0.0


def test_run_many_raises_the_first_failure_in_input_order_with_its_index():
    good = sedof.Scenario.load("quick-release")
    bad = scenario_with("isometric-tetanus", {"solver.max_steps": 40})
    with pytest.raises(sedof.SolverError) as e:
        sedof.run_many([good, good, bad, good, bad], threads=2)
    assert e.value.index == 2 and e.value.kind == "step_budget"


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="outputs"):
        sedof.run("quick-release", outputs="everything")
    with pytest.raises(sedof.ScenarioError):
        sedof.run("quick-release", method="euler")
    with pytest.raises(sedof.ScenarioError):
        sedof.run("quick-release", rate=-5)
    with pytest.raises(ValueError, match="threads"):
        sedof.run_many(["quick-release"], threads=0)
    with pytest.raises(TypeError):
        sedof.run(42)


def test_run_many_names_a_scenario_without_an_initial_state_by_index():
    good = sedof.Scenario.load("quick-release")
    bad = good.set("muscle.serial.stiffness", 100.0)
    with pytest.raises(sedof.ScenarioError, match="no isometric equilibrium") as e:
        sedof.run_many([good, bad, good], threads=2)
    assert e.value.index == 1 and e.value.problems == []
