"""Arguments of the wrong kind get messages that name the argument; NaN and
infinities are refused as the CLI refuses them, naming the field; every function
takes the same kinds of scenario (dicts included)."""

import numpy as np
import pytest

import sedof


@pytest.fixture
def qr():
    return sedof.Scenario.load("quick-release")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -np.inf, np.float64("nan")])
def test_nan_and_infinities_in_set_raise_scenario_error_naming_the_field(qr, value):
    with pytest.raises(sedof.ScenarioError, match=r"muscle\.r_pde = (NaN|-?Infinity): must be a finite number") as e:
        qr.set("muscle.r_pde", value)
    (path, shown, rule), = e.value.problems
    assert path == "muscle.r_pde" and shown in ("NaN", "Infinity", "-Infinity") and "finite" in rule


def test_nan_inside_a_dict_names_its_path(qr):
    d = qr.to_dict()
    d["muscle"]["serial"]["stiffness"] = np.nan
    with pytest.raises(sedof.ScenarioError, match=r'<dict "quick-release">: muscle\.serial\.stiffness = NaN') as e:
        sedof.Scenario(d)
    assert e.value.problems[0][:2] == ("muscle.serial.stiffness", "NaN")
    with pytest.raises(sedof.ScenarioError, match=r"protocol\.x = Infinity"):
        qr.set("protocol", {**qr.to_dict()["protocol"], "x": float("inf")})


@pytest.mark.parametrize(
    "call, kind, words",
    [
        (lambda: sedof.run_many(["quick-release"], threads=-1), ValueError, "threads = -1: must be at least 1"),
        (lambda: sedof.run_many(["quick-release"], threads=0), ValueError, "threads = 0"),
        (lambda: sedof.run_many(["quick-release"], threads=10**6), ValueError, "threads = 1000000: must be at most 1024"),
        (lambda: sedof.run_many(["quick-release"], threads="2"), TypeError, "threads = '2': must be a whole number"),
        (lambda: sedof.run_many(["quick-release"], threads=True), TypeError, "threads = True"),
        (lambda: sedof.hill("isotonic-clamp", threads=-1), ValueError, "threads = -1"),
        (lambda: sedof.hill("isotonic-clamp", points=-1), ValueError, "points = -1: must be at least"),
        (lambda: sedof.fit("scenarios/guenther2007", "x.dat", ["muscle.f_ae_max"]), TypeError,
         "data = 'x.dat': must be a list of paths, not one str"),
        (lambda: sedof.fit("scenarios/guenther2007", ["x.dat"], "muscle.f_ae_max"), TypeError,
         "params = 'muscle.f_ae_max': must be a list of str"),
        (lambda: sedof.fit("scenarios/guenther2007", [3], ["p"]), TypeError, r"data\[0\] = 3: must be a path"),
        (lambda: sedof.fit("scenarios/guenther2007", ["x.dat"], ["p"], bounds=[1, 2]), TypeError, "bounds = "),
        (lambda: sedof.fit("scenarios/guenther2007", ["x.dat"], ["p"], bounds={"p": 3}), TypeError,
         "must be a pair"),
        (lambda: sedof.fit("scenarios/guenther2007", ["x.dat"], ["p"], max_iterations=-2), ValueError,
         "max_iterations = -2"),
        (lambda: sedof.Scenario.load("quick-release").set(3, 1.0), TypeError, "path = 3: must be a str"),
        (lambda: sedof.analytic(kappa="0.1"), TypeError, "kappa = '0.1': must be a number, not str"),
        (lambda: sedof.analytic(r_pde=[0.1]), TypeError, "r_pde = "),
        (lambda: sedof.run("quick-release", sensitivities="muscle.f_ae_max"), TypeError,
         "sensitivities = 'muscle.f_ae_max': must be a list of str"),
        (lambda: sedof.run_many("quick-release"), TypeError, "scenarios: must be a list of scenarios, not one str"),
        (lambda: sedof.run_many({"name": "x"}), TypeError, "not one dict"),
        (lambda: sedof.run_many(["quick-release"], errors="ignore"), ValueError, 'errors = "ignore"'),
        (lambda: sedof.run(42), TypeError, "expected a sedof.Scenario, a dict"),
    ],
)
def test_arguments_of_the_wrong_kind_are_named(call, kind, words):
    with pytest.raises(kind, match=words):
        call()


def test_a_differentiable_path_this_scenario_lacks_says_so():
    with pytest.raises(ValueError, match=r"this scenario has no field muscle\.closure\.kappa.*gearing") as e:
        sedof.run("quick-release", sensitivities=["muscle.closure.kappa"])
    assert "supported" not in str(e.value)
    geared = sedof.Scenario.load("gearing-median-piglet")
    s = sedof.run(geared, sensitivities=["muscle.closure.kappa"])
    assert s.directions == ["muscle.closure.kappa"]
    with pytest.raises(ValueError, match="not a differentiable parameter"):
        sedof.run("quick-release", sensitivities=["name"])


def test_run_run_many_and_map_runs_take_the_same_dicts(qr):
    d = qr.to_dict()
    one = sedof.run(d, outputs="summary")
    many = sedof.run_many([d, qr, "quick-release"], outputs="summary")
    assert one.summary["final"] == many[0].summary["final"] == many[1].summary["final"] == many[2].summary["final"]
    with pytest.raises(sedof.ScenarioError, match=r'(?s)scenarios\[1\]: <dict "quick-release">: .*muscle\.r_pde = -1\.0'):
        sedof.run_many([d, {**d, "muscle": {**d["muscle"], "r_pde": -1.0}}])


def test_a_failed_run_names_its_scenario(qr):
    d = dict(qr.to_dict(), name="my-weak-run", solver={"max_steps": 40})
    with pytest.raises(sedof.SolverError, match=r'^<dict "my-weak-run">: step budget'):
        sedof.run(d)
    with pytest.raises(sedof.SolverError, match=r'^scenarios\[1\] \(<dict "my-weak-run">\): step budget') as e:
        sedof.run_many([qr, d], outputs="summary")
    assert e.value.index == 1
