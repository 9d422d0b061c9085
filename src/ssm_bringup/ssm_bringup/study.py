"""``ssm-study``: the paper's 27-participant study re-run in simulation, compared with its Tables V and VI.

    ssm-study --participants 27 --out build/study [--tests A B] [--jobs N] [--bags]
              [--backend local|ray] [--address auto|ray://HOST:10001] [--resume]
              [--task-file [A=]my_task.yaml] [--path-file my_floor.yaml --path [A=]my_path]
              [--params-dir my_config/] [--set stop_time.safety_factor=0.9] [--paper-results file.json]

Plans every run (``study_plan``), runs them on ``batch_runner.run_batch`` (``batch_run.run_one``, one run
per task, longest expected first; local processes or Ray), appends each finished run to ``<out>/runs.jsonl``
at once (``--resume`` continues a killed study from it), prints a progress line (runs done/total, ETA, stops
so far, contacts), then writes ``<out>/results.json`` (``study_results``), ``<out>/report.md`` and the box
plots (``study_report``). Exit status 0 when the study ran (whether or not it reproduces the paper), 1 when
some runs failed (each in results.json's ``failed_runs``) or the backend was lost (resumable), 2 on bad
options, 130 on Ctrl-C (resumable).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from panda_sim_bridge.tasks import load_task
from ssm_bringup.batch_run import APPROACH_NAMES, RunError, RunResult, RunSpec, run_one
from ssm_bringup.batch_runner import (
    BACKENDS,
    RESULTS_FILE,
    BatchInterrupted,
    Record,
    available_cores,
    clock_text,
    run_batch,
)
from ssm_bringup.batch_runner import Progress as BatchProgress
from ssm_bringup.study_plan import (
    PlanOptions,
    StudyDesign,
    StudyPlanError,
    approaches_run,
    load_design,
    path_min_distance_to_base_m,
    per_test,
    plan_runs,
)
from ssm_bringup.study_results import aggregate, json_safe, load_paper_results, run_results_from_json
from ssm_supervisor.params import PAPER_CHECK

# Expected sim time per approach relative to the nominal task, to start the longest runs first (load
# balancing only; a guess from the paper's T-TIME: Approach 3 about three times the nominal time).
_EXPECTED_LENGTH = {1: 1.2, 2: 1.4, 3: 3.0}
INTERRUPTED_EXIT = 130  # Ctrl-C: the shells' 128 + SIGINT


@dataclass(frozen=True)
class Backend:
    """Where and how the runs go (``batch_runner.run_batch`` options)."""

    name: str = "local"
    address: str | None = None
    results_path: str | Path | None = None
    resume: bool = False


def expected_length(spec: RunSpec) -> float:
    """Relative expected length of a run (``_EXPECTED_LENGTH``), to start the longest first."""
    return _EXPECTED_LENGTH.get(spec.approach, 1.0)


def run_specs(
    specs: Sequence[RunSpec],
    jobs: int,
    progress: Callable[[BatchProgress], None] | None = None,
    backend: Backend = Backend(),
) -> tuple[list[RunResult], list[Record], float]:
    """Run every spec (``batch_runner.run_batch``: in ``jobs`` processes, this one for jobs <= 1, or Ray);
    the results of the runs that finished in ``specs`` order, the failed runs' records and the wall time [s]."""
    start = time.perf_counter()
    records = run_batch(
        run_one,
        specs,
        backend=backend.name,
        address=backend.address,
        jobs=jobs,
        results_path=backend.results_path,
        resume=backend.resume,
        priority=expected_length,
        progress=progress,
    )
    runs = run_results_from_json([r.result for r in records if r.ok])
    return runs, [r for r in records if not r.ok], time.perf_counter() - start


class Progress:
    """One status line on stderr: runs done/total, elapsed, ETA, stops and contacts so far (and failed runs);
    called by ``run_batch`` after every finished run (``batch_runner.Progress``)."""

    def __init__(self, stream=sys.stderr, enabled: bool = True, specs: Sequence[RunSpec] = (), jobs: int = 1):
        self.stream, self.enabled = stream, enabled
        self.stops = self.contacts = self.failed = 0
        self.sim_s = 0.0
        self.jobs = max(int(jobs), 1)
        self.pending = [(s.test, s.approach) for s in specs]
        self.walls: dict[tuple[str, int], list[float]] = {}

    def eta_s(self, done: int, total: int, elapsed_s: float) -> float:
        """Remaining wall time: each pending run at the mean wall time of finished runs of its test and
        approach (else of all finished runs), shared by the worker processes."""
        everyone = [w for ws in self.walls.values() for w in ws]
        if not everyone:
            return float("nan")
        mean_all = sum(everyone) / len(everyone)
        left = sum(
            sum(self.walls[k]) / len(self.walls[k]) if k in self.walls else mean_all for k in self.pending
        )
        return left / self.jobs if self.pending else 0.0

    def __call__(self, event: BatchProgress) -> None:
        done, total, elapsed_s, spec = event.done, event.total, event.elapsed_s, event.record.spec
        key = (spec["test"], spec["approach"])
        if key in self.pending:
            self.pending.remove(key)
        result = event.record.result
        if result is None:
            self.failed += 1
        else:
            self.stops += int(result["counts"]["stops_engaged"])
            self.contacts += int(result["safety"].get("violations", result["safety"]["contacts"]))
            self.sim_s += float(result["sim_time_s"])
            self.walls.setdefault(key, []).append(float(result["timing"]["wall_s"]))
        if not self.enabled:
            return
        eta = self.eta_s(done, total, elapsed_s)
        last = "FAILED" if result is None else f"T-TIME {result['paper']['T_TIME_s']:.1f} s"
        line = (
            f"\r[ssm-study] {done}/{total} runs | {clock_text(elapsed_s)} elapsed | ETA {clock_text(eta)} | "
            f"stops {self.stops} | violations {self.contacts}"
            + (f" | failed {self.failed}" if self.failed else "")
            + f" | last: {spec['test']}/A{spec['approach']}/P{spec['participant']:02d} {last}"
        )
        self.stream.write(line.ljust(110))
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


def parse_overrides(items: Sequence[str]) -> tuple[tuple[str, object], ...]:
    """``name=value`` pairs (value parsed as YAML: 0.5, true, [0.1, 0.2]) for supervisor parameters."""
    out = []
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise StudyPlanError(f"--set expects name=value, got {item!r}")
        out.append((name.strip(), yaml.safe_load(value)))
    return tuple(out)


def per_test_values(items: Sequence[str], design: StudyDesign) -> tuple[tuple[str, str], ...]:
    """``TEST=value`` (a test of the design) or ``value`` (every test, key "*")."""
    out = []
    for item in items:
        test, sep, value = item.partition("=")
        out.append((test, value) if sep and test in design.tests else ("*", item))
    return tuple(out)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="ssm-study",
        description="Re-run the paper's study (27 participants, Tests A and B) in simulation and compare it "
        "with Tables V and VI.",
    )
    p.add_argument("--participants", type=int, default=None, help="participants (default: the design's 27)")
    p.add_argument("--out", default="build/study", help="output folder (results.json, report.md, PNGs)")
    p.add_argument("--tests", nargs="+", default=None, help="tests to run (default: A B)")
    p.add_argument(
        "--approaches",
        nargs="+",
        type=int,
        default=None,
        help="approaches (default: each test's, study.yaml); a test runs those of its own among them",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes (local), or the CPUs of a local Ray instance (default: available cores)",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: a process pool on this machine (default); ray: Ray tasks (README, 'Scaling out')",
    )
    p.add_argument(
        "--address",
        default=None,
        help="with --backend ray: an existing cluster ('auto', 'ray://HOST:10001'); default: start a "
        "local Ray instance with --jobs CPUs",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help=f"continue a stopped study: keep the runs recorded in <out>/{RESULTS_FILE} and run the rest "
        "(without it, that file is started anew)",
    )
    p.add_argument(
        "--task-file",
        action="append",
        default=[],
        metavar="[TEST=]FILE",
        help="task YAML (panda_sim_bridge format), for every test or for one (A=my_task.yaml)",
    )
    p.add_argument("--path-file", default=None, help="floor plan YAML (human_tracker paths format)")
    p.add_argument(
        "--path",
        dest="path_name",
        action="append",
        default=[],
        metavar="[TEST=]NAME",
        help="path name in the floor plan, for every test or for one (B=my_loop)",
    )
    p.add_argument("--params-dir", default=None, help="folder with optimal/linear_search/static.yaml")
    p.add_argument(
        "--robot",
        default="panda",
        help="the robot: panda (the paper's), or one with a layer in ssm_bringup config/robots (ur10); its "
        "own tasks test_A and test_B (docs/robots.md)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a supervisor parameter for every approach, e.g. zones.xi_m=0.1",
    )
    p.add_argument("--mode", choices=("kinematic", "dynamic"), default=None, help="simulated arm")
    p.add_argument(
        "--camera",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="skeletons through the camera model (default: the design's, on); --no-camera: true keypoints",
    )
    p.add_argument(
        "--cameras",
        type=int,
        default=None,
        help="cameras of human_tracker data/cameras.yaml (default: the design's, 2); 1: the paper's one "
        "camera, calibrated, with keypoint bounds; 0: the one camera at its true pose with the global Z_d",
    )
    p.add_argument(
        "--camera-fps",
        type=float,
        default=None,
        help="frame rate of the cameras [Hz] (default: human_tracker data/camera.yaml's, 30); with "
        "--set timing.trigger=frame, also --set timing.frame_rate_hz=<the same>",
    )
    p.add_argument(
        "--check",
        choices=("safe", "paper"),
        default="safe",
        help="safe: the project's check (zones until the next cycle, hands, tracking; default); paper: the "
        "paper's (ssm_supervisor.params.PAPER_CHECK), for the reproduction and the fluency cost",
    )
    p.add_argument("--max-time", type=float, default=None, help="time limit per run [s] (default 300)")
    p.add_argument("--bags", action="store_true", help="write one bag per run to <out>/bags/")
    p.add_argument("--design", default=None, help="study design YAML (default: ssm_bringup data/study.yaml)")
    p.add_argument(
        "--paper-results", default=None, help="the paper's Tables V/VI JSON (default: packaged copy)"
    )
    p.add_argument("--no-report", action="store_true", help="write results.json only")
    p.add_argument(
        "--from-results",
        default=None,
        metavar="RESULTS_JSON",
        help="do not run: write report.md and the figures from an existing results.json into --out",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def options_from_args(args: argparse.Namespace, design: StudyDesign) -> PlanOptions:
    return PlanOptions(
        participants=int(args.participants if args.participants is not None else design.participants),
        tests=tuple(args.tests or sorted(design.tests)),
        approaches=tuple(args.approaches) if args.approaches else None,
        task_files=per_test_values(args.task_file, design),
        path_file=args.path_file,
        path_names=per_test_values(args.path_name, design),
        params_dir=args.params_dir,
        overrides=(tuple(PAPER_CHECK.items()) if args.check == "paper" else ())
        + parse_overrides(args.overrides),
        mode=args.mode,
        camera=args.camera,
        cameras=args.cameras,
        camera_fps=args.camera_fps,
        max_time_s=args.max_time,
        bag_root=str(Path(args.out) / "bags") if args.bags else None,
        robot=args.robot,
    )


def run_study(
    options: PlanOptions,
    design: StudyDesign,
    out: Path,
    *,
    jobs: int | None = None,
    paper_results: str | None = None,
    report: bool = True,
    quiet: bool = False,
    command: str = "",
    backend: Backend | None = None,
) -> dict:
    """Plan, run, aggregate and write the study; returns the results dict (as written to results.json).
    ``backend``: where the runs go (default: local processes, the results file ``<out>/runs.jsonl``)."""
    specs = plan_runs(design, options)
    paper = load_paper_results(paper_results)
    tests = {t: approaches_run(design.tests[t], options.approaches) for t in options.tests}
    design_dict = _design_dict(design, options, tests)  # before any run: checks the task and path files
    jobs = max(1, min(int(jobs or available_cores()), len(specs)))
    backend = backend or Backend()
    if backend.results_path is None:
        backend = replace(backend, results_path=out / RESULTS_FILE)
    progress = Progress(enabled=not quiet, specs=specs, jobs=jobs)
    runs, failed, wall_s = run_specs(specs, jobs, progress, backend)
    static = next((s.parameters for s in specs if s.approach == 3), None)
    results = aggregate(runs, tests, paper, static) if runs else {}  # no statistics of no run
    sim_s = sum(r.sim_time_s for r in runs)
    design_dict["parameters"] = {
        str(a): dict(next(s.parameters for s in specs if s.approach == a))
        for a in sorted({s.approach for s in specs})
    }
    results = {
        "schema": "ssm_study_results/1",
        "command": command,
        "design": design_dict,
        **results,
        "timing": {
            "wall_s": wall_s,
            "runs": len(runs),
            "jobs": jobs,
            "sim_s": sim_s,
            "sim_to_wall": sim_s / wall_s if wall_s > 0 else None,
            "backend": backend.name,
        },
        "runs": [r.as_dict() for r in runs],
    }
    if failed:
        results["failed_runs"] = [{"spec": r.spec, "error": r.error} for r in failed]
    results = json_safe(results)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    if report and runs:
        from ssm_bringup.study_report import write_report

        write_report(results, paper, out, options=options)
    return results


def _design_dict(design: StudyDesign, options: PlanOptions, tests: dict) -> dict:
    return {
        "participants": options.participants,
        "cohort_seed": design.cohort_seed,
        "order_seed": design.order_seed,
        "start_seed": design.start_seed,
        "start": design.start,
        "robot": options.robot,
        "tests": {
            t: {
                "task": per_test(options.task_files, t, design.tests[t].task),
                "path": per_test(options.path_names, t, design.tests[t].path),
                "path_file": options.path_file,
                "nominal_s": load_task(
                    per_test(options.task_files, t, design.tests[t].task), robot=options.robot
                ).duration_s,
                "path_min_distance_to_base_m": path_min_distance_to_base_m(
                    per_test(options.path_names, t, design.tests[t].path), options.path_file
                ),
                "approaches": list(a),
            }
            for t, a in tests.items()
        },
        "approach_names": {str(k): v for k, v in APPROACH_NAMES.items()},
        "params_dir": options.params_dir,
        "overrides": {k: v for k, v in options.overrides},
        "run": {
            **design.run,
            **{
                k: v
                for k, v in (
                    ("mode", options.mode),
                    ("camera", options.camera),
                    ("cameras", options.cameras),
                    ("camera_fps", options.camera_fps),
                    ("max_time_s", options.max_time_s),
                )
                if v is not None
            },
        },
    }


def report_from_results(results_path: Path, out: Path, paper_results: str | None = None) -> int:
    """Aggregate the runs of an existing results.json again (current statistics and paper file) and write
    results.json, report.md and the box plots into ``out`` (no run)."""
    from ssm_bringup.study_report import write_report

    try:
        results = json.loads(results_path.read_text(encoding="utf-8"))
        paper = load_paper_results(paper_results)
        runs = run_results_from_json(results["runs"])
        tests = {t: tuple(d["approaches"]) for t, d in results["design"]["tests"].items()}
        for d in results["design"][
            "tests"
        ].values():  # results of older versions: from the current floor plan
            d.setdefault(
                "path_min_distance_to_base_m", path_min_distance_to_base_m(d["path"], d.get("path_file"))
            )
        static = results["design"].get("parameters", {}).get("3")
        results.update(json_safe(aggregate(runs, tests, paper, static)))
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
        path = write_report(results, paper, out)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"ssm-study: error: cannot report {results_path}: {exc}", file=sys.stderr)
        return 2
    print(f"ssm-study: wrote {out / 'results.json'} and {path}")
    return 0


def check_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Refuse option combinations argparse cannot (exit 2 with the usage)."""
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    if args.address and args.backend != "ray":
        parser.error("--address needs --backend ray")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_args(args, parser)
    if args.from_results:
        return report_from_results(Path(args.from_results), Path(args.out), args.paper_results)
    try:
        design = load_design(args.design)
        options = options_from_args(args, design)
        out = Path(args.out)
        command = "ssm-study " + " ".join(sys.argv[1:] if argv is None else argv)
        results = run_study(
            options,
            design,
            out,
            jobs=args.jobs,
            paper_results=args.paper_results,
            report=not args.no_report,
            quiet=args.quiet,
            command=command,
            backend=Backend(args.backend, args.address, resume=args.resume),
        )
    except BatchInterrupted as exc:
        print(
            f"ssm-study: error: {exc}; the finished runs are in {Path(args.out) / RESULTS_FILE}: "
            "run the same command with --resume to continue",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print(
            f"\nssm-study: interrupted; the finished runs are in {Path(args.out) / RESULTS_FILE}: "
            "run the same command with --resume to continue",
            file=sys.stderr,
        )
        return INTERRUPTED_EXIT
    except (StudyPlanError, RunError, ValueError) as exc:
        print(f"ssm-study: error: {exc}", file=sys.stderr)
        return 2
    t = results["timing"]
    where = (
        f"{t['jobs']} processes" if t["backend"] == "local" else f"Ray ({args.address or 'local instance'})"
    )
    print(
        f"ssm-study: {t['runs']} runs in {t['wall_s']:.0f} s on {where} "
        f"(simulated {t['sim_s']:.0f} s, {(t['sim_to_wall'] or 0.0):.1f}x real time)"
    )
    print(
        f"ssm-study: wrote {out / 'results.json'}"
        + ("" if args.no_report or not results["runs"] else f" and {out / 'report.md'}")
    )
    targets = results.get("targets", {"ordering": {}, "approach3_exact_ok": None, "zero_contacts": None})
    print(
        f"ssm-study: orderings reproduced: {sum(targets['ordering'].values())}/{len(targets['ordering'])}; "
        f"Approach 3 exact: {targets['approach3_exact_ok']}; zero violations: {targets['zero_contacts']}"
    )
    failed = results.get("failed_runs", [])
    for f in failed:
        print(
            f"ssm-study: FAILED {f['spec']['test']}/A{f['spec']['approach']}/P{f['spec']['participant']:02d}:"
            f" {f['error'].strip().splitlines()[-1]}",
            file=sys.stderr,
        )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
