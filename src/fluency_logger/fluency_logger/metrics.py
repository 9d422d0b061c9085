"""Fluency and safety metrics of one run (paper section 3.5; Hoffman, IEEE THMS 49(3) 2019).

Numbers in, numbers out: every function takes the arrays of ``traces`` (from a bag or from the in-process
study) and returns plain floats. Time shares are integrated over the joint-state samples, each holding for
``[t_i, t_{i+1})`` and clipped to the task window ``[t_start, t_end)``.

- **T-TIME** [s]: t_end - t_start. With a TaskStatus trace: the executor's ``elapsed_s`` at the first ``done``
  sample (t_start = t_done - elapsed_s); if the task never completed, the last sample (``completed`` False).
  Without it: from the first to the last joint sample with max_i |dq_i| > ``motion_speed_rad_s``.
- **R-IDLE** [%] = 100 * T_idle / T-TIME, T_idle = time with ||dq|| < ``idle_speed_rad_s`` (0.05 rad/s).
- **C-ACT-WS** [%] = 100 * T_cws / T-TIME, T_cws = time with ||dq|| >= 0.05 rad/s (robot active) and
  the human at least partly inside the workspace (``workspace.human_inside``; the last skeleton, held for
  at most ``human_max_age_s``). The paper's participants always walk, so the human is always active.
- **R-STOPS**: stop trajectories engaged by the robot (paper: "the number of times a stop trajectory has been
  engaged"): the increase of the executor's ``TaskStatus.stops`` counter over the window; without TaskStatus,
  the stop trajectories published on ``/ssm/stop_trajectory`` whose start lies in the window; without those,
  the supervisor cycles with ``stop_requested``. ``r_stops_source`` says which was used.
- **mean stop time** [s] and **mean zone radius per robot capsule** [m]: means over the supervisor cycles
  of the window in which the robot moves (||dq|| >= 0.05 rad/s at the cycle time).
- **minimum clearance** [m]: smallest gap between a human and a robot capsule over the window (from
  ``SafetyStatus.min_clearance_m``, or a denser ``ClearanceTrace``); ``inf`` if nobody was seen.
- **contacts**: number of episodes in which the clearance is negative (capsules overlap) while any joint speed
  exceeds ``contact_speed_rad_s`` (1e-3 rad/s); ``contact_time_s`` their duration. For the study's safety
  figures, ``min_clearance_moving_m`` (the smallest clearance while a joint moves) and ``contact_events``
  (each episode with its depth, the robot's speed, the executor's state and the last stop before it).
- **reaction-time violations**: stops the executor received after their start time t0 + t_r (increase of
  ``TaskStatus.late_stops``); ``reaction_budget_exceeded`` counts supervisor cycles whose skeleton-to-stop
  latency exceeded t_r.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from .contact_rule import contact_speed_ratio, violation_gap_m
from .traces import ClearanceTrace, HumanTrace, JointTrace, RunArrays, SafetyTrace, StopTrace, TaskTrace
from .workspace import HumanCapsule, Workspace, WorkspaceError, human_inside

DONE_STATE = 4  # ssm_interfaces/TaskStatus.STATE_DONE


class MetricsError(ValueError):
    """The traces cannot give the metric (no joint states, empty task window, mismatched shapes)."""


@dataclass(frozen=True)
class MetricParams:
    """Thresholds and regions of the metrics; defaults from ``data/metrics.yaml`` (sources there)."""

    idle_speed_rad_s: float = 0.05
    contact_speed_rad_s: float = 1e-3
    motion_speed_rad_s: float = 1e-3
    human_max_age_s: float = 0.2
    keypoint_min_confidence: float = 0.0
    capsule_samples: int = 5
    workspace: Workspace = field(default_factory=Workspace)
    human_capsules: tuple[HumanCapsule, ...] = ()
    default_keypoint_names: tuple[str, ...] = ()


def load_metric_params(path: str | Path | None = None) -> MetricParams:
    """MetricParams from a YAML file (default: the package's ``data/metrics.yaml``)."""
    if path is None:
        text = resources.files("fluency_logger").joinpath("data/metrics.yaml").read_text(encoding="utf-8")
    else:
        text = Path(path).read_text(encoding="utf-8")
    data = yaml.safe_load(text) or {}
    ws = data.get("workspace", {})
    return MetricParams(
        idle_speed_rad_s=float(data.get("idle_speed_rad_s", 0.05)),
        contact_speed_rad_s=float(data.get("contact_speed_rad_s", 1e-3)),
        motion_speed_rad_s=float(data.get("motion_speed_rad_s", 1e-3)),
        human_max_age_s=float(data.get("human_max_age_s", 0.2)),
        keypoint_min_confidence=float(data.get("keypoint_min_confidence", 0.0)),
        capsule_samples=int(data.get("capsule_samples", 5)),
        workspace=Workspace(
            radius_m=float(ws.get("radius_m", 0.98)),
            z_min_m=float(ws.get("z_min_m", 0.0)),
            z_max_m=float(ws.get("z_max_m", 1.5)),
            center_xy_m=tuple(float(v) for v in ws.get("center_xy_m", (0.0, 0.0))),
        ),
        human_capsules=tuple(
            HumanCapsule(str(c["name"]), tuple(c["a"]), tuple(c["b"]), float(c["radius_m"]))
            for c in data.get("human_capsules", [])
        ),
        default_keypoint_names=tuple(data.get("default_keypoint_names", ())),
    )


@dataclass
class RunMetrics:
    """Metrics of one run (see module docstring for every definition)."""

    t_time_s: float
    r_idle_pct: float
    c_act_ws_pct: float
    r_stops: int
    mean_stop_time_s: float
    mean_zone_radius_m: tuple[float, ...]
    min_clearance_m: float
    contacts: int
    contact_time_s: float
    reaction_time_violations: int
    reaction_budget_exceeded: int
    idle_time_s: float
    concurrent_ws_time_s: float
    human_in_workspace_time_s: float
    task_start_s: float
    task_end_s: float
    completed: bool
    t_time_source: str = ""
    r_stops_source: str = ""
    approach: str = ""
    notes: tuple[str, ...] = ()
    undecodable_messages: dict[str, int] = field(default_factory=dict)  # topic -> skipped (bag_reader)
    violations: int = 0  # contact episodes that are violations (``contact_rule``; Approaches 1-4: contacts)
    permitted_contacts: int = 0  # contact episodes while moving that are not (Approach 5)
    max_contact_speed_ratio: float = 0.0  # largest robot speed / v_perm of a contact while moving

    def as_dict(self) -> dict:
        """JSON-friendly dict (tuples become lists, inf/NaN stay floats)."""
        out = asdict(self)
        out["mean_zone_radius_m"] = list(self.mean_zone_radius_m)
        out["notes"] = list(self.notes)
        return out


# -- sample-and-hold helpers --------------------------------------------------------------------------------
def hold_durations(t_s: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    """Duration [s] each sample holds inside [start, end): sample i covers [t_i, t_{i+1}), the last to end."""
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return np.zeros(0)
    upper = np.append(t[1:], max(end_s, t[-1]))
    lo = np.clip(t, start_s, end_s)
    hi = np.clip(upper, start_s, end_s)
    return np.maximum(hi - lo, 0.0)


def hold_lookup(t_samples: np.ndarray, t_query: np.ndarray, max_age_s: float = math.inf) -> np.ndarray:
    """Index of the latest sample at or before each query time, -1 if none or older than max_age_s."""
    t_samples = np.asarray(t_samples, dtype=float)
    t_query = np.asarray(t_query, dtype=float)
    if t_samples.size == 0:
        return np.full(t_query.shape, -1, dtype=np.int64)
    idx = np.searchsorted(t_samples, t_query, side="right") - 1
    ok = idx >= 0
    age = np.where(ok, t_query - t_samples[np.maximum(idx, 0)], np.inf)
    return np.where(ok & (age <= max_age_s), idx, -1)


def joint_speed_norm(joints: JointTrace) -> np.ndarray:
    """||dq|| [rad/s] per joint sample (NaN velocities count as 0)."""
    return np.linalg.norm(np.nan_to_num(np.asarray(joints.velocity, dtype=float)), axis=1)


def joint_speed_max(joints: JointTrace) -> np.ndarray:
    """max_i |dq_i| [rad/s] per joint sample."""
    velocity = np.nan_to_num(np.asarray(joints.velocity, dtype=float))
    return np.abs(velocity).max(axis=1) if velocity.shape[1] else np.zeros(velocity.shape[0])


def _speed_at(joints: JointTrace, t_query: np.ndarray, speed: np.ndarray) -> np.ndarray:
    idx = hold_lookup(joints.t_s, t_query)
    return np.where(idx >= 0, speed[np.maximum(idx, 0)], 0.0)


# -- the metrics ---------------------------------------------------------------------------------------------
def task_window(
    joints: JointTrace | None, task: TaskTrace | None, motion_speed_rad_s: float = 1e-3
) -> tuple[float, float, bool, str]:
    """(t_start [s], t_end [s], completed, source) of the task (T-TIME = t_end - t_start)."""
    if task is not None and len(task) > 0:
        done = np.asarray(task.done, dtype=bool) | (np.asarray(task.state) == DONE_STATE)
        elapsed = np.asarray(task.elapsed_s, dtype=float)
        i = int(np.argmax(done)) if done.any() else len(task) - 1
        t_end = float(task.t_s[i])
        t_start = t_end - float(elapsed[i]) if np.isfinite(elapsed[i]) else float(task.t_s[0])
        return t_start, t_end, bool(done.any()), "task_status"
    if joints is None or len(joints) == 0:
        raise MetricsError("neither a TaskStatus nor a JointState trace: no task window")
    moving = np.nonzero(joint_speed_max(joints) > motion_speed_rad_s)[0]
    if moving.size == 0:
        t0 = float(joints.t_s[0])
        return t0, t0, False, "joint_motion"
    t_end_index = moving[-1] + 1 if moving[-1] + 1 < len(joints) else moving[-1]
    return float(joints.t_s[moving[0]]), float(joints.t_s[t_end_index]), True, "joint_motion"


def idle_time_s(joints: JointTrace, start_s: float, end_s: float, idle_speed_rad_s: float = 0.05) -> float:
    """Time [s] in [start, end) with ||dq|| < idle_speed_rad_s (R-IDLE numerator)."""
    dt = hold_durations(joints.t_s, start_s, end_s)
    return float(dt[joint_speed_norm(joints) < idle_speed_rad_s].sum())


def human_inside_samples(human: HumanTrace, params: MetricParams) -> np.ndarray:
    """Bool per skeleton sample: the human is at least partly inside the workspace."""
    names = human.keypoint_names or params.default_keypoint_names
    return human_inside(
        human.keypoints,
        human.confidence,
        tuple(names),
        params.human_capsules,
        params.workspace,
        min_confidence=params.keypoint_min_confidence,
        samples=params.capsule_samples,
    )


def inside_at(
    human: HumanTrace | None, inside: np.ndarray | None, t_query: np.ndarray, max_age_s: float
) -> np.ndarray:
    """Human-inside flag held at query times (False where no recent skeleton)."""
    if human is None or inside is None or len(human) == 0:
        return np.zeros(np.shape(t_query), dtype=bool)
    idx = hold_lookup(human.t_s, t_query, max_age_s)
    return np.where(idx >= 0, inside[np.maximum(idx, 0)], False)


def concurrent_ws_time_s(
    joints: JointTrace,
    human: HumanTrace | None,
    inside: np.ndarray | None,
    start_s: float,
    end_s: float,
    idle_speed_rad_s: float = 0.05,
    max_age_s: float = 0.2,
) -> tuple[float, float]:
    """(time robot active and human inside, time human inside) [s] over [start, end) (C-ACT-WS)."""
    dt = hold_durations(joints.t_s, start_s, end_s)
    human_in = inside_at(human, inside, joints.t_s, max_age_s)
    active = joint_speed_norm(joints) >= idle_speed_rad_s
    return float(dt[active & human_in].sum()), float(dt[human_in].sum())


def count_increase(counter: np.ndarray) -> int:
    """Total increase of a monotonic counter, robust to restarts (sum of positive steps)."""
    values = np.asarray(counter, dtype=np.int64)
    if values.size < 2:
        return 0
    steps = np.diff(values)
    return int(steps[steps > 0].sum())


def counter_increase_in_window(t_s: np.ndarray, counter: np.ndarray, start_s: float, end_s: float) -> int:
    """Increase of a counter over [start, end]: from its last value at or before start (0 if none)."""
    t = np.asarray(t_s, dtype=float)
    values = np.asarray(counter, dtype=np.int64)
    before = values[t <= start_s]
    base = before[-1:] if before.size else np.zeros(1, dtype=np.int64)
    return count_increase(np.concatenate([base, values[(t > start_s) & (t <= end_s)]]))


def _in_window(t_s: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    t = np.asarray(t_s, dtype=float)
    return (t >= start_s) & (t <= end_s)


def stops_engaged(
    task: TaskTrace | None, stops: StopTrace | None, safety: SafetyTrace | None, start_s: float, end_s: float
) -> tuple[int, str]:
    """(R-STOPS, source): executor counter, else published stop trajectories, else stop requests."""
    if task is not None and len(task) > 0:
        return counter_increase_in_window(task.t_s, task.stops, start_s, end_s), "task_status.stops"
    if stops is not None and len(stops) > 0:
        return int(_in_window(stops.start_s, start_s, end_s).sum()), "stop_trajectory"
    if safety is not None and len(safety) > 0:
        mask = _in_window(safety.t_s, start_s, end_s) & np.asarray(safety.stop_requested, dtype=bool)
        return int(mask.sum()), "safety_status.stop_requested"
    return 0, "none"


def means_while_moving(
    safety: SafetyTrace, joints: JointTrace, start_s: float, end_s: float, idle_speed_rad_s: float = 0.05
) -> tuple[float, tuple[float, ...]]:
    """(mean stop time [s], mean zone radius per capsule [m]) over the cycles in the window with the robot
    moving; NaN when there is no such cycle."""
    t = np.asarray(safety.t_s, dtype=float)
    moving = _speed_at(joints, t, joint_speed_norm(joints)) >= idle_speed_rad_s
    mask = _in_window(t, start_s, end_s) & moving
    radii = np.asarray(safety.zone_radius_m, dtype=float)
    if not mask.any():
        return math.nan, tuple(math.nan for _ in range(radii.shape[1] if radii.ndim == 2 else 0))
    stop_time = exact_mean(np.asarray(safety.stop_time_s, dtype=float)[mask])
    zone = tuple(exact_mean(radii[mask][:, k]) for k in range(radii.shape[1])) if radii.ndim == 2 else ()
    return stop_time, zone


def exact_mean(values: np.ndarray) -> float:
    """Mean of the finite values, exact for a constant series (0.40 s stays 0.40 s); NaN if none."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan
    if np.all(x == x[0]):
        return float(x[0])
    return math.fsum(x.tolist()) / x.size


STATE_FAULT = 3  # SafetyStatus.STATE_FAULT


def clearance_from_safety(safety: SafetyTrace) -> ClearanceTrace:
    """The supervisor's min clearance per cycle as a ClearanceTrace; NaN (no clearance) in the cycles that
    faulted: their inputs were rejected (a malformed, unknown or stale skeleton, a bad joint state), so what
    the supervisor measured there is no clearance of the run (issue 23: fuzzed skeletons gave -0.89 m)."""
    gap = np.asarray(safety.min_clearance_m, dtype=float)
    state = np.asarray(safety.state)
    if state.shape == gap.shape:
        gap = np.where(state == STATE_FAULT, np.nan, gap)
    return ClearanceTrace(np.asarray(safety.t_s, dtype=float), gap)


def min_clearance_m(clearance: ClearanceTrace, start_s: float, end_s: float) -> float:
    """Smallest finite clearance [m] in the window (inf if none)."""
    values = np.asarray(clearance.clearance_m, dtype=float)[_in_window(clearance.t_s, start_s, end_s)]
    values = values[np.isfinite(values)]
    return float(values.min()) if values.size else math.inf


def contacts(
    clearance: ClearanceTrace,
    joints: JointTrace,
    start_s: float,
    end_s: float,
    contact_speed_rad_s: float = 1e-3,
) -> tuple[int, float]:
    """(number of contact episodes, their duration [s]): clearance < 0 while max |dq_i| > threshold."""
    t = np.asarray(clearance.t_s, dtype=float)
    if t.size == 0:
        return 0, 0.0
    overlap = np.nan_to_num(np.asarray(clearance.clearance_m, dtype=float), nan=np.inf) < 0.0
    moving = _speed_at(joints, t, joint_speed_max(joints)) > contact_speed_rad_s
    contact = overlap & moving & _in_window(t, start_s, end_s)
    episodes = int(np.count_nonzero(contact & ~np.concatenate([[False], contact[:-1]])))
    duration = float(hold_durations(t, start_s, end_s)[contact].sum())
    return episodes, duration


def _moving_at(t: np.ndarray, joints: JointTrace, speed_rad_s: float) -> np.ndarray:
    return _speed_at(joints, t, joint_speed_max(joints)) > speed_rad_s


def contact_masks(
    clearance: ClearanceTrace,
    violating: ClearanceTrace,
    joints: JointTrace,
    start_s: float,
    end_s: float,
    contact_speed_rad_s: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """(violation, permitted) per instant of ``clearance`` in the window: a contact while moving
    (``clearance`` < 0) that is a violation (``violating``, the ``contact_rule.violation_gap_m`` trace at the
    same instants, < 0), or not (Approach 5's permitted contacts)."""
    t = np.asarray(clearance.t_s, dtype=float)
    gap = np.nan_to_num(np.asarray(clearance.clearance_m, dtype=float), nan=np.inf)
    bad = np.nan_to_num(np.asarray(violating.clearance_m, dtype=float), nan=np.inf) < 0.0
    hit = (gap < 0.0) & _moving_at(t, joints, contact_speed_rad_s) & _in_window(t, start_s, end_s)
    return hit & bad, hit & ~bad


def permitted_contacts(
    clearance: ClearanceTrace,
    violating: ClearanceTrace,
    joints: JointTrace,
    start_s: float,
    end_s: float,
    contact_speed_rad_s: float = 1e-3,
) -> int:
    """Episodes of Approach 5's permitted contacts (``contact_masks``)."""
    if np.asarray(clearance.t_s).size == 0:
        return 0
    return len(true_runs(contact_masks(clearance, violating, joints, start_s, end_s, contact_speed_rad_s)[1]))


def max_contact_speed_ratio(
    clearance: ClearanceTrace,
    ratio: np.ndarray,
    joints: JointTrace,
    start_s: float,
    end_s: float,
    contact_speed_rad_s: float = 1e-3,
) -> float:
    """The largest ``ratio`` (``contact_rule.contact_speed_ratio``, per instant of ``clearance``) of a contact
    while moving in the window (0 without one)."""
    t = np.asarray(clearance.t_s, dtype=float)
    gap = np.nan_to_num(np.asarray(clearance.clearance_m, dtype=float), nan=np.inf)
    hit = (gap < 0.0) & _moving_at(t, joints, contact_speed_rad_s) & _in_window(t, start_s, end_s)
    return float(np.asarray(ratio, dtype=float)[hit].max()) if hit.any() else 0.0


def supervisor_contact_traces(safety: SafetyTrace) -> tuple[ClearanceTrace, np.ndarray]:
    """(the violation-gap trace, the speed ratio per cycle) of a bag's SafetyStatus (``contact_rule`` on the
    closest pair's v_perm and robot speed; Approach 5 only, the strict rule otherwise; faulted cycles none)."""
    gap = np.asarray(clearance_from_safety(safety).clearance_m, dtype=float)
    pfl = safety.approach == "pfl_scaling" and len(safety.closest_permissible_speed_m_s) == len(safety)
    v_perm = np.asarray(safety.closest_permissible_speed_m_s, dtype=float) if pfl else None
    speed = np.asarray(safety.closest_robot_speed_m_s, dtype=float) if pfl else np.zeros_like(gap)
    pair = (gap[:, None], speed[:, None], None if v_perm is None else v_perm[:, None])
    trace = ClearanceTrace(np.asarray(safety.t_s, dtype=float), violation_gap_m(*pair))
    return trace, contact_speed_ratio(*pair)


def contact_kinds(arrays: RunArrays, params: MetricParams | None = None):
    """(t, clearance, violation, permitted) per supervisor cycle of a bag: the contacts while the robot moves
    (``contact_speed_rad_s``) by the supervisor's clearance, as violations or permitted contacts
    (``contact_rule`` on the closest pair; the faulted cycles have no clearance)."""
    params = params or load_metric_params()
    clearance = clearance_from_safety(arrays.safety)
    violating, _ = supervisor_contact_traces(arrays.safety)
    masks = contact_masks(
        clearance, violating, arrays.joints, -math.inf, math.inf, params.contact_speed_rad_s
    )
    gap = np.nan_to_num(np.asarray(clearance.clearance_m, dtype=float), nan=np.inf)
    return np.asarray(clearance.t_s, dtype=float), gap, *masks


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of consecutive True values of ``mask`` (contact episodes)."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def min_clearance_moving_m(
    clearance: ClearanceTrace, joints: JointTrace, start_s: float, end_s: float, speed_rad_s: float
) -> float:
    """Smallest clearance [m] in [start, end] at instants where some joint moves faster than ``speed_rad_s``."""
    t = np.asarray(clearance.t_s, dtype=float)
    speed = _speed_at(joints, t, joint_speed_max(joints))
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
    last stop request before it (``stops``: dicts with ``t0_s``, in time order; for the report's
    explanation)."""
    t = np.asarray(clearance.t_s, dtype=float)
    gap = np.asarray(clearance.clearance_m, dtype=float)
    speed = _speed_at(arrays.joints, t, joint_speed_max(arrays.joints))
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


def reaction_violations(
    task: TaskTrace | None, safety: SafetyTrace | None, start_s: float, end_s: float
) -> tuple[int, int]:
    """(late stops from TaskStatus.late_stops, cycles with reaction_budget_exceeded) in the window."""
    late = 0
    if task is not None and len(task) > 0:
        late = counter_increase_in_window(task.t_s, task.late_stops, start_s, end_s)
    budget = 0
    if safety is not None and len(safety) > 0 and len(safety.reaction_budget_exceeded) == len(safety):
        mask = _in_window(safety.t_s, start_s, end_s) & np.asarray(
            safety.reaction_budget_exceeded, dtype=bool
        )
        budget = int(mask.sum())
    return late, budget


def compute_metrics(
    arrays: RunArrays,
    params: MetricParams | None = None,
    clearance: ClearanceTrace | None = None,
    contact_traces: tuple[ClearanceTrace, np.ndarray] | None = None,
) -> RunMetrics:
    """All metrics of one run. ``clearance`` defaults to the supervisor's ``min_clearance_m``;
    ``contact_traces`` (the ``contact_rule.violation_gap_m`` trace at the instants of ``clearance`` and the
    speed ratio at each) default to the rule on the supervisor's closest pair with the supervisor's
    clearance, and to the strict rule (violations = contacts) with a ``clearance`` given alone."""
    params = params or load_metric_params()
    joints = arrays.joints
    if joints is None or len(joints) == 0:
        raise MetricsError("the run has no joint states" + _skipped_note(arrays.undecodable, ": "))
    start, end, completed, window_source = task_window(joints, arrays.task, params.motion_speed_rad_s)
    t_time = end - start
    idle = idle_time_s(joints, start, end, params.idle_speed_rad_s) if t_time > 0 else 0.0
    inside, notes, supervisor_clearance = None, [], False
    if arrays.human is not None and len(arrays.human) > 0 and params.human_capsules:
        try:
            inside = human_inside_samples(arrays.human, params)
        except WorkspaceError as err:  # e.g. keypoint names the capsules do not know
            notes.append(f"C-ACT-WS not computed: {err}")
    cws, human_in = concurrent_ws_time_s(
        joints, arrays.human, inside, start, end, params.idle_speed_rad_s, params.human_max_age_s
    )
    if notes:
        cws = human_in = math.nan
    r_stops, stops_source = stops_engaged(arrays.task, arrays.stops, arrays.safety, start, end)
    mean_ts, mean_zone = math.nan, ()
    if arrays.safety is not None and len(arrays.safety) > 0:
        mean_ts, mean_zone = means_while_moving(arrays.safety, joints, start, end, params.idle_speed_rad_s)
        supervisor_clearance = clearance is None
        clearance = clearance or clearance_from_safety(arrays.safety)
    min_gap, n_contacts, contact_s, n_violations, n_permitted, ratio = math.inf, 0, 0.0, 0, 0, 0.0
    if clearance is not None:
        speed = params.contact_speed_rad_s
        min_gap = min_clearance_m(clearance, start, end)
        n_contacts, contact_s = contacts(clearance, joints, start, end, speed)
        n_violations = n_contacts
        if contact_traces is None and supervisor_clearance:  # the rule on the supervisor's closest pair
            contact_traces = supervisor_contact_traces(arrays.safety)
        if contact_traces is not None:
            violating, ratios = contact_traces
            n_violations = contacts(violating, joints, start, end, speed)[0]
            n_permitted = permitted_contacts(clearance, violating, joints, start, end, speed)
            ratio = max_contact_speed_ratio(clearance, ratios, joints, start, end, speed)
    late, budget = reaction_violations(arrays.task, arrays.safety, start, end)
    if arrays.undecodable:
        notes.append(_skipped_note(arrays.undecodable))
    share = (lambda x: 100.0 * x / t_time) if t_time > 0 else (lambda x: math.nan)
    approach = arrays.run_metadata.get("approach", "") or (arrays.safety.approach if arrays.safety else "")
    return RunMetrics(
        t_time_s=t_time,
        r_idle_pct=share(idle),
        c_act_ws_pct=share(cws),
        r_stops=r_stops,
        mean_stop_time_s=mean_ts,
        mean_zone_radius_m=mean_zone,
        min_clearance_m=min_gap,
        contacts=n_contacts,
        contact_time_s=contact_s,
        reaction_time_violations=late,
        reaction_budget_exceeded=budget,
        idle_time_s=idle,
        concurrent_ws_time_s=cws,
        human_in_workspace_time_s=human_in,
        task_start_s=start,
        task_end_s=end,
        completed=completed,
        t_time_source=window_source,
        r_stops_source=stops_source,
        approach=approach,
        notes=tuple(notes),
        undecodable_messages=dict(arrays.undecodable),
        violations=n_violations,
        permitted_contacts=n_permitted,
        max_contact_speed_ratio=ratio,
    )


def metric_lines(metrics: dict) -> list[str]:
    """``RunMetrics.as_dict()`` as aligned "name  value" lines: floats with 3 decimals, lists item by item (zone
    radii are floats, notes strings), anything else as it is."""
    width = max((len(k) for k in metrics), default=0)

    def shown(value) -> str:
        return f"{value:.3f}" if isinstance(value, float) else str(value)

    return [
        f"{key:{width}s}  {', '.join(map(shown, value)) if isinstance(value, list) else shown(value)}"
        for key, value in metrics.items()
    ]


def _skipped_note(undecodable: dict[str, int], prefix: str = "") -> str:
    """The note for messages the bag reader skipped ("" when none): the metrics come from the rest."""
    if not undecodable:
        return ""
    listed = ", ".join(f"{n} on {topic}" for topic, n in sorted(undecodable.items()))
    return f"{prefix}undecodable messages skipped ({listed}); metrics from the rest"
