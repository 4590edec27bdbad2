"""The `sedof` console command that `pip install ./python` installs: the command line's
own main (every subcommand, message and exit code of the binary), found beside this
interpreter, with no Rust build of its own."""

import json
import pathlib
import subprocess
import sys

import sedof
from conftest import cli, sedof_bin


def test_the_command_is_installed_beside_the_interpreter_and_is_a_python_entry_point():
    path = sedof_bin()
    assert path.parent == pathlib.Path(sys.executable).parent
    # pip's console-script launcher: a Python file, not a compiled binary from target/
    assert path.read_bytes()[:2] == b"#!" and b"sedof.__main__" in path.read_bytes()


def test_run_json_is_the_package_summary_but_for_the_wall_time():
    p = cli("run", "quick-release", "--no-output", "--json", "-q")
    theirs = json.loads(p.stdout)
    mine = dict(sedof.run("quick-release", outputs="summary").summary)
    theirs.pop("wall_time_s"), mine.pop("wall_time_s")
    assert mine == theirs


def test_exit_codes_and_messages_are_the_binarys(tmp_path):
    bad = cli("run", "quick-release", "--set", "muscle.r_pde=-3", "--no-output", check=False)
    assert bad.returncode == 2 and "muscle.r_pde" in bad.stderr
    missing = cli("bogus", check=False)
    assert missing.returncode == 2 and "unrecognized subcommand" in missing.stderr
    failed = cli("run", "isometric-tetanus", "--set", "solver.max_steps=40", "--no-output", "-q", check=False)
    assert failed.returncode == 3
    version = cli("--version")
    assert version.stdout.strip() == f"sedof {sedof.__version__}"


def test_every_subcommand_is_there_and_output_is_complete_through_a_pipe(tmp_path):
    listed = json.loads(cli("scenarios", "--json").stdout)
    assert sorted(s["name"] for s in listed) == sorted(sedof.scenarios())
    lines = cli("scenarios").stdout.splitlines()
    assert len(lines) == len(sedof.scenarios()) and lines[-1].strip(), "the last line arrived"
    schema = json.loads(cli("schema").stdout)
    assert schema["properties"]["duration"]
    cli("run", "quick-release", "-o", str(tmp_path / "qr.mcap"), "-q")
    assert "channels" in cli("inspect", str(tmp_path / "qr.mcap")).stdout.lower()
    helps = cli("--help").stdout
    for sub in ("run", "inspect", "plot", "paper", "compare", "fit", "hill", "analytic", "validate", "serve", "schema"):
        assert f"  {sub}" in helps, sub


def test_python_dash_m_sedof_is_the_same_command():
    p = subprocess.run([sys.executable, "-m", "sedof", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == f"sedof {sedof.__version__}"
