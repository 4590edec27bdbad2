"""Ctrl-C during a long run raises KeyboardInterrupt within a fraction of a second."""

import os
import signal
import threading
import time

import pytest

import sedof
from conftest import REPO

LONG = REPO / "bench" / "scenarios" / "cycles-100s.json"


@pytest.fixture(autouse=True)
def python_handles_sigint():
    """Ctrl-C as in a notebook or a terminal: Python's own SIGINT handler installed.

    A process started in the background by a non-interactive shell (a CI runner, `cmd &`
    in a script) inherits SIGINT as ignored, and Python then leaves it ignored; these tests
    must not depend on how pytest was started."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def long_scenario():
    """The 100 s activation cycles held on to 10 000 s: about 20 s of work here."""
    return sedof.Scenario.load(LONG).set("duration", 1e4)


def interrupt_after(seconds, sent):
    def fire():
        time.sleep(seconds)
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=fire, daemon=True)
    t.start()
    return t


@pytest.mark.parametrize("many", [False, True], ids=["run", "run_many"])
def test_sigint_raises_keyboard_interrupt_within_a_fraction_of_a_second(many):
    sc = long_scenario()
    sent = []
    thread = interrupt_after(0.3, sent)
    started = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        if many:
            sedof.run_many([sc, sc, sc], threads=2, outputs="summary")
        else:
            sedof.run(sc, outputs="summary")
    raised = time.perf_counter()
    thread.join()
    assert sent, "the signal was sent"
    latency = raised - sent[0]
    assert latency < 0.25, f"KeyboardInterrupt {latency:.3f} s after SIGINT"
    assert raised - started < 2, "the run was cut short (it takes about 20 s)"


def test_after_an_interrupt_the_next_run_works():
    sent = []
    thread = interrupt_after(0.2, sent)
    with pytest.raises(KeyboardInterrupt):
        sedof.run(long_scenario(), outputs="summary")
    thread.join()
    assert sedof.run("quick-release", outputs="summary").summary["status"] == "completed"
