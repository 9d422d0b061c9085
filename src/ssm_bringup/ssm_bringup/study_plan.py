"""The study's design and its runs: tests, approaches, the cohort, each participant's seeded order of runs.

The design lives in ``data/study.yaml`` (paper sections 3.3-3.4): Test A with Approaches 1, 2 and 3, Test B
with Approaches 1 and 2, 27 participants. Each participant's runs are put in a random order seeded by
(``order_seed``, participant) as in the paper ("provided in random order", section 3.4). Runs are independent
here (nothing carries over from one run to the next), so the order only labels the runs (``RunSpec.order``)
and does not change any result; it is kept, with its seed, in the results.

Where the walker is on its path when the robot starts is drawn per run from (``start_seed``, participant,
test, approach) by default (``start: per_run``): every trial of the paper starts wherever the participant
happens to be. ``start: participant`` uses the participant's own ``path_start_fraction`` for all runs.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from human_tracker.paths import load_floor_plan
from ssm_bringup.batch_run import APPROACH_NAMES, RunSpec, supervisor_params
from ssm_bringup.config import cell_robots

DATA_FILE = Path(__file__).parent / "data" / "study.yaml"
START_MODES = ("per_run", "participant")


class StudyPlanError(ValueError):
    """An invalid study design, test name, approach or option."""


@dataclass(frozen=True)
class TestDesign:
    """One test: the robot's task, the human's path and the approaches compared on it."""

    name: str
    task: str
    path: str
    approaches: tuple[int, ...]


@dataclass(frozen=True)
class StudyDesign:
    """Everything of ``data/study.yaml``."""

    tests: dict[str, TestDesign]
    participants: int
    cohort_seed: int
    order_seed: int
    start_seed: int
    start: str
    run: dict = field(default_factory=dict)


def load_design(path: str | Path | None = None) -> StudyDesign:
    """The study design of ``data/study.yaml`` (or another file with the same keys)."""
    try:
        doc = yaml.safe_load(Path(path or DATA_FILE).read_text(encoding="utf-8"))
        names = {int(k): str(v) for k, v in doc["approaches"].items()}
        if names != APPROACH_NAMES:
            raise StudyPlanError(f"approaches must map {APPROACH_NAMES}, got {names}")
        tests = {
            str(name): TestDesign(
                str(name), str(t["task"]), str(t["path"]), tuple(int(a) for a in t["approaches"])
            )
            for name, t in doc["tests"].items()
        }
        design = StudyDesign(
            tests=tests,
            participants=int(doc["participants"]),
            cohort_seed=int(doc["cohort_seed"]),
            order_seed=int(doc["order_seed"]),
            start_seed=int(doc["start_seed"]),
            start=str(doc["start"]),
            run=dict(doc.get("run", {})),
        )
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError) as exc:
        if isinstance(exc, StudyPlanError):
            raise
        raise StudyPlanError(f"invalid study design file: {exc}") from exc
    if design.start not in START_MODES:
        raise StudyPlanError(f"start must be one of {START_MODES}, got {design.start!r}")
    return design


def session_order(participant: int, runs: list[tuple[str, int]], order_seed: int) -> list[tuple[str, int]]:
    """The participant's runs (test, approach) in their seeded random order (paper section 3.4)."""
    rng = np.random.default_rng([int(order_seed), int(participant)])
    return [runs[i] for i in rng.permutation(len(runs))]


def start_fraction(start_seed: int, participant: int, test: str, approach: int) -> float:
    """Where the walker is in its path cycle at t = 0 for one run, uniform in [0, 1), seeded."""
    rng = np.random.default_rng([int(start_seed), int(participant), zlib.crc32(test.encode()), int(approach)])
    return float(rng.uniform(0.0, 1.0))


@dataclass(frozen=True)
class PlanOptions:
    """Choices of one study invocation (CLI options of ``ssm-study``)."""

    participants: int
    tests: tuple[str, ...]
    approaches: tuple[int, ...] | None = None  # None: each test's own
    task_files: tuple[tuple[str, str], ...] = ()  # (test or "*", task YAML): replaces the test's task
    path_file: str | None = None  # floor plan YAML (human_tracker paths format)
    path_names: tuple[tuple[str, str], ...] = ()  # (test or "*", path name in the floor plan)
    params_dir: str | None = None  # folder with optimal.yaml, linear_search.yaml, static.yaml
    overrides: tuple[tuple[str, object], ...] = ()
    mode: str | None = None
    camera: bool | None = None
    cameras: int | None = None  # None: the design's run.cameras
    camera_fps: float | None = None  # None: the camera model's (human_tracker data/camera.yaml)
    max_time_s: float | None = None
    bag_root: str | None = None  # write one bag per run below this folder
    robot: str = "panda"  # the robot (its parameter files ``config/<robot>/``, its tasks in its description)


def path_min_distance_to_base_m(path_name: str, path_file: str | None = None) -> float:
    """Smallest horizontal distance [m] of a walking path (the path line, i.e. the trunk axis before the
    walker's lateral deviation) from the robot's base axis, over one cycle."""
    path = load_floor_plan(path_file).path(path_name)
    times = np.linspace(0.0, path.cycle_time_s(1.0, 1.0), 4000)
    xy = path.walk(times, 1.0, 1.0).xy_m
    return float(np.hypot(xy[:, 0], xy[:, 1]).min())


def per_test(values: tuple[tuple[str, str], ...], test: str, default: str) -> str:
    """The value given for ``test``, else the one given for every test ("*"), else ``default``."""
    by_test = dict(values)
    return by_test.get(test, by_test.get("*", default))


def approaches_run(test: TestDesign, wanted: tuple[int, ...] | None) -> tuple[int, ...]:
    """The approaches of ``test`` that the study runs: all of the design's, or those of them in ``wanted``
    (``--approaches 1 2 3``: the paper's, Approach 3 in Test A only, as in the paper)."""
    return test.approaches if wanted is None else tuple(a for a in test.approaches if a in wanted)


def plan_runs(design: StudyDesign, options: PlanOptions) -> list[RunSpec]:
    """Every run of the study, participant by participant, each participant's runs in their session order."""
    if options.participants < 1:
        raise StudyPlanError(f"need at least 1 participant, got {options.participants}")
    unknown = [t for t in options.tests if t not in design.tests]
    if unknown or not options.tests:
        raise StudyPlanError(f"unknown test(s) {unknown}; the design has {sorted(design.tests)}")
    if options.approaches is not None and any(a not in APPROACH_NAMES for a in options.approaches):
        raise StudyPlanError(f"approaches must be among {sorted(APPROACH_NAMES)}, got {options.approaches}")
    if not any(approaches_run(design.tests[t], options.approaches) for t in options.tests):
        raise StudyPlanError(
            f"no run: the tests {list(options.tests)} have none of the approaches {options.approaches}"
        )
    if options.robot not in cell_robots():
        raise StudyPlanError(f"robot must be one of {cell_robots()}, got {options.robot!r}")
    run = design.run
    camera = bool(run.get("camera", False) if options.camera is None else options.camera)
    cameras = int(run.get("cameras", 0) if options.cameras is None else options.cameras)
    # camera runs: xi includes the sensor's position uncertainty Z_d (an explicit --set zones.xi_m wins),
    # unless the skeletons carry per-keypoint bounds (cameras >= 1): the capsules grow by those instead
    sensing = (
        (("zones.xi_m", float(run["camera_position_uncertainty_m"])),)
        if camera and cameras == 0 and "camera_position_uncertainty_m" in run
        else ()
    )
    base = RunSpec(
        test="",
        approach=1,
        participant=0,
        cohort_seed=design.cohort_seed,
        path_file=options.path_file,
        overrides=sensing + tuple(options.overrides),
        mode=str(options.mode or run.get("mode", "kinematic")),
        camera=camera,
        cameras=cameras,
        camera_fps=float(options.camera_fps or 0.0),
        max_time_s=float(options.max_time_s or run.get("max_time_s", 300.0)),
        clearance_period_s=float(run.get("clearance_period_s", 0.01)),
        robot=options.robot,
    )
    specs = []
    for p in range(int(options.participants)):
        runs = [(t, a) for t in options.tests for a in approaches_run(design.tests[t], options.approaches)]
        for order, (test_name, approach) in enumerate(session_order(p, runs, design.order_seed), start=1):
            test = design.tests[test_name]
            params_file = (
                str(Path(options.params_dir) / f"{APPROACH_NAMES[approach]}.yaml")
                if options.params_dir
                else None
            )
            fraction = (
                start_fraction(design.start_seed, p, test_name, approach)
                if design.start == "per_run"
                else None
            )
            bag = (
                str(Path(options.bag_root) / f"test_{test_name}_approach{approach}_participant{p:02d}")
                if options.bag_root
                else None
            )
            specs.append(
                replace(
                    base,
                    test=test_name,
                    approach=approach,
                    participant=p,
                    task=per_test(options.task_files, test_name, test.task),
                    path=per_test(options.path_names, test_name, test.path),
                    params_file=params_file,
                    start_fraction=fraction,
                    order=order,
                    camera_seed=p,
                    bag_dir=bag,
                )
            )
    return resolve_parameters(specs)


def resolve_parameters(specs: list[RunSpec]) -> list[RunSpec]:
    """Each spec with its full flat supervisor parameters, read once per (file, overrides): a parameter file
    edited while the study runs cannot make runs differ."""
    cache: dict[tuple, tuple] = {}
    out = []
    for s in specs:
        key = (s.approach, s.robot, s.params_file, s.overrides)
        if key not in cache:
            flat = supervisor_params(s).to_ros_parameters()
            cache[key] = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in flat.items()))
        out.append(replace(s, parameters=cache[key]))
    return out
