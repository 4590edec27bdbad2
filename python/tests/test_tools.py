"""sedof.analytic() and sedof.validate(): the same documents as the CLI's --json."""

import pytest

import sedof
from conftest import cli_json


def test_analytic_defaults_are_the_cli_defaults():
    assert sedof.analytic() == cli_json("analytic")


def test_analytic_of_muscle_parameters_and_c_h0():
    mine = sedof.analytic(kappa=0.09, d_pde_max=2200.0, c_h0=0.3)
    assert mine == cli_json("analytic", "--kappa", "0.09", "--d-pde-max", "2200", "--c-h0", "0.3")
    assert mine["c_h0_source"] == "given" and mine["inputs"]["kappa"] == 0.09


def test_analytic_of_a_scenario_is_the_cli_one():
    mine = sedof.analytic(sedof.Scenario.load("isotonic-clamp").set("muscle.r_pde", 0.1))
    assert mine == cli_json("analytic", "isotonic-clamp", "--set", "muscle.r_pde=0.1")
    assert mine["scenario"] == "isotonic-clamp"
    assert sedof.analytic("isotonic-clamp")["a"] > 0


def test_analytic_refuses_bad_parameters_naming_each():
    with pytest.raises(ValueError) as e:
        sedof.analytic(kappa=1.5, f_ae_max=-1.0)
    assert "kappa = 1.5: must be in [0, 1)" in str(e.value) and "f_ae_max = -1: must be > 0" in str(e.value)
    with pytest.raises(ValueError, match="l_M,max is infinite"):
        sedof.analytic(kappa=0.0, r_pde=0.0)
    with pytest.raises(ValueError, match="c_h0 = -1: must be >= 0"):
        sedof.analytic(c_h0=-1.0)
    with pytest.raises(ValueError, match="not both"):
        sedof.analytic("isotonic-clamp", kappa=0.2)


def test_validate_is_the_cli_table():
    mine = sedof.validate()
    theirs = cli_json("validate")
    assert mine == theirs
    assert mine["passed"] is True and mine["failed"] == 0 and mine["total"] == len(mine["checks"]) > 20


def test_hill_is_the_cli_sweep_and_fit():
    mine = sedof.hill("isotonic-clamp", points=6)
    assert mine == cli_json("hill", "isotonic-clamp", "--points", "6", "-q")
    assert mine["fit"]["n_points"] >= 4 and mine["fit_error"] is None
    two = sedof.hill(sedof.Scenario.load("gearing-median-piglet"), mode="isovelocity", points=5, threads=1)
    assert two == cli_json("hill", "gearing-median-piglet", "--mode", "isovelocity", "--points", "5", "--threads", "1", "-q")


def test_hill_refuses_bad_settings():
    with pytest.raises(ValueError, match="points = 3"):
        sedof.hill("isotonic-clamp", points=3)
    with pytest.raises(ValueError, match="mode"):
        sedof.hill("isotonic-clamp", mode="sideways")
    with pytest.raises(ValueError, match="settle.rtol"):
        sedof.hill("isotonic-clamp", settle_rtol=2.0)
    with pytest.raises(ValueError, match="paper_kappa"):
        sedof.hill("isotonic-clamp", paper_kappa=1.0)
