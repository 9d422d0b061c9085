"""One run of the cell in-process: the nodes' own cores stepped together, deterministically, without DDS.

The same code as the nodes: ``ssm_supervisor.cycle.Supervisor`` (the supervisor node's core),
``panda_sim_bridge.sim_step.RobotSim`` (executor, libfranka-like checks and arm of the ``sim`` node) and
``human_tracker.sources.SyntheticSource`` (the tracker node's synthetic source). Time is the executor's task
time t (tick k at t = k ms). The timing model of the nodes (docs/design.md, "Timing model"):

- the arm steps at 1 kHz (``RobotSim.step``), kinematic (default) or through its dynamics;
- the camera delivers a frame every 1/30 s (frame k captured at k / 30 s); the tracker publishes it, stamped
  with its capture time;
- the supervisor runs at t0 = 0, 50 ms, 100 ms, ... (20 Hz) with the latest joint state (stamp t0, the tick
  at t0), the latest skeleton frame (stamp = its capture time <= t0, so 0 to 33 ms old) and the executor's
  reference window (``RobotSim.reference_window``: the next 0.25 s every 5 ms);
- a stop requested at t0 is pushed to the robot at once with start time t0 + t_r, then the status
  (clear_to_resume, stamp t0) of every cycle, in the node's order (stop before status). Transport latency is
  zero here (over DDS it is a few ms, far below t_r = 50 ms, so a stop is never late in either case);
- the supervisor's cycle-time budget check reads a constant clock (``CONSTANT_CLOCK``): every cycle takes
  "0 s", so no run depends on the machine's load and the same inputs give identical results. The strategies'
  own solve times are still measured with the wall clock and reported (``RunResult.timing``) but decide
  nothing.

Recorded: joint positions and velocities at 1 kHz (R-IDLE, C-ACT-WS and the contact test use every tick),
the supervisor's status per cycle (stop time, zone radii, clearance, decision), the task status per cycle,
every camera frame (C-ACT-WS), and a fine clearance trace: every ``clearance_period_s`` (10 ms) the robot
capsules at the measured configuration of that tick against the human capsules of the participant's *true*
body at that same instant (the walker model, not the possibly late or noisy camera frame). A contact is a
human capsule overlapping a robot capsule (clearance < 0) while any joint speed exceeds 1e-3 rad/s
(``fluency_logger.metrics.contacts``). Two human models are checked: the supervisor's six capsules (head,
trunk, arms; paper section 3.2, the radii of the parameter file) from the true keypoints, which is the
definition of the study's contact target, and the walker's 17 body-surface capsules (with hands, legs and
feet, which the six capsules do not cover), reported for information.

Metrics come from ``fluency_logger.metrics.compute_metrics`` on the recorded traces, the code that computes
them from a recorded bag.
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
    contacts,
    hold_lookup,
    joint_speed_max,
    load_metric_params,
    min_clearance_m,
    true_runs,
)
from fluency_logger.traces import ClearanceTrace, HumanTrace, JointTrace, RunArrays, SafetyTrace, TaskTrace
from human_tracker.participants import DEFAULT_COHORT_SEED, participant
from human_tracker.paths import load_floor_plan
from human_tracker.sources import SyntheticSource
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_bringup.config import config_path
from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES, human_capsules
from ssm_supervisor.cycle import CycleInputs, StepOutput, Supervisor, no_people
from ssm_supervisor.distances import closest_points
from ssm_supervisor.keypoints import KEYPOINT_NAMES, NUM_KEYPOINTS
from ssm_supervisor.params import SupervisorParams, from_ros_parameters, load_params, parameter_specs
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.speed_scaling import PathPreview
from ssm_supervisor.stop_trajectory import StopTrajectory

BODY = len(HUMAN_CAPSULE_NAMES)  # the supervisor's capsules (hands included), then the walker's surface

# paper section 2.2 (data/study.yaml); 4: speed scaling (issue 14, ssm_supervisor.speed_scaling)
APPROACH_NAMES = {1: "optimal", 2: "linear_search", 3: "static", 4: "speed_scaling"}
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


def CONSTANT_CLOCK() -> float:
    """The supervisor's cycle clock in batch runs: always 0 s, so no cycle overruns its budget (module doc)."""
    return 0.0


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
    max_time_s: float = 300.0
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
    fault_reasons: dict[str, int]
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
    path = Path(spec.params_file) if spec.params_file else config_path(spec.approach_name)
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
    try:
        return SyntheticSource(
            make_participant(spec),
            spec.path,
            seed=int(spec.camera_seed),
            camera_pipeline=bool(spec.camera),
            floor_plan=floor_plan,
        )
    except ValueError as exc:
        raise RunError(f"{spec.label}: {exc}") from exc


# ----- recording ----------------------------------------------------------------------------------------------
@dataclass
class Recorder:
    """Growing lists of the traces; ``arrays()`` turns them into fluency_logger traces (``CellLoop`` fills it)."""

    capsule_names: tuple[str, ...]
    approach: str
    copy_joints: bool
    q: list = field(default_factory=list)
    dq: list = field(default_factory=list)
    safety: dict = field(default_factory=lambda: {k: [] for k in _SAFETY_FIELDS})
    task: dict = field(default_factory=lambda: {k: [] for k in _TASK_FIELDS})
    human_t: list = field(default_factory=list)
    human_kp: list = field(default_factory=list)
    human_conf: list = field(default_factory=list)
    human_ids: list = field(default_factory=list)
    clear_t: list = field(default_factory=list)
    clear_m: list = field(default_factory=list)
    surface_m: list = field(default_factory=list)

    def joint(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self.copy_joints:
            q, dq = np.array(q), np.array(dq)
        self.q.append(q)
        self.dq.append(dq)

    def cycle(self, out: StepOutput) -> None:
        r, s = out.result, self.safety
        s["t_s"].append(r.t0_s)
        s["state"].append(out.state_code)
        s["stop_requested"].append(out.stop_requested)
        s["stop_time_s"].append(r.stop_time_s)
        s["zone_radius_m"].append(np.asarray(r.zone_radius_m, dtype=float))
        s["separation_m"].append(np.asarray(r.separation_m, dtype=float))
        s["min_clearance_m"].append(r.min_clearance_m)
        s["min_zone_margin_m"].append(r.min_zone_margin_m)
        s["min_distance_m"].append(r.min_distance_m)
        s["stops_requested"].append(out.stops_requested)
        s["people"].append(r.people)
        s["solve_time_ms"].append(1e3 * r.solve_time_s)
        s["cycle_time_ms"].append(1e3 * r.cycle_time_s)

    def task_status(self, status) -> None:
        t = self.task
        t["t_s"].append(status.time_s)
        t["state"].append(status.state)
        t["elapsed_s"].append(status.elapsed_s)
        t["done"].append(status.done)
        t["stops"].append(status.stops)
        t["late_stops"].append(status.late_stops)
        t["watchdog_stops"].append(status.watchdog_stops)
        t["progress"].append(status.progress)
        t["nominal_time_s"].append(status.nominal_time_s)

    def frame(self, frame) -> None:
        people = frame.people
        self.human_t.append(frame.t_s)
        if people:
            self.human_kp.append(np.stack([p.keypoints_m for p in people]))
            self.human_conf.append(np.stack([p.confidence for p in people]).astype(float))
            self.human_ids.append(np.array([p.person_id for p in people], dtype=np.int64))
        else:
            self.human_kp.append(np.full((1, NUM_KEYPOINTS, 3), np.nan))
            self.human_conf.append(np.zeros((1, NUM_KEYPOINTS)))
            self.human_ids.append(np.full(1, -1, dtype=np.int64))

    def arrays(self, dt_s: float, task_name: str) -> RunArrays:
        n = len(self.q)
        joints = JointTrace(
            t_s=np.arange(n) * dt_s,
            position=np.asarray(self.q, dtype=float).reshape(n, 7),
            velocity=np.asarray(self.dq, dtype=float).reshape(n, 7),
            names=tuple(f"panda_joint{i}" for i in range(1, 8)),
        )
        s = {k: np.asarray(v) for k, v in self.safety.items()}
        safety = SafetyTrace(
            t_s=s["t_s"].astype(float),
            state=s["state"].astype(np.uint8),
            stop_requested=s["stop_requested"].astype(bool),
            stop_time_s=s["stop_time_s"].astype(float),
            zone_radius_m=s["zone_radius_m"].astype(float).reshape(len(s["t_s"]), -1),
            min_clearance_m=s["min_clearance_m"].astype(float),
            min_zone_margin_m=s["min_zone_margin_m"].astype(float),
            min_distance_m=s["min_distance_m"].astype(float),
            separation_m=s["separation_m"].astype(float).reshape(len(s["t_s"]), -1),
            reaction_time_s=np.zeros(len(s["t_s"])),  # zero transport latency in-process
            reaction_budget_exceeded=np.zeros(len(s["t_s"]), dtype=bool),
            stops_requested=s["stops_requested"].astype(np.int64),
            people=s["people"].astype(np.int64),
            solve_time_ms=s["solve_time_ms"].astype(float),
            cycle_time_ms=s["cycle_time_ms"].astype(float),
            capsule_names=self.capsule_names,
            approach=self.approach,
        )
        t = {k: np.asarray(v) for k, v in self.task.items()}
        task = TaskTrace(
            t_s=t["t_s"].astype(float),
            state=t["state"].astype(np.uint8),
            elapsed_s=t["elapsed_s"].astype(float),
            done=t["done"].astype(bool),
            stops=t["stops"].astype(np.int64),
            late_stops=t["late_stops"].astype(np.int64),
            watchdog_stops=t["watchdog_stops"].astype(np.int64),
            progress=t["progress"].astype(float),
            nominal_time_s=t["nominal_time_s"].astype(float),
            task_name=task_name,
        )
        human = _human_trace(self.human_t, self.human_kp, self.human_conf, self.human_ids)
        return RunArrays(joints=joints, safety=safety, task=task, human=human, source="batch_run")


_SAFETY_FIELDS = (
    "t_s",
    "state",
    "stop_requested",
    "stop_time_s",
    "zone_radius_m",
    "separation_m",
    "min_clearance_m",
    "min_zone_margin_m",
    "min_distance_m",
    "stops_requested",
    "people",
    "solve_time_ms",
    "cycle_time_ms",
)
_TASK_FIELDS = (
    "t_s",
    "state",
    "elapsed_s",
    "done",
    "stops",
    "late_stops",
    "watchdog_stops",
    "progress",
    "nominal_time_s",
)


def _human_trace(t: list, kp: list, conf: list, ids: list) -> HumanTrace:
    """Frames with possibly different numbers of people, padded to the largest (NaN, confidence 0, id -1)."""
    n = len(t)
    people = max((k.shape[0] for k in kp), default=1)
    keypoints = np.full((n, people, NUM_KEYPOINTS, 3), np.nan)
    confidence = np.zeros((n, people, NUM_KEYPOINTS))
    person_id = np.full((n, people), -1, dtype=np.int64)
    for i, (k, c, p) in enumerate(zip(kp, conf, ids, strict=True)):
        keypoints[i, : k.shape[0]], confidence[i, : c.shape[0]], person_id[i, : p.shape[0]] = k, c, p
    return HumanTrace(np.asarray(t, dtype=float), keypoints, confidence, person_id, tuple(KEYPOINT_NAMES))


# ----- the fine clearance check --------------------------------------------------------------------------------
class ClearanceProbe:
    """Human-robot clearance [m] at given instants: robot capsules at q against the true human body.

    Two human models: the supervisor's six capsules (``ssm_supervisor.capsules``, radii of the parameter file)
    from the walker's true keypoints, and the walker's 17 body-surface capsules (``human_tracker.body``).
    Clearance = axis distance - r_robot - r_human, minimum over all pairs and people. The true bodies are
    computed in vectorised chunks of ``chunk`` check instants (the instants are multiples of ``period_s``).
    """

    def __init__(self, source: SyntheticSource, model: PandaModel, params: SupervisorParams, period_s: float):
        self.walkers = source.walkers
        self.model = model
        self.capsule_params = params.capsules
        self.r_robot = np.asarray(params.capsules.robot_radius_m, dtype=float)
        self.period_s = float(period_s)
        self.chunk = 200
        self._cache: dict[int, tuple] = {}

    def _chunk(self, c: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per person for the instants of chunk ``c``: segments (n, 6 + 17, 2, 3) (the six capsules, NaN where
        one is invalid, then the surface), radii (23,), and the mask (n, 23) of usable segments."""
        if c not in self._cache:
            t = (c * self.chunk + np.arange(self.chunk)) * self.period_s
            people = []
            for w in self.walkers:
                b = w.state(t)
                hum = human_capsules(b.keypoints_m, np.ones(b.keypoints_m.shape[:2]), self.capsule_params)
                six = np.full((len(t), BODY, 2, 3), np.nan)
                radii = np.zeros(BODY)
                for j, (pid, name) in enumerate(zip(hum.person_ids, hum.names, strict=True)):
                    k = HUMAN_CAPSULE_NAMES.index(name)
                    six[pid, k], radii[k] = hum.segments_m[j], hum.radii_m[j]
                segments = np.concatenate([six, b.capsules_m], axis=1)
                usable = np.isfinite(segments).all(axis=(2, 3))
                people.append(
                    (
                        np.where(usable[..., None, None], segments, 0.0),
                        np.concatenate([radii, b.capsule_radii_m]),
                        usable,
                    )
                )
            self._cache = {c: people}  # one chunk at a time: instants only move forward
        return self._cache[c]

    def clearances(self, ticks: list[int], dt_s: float, q: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(six-capsule clearance (n,), surface clearance (n,)) [m] for the robot at ``q[i]`` at tick ``ticks[i]``.

        One ``closest_points`` call for all n instants: every robot capsule of every instant against every
        human capsule of every instant, of which the n diagonal blocks (same instant) are used.
        """
        n = len(ticks)
        robot = np.concatenate([self.model.capsule_points(qi) for qi in q])  # (4n, 2, 3)
        six_out, surf_out = np.full(n, np.inf), np.full(n, np.inf)
        idx = [divmod(int(round(t * dt_s / self.period_s)), self.chunk) for t in ticks]
        for p in range(len(self.walkers)):
            people = [self._chunk(c)[p] for c, _ in idx]
            segments = np.concatenate([people[i][0][r] for i, (_, r) in enumerate(idx)])  # (23n, 2, 3)
            usable = np.stack([people[i][2][r] for i, (_, r) in enumerate(idx)])  # (n, 23)
            radii = people[0][1]
            d = closest_points(robot, segments).distance_m.reshape(n, 4, n, -1)
            d = d[np.arange(n), :, np.arange(n), :]  # (n, 4, 23): each instant against itself
            gap = d - self.r_robot[None, :, None] - radii[None, None, :]
            gap = np.where(usable[:, None, :], gap, np.inf).min(axis=1)  # (n, 23)
            six_out = np.minimum(six_out, gap[:, :BODY].min(axis=1))
            surf_out = np.minimum(surf_out, gap[:, BODY:].min(axis=1))
        return six_out, surf_out


# ----- the run --------------------------------------------------------------------------------------------------
@dataclass
class _Shared:
    """Per-process cache: the Pinocchio model (loading the URDF takes about 0.7 s)."""

    models: dict = field(default_factory=dict)

    def model(self, friction: str) -> PandaModel:
        if friction not in self.models:
            self.models[friction] = PandaModel(friction=friction)
        return self.models[friction]


_SHARED = _Shared()


def shared_model(friction: str) -> PandaModel:
    """The process's PandaModel with that friction model, loaded once (``_Shared``)."""
    return _SHARED.model(friction)


def run_one(spec: RunSpec, metric_params: MetricParams | None = None) -> RunResult:
    """Run one cell to the end of its task (or ``spec.max_time_s``, or an arm error); see the module docstring."""
    wall0 = time.perf_counter()
    params = supervisor_params(spec)
    model = shared_model(params.stop_time.friction)
    supervisor = Supervisor(params, model=model)
    try:
        task = load_task(spec.task)
    except ValueError as exc:
        raise RunError(f"{spec.label}: {exc}") from exc
    sim = RobotSim(
        task,
        mode=spec.mode,
        executor_config=ExecutorConfig(
            stop_time_wc_s=params.stop_time.t_s_wc_s,
            speed_override=params.approach == "speed_scaling",
            scaling_limits=params.speed_scaling.limits,  # the executor's bounds, as the supervisor predicts
        ),
        model=model,
    )
    source = make_source(spec)
    probe = ClearanceProbe(source, model, params, spec.clearance_period_s)
    names = tuple(getattr(model, "capsule_names", ("base", "upper_arm", "forearm", "hand")))
    rec = Recorder(names, params.approach, copy_joints=spec.mode != "kinematic")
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
    mp = metric_params or load_metric_params()
    metrics = compute_metrics(arrays, mp, clearance=clearance)
    start, end = metrics.task_start_s, metrics.task_end_s
    surface_contacts, surface_contact_s = contacts(surface, arrays.joints, start, end, mp.contact_speed_rad_s)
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
        contact_events=contact_events(
            clearance, arrays, loop.stop_events, start, end, mp.contact_speed_rad_s
        ),
        fault_reasons=dict(sorted(loop.fault_reasons.items())),
        diagnostics=_all_cycle_means(arrays.safety, start, end),
        timing=_timing(arrays.safety, time.perf_counter() - wall0, sim.time_s),
        sim_time_s=sim.time_s,
        completed=bool(status.done),
        error=status.error,
    )
    if spec.bag_dir:
        from ssm_bringup.run_bag import write_run_bag

        result.bag = str(write_run_bag(Path(spec.bag_dir), arrays, loop.published, params, result))
    return result


class CellLoop:
    """The stepping loop of one cell (module docstring, timing model), from the sim's current tick on.

    ``source``: ``frame_index_at(t)`` and ``frame(k)`` as a ``human_tracker`` skeleton source; ``probe``:
    ``clearances(ticks, dt_s, qs) -> (clearance (n,), second clearance (n,))`` [m] at the check instants,
    every ``check_period_s``; ``rec``: a ``Recorder``. Stops when the task is done, on an arm error or at
    ``max_time_s`` of task time.
    """

    def __init__(
        self, params, sim, supervisor, source, probe, rec, *, check_period_s: float, max_time_s: float
    ):
        self.params, self.sim, self.supervisor = params, sim, supervisor
        self.source, self.probe, self.rec = source, probe, rec
        dt = sim.dt_s
        self.period_ticks = max(int(round(params.timing.period_s / dt)), 1)
        self.check_ticks = max(int(round(check_period_s / dt)), 1)
        self.max_ticks = int(round(max_time_s / dt))
        self.last_frame: int | None = None
        self.stop_causes: dict[str, int] = {"zone": 0, "fault_strategy_fallback": 0, "fault_other": 0}
        self.stop_events: list[dict] = []
        self.published: list[tuple[float, StopTrajectory]] = []
        self.fault_cycles = 0
        self.fault_reasons: dict[str, int] = {}
        self.fallback_cycles = 0
        self.speed_overrides: list[tuple[float, float]] = []  # (t0, alpha commanded) per cycle (Approach 4)

    def run(self) -> None:
        sim = self.sim
        self.rec.joint(sim.joint_state().position, sim.joint_state().velocity)
        while True:
            self.rec.task_status(sim.status())
            if sim.done or sim.in_error or sim.tick >= self.max_ticks:
                break
            self.cycle()
            self.advance()

    def cycle(self) -> None:
        """One supervisory cycle at t0 = now, and its outputs pushed to the robot."""
        sim = self.sim
        t0 = sim.time_s
        js = sim.joint_state()
        frame = self._latest_frame(t0)
        if frame is not None and frame.people:
            kp = np.stack([p.keypoints_m for p in frame.people])
            conf = np.stack([p.confidence for p in frame.people]).astype(float)
            ids = np.array([p.person_id for p in frame.people], dtype=np.int64)
        else:
            kp, conf, ids = no_people()
        window = sim.reference_window()
        inputs = CycleInputs(
            t0_s=t0,
            q_rad=js.position,
            dq_rad_s=js.velocity,
            joint_state_stamp_s=js.time_s,
            keypoints_m=kp,
            confidence=conf,
            person_ids=ids,
            skeleton_stamp_s=None if frame is None else frame.t_s,
            reference=ReferenceWindow(window.times_s, window.q, window.dq, window.ddq),
            path_preview=self._path_preview(),
        )
        out = self.supervisor.step(inputs, clock=CONSTANT_CLOCK)
        r = out.result
        if r.decision == "fault":
            self.fault_cycles += 1
            why = r.reasons[0].split(":")[0] if r.reasons else "unknown"
            self.fault_reasons[why] = self.fault_reasons.get(why, 0) + 1
            self.fallback_cycles += int(bool(r.fallback and r.stop_result is not None))
        if out.stop_requested:
            sim.push_stop(r.stop_trajectory, r.stop_start_s)
            self.published.append((t0, r.stop_trajectory))
            self._count_stop(out)
        if self.params.approach == "speed_scaling":  # every cycle: without it the robot stops (executor)
            sim.push_override(out.speed_override, r.stop_start_s)
            self.speed_overrides.append((t0, float(out.speed_override)))
        sim.push_status(out.clear_to_resume, t0)
        self.rec.cycle(out)

    def _path_preview(self) -> PathPreview | None:
        """Approach 4: the executor's planned rate and the task's path (None otherwise, or not running)."""
        if self.params.approach != "speed_scaling":
            return None
        schedule = self.sim.scaling_preview()
        if schedule is None:
            return None
        task = self.sim.task
        return PathPreview(schedule, lambda s: task.evaluate(s, 2))

    def _latest_frame(self, t0: float):
        """The latest camera frame at or before t0; every frame since the last cycle is recorded."""
        k = self.source.frame_index_at(t0)
        if k is None:
            return None
        start = 0 if self.last_frame is None else self.last_frame + 1
        for i in range(start, k + 1):
            self.rec.frame(self.source.frame(i))
        self.last_frame = k
        return self.source.frame(k)

    def _count_stop(self, out: StepOutput) -> None:
        r = out.result
        if r.decision == "fault":
            cause = "fault_strategy_fallback" if (r.fallback and r.stop_result is not None) else "fault_other"
        else:
            cause = "zone"
        self.stop_causes[cause] += 1
        self.stop_events.append(
            {
                "t0_s": r.t0_s,
                "start_s": r.stop_start_s,
                "stop_time_s": r.stop_time_s,
                "cause": cause,
                "reason": r.reasons[0] if r.reasons else "",
            }
        )

    def advance(self) -> None:
        """One supervisor period of 1 kHz steps; the fine clearance check every ``check_ticks``."""
        sim, rec = self.sim, self.rec
        n = min(self.period_ticks, self.max_ticks - sim.tick)
        ticks, qs = [], []
        for _ in range(n):
            sim.step()
            arm = sim.arm
            rec.joint(arm.q, arm.dq)
            if sim.tick % self.check_ticks == 0:
                ticks.append(sim.tick)
                qs.append(np.array(arm.q))
            if sim.done or sim.in_error:
                break
        if ticks:
            six, surface = self.probe.clearances(ticks, sim.dt_s, qs)
            rec.clear_t.extend(t * sim.dt_s for t in ticks)
            rec.clear_m.extend(six.tolist())
            rec.surface_m.extend(surface.tolist())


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


def min_clearance_moving_m(
    clearance: ClearanceTrace, joints: JointTrace, start_s: float, end_s: float, speed_rad_s: float
) -> float:
    """Smallest clearance [m] in [start, end] at instants where some joint moves faster than ``speed_rad_s``."""
    t = np.asarray(clearance.t_s, dtype=float)
    idx = hold_lookup(joints.t_s, t)
    speed = np.where(idx >= 0, joint_speed_max(joints)[np.maximum(idx, 0)], 0.0)
    values = np.asarray(clearance.clearance_m, dtype=float)
    keep = (t >= start_s) & (t <= end_s) & (speed > speed_rad_s) & np.isfinite(values)
    return float(values[keep].min()) if keep.any() else math.inf


def contact_events(
    clearance: ClearanceTrace,
    arrays: RunArrays,
    stops: list[dict],
    start_s: float,
    end_s: float,
    speed_rad_s: float,
) -> list[dict]:
    """Each contact episode (clearance < 0 while a joint moves faster than ``speed_rad_s``): its start [s],
    duration [s], deepest overlap [m], the robot's largest joint speed [rad/s], the executor's state and the
    last stop request before it (for the report's explanation)."""
    t = np.asarray(clearance.t_s, dtype=float)
    gap = np.asarray(clearance.clearance_m, dtype=float)
    idx = hold_lookup(arrays.joints.t_s, t)
    speed = np.where(idx >= 0, joint_speed_max(arrays.joints)[np.maximum(idx, 0)], 0.0)
    hit = (gap < 0.0) & (speed > speed_rad_s) & (t >= start_s) & (t <= end_s)
    events = []
    for i, j in true_runs(hit):
        task_i = int(np.searchsorted(arrays.task.t_s, t[i], side="right")) - 1
        before = [e for e in stops if e["t0_s"] <= t[i]]
        events.append(
            {
                "t_s": float(t[i]),
                "duration_s": float(t[j] - t[i]) + (t[1] - t[0] if len(t) > 1 else 0.0),
                "min_clearance_m": float(gap[i : j + 1].min()),
                "max_joint_speed_rad_s": float(speed[i : j + 1].max()),
                "executor_state": int(arrays.task.state[max(task_i, 0)]),
                "last_stop_request": before[-1] if before else None,
            }
        )
    return events


def _all_cycle_means(safety: SafetyTrace, start_s: float, end_s: float) -> dict:
    """Means of t_s and r_sz over every cycle of the task window, the robot moving or not (a diagnostic: the
    paper does not say over which cycles its per-run means are taken; the tables use the moving ones)."""
    keep = (safety.t_s >= start_s) & (safety.t_s <= end_s)
    if not keep.any():
        return {"t_s_all_cycles_s": math.nan, "r_sz_all_cycles_m": [math.nan] * 4}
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
