"""One run of the cell in-process: ``RunSpec`` -> ``run_one(spec)`` -> ``RunResult``, deterministic, without DDS.

The run is assembled from one module per concept:

- ``cell_loop``: ``CellLoop``, the nodes' own cores (``Supervisor``, ``RobotSim``, the tracker's
  ``SyntheticSource``) stepped together under the nodes' timing model, with ``CONSTANT_CLOCK`` for the
  supervisor's cycle budget (its docstring, and docs/design.md, "Timing model");
- ``run_recorder``: ``Recorder``, the traces the loop sees, with the fields of the ``fluency_logger.traces``
  dataclasses: joint positions and velocities at 1 kHz (R-IDLE, C-ACT-WS and the contact test use every
  tick), the supervisor's status per cycle (stop time, zone radii, clearance, decision), the task status per
  cycle and every camera frame (C-ACT-WS);
- ``clearance_probe``: ``ClearanceProbe``, the fine clearance trace: every ``clearance_period_s`` (10 ms)
  the robot capsules at the measured configuration against the participant's *true* body, as the
  supervisor's capsules (the study's contact target) and as the walker's 17 body-surface capsules;
- ``fluency_logger.metrics``: every metric, from the recorded traces, the code that computes them from a
  recorded bag (``compute_metrics``, ``contacts``, ``min_clearance_moving_m``, ``contact_events``).

This module sets a run up (parameters, participant, source), runs it and gathers its ``RunResult``; the
names above are importable from here too (``from ssm_bringup.batch_run import CellLoop, Recorder, ...``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fluency_logger.metrics import (
    MetricParams,
    compute_metrics,
    contact_events,
    contacts,
    load_metric_params,
    min_clearance_m,
    min_clearance_moving_m,
)
from fluency_logger.traces import ClearanceTrace, SafetyTrace
from human_tracker.calibration import pose_error
from human_tracker.camera import load_camera
from human_tracker.participants import DEFAULT_COHORT_SEED, participant
from human_tracker.paths import load_floor_plan
from human_tracker.sources import SyntheticSource
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_bringup.cell_loop import CONSTANT_CLOCK, CellLoop
from ssm_bringup.clearance_probe import BODY, ClearanceProbe
from ssm_bringup.config import config_path, robot_config_name
from ssm_bringup.run_recorder import Recorder
from ssm_supervisor.params import SupervisorParams, from_ros_parameters, load_params, parameter_specs
from ssm_supervisor.robot_description import DEFAULT_ROBOT
from ssm_supervisor.robot_model import RobotModel
from ssm_supervisor.supervisor import Supervisor

__all__ = [  # the run's names, and those of the modules it is assembled from (module docstring)
    "APPROACH_NAMES",
    "BODY",
    "C_ACT_WS_OF_HUMAN",
    "CONSTANT_CLOCK",
    "PAPER_METRICS",
    "CellLoop",
    "ClearanceProbe",
    "Recorder",
    "RunError",
    "RunResult",
    "RunSpec",
    "apply_overrides",
    "contact_events",
    "make_participant",
    "make_source",
    "mean_speed_override",
    "min_clearance_moving_m",
    "run_one",
    "shared_model",
    "supervisor_params",
]

# paper section 2.2 (data/study.yaml); 4: speed scaling (issue 14, ssm_supervisor.speed_scaling)
APPROACH_NAMES = {1: "optimal", 2: "linear_search", 3: "static", 4: "speed_scaling", 5: "pfl_scaling"}
PAPER_METRICS = (
    "t_s_s",
    "r_sz1_m",
    "r_sz2_m",
    "r_sz3_m",
    "r_sz4_m",
    "T_TIME_s",
    "R_IDLE_pct",
    "C_ACT_WS_pct",
    "R_STOPS_n",
)  # the rows of Tables V and VI, keys as in paper_results.json
# C-ACT-WS read as a share of the time the human is in the workspace (paper section 3.5: "... out of which
# the human intrudes at least partially"), next to fluency_logger's share of T-TIME (README, "Study").
C_ACT_WS_OF_HUMAN = "C_ACT_WS_of_human_pct"


class RunError(ValueError):
    """A run that cannot be set up: unknown approach, bad parameter override, task or path file."""


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run (JSON-friendly; ``run_one(spec)`` is a pure function of it).

    ``task``: packaged task name (``test_A``) or task YAML path (panda_sim_bridge format); ``path``: path
    name in the floor plan ``path_file`` (None: human_tracker's ``data/paths.yaml``); ``params_file``: the
    supervisor parameter file (None: ssm_bringup's file of the approach); ``overrides``: dotted supervisor
    parameter names and values applied on top; ``parameters``: the complete flat parameter set, which
    replaces file and overrides (the study resolves it once, so every run uses the same values); ``start_fraction``: where the walker is in its path cycle at
    t = 0 (None: the participant's own ``path_start_fraction``).
    """

    test: str
    approach: int
    participant: int
    cohort_seed: int = DEFAULT_COHORT_SEED
    task: str = "test_A"
    path: str = "test_A"
    path_file: str | None = None
    params_file: str | None = None
    overrides: tuple[tuple[str, Any], ...] = ()
    parameters: tuple[tuple[str, Any], ...] = ()  # the full flat parameter set (takes precedence; study_plan)
    start_fraction: float | None = None
    mode: str = "kinematic"
    camera: bool = False
    camera_seed: int = 0
    # cameras of human_tracker's data/cameras.yaml (issue 24): 0 = the single camera of camera.yaml at its
    # true pose without keypoint bounds (the study before issue 24); N >= 1: the first N, each calibrated,
    # fused, with a per-keypoint bound in every skeleton
    cameras: int = 0
    camera_fps: float = 0.0  # the camera model's frame rate [Hz]; 0: human_tracker's data/camera.yaml fps
    max_time_s: float = 300.0
    robot: str = DEFAULT_ROBOT  # the parameter files of this robot (``robot_config_name``)
    clearance_period_s: float = 0.01
    order: int = 0  # position of the run in the participant's session (1..5): reporting only
    bag_dir: str | None = None  # write a bag of the run there (None: no bag)

    @property
    def approach_name(self) -> str:
        try:
            return APPROACH_NAMES[int(self.approach)]
        except (KeyError, ValueError, TypeError):
            raise RunError(
                f"approach must be one of {sorted(APPROACH_NAMES)}, got {self.approach!r}"
            ) from None

    @property
    def label(self) -> str:
        return f"test {self.test} approach {self.approach} participant {self.participant}"

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["overrides"] = {k: v for k, v in self.overrides}
        d.pop("parameters")  # stored once per approach in the study's results
        return d


@dataclass
class RunResult:
    """Outcome of one run: the paper's metrics, safety figures, stop causes and a summary of the traces.

    ``metrics``: ``fluency_logger.metrics.RunMetrics.as_dict()``; ``paper``: the rows of Tables V/VI
    (``PAPER_METRICS`` keys); ``safety``: clearances [m] and contacts; ``stops``: counts by cause;
    ``timing``: wall-clock figures (not deterministic, excluded from ``deterministic_view``).
    """

    spec: dict
    paper: dict[str, float]
    metrics: dict
    safety: dict
    stops: dict
    counts: dict
    stop_events: list[dict]
    contact_events: list[dict]
    fault_codes: dict[str, int]  # faulted cycles by the code of their first fault (FaultCode values)
    diagnostics: dict
    timing: dict
    sim_time_s: float
    completed: bool
    error: str = ""
    bag: str = ""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def deterministic_view(self) -> dict:
        """Everything but the wall-clock timing (identical for identical specs)."""
        d = self.as_dict()
        d.pop("timing")
        return d


# ----- setup ------------------------------------------------------------------------------------------------
def supervisor_params(spec: RunSpec) -> SupervisorParams:
    """The supervisor parameters of a run: ``spec.parameters`` if given, else the approach's file, then the
    overrides (RunError if invalid)."""
    if spec.parameters:
        try:
            return from_ros_parameters(dict(spec.parameters))
        except ValueError as exc:
            raise RunError(f"{spec.label}: {exc}") from exc
    path = (
        Path(spec.params_file)
        if spec.params_file
        else config_path(robot_config_name(spec.approach_name, spec.robot))
    )
    params = load_params(path)
    if not spec.overrides:
        return params
    return apply_overrides(params, dict(spec.overrides))


def apply_overrides(params: SupervisorParams, overrides: Mapping[str, Any]) -> SupervisorParams:
    """Parameters with some dotted names replaced; ints are accepted for doubles (CLI convenience)."""
    kinds = {s.name: s.kind for s in parameter_specs()}
    flat = params.to_ros_parameters()
    for name, value in overrides.items():
        if name not in kinds:
            raise RunError(f"unknown supervisor parameter {name!r}")
        if kinds[name] == "double" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kinds[name] == "double_array" and isinstance(value, list | tuple):
            value = [float(v) for v in value]
        flat[name] = value
    try:
        return from_ros_parameters(flat)
    except ValueError as exc:
        raise RunError(f"parameter override: {exc}") from exc


def make_participant(spec: RunSpec):
    """The participant of the run, with the run's start point on the path if one is given."""
    p = participant(int(spec.participant), int(spec.cohort_seed))
    if spec.start_fraction is not None:
        p = dataclasses.replace(p, path_start_fraction=float(spec.start_fraction))
    return p


def make_source(spec: RunSpec) -> SyntheticSource:
    floor_plan = load_floor_plan(spec.path_file) if spec.path_file else None
    camera = None
    if (
        spec.camera_fps
    ):  # the camera model of data/camera.yaml at another frame rate (every camera of the rig)
        if not (math.isfinite(spec.camera_fps) and spec.camera_fps > 0):
            raise RunError(f"{spec.label}: camera_fps must be > 0, got {spec.camera_fps}")
        camera = dataclasses.replace(load_camera()[0], fps=float(spec.camera_fps))
    try:
        return SyntheticSource(
            make_participant(spec),
            spec.path,
            seed=int(spec.camera_seed),
            camera_pipeline=bool(spec.camera),
            camera=camera,
            floor_plan=floor_plan,
            cameras=int(spec.cameras) if spec.camera and spec.cameras > 0 else None,
        )
    except ValueError as exc:
        raise RunError(f"{spec.label}: {exc}") from exc


def check_frame_rate(params: SupervisorParams, source: SyntheticSource, label: str) -> None:
    """With ``timing.trigger: frame`` the supervisor's frame rate must be the camera's (RunError if not): its
    zones and watchdog are sized with that frame period (``ssm_supervisor.cycle_trigger``)."""
    timing = params.timing
    if timing.trigger == "frame" and abs(timing.frame_period_s - source.frame_period_s) > 1e-9:
        raise RunError(
            f"{label}: timing.frame_rate_hz ({timing.frame_rate_hz:g}) must be the camera's frame rate "
            f"({1.0 / source.frame_period_s:g} fps) with timing.trigger frame"
        )


# ----- the run --------------------------------------------------------------------------------------------------
@dataclass
class _Shared:
    """Per-process cache: the Pinocchio models (loading a URDF takes about 0.7 s)."""

    models: dict = field(default_factory=dict)

    def model(self, friction: str, robot: str) -> RobotModel:
        if (friction, robot) not in self.models:
            self.models[friction, robot] = RobotModel(robot, friction=friction)
        return self.models[friction, robot]


_SHARED = _Shared()


def shared_model(friction: str, robot: str = DEFAULT_ROBOT) -> RobotModel:
    """The process's RobotModel of ``robot`` with that friction model, loaded once (``_Shared``)."""
    return _SHARED.model(friction, robot)


def run_one(spec: RunSpec, metric_params: MetricParams | None = None) -> RunResult:
    """Run one cell to the end of its task (or ``spec.max_time_s``, or an arm error); see the module docstring."""
    wall0 = time.perf_counter()
    params = supervisor_params(spec)
    model = shared_model(params.stop_time.friction, params.robot)
    supervisor = Supervisor(params, model=model)
    try:
        task = load_task(spec.task, robot=model.description)
    except ValueError as exc:
        raise RunError(f"{spec.label}: {exc}") from exc
    sim = RobotSim(
        task,
        mode=spec.mode,
        executor_config=ExecutorConfig(
            stop_time_wc_s=params.stop_time.t_s_wc_s,
            speed_override=params.speed_override,
            scaling_limits=params.speed_scaling.limits,  # the executor's bounds, as the supervisor predicts
        ),
        model=model,
    )
    source = make_source(spec)
    check_frame_rate(params, source, spec.label)
    probe = ClearanceProbe(source, model, params, spec.clearance_period_s)
    names = tuple(model.capsule_names)
    rec = Recorder(
        names, params.approach, copy_joints=spec.mode != "kinematic", joint_names=model.joint_names
    )
    loop = CellLoop(
        params,
        sim,
        supervisor,
        source,
        probe,
        rec,
        check_period_s=spec.clearance_period_s,
        max_time_s=spec.max_time_s,
    )
    loop.run()
    arrays = rec.arrays(sim.dt_s, task.name)
    arrays.run_metadata = {k: str(v) for k, v in spec.as_dict().items()}
    arrays.run_metadata["approach"] = params.approach
    clearance = ClearanceTrace(np.asarray(rec.clear_t, dtype=float), np.asarray(rec.clear_m, dtype=float))
    surface = ClearanceTrace(clearance.t_s, np.asarray(rec.surface_m, dtype=float))
    violating = ClearanceTrace(clearance.t_s, np.asarray(rec.violation_gap_m, dtype=float))
    ratios = np.asarray(rec.speed_ratio, dtype=float)
    mp = metric_params or load_metric_params()
    metrics = compute_metrics(arrays, mp, clearance=clearance, contact_traces=(violating, ratios))
    start, end = metrics.task_start_s, metrics.task_end_s
    surface_contacts, surface_contact_s = contacts(surface, arrays.joints, start, end, mp.contact_speed_rad_s)
    violation_s = contacts(violating, arrays.joints, start, end, mp.contact_speed_rad_s)[1]
    supervisor_gap = min_clearance_m(
        ClearanceTrace(arrays.safety.t_s, arrays.safety.min_clearance_m), start, end
    )
    status = sim.status()
    counters = sim.executor.counters
    paper = _paper_row(metrics)
    paper["mean_speed_override"] = mean_speed_override(loop.speed_overrides, start, end)  # issue 14
    result = RunResult(
        spec=spec.as_dict(),
        paper=paper,
        metrics=metrics.as_dict(),
        safety={
            "min_clearance_m": metrics.min_clearance_m,
            "min_clearance_moving_m": min_clearance_moving_m(
                clearance, arrays.joints, start, end, mp.contact_speed_rad_s
            ),
            "contacts": metrics.contacts,
            "contact_time_s": metrics.contact_time_s,
            "violations": metrics.violations,  # fluency_logger.contact_rule: for Approaches 1-4 the contacts
            "violation_time_s": violation_s,
            "permitted_contacts": metrics.permitted_contacts,
            "max_contact_speed_ratio": metrics.max_contact_speed_ratio,
            "min_surface_clearance_m": min_clearance_m(surface, start, end),
            "min_surface_clearance_moving_m": min_clearance_moving_m(
                surface, arrays.joints, start, end, mp.contact_speed_rad_s
            ),
            "surface_contacts": surface_contacts,
            "surface_contact_time_s": surface_contact_s,
            "min_supervisor_clearance_m": supervisor_gap,
            "clearance_period_s": spec.clearance_period_s,
        },
        stops=dict(loop.stop_causes),
        counts={
            "cycles": len(arrays.safety),
            "fault_cycles": loop.fault_cycles,
            "fallback_cycles": loop.fallback_cycles,
            "stops_engaged": status.stops,
            "watchdog_stops": status.watchdog_stops,
            "late_stops": status.late_stops,
            "ignored_stops": status.ignored_stops,
            "adjusted_stops": counters.adjusted_stops,
            "resumes": counters.resumes,
            "max_start_mismatch_rad": counters.max_start_mismatch_rad,
            "camera_frames": len(arrays.human),
        },
        stop_events=loop.stop_events,
        contact_events=_rule_per_event(
            contact_events(clearance, arrays, loop.stop_events, start, end, mp.contact_speed_rad_s),
            violating,
            ratios,
        ),
        fault_codes=dict(sorted(loop.fault_codes.items())),
        diagnostics=_all_cycle_means(arrays.safety, start, end),
        timing=_timing(arrays.safety, time.perf_counter() - wall0, sim.time_s),
        sim_time_s=sim.time_s,
        completed=bool(status.done),
        error=status.error,
    )
    if getattr(source, "rig", ()):  # the cameras' calibration errors (issue 24: the study reports them)
        result.spec["camera_calibration"] = camera_calibration_errors(source)
    if spec.bag_dir:
        from ssm_bringup.run_bag import write_run_bag

        result.bag = str(write_run_bag(Path(spec.bag_dir), arrays, loop.published, params, result))
    return result


def _rule_per_event(events: list[dict], violating: ClearanceTrace, ratios: np.ndarray) -> list[dict]:
    """Each contact event with whether it is a violation (``fluency_logger.contact_rule``: a violation-gap
    instant < 0 within it) and its largest contact speed / v_perm."""
    t = np.asarray(violating.t_s, dtype=float)
    for e in events:
        inside = (t >= e["t_s"]) & (t < e["t_s"] + e["duration_s"])
        e["violation"] = bool((np.asarray(violating.clearance_m)[inside] < 0.0).any())
        e["max_contact_speed_ratio"] = float(ratios[inside].max()) if inside.any() else 0.0
    return events


def camera_calibration_errors(source: SyntheticSource) -> dict[str, dict[str, float]]:
    """Per camera of the source's rig: the error of its calibrated pose against the true one [mm, deg]."""
    out = {}
    for cam_spec, t_est in zip(source.rig, source.rig_t_est, strict=True):
        pos_m, rot_rad = pose_error(t_est, cam_spec.t_base_cam)
        out[cam_spec.name] = {"position_mm": 1e3 * pos_m, "rotation_deg": float(np.rad2deg(rot_rad))}
    return out


def mean_speed_override(overrides: list[tuple[float, float]], start_s: float, end_s: float) -> float:
    """Mean of the override alpha commanded by the cycles in [start, end] of the task (issue 14's extra
    metric); 1.0 (the nominal rate) for Approaches 1-3, which command none."""
    values = [a for t, a in overrides if start_s <= t <= end_s]
    return float(np.mean(values)) if values else 1.0


def _paper_row(metrics) -> dict[str, float]:
    """The metrics of Tables V and VI for one run (keys of paper_results.json)."""
    zone = list(metrics.mean_zone_radius_m) + [math.nan] * 4
    return {
        "t_s_s": metrics.mean_stop_time_s,
        "r_sz1_m": zone[0],
        "r_sz2_m": zone[1],
        "r_sz3_m": zone[2],
        "r_sz4_m": zone[3],
        # every capsule of the robot (issue 25: the UR10 has 6), the mean of the per-capsule means
        "r_sz_mean_m": float(np.mean(metrics.mean_zone_radius_m))
        if len(metrics.mean_zone_radius_m)
        else math.nan,
        "T_TIME_s": metrics.t_time_s,
        "R_IDLE_pct": metrics.r_idle_pct,
        "C_ACT_WS_pct": metrics.c_act_ws_pct,
        "R_STOPS_n": float(metrics.r_stops),
        C_ACT_WS_OF_HUMAN: (
            100.0 * metrics.concurrent_ws_time_s / metrics.human_in_workspace_time_s
            if metrics.human_in_workspace_time_s > 0
            else math.nan
        ),
    }


def _all_cycle_means(safety: SafetyTrace, start_s: float, end_s: float) -> dict:
    """Means of t_s and r_sz over every cycle of the task window, the robot moving or not (a diagnostic: the
    paper does not say over which cycles its per-run means are taken; the tables use the moving ones)."""
    keep = (safety.t_s >= start_s) & (safety.t_s <= end_s)
    if not keep.any():
        return {"t_s_all_cycles_s": math.nan, "r_sz_all_cycles_m": [math.nan] * len(safety.capsule_names)}
    return {
        "t_s_all_cycles_s": float(np.mean(safety.stop_time_s[keep])),
        "r_sz_all_cycles_m": np.mean(safety.zone_radius_m[keep], axis=0).tolist(),
    }


def _timing(safety: SafetyTrace, wall_s: float, sim_s: float) -> dict:
    solve = np.asarray(safety.solve_time_ms, dtype=float)
    return {
        "wall_s": wall_s,
        "sim_to_wall": sim_s / wall_s if wall_s > 0 else math.inf,
        "solve_ms_p50": float(np.percentile(solve, 50)) if solve.size else math.nan,
        "solve_ms_p99": float(np.percentile(solve, 99)) if solve.size else math.nan,
    }
