"""The node's hot messages (issue 16): the reference read in one numpy pass and the stop trajectory written
pre-serialized are, bit for bit, what the field-by-field messages gave."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ssm_common.cdr_arrays import TrajectoryEncoder, durations_ns
from ssm_common.ros_time import s_to_sec_nanosec
from ssm_supervisor import topics
from ssm_supervisor.node_inputs import STOP_SAMPLE_PERIOD_S, reference_window, stop_trajectory_bytes
from ssm_supervisor.reference import ReferenceWindowError, window_from_cdr
from ssm_supervisor.robot_description import load_description

JOINT_NAMES = load_description("panda").joint_names


def test_reference_read_in_one_pass_is_the_deserialized_window():
    """The node reads the executor's reference with ``reference.window_from_cdr`` (issue 16): the same floats,
    bit for bit, as ``node.reference_window`` of the deserialized message, so no decision changes."""
    rng = np.random.default_rng(5)
    q, dq, ddq = rng.standard_normal((3, 51, 7))
    encoder, times_ns = TrajectoryEncoder(JOINT_NAMES), durations_ns(np.arange(51) * 0.005)
    for stamp_ns in (1_234_567_891, 69_999_000_000, 3_000_000_000_123):
        raw = encoder.encode(stamp_ns, times_ns, q, dq, ddq)
        fast, slow = (
            window_from_cdr(raw, JOINT_NAMES),
            reference_window(deserialize_message(raw, JointTrajectory), JOINT_NAMES),
        )
        for name in ("times_s", "q", "dq", "ddq"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name))
    with pytest.raises(ReferenceWindowError):
        window_from_cdr(TrajectoryEncoder(JOINT_NAMES[::-1]).encode(1, times_ns[:2], q[:2], dq[:2], ddq[:2]),
                        JOINT_NAMES)  # fmt: skip


def _field_by_field_stop(result) -> JointTrajectory:
    """The stop message as the node built it before issue 16 (one JointTrajectoryPoint per 5 ms)."""
    traj = result.stop_trajectory
    msg = JointTrajectory(joint_names=list(JOINT_NAMES))
    msg.header.stamp.sec, msg.header.stamp.nanosec = s_to_sec_nanosec(result.stop_start_s)
    msg.header.frame_id = topics.BASE_FRAME
    n = max(1, int(np.ceil(traj.stop_time_s / STOP_SAMPLE_PERIOD_S - 1e-9)))
    times = np.minimum(np.arange(n + 1) * STOP_SAMPLE_PERIOD_S, traj.stop_time_s)
    q, dq, ddq = traj.state(times)
    for i in range(n + 1):
        p = JointTrajectoryPoint(
            positions=q[i].tolist(), velocities=dq[i].tolist(), accelerations=ddq[i].tolist()
        )
        p.time_from_start.sec, p.time_from_start.nanosec = s_to_sec_nanosec(float(times[i]))
        msg.points.append(p)
    return msg


@pytest.mark.parametrize("t_s, start_s", [(0.0123, 1.05), (0.2, 12.345678901), (1.4371, 99.95)])
def test_stop_trajectory_bytes_are_the_field_by_field_message(t_s, start_s):
    weights = np.random.default_rng(7).standard_normal((3, 7))

    def state(times):
        t = np.asarray(times)[:, None]
        return weights[0] * t, weights[1] * t**2, weights[2] * np.cos(t)

    result = SimpleNamespace(
        stop_trajectory=SimpleNamespace(stop_time_s=t_s, state=state), stop_start_s=start_s
    )
    raw = stop_trajectory_bytes(result, TrajectoryEncoder(JOINT_NAMES, topics.BASE_FRAME))
    assert deserialize_message(raw, JointTrajectory) == _field_by_field_stop(result)
