"""Per-keypoint position bounds (Skeleton.position_uncertainty_m, issue 24): capsules grow by them, a bad
bound is a missing keypoint, held parts keep theirs, and the messages carry them (old ones: none)."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Point
from rclpy.serialization import serialize_message
from ssm_interfaces.msg import Skeleton, Skeletons

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import load, standing_person
from test_cycle import inputs_at, model, run, setups  # noqa: F401

from fluency_logger.fixed_layout_decoders import SkeletonsDecoder
from ssm_supervisor import input_checks
from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES, body_parts, human_capsules, valid_capsules
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K
from ssm_supervisor.keypoints import KEYPOINT_NAMES
from ssm_supervisor.node_inputs import skeleton_arrays
from ssm_supervisor.person_tracking import PeopleTracks, update_tracks

CAPS = load("optimal").capsules


def _person():
    kp, conf = standing_person(0.0, -1.5)
    return kp[None], conf[None]


def test_capsules_grow_by_the_largest_bound_of_their_end_points() -> None:
    kp, conf = _person()
    u = np.full((1, 18), 0.05)
    u[0, K["left_wrist"]] = 0.12
    plain = human_capsules(kp, conf, CAPS)
    bounded = human_capsules(kp, conf, CAPS, position_uncertainty_m=u)
    grow = dict(zip(bounded.names, bounded.radii_m - plain.radii_m, strict=True))
    assert grow["trunk"] == pytest.approx(0.05) and grow["head"] == pytest.approx(0.05)
    assert grow["left_forearm"] == pytest.approx(0.12) and grow["right_forearm"] == pytest.approx(0.05)
    if "left_hand" in grow:
        assert grow["left_hand"] == pytest.approx(0.12)  # the hand takes its forearm's bound


def test_nan_or_negative_bound_is_a_missing_keypoint() -> None:
    kp, conf = _person()
    for bad in (np.nan, -0.1, np.inf):
        u = np.full((1, 18), 0.05)
        u[0, K["left_wrist"]] = bad
        parts = body_parts(kp, conf, CAPS, position_uncertainty_m=u)
        assert not parts.valid[0, HUMAN_CAPSULE_NAMES.index("left_forearm")]
        assert any("left_wrist" in d.reason for d in parts.dropped)
    with pytest.raises(ValueError, match="bounds must have shape"):
        body_parts(kp, conf, CAPS, position_uncertainty_m=np.zeros((1, 5)))


def test_without_bounds_nothing_changes() -> None:
    kp, conf = _person()
    a, b = body_parts(kp, conf, CAPS), body_parts(kp, conf, CAPS, position_uncertainty_m=None)
    assert a.inflation_m is None and b.inflation_m is None
    np.testing.assert_array_equal(valid_capsules(a, CAPS).radii_m, valid_capsules(b, CAPS).radii_m)


def test_held_parts_keep_their_bound() -> None:
    kp, conf = _person()
    u = np.full((1, 18), 0.08)
    speed = np.zeros(CAPS.count)
    tracking = load("optimal").tracking
    first = update_tracks(
        PeopleTracks(), body_parts(kp, conf, CAPS, None, u), 0.0, 0.0, CAPS, tracking, speed
    )
    hidden = conf.copy()
    hidden[0, K["left_wrist"]] = 0.0
    second = update_tracks(
        first.tracks, body_parts(kp, hidden, CAPS, None, u * 0.5), 0.05, 0.05, CAPS, tracking, speed
    )
    h = second.humans
    j = h.names.index("left_forearm")
    i = h.names.index("right_forearm")
    assert h.radii_m[j] == pytest.approx(CAPS.forearm_radius_m + 0.08)  # held: the bound it was seen with
    assert h.radii_m[i] == pytest.approx(CAPS.forearm_radius_m + 0.04)


def test_the_cycle_uses_the_bounds_of_its_inputs(setups, model) -> None:  # noqa: F811
    inp = inputs_at(3.0, person_x=0.0, person_y=-1.5)
    plain = run(setups, model, "optimal", inp)
    bounded = run(setups, model, "optimal", replace(inp, position_uncertainty_m=np.full((1, 18), 0.1)))
    assert bounded.closest.clearance_m == pytest.approx(plain.closest.clearance_m - 0.1, abs=0.02)
    bad = run(setups, model, "optimal", replace(inp, position_uncertainty_m=np.full((1, 18), np.nan)))
    assert bad.decision == "fault"  # every keypoint missing: the skeleton is unknown


def _message(with_bounds: bool, people: int = 2) -> Skeletons:
    msg = Skeletons()
    msg.header.frame_id = "panda_link0"
    for p in range(people):
        sk = Skeleton(
            person_id=p,
            keypoint_names=list(KEYPOINT_NAMES),
            keypoints=[Point(x=float(k), y=float(p), z=1.0) for k in range(18)],
            confidence=[0.9] * 18,
        )
        if with_bounds:
            sk.position_uncertainty_m = [0.01 * (k + 1) for k in range(18)]
            sk.cameras = ["front_right", "left"]
        msg.skeletons.append(sk)
    return msg


def test_node_conversion_reads_the_bounds_and_old_messages_have_none() -> None:
    _, _, _, bound = skeleton_arrays(_message(True))
    np.testing.assert_allclose(bound[1], 0.01 * np.arange(1, 19), rtol=1e-6)
    assert skeleton_arrays(_message(False))[3] is None
    mixed = _message(True)
    mixed.skeletons[1].position_uncertainty_m = []
    assert np.all(skeleton_arrays(mixed)[3][1] == 0.0)  # a person without: 0 (the global xi covers it)
    short = _message(True)
    short.skeletons[0].position_uncertainty_m = [0.1] * 5
    with pytest.raises(ValueError):
        skeleton_arrays(short)


def test_fixed_layout_decoder_reads_both_layouts_and_the_input_check_passes() -> None:
    data = serialize_message(_message(True))
    msg = SkeletonsDecoder(with_bounds=True)(data)
    assert msg.cameras == [("front_right", "left")] * 2
    np.testing.assert_allclose(msg.uncertainty[0], 0.01 * np.arange(1, 19), rtol=1e-6)
    limits = input_checks.InputLimits(16, 32, 64, 1000)
    assert input_checks.skeletons_error(data, limits) == ""
    old = serialize_message(_message(False, people=1))[:-8]  # the same without the two empty sequences
    msg_old = SkeletonsDecoder(with_bounds=False)(old)
    assert msg_old.uncertainty == [] and len(msg_old.keypoints) == 1
