"""Runs larger than memory raise instead of aborting the interpreter (each case in a
child process under an address-space limit, so an unbounded allocation fails the test,
not the machine), and Ctrl-C during the first numpy import is a KeyboardInterrupt."""

import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="address-space limits: Linux")

LIMITED = """
import resource, sys
def vm_size():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()
import numpy, sedof
"""


def child(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs `code` in a fresh interpreter; its last line printed is its verdict."""
    p = subprocess.run([sys.executable, "-c", LIMITED + textwrap.dedent(code)], capture_output=True, text=True,
                       timeout=timeout)
    assert p.returncode == 0, f"the child ended with {p.returncode} (an abort is -6): {p.stderr[-2000:]}"
    return p


def test_a_run_larger_than_the_address_space_is_refused_up_front_naming_duration_and_rate():
    p = child("""
        resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, resource.RLIM_INFINITY))
        sc = sedof.Scenario.load("quick-release").set("duration", 2000.0).set("output.rate", 10000.0)
        try:
            sedof.run(sc)
        except sedof.ScenarioError as e:
            print([p[0] for p in e.problems])
            print(str(e))
        # a run that keeps no samples has nothing to refuse
        print(sedof.run(sc.set("duration", 0.35), outputs="summary").summary["status"])
    """)
    paths, message, status = p.stdout.strip().splitlines()[-3:]
    assert paths == "['duration', 'output.rate']"
    assert "20000001 samples" in message and "GB" in message and "ulimit -v" in message
    assert "outputs=\"summary\"" in message
    assert status == "completed"


def test_runs_that_fit_one_by_one_but_not_together_raise_memory_error_not_abort():
    # Each run's columns take ~0.4 GB and pass the check; the address space left holds
    # one of them, so the other's allocation fails (try_reserve) and becomes MemoryError.
    p = child("""
        resource.setrlimit(resource.RLIMIT_AS, (vm_size() + 700 * 2**20, resource.RLIM_INFINITY))
        sc = sedof.Scenario.load("isometric-tetanus").set("duration", 1.2).set("output.rate", 1e6)
        out = sedof.run_many([sc, sc], threads=2, errors="return")
        print(sorted(type(x).__name__ for x in out))
        bad = [x for x in out if isinstance(x, BaseException)][0]
        print(bad)
        good = [x for x in out if not isinstance(x, BaseException)][0]
        print(len(good))
        del out, bad, good
        try:
            sedof.run_many([sc, sc], threads=2)
        except MemoryError as e:
            print("raised", e.index)
    """)
    kinds, message, length, raised = p.stdout.strip().splitlines()[-4:]
    assert kinds == "['MemoryError', 'Run']"
    assert "cannot allocate the run's columns" in message and "out of memory" in message
    assert int(length) == 1_200_001
    assert raised.startswith("raised ")


def test_ctrl_c_during_the_first_numpy_import_is_a_keyboard_interrupt():
    # A KeyboardInterrupt raised while numpy is being imported (as a Ctrl-C that lands
    # there does), the first time sedof needs an array.
    code = """
        import sys
        class Interrupting:
            def find_spec(self, name, path=None, target=None):
                if name == "numpy" or name.startswith("numpy."):
                    raise KeyboardInterrupt
                return None
        sys.meta_path.insert(0, Interrupting())
        import sedof
        assert "numpy" not in sys.modules, "import sedof does not import numpy"
        for call in (lambda: sedof.run("quick-release"), lambda: sedof.read_mcap("nope.mcap")):
            try:
                call()
            except KeyboardInterrupt:
                print("KeyboardInterrupt")
        sys.meta_path.pop(0)
        print(sedof.run("quick-release", outputs="summary").summary["status"])
    """
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "PanicException" not in p.stderr
    assert p.stdout.split() == ["KeyboardInterrupt", "KeyboardInterrupt", "completed"]
