"""A Run crosses processes as plain data (pickle; sedof.dask.map_runs relies on it): the
same columns to the last bit, the same summary, events and units; the Run unpickled holds
its columns, not the run, so it writes no files."""

import pickle

import pytest

import sedof
from conftest import same_bits


def roundtrip(run):
    return pickle.loads(pickle.dumps(run, protocol=pickle.HIGHEST_PROTOCOL))


def test_a_pickled_run_has_the_same_columns_summary_and_events():
    run = sedof.run("quick-release")
    back = roundtrip(run)
    assert type(back) is sedof.Run
    assert back.columns == run.columns and back.units == run.units and len(back) == len(run) > 1000
    for name in run.columns:
        assert same_bits(back[name], run[name]), name
    assert back.summary == run.summary
    assert back.events == run.events and back.events[0]["kind"] == "release"
    with pytest.raises(ValueError, match="unpickled"):
        back.write_csv("never.csv")


def test_a_pickled_summary_run_keeps_no_samples():
    run = sedof.run("isometric-tetanus", outputs="summary")
    back = roundtrip(run)
    assert len(back) == 0 and back.columns == [] and "f_m" not in back
    assert back.summary == run.summary and back.summary["final"]["f_m"] == run.summary["final"]["f_m"]
    with pytest.raises(KeyError, match="kept no samples"):
        back["f_m"]


def test_a_pickled_partial_run_of_a_solver_error_survives():
    with pytest.raises(sedof.SolverError) as e:
        sedof.run(sedof.Scenario.load("isometric-tetanus").set("solver.max_steps", 40))
    back = roundtrip(e.value.partial)
    assert len(back) == len(e.value.partial) > 0
    assert same_bits(back["f_m"], e.value.partial["f_m"])
    assert back.summary["error"]["kind"] == "step_budget"


def test_a_state_that_is_not_a_run_is_refused():
    from sedof._sedof import _run_from_state

    with pytest.raises(ValueError, match="not a pickled sedof.Run"):
        _run_from_state({"names": []})


# --- errors, scenarios and sensitivities travel too (issue 33) ---

import copy  # noqa: E402
import concurrent.futures  # noqa: E402
import multiprocessing  # noqa: E402

import numpy as np  # noqa: E402


def failing():
    return sedof.Scenario.load("isometric-tetanus").set("solver.max_steps", 40)


def test_the_exceptions_are_named_as_they_are_reached():
    assert sedof.ScenarioError.__name__ == "ScenarioError" and sedof.SolverError.__name__ == "SolverError"
    assert sedof.ScenarioError.__module__ == "sedof" and issubclass(sedof.ScenarioError, ValueError)
    with pytest.raises(sedof.SolverError) as e:
        sedof.run(failing())
    assert type(e.value).__name__ == "SolverError"
    assert "SolverError" in repr(e.value) and "Py" not in repr(e.value)


def test_a_solver_error_pickles_with_kind_time_partial_and_index():
    out = sedof.run_many(["quick-release", failing()], errors="return")
    err = out[1]
    back = roundtrip(err)
    assert type(back) is sedof.SolverError and str(back) == str(err)
    assert (back.kind, back.time, back.index) == ("step_budget", err.time, 1)
    assert len(back.partial) == len(err.partial) > 0 and same_bits(back.partial["f_m"], err.partial["f_m"])


def test_a_scenario_error_pickles_with_its_problems():
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.Scenario.load("quick-release").set("muscle.r_pde", -3.0)
    back = roundtrip(e.value)
    assert type(back) is sedof.ScenarioError and back.problems == e.value.problems
    assert back.problems[0][:2] == ("muscle.r_pde", "-3.0")
    made = sedof.ScenarioError("by hand")  # the documented attributes exist on any instance
    assert list(made.problems) == [] and made.index is None and sedof.SolverError("x").partial is None


def run_failing(_):
    return sedof.run(failing())


def test_a_failed_run_in_a_process_pool_arrives_as_solver_error():
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as pool:
        with pytest.raises(sedof.SolverError) as e:
            pool.submit(run_failing, 0).result(timeout=120)
    assert e.value.kind == "step_budget" and len(e.value.partial) > 0


def test_a_scenario_pickles_copies_and_compares_by_its_resolved_content():
    sc = sedof.Scenario.load("quick-release").set("protocol.mass", 0.4)
    back = roundtrip(sc)
    assert back == sc and hash(back) == hash(sc) and back is not sc
    assert back.to_dict() == sc.to_dict() and back.name == sc.name
    assert copy.deepcopy(sc) == sc and copy.copy(sc) == sc
    # the same content however it was made; a changed field differs
    assert sedof.Scenario(sc.to_dict()) == sc
    assert sc.set("protocol.mass", 0.5) != sc and sc != "quick-release"
    assert len({sc, back, sedof.Scenario(sc.to_dict())}) == 1
    # the unpickled scenario runs as the original and writes the same attachment
    assert same_bits(sedof.run(back)["f_m"], sedof.run(sc)["f_m"])


def test_sensitivities_pickle_and_copy():
    s = sedof.run("quick-release", sensitivities=["muscle.f_ae_max"])
    back = roundtrip(s)
    assert type(back) is sedof.Sensitivities
    assert back.directions == s.directions and back.steps == s.steps and len(back) == len(s)
    assert np.array_equal(back.derivatives, s.derivatives) and np.array_equal(back.values, s.values)
    assert same_bits(back.t, s.t) and not back.values.flags.writeable
    assert copy.deepcopy(s) is s
