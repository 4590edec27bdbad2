"""sedof.run against the command line: the same scenario gives the same numbers, bit for
bit, and the same files, byte for byte."""

import math

import numpy as np
import pytest

import sedof
from conftest import REPO, cli, cli_json, read_csv, same_bits


def test_every_column_equals_the_cli_csv_to_the_last_bit(quick_release_files):
    csv = read_csv(quick_release_files["csv"])
    run = sedof.run(sedof.Scenario.load(REPO / "scenarios" / "quick-release.json"))
    assert run.columns == list(csv) + ["a_m", "f_m0", "load_velocity"], "the CSV columns in order, then the MCAP-only ones"
    for name, col in csv.items():
        assert same_bits(run[name], col), name
    assert same_bits(run.t, csv["t"])
    assert len(run) == len(csv["t"]) == 3501


def test_length_steps_with_set_and_rate_equal_the_cli(tmp_path):
    out = tmp_path / "ls.csv"
    cli("run", "length-steps", "--set", "muscle.r_pde=0.2", "--rate", "2000", "--no-output", "--csv", str(out), "-q")
    csv = read_csv(out)
    run = sedof.run(sedof.Scenario.load("length-steps").set("muscle.r_pde", 0.2), rate=2000)
    for name, col in csv.items():
        assert same_bits(run[name], col), name
    assert [e["kind"] for e in run.events] and all(e["kind"] == "length_step" for e in run.events)


def test_method_is_the_solver_method_override():
    mine = sedof.run("quick-release", method="bdf", outputs="summary").summary
    theirs = cli_json("run", "quick-release", "--set", "solver.method=bdf", "--no-output", "-q")
    assert mine["solver"]["method"] == "bdf"
    assert mine["solver"] == theirs["solver"]
    assert mine["final"] == theirs["final"]


def test_columns_are_float64_arrays_that_own_no_python_objects():
    run = sedof.run("quick-release")
    f = run["f_m"]
    assert isinstance(f, np.ndarray) and f.dtype == np.float64 and f.ndim == 1
    assert f.flags["C_CONTIGUOUS"]
    # Backed by the Rust buffer the run filled (numpy does not own it: no copy was made).
    assert not f.flags["OWNDATA"] and f.base is not None
    assert run["f_m"] is not None and np.shares_memory(run["f_m"], f), "the same buffer every time"
    assert dict(run.units)["f_m"] == "N" and dict(run.units)["t"] == "s"
    with pytest.raises(KeyError, match="no such column"):
        run["nope"]
    assert "f_m" in run and "nope" not in run


def test_summary_is_the_cli_json_but_for_the_wall_time():
    mine = sedof.run("quick-release", outputs="summary")
    theirs = cli_json("run", "quick-release", "--no-output", "-q")
    a, b = dict(mine.summary), dict(theirs)
    assert isinstance(a.pop("wall_time_s"), float) and isinstance(b.pop("wall_time_s"), float)
    assert a == b
    assert mine.columns == [] and len(mine) == 0
    with pytest.raises(KeyError, match="outputs=\"summary\""):
        mine["f_m"]
    with pytest.raises(ValueError, match="kept no samples"):
        mine.write_csv("x.csv")


def test_summary_and_samples_runs_end_in_the_same_state():
    full = sedof.run("isometric-tetanus")
    short = sedof.run("isometric-tetanus", outputs="summary")
    assert full.summary["final"] == short.summary["final"]
    assert full["f_m"][-1] == short.summary["final"]["f_m"]


def test_write_mcap_and_csv_are_the_cli_files_byte_for_byte(tmp_path, quick_release_files):
    run = sedof.run(sedof.Scenario.load("scenarios/quick-release.json"))
    run.write_mcap(tmp_path / "py.mcap")
    run.write_mcap(tmp_path / "py.json.mcap", encoding="json")
    run.write_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.mcap").read_bytes() == quick_release_files["protobuf"].read_bytes()
    assert (tmp_path / "py.json.mcap").read_bytes() == quick_release_files["json"].read_bytes()
    assert (tmp_path / "py.csv").read_bytes() == quick_release_files["csv"].read_bytes()
    with pytest.raises(ValueError, match="encoding"):
        run.write_mcap(tmp_path / "x.mcap", encoding="xml")
    (tmp_path / "a-file").write_text("")
    with pytest.raises(OSError, match="write_csv"):
        run.write_csv(tmp_path / "a-file" / "x.csv")


def test_to_pandas_is_indexed_by_time_with_the_units_in_attrs():
    run = sedof.run("quick-release")
    df = run.to_pandas()
    assert df.index.name == "t" and same_bits(df.index.to_numpy(), run.t)
    assert list(df.columns) == [c for c in run.columns if c != "t"]
    assert len(df) == len(run)
    assert same_bits(df["f_m"].to_numpy(), run["f_m"])
    assert df.attrs["units"] == dict(run.units) and df.attrs["units"]["f_m"] == "N"
    assert df.attrs["units"]["t"] == "s" and df.attrs["units"]["v_m"] == "m/s"
    empty = sedof.run("quick-release", outputs="summary").to_pandas()
    assert empty.empty and empty.attrs["units"] == {}


def test_columns_are_read_only_so_one_write_cannot_change_later_reads():
    run = sedof.run("quick-release")
    first = float(run["f_m"][0])
    with pytest.raises(ValueError, match="read-only"):
        run["f_m"][0] = 99.0
    with pytest.raises(ValueError, match="read-only"):
        run.t[:] = 0.0
    assert run["f_m"][0] == first and not run["f_m"].flags.writeable
    mine = run["f_m"].copy()
    mine[0] = 99.0  # a copy is the caller's own
    assert run["f_m"][0] == first
    import pickle

    back = pickle.loads(pickle.dumps(run))
    assert not back["f_m"].flags.writeable


def test_a_nan_cell_of_the_csv_is_nan_in_the_column(quick_release_files):
    run = sedof.run("quick-release")
    k = run["kappa_eff"]
    assert np.isnan(k).any(), "kappa_eff is undefined while the muscle does not move"
    assert math.isnan(read_csv(quick_release_files["csv"])["kappa_eff"][0]) == math.isnan(k[0])
