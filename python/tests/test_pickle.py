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
