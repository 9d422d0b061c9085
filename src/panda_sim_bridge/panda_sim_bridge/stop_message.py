"""Reading the supervisor's stop trajectory (/ssm/stop_trajectory, a JointTrajectory; pure, no rclpy).

The robot needs only where its stop starts and how long it lasts: start = header.stamp + the first point's
time_from_start [ns], t_s = last - first time_from_start [s], and the first point's (q_i, dq_i, ddq_i),
reordered to the robot's joint order when joint names are given.

``parse_stop_bytes`` reads the serialized message (the node subscribes raw): the supervisor's stops, whose
points all have 7 positions, velocities and accelerations, are read by ``cdr_arrays.decode_trajectory``
in about 45 us, against about 0.5 ms to deserialize 80 points in rclpy, all on the path of the stop. Any
other layout (efforts, points of other lengths) is deserialized by ``deserialize`` and read field by field
by ``parse_stop_message``, so both paths accept and refuse the same messages.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ssm_common.cdr import CdrError
from ssm_common.cdr_arrays import decode_trajectory
from ssm_common.ros_time import NS_PER_S, stamp_to_ns, stamp_to_s

StopFields = tuple[int, float, np.ndarray, "np.ndarray | None", "np.ndarray | None"]


class StopMessageError(ValueError):
    """A stop trajectory message that cannot be read (the node then stops at once with t_s,wc)."""


def parse_stop_bytes(
    data: bytes, deserialize: Callable[[bytes], object], joint_names: tuple[str, ...]
) -> StopFields:
    """(start stamp [ns], t_s [s], q_i, dq_i, ddq_i) of a serialized stop (module docstring) of the robot
    with ``joint_names``; ``deserialize(data)`` -> a JointTrajectory message for the layouts the fast
    reader does not take."""
    try:
        (sec, nanosec), names, d, q, dq, ddq = decode_trajectory(data)
    except CdrError:
        return parse_stop_message(deserialize(data), joint_names)
    if d.shape[0] == 0:
        raise StopMessageError("stop trajectory without points")
    order = _joint_order(names, joint_names)
    first = [
        _vector(v[0], order, what)
        for v, what in ((q, "positions"), (dq, "velocities"), (ddq, "accelerations"))
    ]
    t0 = float(d[0, 0]) + float(d[0, 1]) * 1e-9
    t1 = float(d[-1, 0]) + float(d[-1, 1]) * 1e-9
    return _fields(sec * NS_PER_S + nanosec, t0, t1, *first)


def parse_stop_message(msg, joint_names: tuple[str, ...]) -> StopFields:
    """(start stamp [ns], t_s [s], q_i, dq_i, ddq_i) of a JointTrajectory stop message (module docstring)
    of the robot with ``joint_names``; velocities and accelerations may be empty (None)."""
    if not msg.points:
        raise StopMessageError("stop trajectory without points")
    order = _joint_order(list(msg.joint_names), joint_names)
    first, last = msg.points[0], msg.points[-1]

    def vec(values, what: str, optional: bool) -> np.ndarray | None:
        if len(values) == 0 and optional:
            return None
        return _vector(values, order, what)

    q = vec(first.positions, "positions", optional=False)
    dq = vec(first.velocities, "velocities", optional=True)
    ddq = vec(first.accelerations, "accelerations", optional=True)
    t0 = stamp_to_s(first.time_from_start)
    return _fields(stamp_to_ns(msg.header.stamp), t0, stamp_to_s(last.time_from_start), q, dq, ddq)


def _joint_order(names: list[str], joint_names: tuple[str, ...]) -> list[int]:
    if not names:
        return list(range(len(joint_names)))
    if sorted(names) != sorted(joint_names) or len(names) != len(joint_names):
        raise StopMessageError(f"stop trajectory joint names {names} are not {list(joint_names)}")
    return [names.index(n) for n in joint_names]


def _vector(values, order: list[int], what: str) -> np.ndarray:
    if len(values) != len(order):
        raise StopMessageError(f"stop trajectory first point has {len(values)} {what}, expected {len(order)}")
    arr = np.asarray(values, dtype=float)[order]
    if not np.all(np.isfinite(arr)):
        raise StopMessageError(f"stop trajectory {what} contain NaN or inf")
    return arr


def _fields(stamp_ns: int, t0_s: float, t1_s: float, q, dq, ddq) -> StopFields:
    stop_time_s = t1_s - t0_s
    if not (math.isfinite(stop_time_s) and stop_time_s > 0.0):
        raise StopMessageError(f"stop trajectory duration must be positive, got {stop_time_s!r} s")
    return stamp_ns + int(round(t0_s * 1e9)), stop_time_s, q, dq, ddq
