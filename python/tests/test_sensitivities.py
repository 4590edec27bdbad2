"""sedof.run(..., sensitivities=[...]): the core's run with forward sensitivities, as
labelled numpy arrays, checked against central differences of two plain runs."""

import numpy as np
import pytest

import sedof

PATHS = ["muscle.f_ae_max", "muscle.serial.stiffness"]


def tight(name: str) -> sedof.Scenario:
    """A shipped scenario at tolerances where central differences resolve the derivative."""
    return sedof.Scenario.load(name).set("solver.rtol", 1e-11).set("solver.atol", 1e-14)


def test_arrays_have_labelled_axes_and_the_values_are_the_run():
    sc = tight("quick-release")
    s = sedof.run(sc, sensitivities=PATHS)
    assert isinstance(s, sedof.Sensitivities)
    n, c = len(s), len(s.columns)
    assert s.directions == PATHS
    assert s.values.shape == (n, c) and s.derivatives.shape == (2, n, c) and s.t.shape == (n,)
    assert s.values.dtype == np.float64 and s.derivatives.dtype == np.float64
    assert "f_m" in s and "t" not in s and s.steps > 0
    plain = sedof.run(sc)
    assert np.array_equal(s.t, plain.t), "the same output grid"
    # Integrated separately (dopri5 on state and sensitivities), so equal to the tolerance.
    assert np.max(np.abs(s["f_m"] - plain["f_m"])) < 1e-6 * np.max(np.abs(plain["f_m"]))
    k, col = s.directions.index("muscle.serial.stiffness"), s.columns.index("l_se")
    assert np.array_equal(s.derivative("muscle.serial.stiffness", "l_se"), s.derivatives[k, :, col])
    frames = s.to_pandas()
    assert list(frames) == ["value", *PATHS]
    assert list(frames["value"].columns) == s.columns
    assert frames["value"].index.name == "t" and np.array_equal(frames["value"].index.to_numpy(), s.t)
    assert np.array_equal(frames["muscle.f_ae_max"]["f_m"].to_numpy(), s.derivative("muscle.f_ae_max", "f_m"))


def test_a_derivative_equals_central_differences_of_two_runs():
    sc = tight("quick-release")
    path, x = "muscle.f_ae_max", sc.to_dict()["muscle"]["f_ae_max"]
    h = 1e-4 * x
    up, down = sedof.run(sc.set(path, x + h)), sedof.run(sc.set(path, x - h))
    s = sedof.run(sc, sensitivities=[path])
    for column in ["f_m", "l_se", "v_m"]:
        fd = (up[column] - down[column]) / (2 * h)
        d = s.derivative(path, column)
        scale = np.max(np.abs(fd))
        assert scale > 0, column
        assert np.max(np.abs(d - fd)) < 1e-5 * scale, f"{column}: {np.max(np.abs(d - fd)) / scale:e}"


def test_bad_paths_and_options_are_refused_with_the_reason():
    with pytest.raises(ValueError, match=r"muscle\.closure\.kappa"):
        sedof.run("quick-release", sensitivities=["muscle.closure.kappa"])
    with pytest.raises(ValueError, match=r"muscle\.nope"):
        sedof.run("quick-release", sensitivities=["muscle.nope"])
    with pytest.raises(ValueError, match="at least one"):
        sedof.run("quick-release", sensitivities=[])
    with pytest.raises(ValueError, match="summary"):
        sedof.run("quick-release", outputs="summary", sensitivities=["muscle.f_ae_max"])
    with pytest.raises(TypeError):
        sedof.run("quick-release", sensitivities="muscle.f_ae_max")
    s = sedof.run("quick-release", sensitivities=["muscle.f_ae_max"])
    with pytest.raises(KeyError, match="muscle.r_pde"):
        s.derivative("muscle.r_pde", "f_m")
    with pytest.raises(KeyError, match="not a column"):
        s["nope"]


def test_the_columns_are_those_of_the_command_line(tmp_path):
    """Issue 34: `sedof run --sensitivity` writes the same derivatives under the names of
    `Sensitivities.headers`, path by path, after the plain columns."""
    import csv

    from conftest import cli

    out = tmp_path / "s.csv"
    cli("run", "quick-release", "--no-output", "-q", "--csv", str(out), "--sensitivity", ",".join(PATHS))
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    s = sedof.run(sedof.Scenario.load("quick-release"), sensitivities=PATHS)
    first = len(rows[0]) - len(s.headers)
    assert rows[0][first:] == s.headers
    assert "d(f_m)/d(muscle.f_ae_max) [1]" in s.headers
    cli_values = np.array([[float(c) for c in r[first:]] for r in rows[1:]])
    mine = s.derivatives.transpose(1, 0, 2).reshape(len(s), -1)
    assert np.array_equal(cli_values, mine)
