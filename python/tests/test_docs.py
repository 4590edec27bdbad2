"""Every ```python block of the README and docs/python.md runs as written, in order, in
one interpreter started in an empty folder, and prints what its comments say
(python/tests/run_docs.py; needs the records in $D, matplotlib and dask)."""

import pathlib
import subprocess
import sys

import pytest

from conftest import records

RUNNER = pathlib.Path(__file__).with_name("run_docs.py")


def test_the_docs_python_blocks_run_as_written(tmp_path):
    records()
    pytest.importorskip("matplotlib", reason="the docs' examples plot with matplotlib (pip install matplotlib)")
    pytest.importorskip("distributed", reason='the docs\' Dask example needs pip install "dask[distributed]"')
    p = subprocess.run([sys.executable, str(RUNNER)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-4000:] + p.stdout[-2000:]
    summary = p.stdout.strip().splitlines()[-1]
    assert " 0 failures" in summary and "14 blocks ran" in summary, summary
