"""Reading the supervisor's stop trajectory: the fast raw path and the field-by-field path agree."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from panda_sim_bridge.stop_message import StopMessageError, parse_stop_bytes, parse_stop_message
from ssm_common.cdr_arrays import TrajectoryEncoder, durations_ns
from ssm_supervisor.robot_description import load_description

JOINT_NAMES = load_description("panda").joint_names


def _deserialize(data: bytes) -> JointTrajectory:
    return deserialize_message(data, JointTrajectory)


def _stop_bytes(names, n: int = 81, t_s: float = 0.4, seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, t_s, n)
    q, dq, ddq = (rng.normal(size=(n, len(names))) for _ in range(3))
    return TrajectoryEncoder(names, "panda_link0").encode(12_345_678_901, durations_ns(times), q, dq, ddq)


def test_parse_stop_message_reorders_joints_and_rejects_bad_ones() -> None:
    names = [f"panda_joint{i}" for i in range(7, 0, -1)]  # reversed order
    msg = JointTrajectory(joint_names=names)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 500_000_000
    msg.points = [
        JointTrajectoryPoint(positions=[float(i) for i in range(7)], velocities=[0.1] * 7, accelerations=[],
                             time_from_start=Duration(sec=0, nanosec=0)),
        JointTrajectoryPoint(positions=[float(i) for i in range(7)],
                             time_from_start=Duration(sec=0, nanosec=300_000_000)),
    ]  # fmt: skip
    stamp_ns, t_s, q, dq, ddq = parse_stop_message(msg, JOINT_NAMES)
    assert stamp_ns == 12_500_000_000 and t_s == pytest.approx(0.3)
    assert list(q) == [6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.0] and dq is not None and ddq is None
    # the same message serialized: not the fast layout (no accelerations), read field by field
    assert parse_stop_bytes(serialize_message(msg), _deserialize, JOINT_NAMES)[:2] == (stamp_ns, t_s)
    msg.points = []
    with pytest.raises(StopMessageError, match="without points"):
        parse_stop_message(msg, JOINT_NAMES)
    msg.points = [JointTrajectoryPoint(positions=[0.0] * 7)]
    with pytest.raises(StopMessageError, match="positive"):
        parse_stop_message(msg, JOINT_NAMES)
    msg.joint_names = ["a"] * 7
    with pytest.raises(StopMessageError, match="names"):
        parse_stop_message(msg, JOINT_NAMES)


@pytest.mark.parametrize("names", [list(JOINT_NAMES), list(reversed(JOINT_NAMES))])
def test_the_raw_reader_gives_what_the_message_gives(names) -> None:
    data = _stop_bytes(names)
    fast = parse_stop_bytes(data, _deserialize, JOINT_NAMES)
    slow = parse_stop_message(_deserialize(data), JOINT_NAMES)
    assert fast[:2] == slow[:2]
    for a, b in zip(fast[2:], slow[2:], strict=True):
        assert np.array_equal(a, b)


def test_the_raw_reader_refuses_what_the_message_path_refuses() -> None:
    with pytest.raises(StopMessageError, match="names"):
        parse_stop_bytes(_stop_bytes(["a", "b", "c", "d", "e", "f", "g"]), _deserialize, JOINT_NAMES)
    with pytest.raises(StopMessageError, match="positive"):
        parse_stop_bytes(_stop_bytes(list(JOINT_NAMES), n=1), _deserialize, JOINT_NAMES)
    with pytest.raises(StopMessageError, match="without points"):
        parse_stop_bytes(_stop_bytes(list(JOINT_NAMES), n=0), _deserialize, JOINT_NAMES)
    bad = JointTrajectory(joint_names=list(JOINT_NAMES))
    bad.points = [JointTrajectoryPoint(positions=[np.nan] * 7, velocities=[0.0] * 7, accelerations=[0.0] * 7,
                                       time_from_start=Duration(sec=0, nanosec=0)),
                  JointTrajectoryPoint(positions=[0.0] * 7, velocities=[0.0] * 7, accelerations=[0.0] * 7,
                                       time_from_start=Duration(sec=0, nanosec=100_000_000))]  # fmt: skip
    with pytest.raises(StopMessageError, match="NaN"):
        parse_stop_bytes(serialize_message(bad), _deserialize, JOINT_NAMES)
    # truncated: neither reader takes it (the node then stops at once with t_s,wc)
    with pytest.raises(RuntimeError, match="deserialize"):
        parse_stop_bytes(_stop_bytes(list(JOINT_NAMES))[:200], _deserialize, JOINT_NAMES)
