"""What ``cell_loop.CellLoop`` sees, recorded as growing columns and turned into fluency_logger traces.

The columns are the array fields of the trace dataclasses themselves (``fluency_logger.traces``: one
column per ``np.ndarray`` field of ``SafetyTrace`` and ``TaskTrace``), so a field added there is recorded
once its row gives it a value, and a row naming a field the trace does not have is an error. Each row gives
its values with their types (``np.uint8`` state, ``bool`` flags, ``int`` counters, ``float`` times), which
the stacked arrays keep. Recorded: joint positions and velocities at 1 kHz, the supervisor's status per
cycle, the task status per cycle, every camera frame, and the probe's clearances.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

import numpy as np

from fluency_logger.traces import HumanTrace, JointTrace, RunArrays, SafetyTrace, TaskTrace
from human_tracker.frames import frame_bounds
from ssm_supervisor.keypoints import KEYPOINT_NAMES, NUM_KEYPOINTS
from ssm_supervisor.supervisor import StepOutput

# SafetyTrace fields the in-process cell does not measure: zero transport latency, so no reaction budget
# is ever exceeded (``Recorder.arrays`` fills them)
_NOT_RECORDED = ("reaction_time_s", "reaction_budget_exceeded")


def array_fields(trace_cls: type, skip: tuple[str, ...] = ()) -> tuple[str, ...]:
    """The names of the ``np.ndarray`` fields of a trace dataclass (not the optional ones, e.g. t_log_s)."""
    hints = typing.get_type_hints(trace_cls)
    return tuple(
        f.name for f in dataclasses.fields(trace_cls) if hints[f.name] is np.ndarray and f.name not in skip
    )


def _columns(trace_cls: type, skip: tuple[str, ...] = ()) -> dict[str, list]:
    return {name: [] for name in array_fields(trace_cls, skip)}


def _append(columns: dict[str, list], row: dict) -> None:
    """One row into the columns; every column gets a value (KeyError/ValueError on a mismatch)."""
    if row.keys() != columns.keys():
        raise ValueError(f"row fields {sorted(row)} are not the trace's {sorted(columns)}")
    for name, value in row.items():
        columns[name].append(value)


def _stacked(columns: dict[str, list]) -> dict[str, np.ndarray]:
    return {name: np.asarray(values) for name, values in columns.items()}


def safety_row(out: StepOutput) -> dict:
    """The SafetyTrace row of one cycle (the node's SafetyStatus fields)."""
    r = out.result
    return {
        "t_s": float(r.t0_s),
        "state": np.uint8(out.state_code),
        "stop_requested": bool(out.stop_requested),
        "stop_time_s": float(r.stop_time_s),
        "zone_radius_m": np.asarray(r.zone_radius_m, dtype=float),
        "min_clearance_m": float(r.min_clearance_m),
        "min_zone_margin_m": float(r.min_zone_margin_m),
        "min_distance_m": float(r.min_distance_m),
        "separation_m": np.asarray(r.separation_m, dtype=float),
        "stops_requested": int(out.stops_requested),
        "people": int(r.people),
        "solve_time_ms": 1e3 * float(r.solve_time_s),
        "cycle_time_ms": 1e3 * float(r.cycle_time_s),
        "closest_permissible_speed_m_s": float(r.closest.permissible_speed_m_s) if r.closest else 0.0,
        "closest_robot_speed_m_s": float(r.closest.robot_speed_m_s) if r.closest else float("nan"),
    }


def task_row(status) -> dict:
    """The TaskTrace row of one executor status (``panda_sim_bridge`` TaskStatus fields)."""
    return {
        "t_s": float(status.time_s),
        "state": np.uint8(status.state),
        "elapsed_s": float(status.elapsed_s),
        "done": bool(status.done),
        "stops": int(status.stops),
        "late_stops": int(status.late_stops),
        "watchdog_stops": int(status.watchdog_stops),
        "progress": float(status.progress),
        "nominal_time_s": float(status.nominal_time_s),
    }


@dataclass
class Recorder:
    """Growing lists of the traces; ``arrays()`` turns them into fluency_logger traces (``CellLoop`` fills it)."""

    capsule_names: tuple[str, ...]
    approach: str
    copy_joints: bool
    joint_names: tuple[str, ...] = ()  # the robot's (``RobotModel.joint_names``); () = joint1..n
    q: list = field(default_factory=list)
    dq: list = field(default_factory=list)
    safety: dict = field(default_factory=lambda: _columns(SafetyTrace, _NOT_RECORDED))
    task: dict = field(default_factory=lambda: _columns(TaskTrace))
    human_t: list = field(default_factory=list)
    human_kp: list = field(default_factory=list)
    human_conf: list = field(default_factory=list)
    human_ids: list = field(default_factory=list)
    human_bound: list = field(default_factory=list)  # (people, 18) per frame, or None (no bounds)
    clear_t: list = field(default_factory=list)
    clear_m: list = field(default_factory=list)
    surface_m: list = field(default_factory=list)
    violation_gap_m: list = field(default_factory=list)  # ``fluency_logger.contact_rule``
    speed_ratio: list = field(default_factory=list)

    def joint(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self.copy_joints:
            q, dq = np.array(q), np.array(dq)
        self.q.append(q)
        self.dq.append(dq)

    def cycle(self, out: StepOutput) -> None:
        _append(self.safety, safety_row(out))

    def task_status(self, status) -> None:
        _append(self.task, task_row(status))

    def frame(self, frame) -> None:
        people = frame.people
        self.human_t.append(frame.t_s)
        if people:
            self.human_kp.append(np.stack([p.keypoints_m for p in people]))
            self.human_conf.append(np.stack([p.confidence for p in people]).astype(float))
            self.human_ids.append(np.array([p.person_id for p in people], dtype=np.int64))
            self.human_bound.append(frame_bounds(people))
        else:
            self.human_kp.append(np.full((1, NUM_KEYPOINTS, 3), np.nan))
            self.human_conf.append(np.zeros((1, NUM_KEYPOINTS)))
            self.human_ids.append(np.full(1, -1, dtype=np.int64))
            self.human_bound.append(None)

    def clearances(self, t_s: list[float], sample) -> None:
        """The probe's ``cell_loop.ContactSample`` at the check instants ``t_s`` (the study: the supervisor's
        capsules of the true body, the walker's surface)."""
        self.clear_t.extend(t_s)
        self.clear_m.extend(np.asarray(sample.clearance_m).tolist())
        self.surface_m.extend(np.asarray(sample.second_m).tolist())
        self.violation_gap_m.extend(np.asarray(sample.violation_gap_m).tolist())
        self.speed_ratio.extend(np.asarray(sample.speed_ratio).tolist())

    def arrays(self, dt_s: float, task_name: str) -> RunArrays:
        n = len(self.q)
        joints = JointTrace(
            t_s=np.arange(n) * dt_s,
            position=np.asarray(self.q, dtype=float).reshape(n, -1),
            velocity=np.asarray(self.dq, dtype=float).reshape(n, -1),
            names=self.joint_names
            or tuple(f"joint{i + 1}" for i in range(np.shape(self.q[0])[0] if n else 0)),
        )
        cycles = len(self.safety["t_s"])
        safety = SafetyTrace(
            **_stacked(self.safety),
            reaction_time_s=np.zeros(cycles),  # zero transport latency in-process
            reaction_budget_exceeded=np.zeros(cycles, dtype=bool),
            capsule_names=self.capsule_names,
            approach=self.approach,
        )
        task = TaskTrace(**_stacked(self.task), task_name=task_name)
        human = _human_trace(self.human_t, self.human_kp, self.human_conf, self.human_ids, self.human_bound)
        return RunArrays(joints=joints, safety=safety, task=task, human=human, source="batch_run")


def _human_trace(t: list, kp: list, conf: list, ids: list, bounds: list | None = None) -> HumanTrace:
    """Frames with possibly different numbers of people, padded to the largest (NaN, confidence 0, id -1);
    the per-keypoint bounds when any frame has them (NaN elsewhere)."""
    n = len(t)
    people = max((k.shape[0] for k in kp), default=1)
    keypoints = np.full((n, people, NUM_KEYPOINTS, 3), np.nan)
    confidence = np.zeros((n, people, NUM_KEYPOINTS))
    person_id = np.full((n, people), -1, dtype=np.int64)
    for i, (k, c, p) in enumerate(zip(kp, conf, ids, strict=True)):
        keypoints[i, : k.shape[0]], confidence[i, : c.shape[0]], person_id[i, : p.shape[0]] = k, c, p
    bound = None
    if bounds and any(b is not None for b in bounds):
        bound = np.full((n, people, NUM_KEYPOINTS), np.nan)
        for i, b in enumerate(bounds):
            if b is not None:
                bound[i, : b.shape[0]] = b
    return HumanTrace(
        np.asarray(t, dtype=float), keypoints, confidence, person_id, tuple(KEYPOINT_NAMES), None, bound
    )
