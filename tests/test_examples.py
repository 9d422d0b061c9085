"""The examples run as a user runs them (a fresh interpreter of the project's venv) and print what they say."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_example(name: str) -> str:
    """stdout of ``examples/<name>`` run with this interpreter (the venv's python under ``make test``)."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name)], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    return done.stdout


def test_one_cycle_prints_the_decision_stop_time_and_zones() -> None:
    from ssm_bringup.config import config_path
    from ssm_supervisor.params import load_params

    stop_time = load_params(config_path("optimal")).stop_time
    out = run_example("one_cycle.py")
    decision = re.search(r"^decision: (\w+) \(state (\w+);", out, re.MULTILINE)
    assert decision, out
    assert decision.group(1) in ("clear", "stop"), out  # a fault would mean the example's inputs are unusable
    t_s = re.search(r"^t_s: ([0-9.]+) s \(approach optimal, solver exact,", out, re.MULTILINE)
    assert t_s, out
    assert stop_time.t_s_min_s <= float(t_s.group(1)) <= max(stop_time.t_s_wc_s, stop_time.t_s_extend_max_s)
    zones = dict(re.findall(r"^zone (\w+): r_sz = ([0-9.]+) m$", out, re.MULTILINE))
    assert list(zones) == ["base", "upper_arm", "forearm", "hand"], out
    assert all(float(r) > 0.125 for r in zones.values()), out  # r_sz = r_v + S_p > r_v
