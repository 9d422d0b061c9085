"""``ssm-safety``: the adversarial safety suite (``make safety``), writing ``build/bench/safety.json``.

    ssm-safety [--episodes 2000] [--seed 0] [--approaches optimal linear_search static]
               [--families walk_at_capsule ...] [--jobs N] [--out build/bench/safety.json]
    ssm-safety --replay FAMILY:APPROACH:SEED        # one episode's timeline, cycle by cycle

Per approach, episode i (0-based) is family ``families[i % F]`` with seed ``seed + i // F``: the same people
meet every approach. Episodes run in a process pool (multiprocessing, as ``ssm-study``), a progress line on
stderr shows episodes done/total, ETA and violations so far (``fluency_logger.contact_rule``: every contact
with the moving robot for Approaches 1-4; for Approach 5 one faster than the body region's permissible speed,
or any with the head). Exit status 0 when the suite ran (violations or not), 2 on bad options.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from ssm_bringup.batch_runner import BACKENDS, BatchError, BatchInterrupted, clock_text, run_batch
from ssm_bringup.config import ConfigError, cell_robots
from ssm_bringup.safety_scenarios import FAMILIES
from ssm_bringup.safety_suite import (
    APPROACHES,
    EpisodeSpec,
    aggregate,
    approach_params,
    run_episode,
    worst_cases,
)
from ssm_bringup.study import available_cores
from ssm_bringup.study_results import json_safe
from ssm_supervisor.robot_description import DEFAULT_ROBOT

SCHEMA = "ssm_bringup/safety/1"


def plan(
    episodes: int, seed: int, approaches: Sequence[str], families: Sequence[str], robot: str = DEFAULT_ROBOT
) -> list[EpisodeSpec]:
    """Every episode of the suite (module docstring), approach by approach, on ``robot``."""
    f = len(families)
    return [
        EpisodeSpec(families[i % f], a, seed + i // f, robot) for a in approaches for i in range(episodes)
    ]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="ssm-safety",
        description="Adversarial safety suite of the SSM cell: scripted people approaching the in-process cell; "
        "violations by the true body (six capsules plus hands): contacts with the moving robot (Approaches 1-4), "
        "or faster than the body region's permissible speed or with the head (Approach 5).",
    )
    p.add_argument("--episodes", type=int, default=2000, help="episodes per approach (default 2000)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument(
        "--approaches",
        nargs="+",
        default=list(APPROACHES),
        metavar="NAME",
        help="parameter files of ssm_bringup/config",
    )
    p.add_argument(
        "--families", nargs="+", default=list(FAMILIES), metavar="NAME", help=f"of: {' '.join(FAMILIES)}"
    )
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: the available cores)")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local processes (default) or Ray (README, Scaling out)",
    )
    p.add_argument(
        "--address", default=None, help="Ray cluster: auto, HOST:PORT or ray://... (default: local)"
    )
    p.add_argument(
        "--resume", action="store_true", help="continue from <out>.runs.jsonl: episodes already done are kept"
    )
    p.add_argument(
        "--out", default="build/bench/safety.json", help="output JSON (default build/bench/safety.json)"
    )
    p.add_argument(
        "--robot", default=DEFAULT_ROBOT, help="panda, or a robot with a layer in ssm_bringup config/robots"
    )
    p.add_argument("--replay", metavar="FAMILY:APPROACH:SEED", help="print one episode's timeline and exit")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def _check(args, parser: argparse.ArgumentParser) -> None:
    """Bad options -> parser.error (exit status 2, a message, no traceback)."""
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    unknown = [f for f in args.families if f not in FAMILIES]
    if unknown:
        parser.error(f"unknown families {unknown}; known: {', '.join(FAMILIES)}")
    if args.robot not in cell_robots():
        parser.error(f"--robot must be one of {cell_robots()}, got {args.robot!r}")
    for a in args.approaches:
        try:
            approach_params(a, args.robot)
        except (ConfigError, ValueError, OSError) as exc:
            parser.error(f"approach {a!r}: {exc}")


def _parse_replay(text: str, parser, robot: str = DEFAULT_ROBOT) -> EpisodeSpec:
    parts = text.split(":")
    if len(parts) != 3:
        parser.error(f"--replay needs FAMILY:APPROACH:SEED, got {text!r}")
    family, approach, seed = parts
    if family not in FAMILIES:
        parser.error(f"unknown family {family!r}; known: {', '.join(FAMILIES)}")
    try:
        approach_params(approach, robot)
        return EpisodeSpec(family, approach, int(seed), robot)
    except ValueError:
        parser.error(f"--replay: the seed must be an integer, got {seed!r}")
    except (ConfigError, OSError) as exc:
        parser.error(f"--replay: approach {approach!r}: {exc}")
    raise AssertionError("unreachable")


def replay(spec: EpisodeSpec, stream=None) -> int:
    """Print the episode's summary and its timeline (one line per supervisor cycle)."""
    stream = stream or sys.stdout
    r = run_episode(spec, keep_timeline=True)
    if r["crash"]:
        stream.write(r["crash"])
        return 1
    stream.write(
        f"{spec.label}: task {r['task']} from s = {r['start_s']:.3f} s "
        f"({'running' if r['running_start'] else 'at rest, waiting'}), statures {r['statures_m']}\n"
        f"contact {r['contact']} depth {r['depth_m']:.3f} m, min clearance moving {r['min_clearance_moving_m']}, "
        f"faults {r['fault_cycles']}/{r['cycles']} cycles, stops {r['stops']}\n"
    )
    for e in r["events"]:
        stream.write(f"  contact at {e['t_s']:.3f} s: {json.dumps(e)}\n")
    stream.write(
        "   t0 [s] state decision stop  t_s [s] margin [m] clear_sup [m] true_clear [m] pair               "
        "dq_max executor  reason\n"
    )
    for row in r["timeline"]:
        stream.write(
            f"{row['t0_s']:8.3f} {row['state']:5s} {row['decision']:8s} {'STOP' if row['stop_requested'] else '    '} "
            f"{row['stop_time_s']:7.3f} {_num(row['min_zone_margin_m'])} {_num(row['min_clearance_m'])} "
            f"{_num(row.get('true_clearance_m', math.nan))} {row.get('pair', ''):18s} "
            f"{row.get('joint_speed_rad_s', math.nan):6.3f} {row['executor']:9s} {row['reason'][:80]}\n"
        )
    return 0


def _num(x: float) -> str:
    return f"{x:10.3f}" if x is not None and math.isfinite(x) else f"{'-':>10s}"


class _Progress:
    """One status line: episodes done/total, elapsed, ETA, violations and crashes so far."""

    def __init__(self, total: int, enabled: bool, stream=sys.stderr):
        self.total, self.enabled, self.stream = total, enabled, stream
        self.violations = self.crashes = 0
        self.start = time.perf_counter()

    def __call__(self, done: int, r: dict) -> None:
        self.violations += int(bool(r.get("violation")))
        self.crashes += int(r.get("crash") is not None)
        if not self.enabled or (done % 10 and done != self.total):
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (self.total - done)
        self.stream.write(
            f"\r[ssm-safety] {done}/{self.total} episodes | {clock_text(elapsed)} elapsed | ETA {clock_text(eta)} | "
            f"violations {self.violations} | crashes {self.crashes}   "
        )
        if done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_all(specs: Sequence[EpisodeSpec], args, jobs: int, progress=None) -> list[dict]:
    """Every episode on the batch runner (``batch_runner.run_batch``: local processes or Ray), each appended to
    ``<out>.runs.jsonl`` as it finishes; results in ``specs`` order. An episode whose worker raised is
    recorded as a crash with its traceback (``run_episode`` already catches what the episode raises)."""
    records = run_batch(
        run_episode,
        specs,
        backend=args.backend,
        address=args.address,
        jobs=jobs,
        results_path=Path(args.out).with_suffix(".runs.jsonl"),
        resume=args.resume,
        progress=(lambda e: progress(e.done, e.record.result or _crash(e.record))) if progress else None,
    )
    return [r.result if r.ok else _crash(r) for r in records]


def _crash(record) -> dict:
    """A failed record as a crashed episode (its spec and traceback)."""
    spec = record.spec if isinstance(record.spec, dict) else {}
    return {
        "family": spec.get("family"), "approach": spec.get("approach"), "seed": spec.get("seed"),
        "crash": record.error or "failed", "contact": False, "violation": False, "cycles": 0, "fault_cycles": 0, "cpu_s": 0.0,
    }  # fmt: skip


def report(results: list[dict], args, wall_s: float, load_before, load_after, jobs: int) -> dict:
    """The content of safety.json (README, "Safety suite")."""
    cpu = sum(r["cpu_s"] for r in results)
    return {
        "schema": SCHEMA,
        "command": "ssm-safety " + " ".join(sys.argv[1:]),
        "seed": args.seed,
        "episodes_per_approach": args.episodes,
        "approaches": list(args.approaches),
        "families": list(args.families),
        "jobs": jobs,
        "wall_s": wall_s,
        "cpu_s": cpu,
        "cpu_s_per_episode": cpu / len(results) if results else 0.0,
        "load_average": {"before": list(load_before), "after": list(load_after)},
        "results": aggregate(results),
        "worst_cases": worst_cases(results),
        "violations": [
            {
                "replay": f"{r['family']}:{r['approach']}:{r['seed']}",
                "depth_m": r["depth_m"],
                "events": r["events"],
            }
            for r in results
            if r.get("violation")
        ],
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.replay:
        return replay(_parse_replay(args.replay, parser, args.robot))
    _check(args, parser)
    jobs = args.jobs or available_cores()
    specs = plan(args.episodes, args.seed, args.approaches, args.families, args.robot)
    load_before = os.getloadavg()
    start = time.perf_counter()
    try:
        results = run_all(specs, args, jobs, _Progress(len(specs), not args.quiet))
    except BatchInterrupted as exc:
        print(f"ssm-safety: {exc}; rerun with --resume", file=sys.stderr)
        return 1
    except BatchError as exc:
        parser.error(str(exc))
    wall = time.perf_counter() - start
    doc = report(results, args, wall, load_before, os.getloadavg(), jobs)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(json_safe(doc), indent=1, allow_nan=False) + "\n")
    for approach, fams in doc["results"].items():
        a = fams["all"]
        print(
            f"{approach}: {a['episodes']} episodes, {a['violations']} with a violation, {a['contacts']} with contact "
            f"(worst {a['worst_depth_m']:.3f} m, {a['permitted_contact_events']} permitted, speed ratio "
            f"{a['max_contact_speed_ratio']:.2f}), fault cycles {100 * a['fault_cycle_fraction']:.2f} %, crashes {len(a['crashes'])}"
        )
    print(f"wall {wall:.1f} s, {doc['cpu_s_per_episode']:.3f} s CPU per episode, {jobs} jobs -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
