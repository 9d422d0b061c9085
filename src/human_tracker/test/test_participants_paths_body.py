"""Participants, paths and the walking body model."""

from __future__ import annotations

import numpy as np
import pytest

from human_tracker.body import CAPSULE_NAMES, Walker
from human_tracker.participants import ParticipantError, cohort, load_ranges, participant
from human_tracker.paths import PathError, load_floor_plan, load_path
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K

# supervisor segment sanity limits (docs/parameters.md "Capsules"): longer segments are dropped as tracking errors
LIMITS_M = {"head": 0.21, "trunk": 0.535, "upper_arm": 0.355, "forearm": 0.305}


def test_cohort_is_fixed_and_participants_do_not_depend_on_its_size() -> None:
    a, b = cohort(27, 2024), cohort(27, 2024)
    assert a == b and len(a) == 27
    assert cohort(5, 2024) == a[:5]
    assert participant(12, 2024) == a[12]
    assert cohort(27, 7) != a
    with pytest.raises(ParticipantError):
        participant(-1)
    with pytest.raises(ParticipantError):
        cohort(0)


def test_participants_stay_in_the_documented_ranges() -> None:
    r = load_ranges()
    people = cohort(200, 3)
    for p in people:
        s = r["stature_m"][p.sex]
        assert abs(p.stature_m - s["mean"]) <= 1.645 * s["sd"] + 1e-9
        assert r["walking_speed_mps"]["min"] <= p.walking_speed_mps <= r["walking_speed_mps"]["max"]
        assert np.deg2rad(10.0) - 1e-9 <= p.arm_swing_rad <= np.deg2rad(20.0) + 1e-9
        assert 1.4 <= p.step_frequency_hz <= 2.3  # cadence 84-138 steps/min: normal adult walking
        assert p.upper_arm_m <= LIMITS_M["upper_arm"] and p.forearm_m <= LIMITS_M["forearm"]
    sexes = {p.sex for p in people}
    assert sexes == {"male", "female"}


def test_shuttle_goes_back_and_forth_at_constant_speed_and_turns_in_place() -> None:
    path = load_path("test_A")
    v, t_turn = 1.2, 1.0
    t = np.arange(0.0, 20.0, 0.01)
    w = path.walk(t, v, t_turn)
    speed = np.linalg.norm(np.diff(w.xy_m, axis=0), axis=1) / 0.01
    moving = w.moving[1:] & w.moving[:-1]
    assert np.allclose(speed[moving], v, atol=1e-6)
    assert np.all(speed[~w.moving[1:] & ~w.moving[:-1]] < 1e-9)  # turning in place
    ends = np.array([path.start_xy_m, path.end_xy_m])
    d = np.min(np.linalg.norm(w.xy_m[:, None, :] - ends[None], axis=2), axis=1)
    assert d.max() <= path.length_m / 2 + 1e-9 and np.sum(d < 1e-9) > 0
    assert np.all(np.diff(w.heading_rad) >= -1e-12)  # always turning left, heading continuous
    assert w.heading_rad[-1] - w.heading_rad[0] > 2 * np.pi
    assert path.cycle_time_s(v, t_turn) == pytest.approx(2 * path.length_m / v + 2 * t_turn)


def test_loop_is_counter_clockwise_around_the_table_at_the_clearance() -> None:
    plan = load_floor_plan()
    path = plan.path("test_B")
    t = np.arange(0.0, path.length_m / 1.3, 0.005)
    w = path.walk(t, 1.3, start_fraction=0.1)
    c = np.array(
        [(plan.table.x_min_m + plan.table.x_max_m) / 2, (plan.table.y_min_m + plan.table.y_max_m) / 2]
    )
    rel = w.xy_m - c
    ang = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    assert ang[-1] - ang[0] == pytest.approx(2 * np.pi, abs=0.05)  # one counter-clockwise lap
    # distance of each point to the table rectangle is the clearance
    dx = np.maximum(np.maximum(plan.table.x_min_m - w.xy_m[:, 0], w.xy_m[:, 0] - plan.table.x_max_m), 0)
    dy = np.maximum(np.maximum(plan.table.y_min_m - w.xy_m[:, 1], w.xy_m[:, 1] - plan.table.y_max_m), 0)
    assert np.allclose(np.hypot(dx, dy), 0.80, atol=1e-9)  # table_clearance_m of data/paths.yaml
    assert np.abs(np.diff(w.heading_rad)).max() < 0.05


def test_unknown_path_and_bad_walk_parameters_are_refused() -> None:
    with pytest.raises(PathError, match="unknown path"):
        load_path("test_C")
    with pytest.raises(PathError):
        load_path("test_A").walk([0.0], -1.0)
    with pytest.raises(PathError):
        load_path("test_A").walk([np.nan], 1.0)


def test_body_keypoints_and_gait() -> None:
    plan = load_floor_plan()
    p = participant(4, 2024)
    walker = Walker(p, plan.path("test_A"), plan.floor_z_m)
    period = 1.0 / p.stride_frequency_hz
    t = np.linspace(0.0, 3 * period, 301)
    s = walker.state(t)
    kp = s.keypoints_m
    assert kp.shape == (301, 18, 3) and s.capsules_m.shape == (301, len(CAPSULE_NAMES), 2, 3)
    seg = lambda a, b: np.linalg.norm(kp[:, K[a]] - kp[:, K[b]], axis=1)  # noqa: E731
    assert np.allclose(seg("right_shoulder", "right_elbow"), p.upper_arm_m)
    assert np.allclose(seg("left_elbow", "left_wrist"), p.forearm_m)
    assert np.allclose(seg("right_shoulder", "left_shoulder"), p.shoulder_breadth_m)
    mid_hip = 0.5 * (kp[:, K["left_hip"]] + kp[:, K["right_hip"]])
    trunk = np.linalg.norm(kp[:, K["neck"]] - mid_hip, axis=1)
    head = np.linalg.norm(kp[:, K["neck"]] - 0.5 * (kp[:, K["left_ear"]] + kp[:, K["right_ear"]]), axis=1)
    assert trunk.max() < LIMITS_M["trunk"] and head.max() < LIMITS_M["head"]
    # heights above the floor: the nose near eye height, the neck at shoulder height (+- bob)
    z = kp[..., 2] - plan.floor_z_m
    assert np.all(np.abs(z[:, K["neck"]] - p.shoulder_height_m) < p.vertical_bob_m + 0.01)
    assert np.ptp(z[:, K["neck"]]) == pytest.approx(2 * p.vertical_bob_m, rel=0.1)
    # arms swing in counter-phase with the legs of the same side: right wrist forward with the left knee
    heading = np.stack([np.cos(s.heading_rad), np.sin(s.heading_rad)], axis=1)
    fwd = lambda name: np.sum((kp[:, K[name], :2] - mid_hip[:, :2]) * heading, axis=1)  # noqa: E731
    assert np.corrcoef(fwd("right_wrist"), fwd("left_knee"))[0, 1] > 0.8
    assert np.corrcoef(fwd("right_wrist"), fwd("left_wrist"))[0, 1] < -0.8
