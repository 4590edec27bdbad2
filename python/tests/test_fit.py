"""sedof.fit(): the same document as `sedof fit --json` (one small, fast fit on a
quick-release record), and bad input refused with the field, value and rule."""

import pytest

import sedof
from conftest import REPO, cli_json, records

FOLDER = str(REPO / "scenarios" / "guenther2007")


@pytest.fixture
def qr_record():
    """A quick-release record of the measured data ($D), or the test is skipped."""
    path = records() / "quickrelease" / "34_quickrelease_piglet_guenther1000.dat"
    if not path.is_file():
        pytest.skip(f"{path}: not among the records in $D")
    return path


def test_fit_is_the_cli_document(qr_record):
    mine = sedof.fit(
        FOLDER,
        [qr_record],
        ["muscle.f_ae_max", "muscle.d_pde_max"],
        bounds={"muscle.d_pde_max": (300.0, 3000.0)},
        max_iterations=4,
    )
    theirs = cli_json(
        "fit", FOLDER, str(qr_record), "--param", "muscle.f_ae_max", "--param", "muscle.d_pde_max",
        "--bounds", "muscle.d_pde_max=300:3000", "--max-iterations", "4", "-q",
    )
    assert mine == theirs
    assert [p["path"] for p in mine["params"]] == ["muscle.f_ae_max", "muscle.d_pde_max"]
    assert mine["rms_after"] < mine["rms_before"]
    assert len(mine["covariance"]) == 2 and mine["correlation"][0][0] == 1.0
    assert mine["weights"] == "noise" and mine["after"][0]["noise"] > 0


def test_fit_with_a_profile_is_the_cli_document(qr_record):
    kw = dict(sets=["muscle.d_pde_max=800"], weights="equal", max_iterations=3)
    mine = sedof.fit(FOLDER, [qr_record], ["muscle.f_ae_max"], profile=True, profile_points=3, **kw)
    theirs = cli_json(
        "fit", FOLDER, str(qr_record), "--param", "muscle.f_ae_max", "--set", "muscle.d_pde_max=800",
        "--weights", "equal", "--max-iterations", "3", "--profile", "--profile-points", "3", "-q",
    )
    assert mine == theirs
    (prof,) = mine["profiles"]
    # The grid's points, then the refits of the root search for each end (issue 34).
    assert prof["path"] == "muscle.f_ae_max" and len(prof["points"]) >= 3
    assert prof["lower"] < prof["optimum"] < prof["upper"] and prof["flat"] is False


def test_fit_refuses_bad_input_naming_field_value_and_rule(tmp_path):
    record = tmp_path / "x_isometric_100.dat"
    record.write_text("time\tforce\n0.0\t0.0\n1.0\t20\n")
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.fit(FOLDER, [record], ["muscle.d_pde_mx"])
    (field, value, rule), = e.value.problems
    assert (field, value) == ("params", "muscle.d_pde_mx") and 'did you mean "muscle.d_pde_max"' in rule
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.fit(FOLDER, [record], ["muscle.f_ae_max"], bounds={"muscle.f_ae_max": (5.0, 1.0)})
    assert e.value.problems[0][0] == "bounds" and "need finite LO < HI" in e.value.problems[0][2]
    with pytest.raises(sedof.ScenarioError) as e:
        sedof.fit(FOLDER, [record], ["muscle.f_ae_max"], max_iterations=0)
    assert e.value.problems == [("max_iterations", "0", "must be >= 1")]
    with pytest.raises(ValueError, match="weights"):
        sedof.fit(FOLDER, [record], ["muscle.f_ae_max"], weights="loud")
    with pytest.raises(sedof.ScenarioError, match="no scenario"):
        sedof.fit(str(tmp_path), [record], ["muscle.f_ae_max"])
    bad = tmp_path / "bad_isometric_100.dat"
    bad.write_text("time\tforce\n0.1\n")
    with pytest.raises(sedof.ScenarioError, match="line 2"):
        sedof.fit(FOLDER, [bad], ["muscle.f_ae_max"])


def test_a_block_bootstrap_fit_is_the_cli_document(qr_record):
    """Issue 34: the bootstrap section (seeded) and the stationarity and model-comparison
    entries are the command line's."""
    mine = sedof.fit(
        FOLDER, [qr_record], ["muscle.f_ae_max"], max_iterations=4,
        uncertainty="block-bootstrap", replicates=20, seed=5,
    )
    theirs = cli_json(
        "fit", FOLDER, str(qr_record), "--param", "muscle.f_ae_max", "--max-iterations", "4", "-q",
        "--uncertainty", "block-bootstrap", "--replicates", "20", "--seed", "5",
    )
    assert mine == theirs
    assert mine["bootstrap"]["seed"] == 5 and mine["bootstrap"]["replicates"] == 20
    assert mine["n_params"] == 1 and mine["n_points"] == mine["after"][0]["points"]
    for key in ("gradient_norm", "stationary", "rss", "aic", "bic", "on_bound", "warnings"):
        assert key in mine
    with pytest.raises(ValueError, match="replicates = 3"):
        sedof.fit(FOLDER, [qr_record], ["muscle.f_ae_max"], uncertainty="block-bootstrap", replicates=3)
