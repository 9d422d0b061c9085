"""Benchmarks idle and under load (issue 16): the same measurement twice, the second with busy loops.

``idle_and_loaded(measure)`` runs ``measure()`` (a function returning a dict of figures) once on the machine
as it is, then again with ``busy`` processes that spin on the cores (started before and killed by their pid
after the measurement), and returns ``{"idle": ..., "loaded": ..., "busy_loops": busy}``. Every half
carries ``load_average`` (os.getloadavg() before and after it). "idle" means no busy loop of ours: the
figures are only as idle as the machine was, which ``load_average.before`` shows.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

BUSY_LOOPS = 2  # issue 16: "under two busy loops" (the machine has 2 cores)


@contextmanager
def busy_loops(n: int) -> Iterator[list[int]]:
    """``n`` processes spinning in a busy loop for the duration of the block; their pids."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


def idle_and_loaded(measure: Callable[[], dict], busy: int = BUSY_LOOPS) -> dict:
    """``measure()`` idle, then with ``busy`` busy loops (module docstring)."""
    out: dict = {"busy_loops": busy}
    for key, n in (("idle", 0), ("loaded", busy)):
        print(f"--- {key} ({n} busy loops) ---", flush=True)
        before = list(os.getloadavg())
        with busy_loops(n):
            figures = measure()
        figures["load_average"] = {"before": before, "after": list(os.getloadavg())}
        out[key] = figures
    return out
