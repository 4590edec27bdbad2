"""Shared helpers of the Python tests: the sedof binary these tests compare with, and
the CLI's CSV read back as float64 columns (Python's float() is correctly rounded, and
the CSV holds the shortest text of each double, so the values come back bit for bit)."""

import csv
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def sedof_bin() -> pathlib.Path:
    """The release binary of this checkout (or $SEDOF_BIN)."""
    path = pathlib.Path(os.environ.get("SEDOF_BIN", REPO / "target" / "release" / "sedof"))
    assert path.is_file(), f"{path}: build it first (cargo build --release) or set SEDOF_BIN"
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
