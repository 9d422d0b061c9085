"""The checks of serialized inputs before conversion (``input_checks``): limits, truncation, frame, cost."""

import math
import struct
import time

import pytest

from ssm_supervisor.input_checks import (
    MAX_STRING_BYTES,
    InputLimits,
    frame_error,
    joint_state_error,
    reference_error,
    skeletons_error,
    undecodable_error,
)
from ssm_supervisor.keypoints import KEYPOINT_NAMES
from ssm_supervisor.params import ParameterError

LIMITS = InputLimits(
    max_skeleton_people=16, max_skeleton_keypoints=32, max_joint_state_joints=32, max_reference_points=256
)
serialization = pytest.importorskip("rclpy.serialization")  # real CDR bytes, as a publisher sends them


def skeletons_bytes(people: int, keypoints: int = 18, frame_id: str = "panda_link0") -> bytes:
    from geometry_msgs.msg import Point
    from ssm_interfaces.msg import Skeleton, Skeletons

    names = [KEYPOINT_NAMES[i % 18] for i in range(keypoints)]
    msg = Skeletons()
    msg.header.frame_id = frame_id
    msg.skeletons = [
        Skeleton(person_id=p, keypoint_names=names, keypoints=[Point(x=1.0)] * keypoints,
                 confidence=[1.0] * keypoints)
        for p in range(people)
    ]  # fmt: skip
    return serialization.serialize_message(msg)


def joint_state_bytes(joints: int = 7) -> bytes:
    from sensor_msgs.msg import JointState

    msg = JointState(name=[f"panda_joint{i}" for i in range(joints)], position=[0.1] * joints,
                     velocity=[0.0] * joints, effort=[0.0] * joints)  # fmt: skip
    return serialization.serialize_message(msg)


def reference_bytes(points: int = 51, joints: int = 7) -> bytes:
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    point = JointTrajectoryPoint(positions=[0.1] * joints, velocities=[0.2] * joints,
                                 accelerations=[0.3] * joints)  # fmt: skip
    msg = JointTrajectory(joint_names=[f"panda_joint{i}" for i in range(1, 8)], points=[point] * points)
    return serialization.serialize_message(msg)


def header_only(count: int) -> bytes:
    """CDR of an empty header followed by one sequence length ``count`` and nothing else."""
    return b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 1) + bytes(4) + struct.pack("<I", count)


def test_the_cells_messages_pass() -> None:
    assert skeletons_error(skeletons_bytes(0), LIMITS) == ""
    assert skeletons_error(skeletons_bytes(16), LIMITS) == ""
    assert skeletons_error(skeletons_bytes(2, keypoints=32), LIMITS) == ""
    assert joint_state_error(joint_state_bytes(), LIMITS) == ""
    assert joint_state_error(joint_state_bytes(9), LIMITS) == ""  # with the two finger joints
    assert reference_error(reference_bytes(), LIMITS) == ""
    assert reference_error(reference_bytes(256, joints=32), LIMITS) == ""


def test_too_many_people_keypoints_joints_or_points_are_rejected_with_the_count() -> None:
    assert skeletons_error(skeletons_bytes(17), LIMITS) == "people in one message: 17 (limit 16)"
    assert skeletons_error(skeletons_bytes(1, keypoints=33), LIMITS) == (
        "keypoint names of person 0: 33 (limit 32)"
    )
    assert joint_state_error(joint_state_bytes(33), LIMITS) == "joint names: 33 (limit 32)"
    assert reference_error(reference_bytes(257), LIMITS) == "reference points: 257 (limit 256)"
    assert "more than" in reference_error(reference_bytes(10, joints=100), LIMITS)  # checked by size
    # a declared count is rejected before any element is read (500 people in 20 bytes)
    assert skeletons_error(header_only(500), LIMITS) == "people in one message: 500 (limit 16)"
    assert skeletons_error(header_only(10_000), InputLimits(1, 1, 1, 1)).endswith("(limit 1)")


def test_truncated_and_foreign_bytes_are_rejected_at_every_cut() -> None:
    for data, check in (
        (skeletons_bytes(2), skeletons_error),
        (joint_state_bytes(), joint_state_error),
    ):
        for cut in range(len(data) - 1):  # the last bytes may be alignment padding of an empty sequence
            reason = check(data[:cut], LIMITS)
            assert reason, (check.__name__, cut)
            assert "truncated" in reason or "not a CDR" in reason
    assert "truncated" in reference_error(reference_bytes(3)[:40], LIMITS)  # its points: by size only
    assert skeletons_error(b"", LIMITS) == "not a CDR message (0 bytes)"
    assert skeletons_error(b"\x01\x01\x00\x00" + bytes(40), LIMITS).startswith("not a CDR")
    long_frame = b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 1 << 20) + bytes(64)
    assert skeletons_error(long_frame, LIMITS) == f"string of {1 << 20} bytes (limit {MAX_STRING_BYTES})"


def test_big_endian_messages_are_walked_in_their_byte_order() -> None:
    big = b"\x00\x00\x00\x00" + struct.pack(">iII", 0, 0, 1) + bytes(4) + struct.pack(">I", 0)
    assert skeletons_error(big, LIMITS) == ""
    assert "limit 16" in skeletons_error(big[:-4] + struct.pack(">I", 17), LIMITS)


def test_the_cost_is_bounded_by_the_limits_not_the_message() -> None:
    huge = skeletons_bytes(1, keypoints=10_000)  # 10,000 keypoints of one person: about 400 kB
    worst = skeletons_bytes(16, keypoints=32)
    for data, rejected in ((huge, True), (worst, False)):
        start = time.perf_counter()
        for _ in range(10):
            reason = skeletons_error(data, LIMITS)
        per_call_s = (time.perf_counter() - start) / 10
        assert bool(reason) is rejected
        assert per_call_s < 0.05, per_call_s  # about 0.3 ms here for the worst passing message


def test_frame_and_undecodable_reasons() -> None:
    assert frame_error("panda_link0") == ""
    assert frame_error("camera_color_optical_frame") == (
        "frame 'camera_color_optical_frame' is not 'panda_link0'"
    )
    assert frame_error("") == "frame '' is not 'panda_link0'"
    assert len(frame_error("x" * 10_000)) < 100
    assert undecodable_error(37) == "undecodable CDR (37 bytes)"


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, math.nan, "16"])
def test_limits_must_be_positive_integers(bad) -> None:
    with pytest.raises(ParameterError, match="max_skeleton_people"):
        InputLimits(
            max_skeleton_people=bad,
            max_skeleton_keypoints=32,
            max_joint_state_joints=32,
            max_reference_points=256,
        )
