"""Metrics on synthetic traces with known answers; the workspace region."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from fluency_logger.metrics import (
    MetricsError,
    compute_metrics,
    hold_durations,
    hold_lookup,
    load_metric_params,
    task_window,
)
from fluency_logger.traces import (
    ClearanceTrace,
    HumanTrace,
    JointTrace,
    RunArrays,
    SafetyTrace,
    StopTrace,
    TaskTrace,
)
from fluency_logger.workspace import HumanCapsule, Workspace, WorkspaceError, human_inside

PARAMS = load_metric_params()
NAMES = PARAMS.default_keypoint_names
END = 40.0
STOPS = ((10.0, 12.0), (20.0, 23.5))  # the robot stands still twice: 2.0 s + 3.5 s


def _stopped(t: np.ndarray) -> np.ndarray:
    return np.any([(t >= a) & (t < b) for a, b in STOPS], axis=0)


def _joints(start: float = 0.0) -> JointTrace:
    t = np.arange(0.0, END + 1.0, 1e-3)
    speed = np.where(_stopped(t) | (t < start) | (t >= END), 0.0, 0.5)  # ||dq|| = 0.5 rad/s when moving
    velocity = np.zeros((t.size, 7))
    velocity[:, 0] = speed
    return JointTrace(t, np.zeros((t.size, 7)), velocity)


def _person(x: float) -> np.ndarray:
    """An upright person whose trunk axis is at (x, 0): (18, 3) keypoints, z relative to the robot base."""
    kp = np.zeros((18, 3))
    kp[:, 0] = x
    z = {"nose": 0.75, "neck": 0.55, "right_ear": 0.75, "left_ear": 0.75, "right_eye": 0.78, "left_eye": 0.78,
         "right_shoulder": 0.55, "left_shoulder": 0.55, "right_elbow": 0.3, "left_elbow": 0.3,
         "right_wrist": 0.1, "left_wrist": 0.1, "right_hip": 0.05, "left_hip": 0.05, "right_knee": -0.4,
         "left_knee": -0.4, "right_ankle": -0.8, "left_ankle": -0.8}  # fmt: skip
    for name, height in z.items():
        kp[NAMES.index(name), 2] = height
    kp[NAMES.index("right_shoulder"), 1] = -0.2
    kp[NAMES.index("left_shoulder"), 1] = 0.2
    kp[NAMES.index("right_elbow"), 1] = -0.25
    kp[NAMES.index("left_elbow"), 1] = 0.25
    return kp


def _human(inside: tuple[float, float] = (5.0, 15.0)) -> HumanTrace:
    """Human with trunk at x = 0.9 m (inside the 0.98 m cylinder) during ``inside``, else at 3 m."""
    t = np.arange(0.0, END + 1.0, 1 / 30)
    x = np.where((t >= inside[0]) & (t < inside[1]), 0.9, 3.0)
    keypoints = np.stack([_person(xi) for xi in x])[:, None]
    return HumanTrace(
        t, keypoints, np.ones(keypoints.shape[:-1]), np.zeros((t.size, 1), dtype=np.int64), NAMES
    )


def _safety() -> SafetyTrace:
    t = np.arange(0.0, END + 1.0, 0.05)
    stopped = _stopped(t)
    clearance = np.ones(t.size)
    clearance[(t >= 21.0) & (t < 21.5)] = -0.05  # overlap while the robot stands still: no contact
    clearance[(t >= 30.0) & (t < 30.2)] = -0.01  # overlap while it moves: one contact of 0.2 s
    radii = np.where(stopped[:, None], 1.0, np.array([0.5, 0.6, 0.6, 0.6]))
    return SafetyTrace(
        t_s=t,
        state=stopped.astype(np.uint8),
        stop_requested=np.isin(np.round(t, 3), [9.95, 19.95]),
        stop_time_s=np.where(stopped, 0.4, 0.2),
        zone_radius_m=radii,
        min_clearance_m=clearance,
        reaction_budget_exceeded=np.isin(np.round(t, 3), [19.95]),
        capsule_names=("base", "upper_arm", "forearm", "hand"),
        approach="optimal",
    )


def _task() -> TaskTrace:
    t = np.arange(0.0, END + 1.0, 0.02)
    stops = (t >= 10.0).astype(int) + (t >= 20.0).astype(int)
    done = t >= END
    return TaskTrace(
        t_s=t,
        state=np.where(done, 4, 0).astype(np.uint8),
        elapsed_s=np.minimum(t, END),
        done=done,
        stops=stops,
        late_stops=(t >= 20.0).astype(int),
    )


def _run(**overrides) -> RunArrays:
    base = {"joints": _joints(), "safety": _safety(), "task": _task(), "human": _human()}
    base.update(overrides)
    return RunArrays(**base)


def test_robot_that_stops_twice_and_human_inside_for_ten_seconds() -> None:
    m = compute_metrics(_run(), PARAMS)
    assert m.completed and m.t_time_source == "task_status"
    assert m.t_time_s == pytest.approx(END, abs=1e-9)
    assert m.idle_time_s == pytest.approx(5.5, abs=2e-3)
    assert m.r_idle_pct == pytest.approx(100 * 5.5 / END, abs=0.01)
    assert m.human_in_workspace_time_s == pytest.approx(10.0, abs=0.04)  # 30 Hz skeletons
    assert m.concurrent_ws_time_s == pytest.approx(8.0, abs=0.04)  # 10 s inside minus the 2 s stop
    assert m.c_act_ws_pct == pytest.approx(20.0, abs=0.1)
    assert m.r_stops == 2 and m.r_stops_source == "task_status.stops"
    assert m.mean_stop_time_s == pytest.approx(0.2)  # only cycles with the robot moving
    assert m.mean_zone_radius_m == pytest.approx((0.5, 0.6, 0.6, 0.6))
    assert m.min_clearance_m == pytest.approx(-0.05)
    assert m.contacts == 1 and m.contact_time_s == pytest.approx(0.2, abs=1e-6)
    assert m.reaction_time_violations == 1 and m.reaction_budget_exceeded == 1
    assert m.approach == "optimal"
    assert m.as_dict()["mean_zone_radius_m"] == pytest.approx([0.5, 0.6, 0.6, 0.6])


def test_without_task_status_the_window_comes_from_joint_motion() -> None:
    m = compute_metrics(_run(task=None, joints=_joints(start=1.0)), PARAMS)
    assert m.t_time_source == "joint_motion"
    assert m.task_start_s == pytest.approx(1.0) and m.task_end_s == pytest.approx(END)
    assert m.t_time_s == pytest.approx(END - 1.0, abs=2e-3)
    assert m.idle_time_s == pytest.approx(5.5, abs=2e-3)
    # R-STOPS falls back to the supervisor's stop requests, then to published stop trajectories
    assert (m.r_stops, m.r_stops_source) == (2, "safety_status.stop_requested")
    stops = StopTrace(np.array([10.0, 20.0, 50.0]), np.array([10.05, 20.05, 50.0]), np.array([0.2, 0.2, 0.2]))
    m2 = compute_metrics(_run(task=None, stops=stops), PARAMS)
    assert (m2.r_stops, m2.r_stops_source) == (2, "stop_trajectory")


def test_static_zones_give_the_exact_constant_means() -> None:
    safety = _safety()
    safety = replace(
        safety, stop_time_s=np.full(len(safety), 0.40), zone_radius_m=np.full((len(safety), 4), 1.745)
    )
    m = compute_metrics(_run(safety=safety), PARAMS)
    assert m.mean_stop_time_s == 0.40 and m.mean_zone_radius_m == (1.745,) * 4


def test_dense_clearance_and_unfinished_task() -> None:
    t = np.arange(0.0, END, 1e-3)
    gap = np.where((t >= 5.0) & (t < 5.5), -0.02, 0.3)
    m = compute_metrics(_run(), PARAMS, clearance=ClearanceTrace(t, gap))
    assert m.contacts == 1 and m.contact_time_s == pytest.approx(0.5, abs=2e-3) and m.min_clearance_m == -0.02
    task = _task()
    task = replace(task, done=np.zeros(len(task), bool), state=np.zeros(len(task), np.uint8))
    m = compute_metrics(_run(task=task, human=None), PARAMS)
    assert not m.completed and m.c_act_ws_pct == 0.0 and m.human_in_workspace_time_s == 0.0
    with pytest.raises(MetricsError):
        compute_metrics(RunArrays(), PARAMS)
    unknown = replace(_human(), keypoint_names=tuple(f"k{i}" for i in range(18)))
    m = compute_metrics(_run(human=unknown), PARAMS)  # no crash: C-ACT-WS unknown, the rest computed
    assert math.isnan(m.c_act_ws_pct) and m.notes and m.r_stops == 2
    idle = _joints()
    idle = replace(idle, velocity=np.zeros_like(idle.velocity))
    assert task_window(idle, None)[3] == "joint_motion"


def test_hold_helpers() -> None:
    assert hold_durations(np.array([0.0, 1.0, 3.0]), 0.5, 4.0) == pytest.approx([0.5, 2.0, 1.0])
    assert hold_lookup(np.array([0.0, 1.0]), np.array([-1.0, 0.5, 1.5, 9.0]), max_age_s=1.0).tolist() == [
        -1,
        0,
        1,
        -1,
    ]


def test_workspace_region() -> None:
    ws = Workspace()
    assert ws.radius_m == pytest.approx(0.855 + 0.125)
    points = np.array([[0.9, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 0.0, 1.6], [0.0, 0.0, -0.05]])
    assert ws.contains(points).tolist() == [True, False, False, False]
    assert ws.contains(points, 0.1).tolist() == [True, True, True, True]
    # a forearm reaching across the cylinder, both ends outside: inside thanks to the axis samples
    kp = np.full((1, 1, 18, 3), np.nan)
    conf = np.zeros((1, 1, 18))
    elbow, wrist = NAMES.index("left_elbow"), NAMES.index("left_wrist")
    kp[0, 0, elbow] = (1.5, -1.2, 0.5)
    kp[0, 0, wrist] = (1.5, 1.2, 0.5)
    conf[0, 0, [elbow, wrist]] = 1.0
    forearm = (HumanCapsule("forearm_left", ("left_elbow",), ("left_wrist",), 0.06),)
    assert not human_inside(kp, conf, NAMES, forearm, ws, samples=2)[0]
    assert not human_inside(kp, conf, NAMES, forearm, ws, samples=5)[0]  # axis at x = 1.5 m: outside
    kp[0, 0, [elbow, wrist], 0] = 0.95
    assert human_inside(kp, conf, NAMES, forearm, ws, samples=5)[0]
    conf[0, 0, wrist] = 0.0  # a missing end point disables the capsule
    assert not human_inside(kp, conf, NAMES, forearm, ws)[0]
    assert (
        human_inside(np.zeros((3, 0, 18, 3)), np.zeros((3, 0, 18)), NAMES, forearm, ws).tolist()
        == [False] * 3
    )
    with pytest.raises(WorkspaceError):
        human_inside(kp, conf, ("a",), forearm, ws)
    with pytest.raises(WorkspaceError):
        human_inside(kp[0], conf[0], NAMES, forearm, ws)


def test_params_file_defaults() -> None:
    assert PARAMS.idle_speed_rad_s == 0.05 and PARAMS.contact_speed_rad_s == 1e-3
    assert [c.name for c in PARAMS.human_capsules][:2] == ["head", "trunk"]
    assert PARAMS.human_capsules[0].radius_m == 0.16 and len(NAMES) == 18
    assert math.isclose(PARAMS.workspace.z_max_m, 1.5)


def test_true_runs_are_the_contact_episodes():
    from fluency_logger.metrics import true_runs

    assert true_runs([]) == []
    assert true_runs([False, False]) == []
    assert true_runs([True]) == [(0, 0)]
    assert true_runs([True, True, False, True, False, False, True, True]) == [(0, 1), (3, 3), (6, 7)]
