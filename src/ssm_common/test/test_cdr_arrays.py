"""cdr_arrays: the pre-serialized JointState and JointTrajectory are the messages rclpy would send, and the
one-pass reader gives what deserializing gives (issue 16: a faster sim-time cell)."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ssm_common.cdr import CdrError
from ssm_common.cdr_arrays import JointStateEncoder, TrajectoryEncoder, decode_trajectory, durations_ns

NAMES = [f"panda_joint{i}" for i in range(1, 8)]
RNG = np.random.default_rng(3)


def trajectory_message(stamp_ns: int, times_s, q, dq, ddq, effort=None) -> JointTrajectory:
    msg = JointTrajectory(joint_names=NAMES)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = "panda_link0"
    for i, t in enumerate(times_s):
        p = JointTrajectoryPoint(
            positions=q[i].tolist(), velocities=dq[i].tolist(), accelerations=ddq[i].tolist()
        )
        if effort is not None:
            p.effort = effort[i].tolist()
        p.time_from_start.sec, p.time_from_start.nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
        msg.points.append(p)
    return msg


@pytest.mark.parametrize("stamp_ns", [1, 1_234_567_891, 69_999_000_000])
def test_joint_state_encoder_is_the_message(stamp_ns):
    q, dq, effort = RNG.standard_normal((3, 7))
    msg = deserialize_message(JointStateEncoder(NAMES).encode(stamp_ns, q, dq, effort), JointState)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(stamp_ns, 1_000_000_000)
    assert list(msg.name) == NAMES and msg.header.frame_id == ""
    assert np.array_equal(msg.position, q) and np.array_equal(msg.velocity, dq)
    assert np.array_equal(msg.effort, effort)


def test_durations_round_as_the_message_fields():
    from ssm_common.ros_time import s_to_sec_nanosec

    times = np.concatenate([np.arange(400) * 0.005, [0.9999999999, 1.0000000004, 2.3456789012345]])
    assert [divmod(int(t), 1_000_000_000) for t in durations_ns(times)] == [
        s_to_sec_nanosec(t) for t in times
    ]


@pytest.mark.parametrize("points", [1, 2, 51])
def test_trajectory_encoder_is_the_message(points):
    times = np.arange(points) * 0.005 + 1.5
    q, dq, ddq = RNG.standard_normal((3, points, 7))
    encoder = TrajectoryEncoder(NAMES, "panda_link0")
    for _ in range(2):  # the second encoding reuses the layout of this number of points
        raw = encoder.encode(7_000_000_005, durations_ns(times), q, dq, ddq)
        assert deserialize_message(raw, JointTrajectory) == trajectory_message(
            7_000_000_005, times, q, dq, ddq
        )


@pytest.mark.parametrize("joints", [1, 2, 3, 7])
@pytest.mark.parametrize("frame_id", ["", "panda_link0"])
def test_trajectory_layouts_of_any_alignment_are_the_message(joints, frame_id):
    """Points that repeat with the same alignment are laid out by copying one (7 joints: float64 arrays of
    8-byte multiples), the others field by field (1 joint: 8 bytes of values after a 4-byte length)."""
    names = [f"j{i}" for i in range(joints)]
    encoder = TrajectoryEncoder(names, frame_id)
    for points in (0, 1, 3, 80):
        times = np.arange(points) * 0.005
        q, dq, ddq = RNG.standard_normal((3, points, joints))
        msg = deserialize_message(encoder.encode(42, durations_ns(times), q, dq, ddq), JointTrajectory)
        assert (
            list(msg.joint_names) == names and msg.header.frame_id == frame_id and len(msg.points) == points
        )
        for i, p in enumerate(msg.points):
            assert np.array_equal(p.positions, q[i]) and np.array_equal(p.velocities, dq[i])
            assert np.array_equal(p.accelerations, ddq[i]) and len(p.effort) == 0
            assert (p.time_from_start.sec, p.time_from_start.nanosec) == divmod(
                int(durations_ns(times)[i]), 10**9
            )


def test_decode_reads_what_rclpy_serialized():
    """rclpy's bytes (with its padding and trailing slack) read as deserializing reads them."""
    times = np.arange(51) * 0.005
    q, dq, ddq = RNG.standard_normal((3, 51, 7))
    raw = serialize_message(trajectory_message(42_000_000_017, times, q, dq, ddq))
    (sec, nanosec), names, d, q2, dq2, ddq2 = decode_trajectory(raw)
    assert (sec, nanosec) == (42, 17) and names == NAMES
    msg = deserialize_message(raw, JointTrajectory)
    assert [tuple(x) for x in d] == [(p.time_from_start.sec, p.time_from_start.nanosec) for p in msg.points]
    assert np.array_equal(q2, q) and np.array_equal(dq2, dq) and np.array_equal(ddq2, ddq)


def test_decode_of_an_empty_window():
    raw = serialize_message(JointTrajectory(joint_names=NAMES))
    _, names, d, q, _, _ = decode_trajectory(raw)
    assert names == NAMES and d.shape == (0, 2) and q.shape == (0, 7)


def test_decode_refuses_other_layouts():
    """Efforts, a short point or truncated bytes are not the fast layout: CdrError, the caller deserializes."""
    times = np.arange(3) * 0.005
    q, dq, ddq = RNG.standard_normal((3, 3, 7))
    with pytest.raises(CdrError):
        decode_trajectory(serialize_message(trajectory_message(1, times, q, dq, ddq, effort=q)))
    short = trajectory_message(1, times, q, dq, ddq)
    short.points[1].velocities = [0.0] * 6
    with pytest.raises(CdrError):
        decode_trajectory(serialize_message(short))
    raw = TrajectoryEncoder(NAMES).encode(1, durations_ns(times), q, dq, ddq)
    with pytest.raises(CdrError):
        decode_trajectory(raw[: len(raw) - 9])
    with pytest.raises(CdrError):
        decode_trajectory(b"\x00\x00\x00\x00" + raw[4:])  # big-endian
    huge = bytearray(raw)  # a point count of 4e9 in a short message: refused before anything is sized by it
    names_end = len(
        TrajectoryEncoder(NAMES).encode(1, [], np.zeros((0, 7)), np.zeros((0, 7)), np.zeros((0, 7)))
    )
    huge[names_end - 4 : names_end] = (0xFFFFFFFF).to_bytes(4, "little")
    with pytest.raises(CdrError, match="truncated"):
        decode_trajectory(bytes(huge))
