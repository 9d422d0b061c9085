"""Benchmark of the batch runner: runs per second on the local and the Ray backend, Ray's overhead per run.

    .venv/bin/python bench/scale.py [--runs 200] [--jobs 2] [--run-time 0.5]

The same ``--runs`` short runs (``batch_run.run_one``, Test A, the three approaches in turn, participants in
turn, ``--run-time`` seconds of simulated cell each, parameters resolved once as the study does) through
``batch_runner.run_batch`` on ``local`` (a pool of ``--jobs`` processes) and on ``ray`` (a local Ray
instance with ``--jobs`` CPUs, started before the timing: its start-up is reported apart as
``ray_init_s``). Writes build/bench/scale.json: per backend ``wall_s`` and ``runs_per_s``, the Ray overhead
per run in ms ((ray wall - local wall) / runs, with and without the start-up), and ``load_average`` before
and after (os.getloadavg: the machine's 2 cores are shared, so read the figures with it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "bench"
RUNS = 200  # the measure (issue 17)
RUN_TIME_S = 0.5  # simulated cell per run: 10 supervisor cycles, about 0.1 s of CPU on this machine


def specs(runs: int, run_time_s: float) -> list:
    """``runs`` short, distinct runs (the study's participants and approaches in turn)."""
    from ssm_bringup.batch_run import RunSpec
    from ssm_bringup.study_plan import resolve_parameters

    return resolve_parameters(
        [
            RunSpec(test="A", approach=1 + i % 3, participant=i % 27, camera_seed=i, max_time_s=run_time_s)
            for i in range(runs)
        ]
    )


def timed(backend: str, work: list, jobs: int, out: Path) -> dict:
    """Wall time and rate of one backend over ``work`` (results to ``out/<backend>.jsonl``)."""
    from ssm_bringup.batch_run import run_one
    from ssm_bringup.batch_runner import run_batch

    start = time.perf_counter()
    records = run_batch(run_one, work, backend=backend, jobs=jobs, results_path=out / f"{backend}.jsonl")
    wall_s = time.perf_counter() - start
    failed = sum(not r.ok for r in records)
    return {"wall_s": wall_s, "runs_per_s": len(work) / wall_s, "failed": failed}


def ray_figures(work: list, jobs: int, out: Path) -> dict:
    """The Ray backend on a local instance started (and timed) here, then shut down."""
    from ssm_bringup.batch_runner import connect_ray, import_ray

    ray = import_ray(local=True)
    start = time.perf_counter()
    connect_ray(ray, None, jobs)
    init_s = time.perf_counter() - start
    try:
        figures = timed("ray", work, jobs, out)
    finally:
        ray.shutdown()
    return {**figures, "ray_init_s": init_s}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=RUNS)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--run-time", type=float, default=RUN_TIME_S, help="simulated seconds per run")
    args = parser.parse_args()
    if args.runs < 1 or args.jobs < 1 or args.run_time <= 0:
        parser.error("--runs and --jobs must be >= 1, --run-time > 0")
    load_before = os.getloadavg()
    work = specs(args.runs, args.run_time)
    out = OUT / "scale"
    out.mkdir(parents=True, exist_ok=True)
    local = timed("local", work, args.jobs, out)
    ray = ray_figures(work, args.jobs, out)
    extra_s = ray["wall_s"] - local["wall_s"]
    figures = {
        "runs": args.runs,
        "jobs": args.jobs,
        "run_time_s": args.run_time,
        "local": local,
        "ray": ray,
        "ray_overhead_per_run_ms": 1000.0 * extra_s / args.runs,
        "ray_overhead_per_run_with_init_ms": 1000.0 * (extra_s + ray["ray_init_s"]) / args.runs,
        "load_average": {"before": list(load_before), "after": list(os.getloadavg())},
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}",
    }
    (OUT / "scale.json").write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    for k, v in figures.items():
        print(f"{k}: {v}")
    print(f"wrote {OUT / 'scale.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
