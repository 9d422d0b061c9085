"""Shared helpers of the study tests: one-cycle versions of the paper's tasks (10 s instead of 30 s)."""

from __future__ import annotations

from pathlib import Path

import yaml

from panda_sim_bridge.tasks import task_path


def short_task(tmp: Path, name: str = "test_A") -> str:
    """The packaged task ``name`` with one cycle instead of three, written to ``tmp``; returns its path."""
    doc = yaml.safe_load(task_path(name).read_text())
    doc["name"] = f"{name}_one_cycle"
    doc["cycles"] = 1
    path = tmp / f"{name}_one_cycle.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)
