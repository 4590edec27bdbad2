"""sedof.Scenario: load, dict, set, to_dict, and ScenarioError with the CLI's problems."""

import json

import pytest

import sedof
from conftest import REPO, cli


def test_load_by_path_and_by_shipped_name_is_the_same_scenario():
    by_path = sedof.Scenario.load(REPO / "scenarios" / "quick-release.json")
    by_name = sedof.Scenario.load("quick-release")
    assert by_path.to_dict() == by_name.to_dict()
    assert by_name.name == "quick-release" and by_name.duration == 0.35
    assert "quick-release" in sedof.scenarios() and "guenther2007/quickrelease-200" in sedof.scenarios()


def test_a_dict_round_trips_through_to_dict():
    sc = sedof.Scenario.load("isometric-tetanus")
    again = sedof.Scenario(sc.to_dict())
    assert again.to_dict() == sc.to_dict()
    raw = json.loads((REPO / "scenarios" / "isometric-tetanus.json").read_text())
    assert sedof.Scenario(raw).to_dict() == sc.to_dict()


def test_set_returns_a_new_checked_scenario_and_keeps_the_old():
    sc = sedof.Scenario.load("quick-release")
    edited = sc.set("muscle.r_pde", 0.05)
    assert edited.to_dict()["muscle"]["r_pde"] == 0.05
    assert sc.to_dict()["muscle"]["r_pde"] == 0.2
    assert sedof.run(edited, outputs="summary").summary["final"] != sedof.run(sc, outputs="summary").summary["final"]


def test_problems_are_the_cli_problems_with_path_value_and_rule():
    sc = sedof.Scenario.load("quick-release")
    with pytest.raises(sedof.ScenarioError) as e:
        sc.set("muscle.r_pde", -3.0)
    assert e.value.problems == [("muscle.r_pde", "-3.0", e.value.problems[0][2])]
    # The CLI lists the same problem, as `path = value: rule`.
    p = cli("run", "quick-release", "--set", "muscle.r_pde=-3.0", "--no-output", check=False)
    assert p.returncode == 2
    path, value, rule = e.value.problems[0]
    assert f"{path} = {value}: {rule}" in p.stderr
    assert isinstance(e.value, ValueError)


def test_every_problem_of_a_dict_is_listed_at_once():
    raw = sedof.Scenario.load("quick-release").to_dict()
    raw["duration"] = -1
    raw["muscle"]["f_ae_max"] = "thirty"
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.Scenario(raw)
    paths = [p[0] for p in e.value.problems]
    assert "duration" in paths and "muscle.f_ae_max" in paths
    assert all(isinstance(x, str) for p in e.value.problems for x in p)


def test_a_file_that_is_not_json_names_the_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "duration": NaN}')
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.Scenario.load(bad)
    assert len(e.value.problems) == 1
    path, value, rule = e.value.problems[0]
    assert path == "duration" and "NaN" in value and rule
    assert "not valid JSON" in str(e.value)


def test_a_missing_file_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="nor is it a shipped scenario"):
        sedof.Scenario.load(tmp_path / "missing.json")


def test_a_bad_set_path_is_a_scenario_error():
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.Scenario.load("quick-release").set("muscle..r_pde", 1.0)
    assert e.value.problems and "empty part" in e.value.problems[0][2]


def test_non_json_values_are_refused_with_their_type():
    with pytest.raises(TypeError, match="not JSON"):
        sedof.Scenario.load("quick-release").set("muscle.r_pde", object())
    with pytest.raises(TypeError, match="must be a dict"):
        sedof.Scenario("quick-release")


def test_numpy_scalars_are_plain_numbers():
    np = pytest.importorskip("numpy")
    a = sedof.Scenario.load("quick-release").set("output.rate", np.int64(500))
    b = sedof.Scenario.load("quick-release").set("output.rate", 500)
    assert a.to_dict() == b.to_dict()


def test_no_equilibrium_is_a_scenario_error_without_field_problems():
    # A 100 N/m SE carries 5 N at the whole 60 mm muscle length; the active AE pulls 30 N.
    sc = sedof.Scenario.load("quick-release").set("muscle.serial.stiffness", 100.0)
    with pytest.raises(sedof.ScenarioError, match="no isometric equilibrium") as e:
        sedof.run(sc)
    assert e.value.problems == []
    p = cli("run", "quick-release", "--set", "muscle.serial.stiffness=100", "--no-output", check=False)
    assert p.returncode == 2 and "no isometric equilibrium" in p.stderr
