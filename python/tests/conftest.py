"""Shared helpers of the Python tests: the `sedof` command these tests compare with
(the console command the package installs, beside this interpreter), the measured
records (`$D`), and the CLI's CSV read back as float64 columns (Python's float() is
correctly rounded, and the CSV holds the shortest text of each double, so the values
come back bit for bit)."""

import csv
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def sedof_bin() -> pathlib.Path:
    """The `sedof` command `pip install ./python` installed with this interpreter (in
    its environment's `bin`, else the first on PATH)."""
    beside = pathlib.Path(sys.executable).parent / "sedof"
    found = beside if beside.is_file() else shutil.which("sedof")
    assert found, "no sedof command: install the package with `pip install ./python`, which installs it"
    return pathlib.Path(found)


def records() -> pathlib.Path:
    """The measured piglet records (the folder `$D` names, as in the README's tour), or
    the test is skipped saying so."""
    d = os.environ.get("D")
    if not d:
        pytest.skip("the measured records are not available: set D to their folder (the README's tour: "
                    "export D=$(realpath ../shared/data/guenther2007))")
    path = pathlib.Path(d)
    if not (path / "quickrelease").is_dir():
        pytest.skip(f"D = {d}: no quickrelease/ folder of piglet records there")
    return path


def cli(*args: str, cwd=None, check=True) -> subprocess.CompletedProcess:
    """Runs `sedof ARGS` and returns the finished process (text output)."""
    p = subprocess.run([str(sedof_bin()), *args], cwd=cwd, capture_output=True, text=True)
    if check:
        assert p.returncode == 0, f"sedof {' '.join(args)} exited {p.returncode}: {p.stderr}"
    return p


def cli_json(*args: str, code: int = 0):
    """`sedof ARGS --json` parsed, with the exit code checked."""
    p = cli(*args, "--json", check=False)
    assert p.returncode == code, f"sedof {' '.join(args)} exited {p.returncode}, not {code}: {p.stderr}"
    return json.loads(p.stdout)


def read_csv(path) -> dict:
    """A `sedof run --csv` file as {column name: float64 array} (NaN for empty cells)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    cols = {n: np.empty(len(rows) - 1) for n in names}
    for i, row in enumerate(rows[1:]):
        for n, cell in zip(names, row):
            cols[n][i] = float(cell) if cell else np.nan
    return cols


def same_bits(a, b) -> bool:
    """Whether two float64 arrays are equal bit for bit (NaN patterns included)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture
def quick_release_files(tmp_path):
    """The CLI's CSV and both MCAP encodings of quick-release."""
    csv_path = tmp_path / "cli.csv"
    proto = tmp_path / "cli.mcap"
    js = tmp_path / "cli.json.mcap"
    cli("run", "quick-release", "-o", str(proto), "--csv", str(csv_path), "-q")
    cli("run", "quick-release", "-o", str(js), "--encoding", "json", "-q")
    return {"csv": csv_path, "protobuf": proto, "json": js}
