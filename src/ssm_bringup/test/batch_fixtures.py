"""Run functions for the batch runner tests, importable by worker processes (this folder is on sys.path)."""

from __future__ import annotations

import os
from pathlib import Path

RAY_CODE = "site-packages/ray/"  # in the command lines of Ray's Python processes (monitors, workers)
# A worker process that dies without a Python exception, as a segfault or an OOM kill would:
CRASH_EXIT_CODE = 70


def double(spec: dict) -> dict:
    """A pure run: twice the spec's x."""
    return {"x2": 2 * spec["x"]}


def crash_or_double(spec: dict) -> dict:
    """``double``, but the whole worker process exits at once for a spec with ``crash`` set."""
    if spec.get("crash"):
        os._exit(CRASH_EXIT_CODE)
    return double(spec)


def raise_or_double(spec: dict) -> dict:
    """``double``, but raising for a spec with ``fail`` set."""
    if spec.get("fail"):
        raise RuntimeError(f"run {spec['x']} failed on purpose")
    return double(spec)


def ray_processes() -> set[int]:
    """Pids of Ray's processes on this machine (GCS server, raylet, workers), from /proc."""
    pids = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            comm = (entry / "comm").read_text().strip()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if comm in ("gcs_server", "raylet") or RAY_CODE in cmdline or cmdline.startswith("ray::"):
            pids.add(int(entry.name))
    return pids
