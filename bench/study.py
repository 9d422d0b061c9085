"""Benchmark of the batch study: wall time of the full study (135 runs), simulated-to-wall time ratio.

    .venv/bin/python bench/study.py [--participants N] [--jobs J] [--backends local ray]

Runs the study exactly as ``ssm-study --participants 27`` does (output in build/bench/study/: results.json,
report.md, box plots) and writes build/bench/study.json with ``wall_s``, ``runs``, ``sim_to_wall``, ``jobs``
and per-approach wall times. With ``--participants N < 27`` it measures that subset and adds
``extrapolated_full_study_wall_s`` (wall time x 27 / N, flagged ``extrapolated: true``): runs are independent
and every participant has the same five runs, so the full study scales with the number of participants.
Target (issue 9): the full study in at most 600 s on this machine (2 cores).

Each of ``--backends`` (default: local, then ray) runs the same study through ``batch_runner.run_batch``:
``local`` a pool of ``--jobs`` processes, ``ray`` a local Ray instance with ``--jobs`` CPUs (its start-up
and shutdown inside ``wall_s``; output in build/bench/study_ray/). The top-level figures are the first
backend's; ``backends`` holds each one's, ``ray_overhead_pct`` is (ray - local) / local wall time (target
issue 17: at most 15 %), ``backends_identical`` whether their runs agree on every deterministic field, and
``load_average`` is os.getloadavg() before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "bench"
FULL_PARTICIPANTS = 27
TARGET_WALL_S = 600.0
RAY_TARGET_OVERHEAD_PCT = 15.0  # issue 17


def run_backend(backend: str, participants: int, jobs: int) -> tuple[dict, dict]:
    """One study on ``backend``: its figures and its results.json content."""
    from ssm_bringup.study import Backend, run_study
    from ssm_bringup.study_plan import PlanOptions, load_design

    design = load_design()
    options = PlanOptions(participants=participants, tests=tuple(sorted(design.tests)), approaches=(1, 2, 3))
    out = OUT / ("study" if backend == "local" else f"study_{backend}")
    t0 = time.perf_counter()
    results = run_study(
        options,
        design,
        out,
        jobs=jobs,
        quiet=False,
        command=f"bench/study.py --backends {backend}",
        report=True,
        backend=Backend(backend),
    )
    return figures_of(results, time.perf_counter() - t0, participants), results


def figures_of(results: dict, total_s: float, participants: int) -> dict:
    """The benchmark figures of one study's results."""
    timing = results["timing"]
    per_approach = defaultdict(list)
    for r in results["runs"]:
        per_approach[f"test_{r['spec']['test']}_approach_{r['spec']['approach']}"].append(
            r["timing"]["wall_s"]
        )
    full = participants >= FULL_PARTICIPANTS
    figures = {
        "wall_s": timing["wall_s"],
        "wall_with_report_s": total_s,
        "runs": timing["runs"],
        "participants": participants,
        "jobs": timing["jobs"],
        "backend": timing["backend"],
        "sim_s": timing["sim_s"],
        "sim_to_wall": timing["sim_to_wall"],
        "extrapolated": not full,
        "target_wall_s": TARGET_WALL_S,
        "run_wall_s_mean": {k: sum(v) / len(v) for k, v in sorted(per_approach.items())},
        "runs_completed": sum(bool(r["completed"]) for r in results["runs"]),
    }
    if not full:
        figures["extrapolated_full_study_wall_s"] = timing["wall_s"] * FULL_PARTICIPANTS / participants
    return figures


def deterministic_runs(results: dict) -> list[dict]:
    """The runs of a results.json without their wall-clock timing."""
    return [{k: v for k, v in r.items() if k != "timing"} for r in results["runs"]]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=FULL_PARTICIPANTS)
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--backends", nargs="+", choices=("local", "ray"), default=["local", "ray"])
    args = parser.parse_args()

    from ssm_bringup.study import available_cores

    jobs = args.jobs or available_cores()
    load_before = os.getloadavg()
    per_backend, runs = {}, {}
    for backend in args.backends:
        per_backend[backend], results = run_backend(backend, args.participants, jobs)
        per_backend[backend]["load_average_after"] = list(os.getloadavg())
        runs[backend] = deterministic_runs(results)
    figures = {**per_backend[args.backends[0]], "backends": per_backend}
    if {"local", "ray"} <= set(per_backend):
        local, ray = per_backend["local"]["wall_s"], per_backend["ray"]["wall_s"]
        figures["ray_overhead_pct"] = 100.0 * (ray - local) / local
        figures["ray_target_overhead_pct"] = RAY_TARGET_OVERHEAD_PCT
        figures["backends_identical"] = runs["local"] == runs["ray"]
    figures["load_average"] = {"before": list(load_before), "after": list(os.getloadavg())}
    figures["machine"] = f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}"
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "study.json").write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    for k, v in figures.items():
        print(f"{k}: {v}")
    print(f"wrote {OUT / 'study.json'} and {OUT / 'study' / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
