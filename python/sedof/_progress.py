"""Progress of long batches (``run_many(..., progress=...)``, ``sedof.dask.map_runs``):
tqdm's bar where tqdm is installed, else one line on stderr, or the caller's function."""

from __future__ import annotations

import sys
import time
from typing import Any, Callable, Optional


class _Callback:
    """Calls ``f(done, total)`` each time the count of finished runs changes."""

    def __init__(self, f: Callable[[int, int], Any]):
        self.f = f
        self.last = -1

    def __call__(self, done: int, total: int) -> None:
        if done != self.last:
            self.last = done
            self.f(done, total)

    def close(self) -> None:
        pass


class _Tqdm:
    """A tqdm bar moved to the count of finished runs."""

    def __init__(self, bar: Any):
        self.bar = bar

    def __call__(self, done: int, total: int) -> None:
        if done > self.bar.n:
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        self.bar.close()


class _Line:
    """``desc: done/total runs`` on stderr, rewritten at most five times a second."""

    def __init__(self, desc: str):
        self.desc = desc
        self.shown = -1
        self.at = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done != self.shown and (done == total or now - self.at >= 0.2):
            self.shown, self.at = done, now
            sys.stderr.write(f"\r{self.desc}: {done}/{total} runs")
            sys.stderr.flush()

    def close(self) -> None:
        if self.shown >= 0:
            sys.stderr.write("\n")
            sys.stderr.flush()


def reporter(progress: Any, total: int, desc: str) -> Optional[Any]:
    """What ``progress=`` asks for: None (False or None), a bar or line (True), or the
    caller's ``f(done, total)``; each result has ``__call__(done, total)`` and
    ``close()``."""
    if progress is None or progress is False:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return _Line(desc)
        return _Tqdm(tqdm(total=total, desc=desc, unit="run"))
    if callable(progress):
        return _Callback(progress)
    raise TypeError(f"progress = {progress!r}: must be True, False or a function f(done, total)")
