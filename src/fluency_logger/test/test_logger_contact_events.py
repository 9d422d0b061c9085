"""The study's contact figures from traces with known answers: clearance while moving, contact episodes."""

from __future__ import annotations

import math

import numpy as np

from fluency_logger.metrics import contact_events, contacts, min_clearance_moving_m
from fluency_logger.traces import ClearanceTrace, JointTrace, RunArrays, TaskTrace


def _run() -> tuple[ClearanceTrace, RunArrays]:
    """10 s at 1 kHz; the robot rests in [4, 6) s; clearance every 10 ms, negative in [2, 2.5) and [5, 5.5)."""
    t = np.arange(10000) * 1e-3
    velocity = np.zeros((t.size, 7))
    velocity[:, 1] = np.where((t >= 4.0) & (t < 6.0), 0.0, 0.5)
    joints = JointTrace(t, np.zeros((t.size, 7)), velocity)
    tc = np.round(np.arange(1000) * 0.01, 6)
    gap = np.full(tc.size, 0.3)
    gap[(tc >= 2.0) & (tc < 2.5)] = -0.02
    gap[(tc >= 5.0) & (tc < 5.5)] = -0.05  # at rest: no contact
    gap[200] = -0.04  # the deepest point of the first episode
    ts = np.arange(0.0, 10.0, 0.02)
    task = TaskTrace(ts, np.zeros(ts.size, dtype=np.uint8), ts, np.zeros(ts.size, bool), ts * 0, ts * 0)
    return ClearanceTrace(tc, gap), RunArrays(joints=joints, task=task)


def test_min_clearance_while_moving_skips_the_robot_at_rest():
    clearance, arrays = _run()
    assert min_clearance_moving_m(clearance, arrays.joints, 0.0, 10.0, 1e-3) == -0.04
    assert min_clearance_moving_m(clearance, arrays.joints, 3.0, 10.0, 1e-3) == 0.3
    assert min_clearance_moving_m(clearance, arrays.joints, 4.2, 5.8, 1e-3) == math.inf


def test_contact_events_are_the_episodes_contacts_counts():
    clearance, arrays = _run()
    stops = [{"t0_s": 1.0, "cause": "zone"}, {"t0_s": 3.0, "cause": "zone"}]
    events = contact_events(clearance, arrays, stops, 0.0, 10.0, 1e-3)
    assert len(events) == contacts(clearance, arrays.joints, 0.0, 10.0, 1e-3)[0] == 1
    (e,) = events
    assert e["t_s"] == 2.0 and math.isclose(e["duration_s"], 0.5)
    assert e["min_clearance_m"] == -0.04 and e["max_joint_speed_rad_s"] == 0.5
    assert e["executor_state"] == 0 and e["last_stop_request"] == stops[0]
    assert contact_events(clearance, arrays, [], 3.0, 10.0, 1e-3) == []
