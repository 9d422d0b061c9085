"""The supervisor node's inputs from ROS messages (a part of the node shell, ``node``): a JointState, a
Skeletons message and the executor's reference window as arrays, the checked deserialization of a serialized
input (``input_checks`` first), a serialized message's header stamp, and the stop trajectory serialized for
the robot. Conversion only; what the arrays mean is decided by the pure cycle. Apart from ``node`` to keep
the node's module about its subscriptions, timing and publishing.
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from ssm_interfaces.msg import Skeletons
from trajectory_msgs.msg import JointTrajectory

from ssm_common import ros_time
from ssm_common.cdr import stamp_ns
from ssm_common.cdr_arrays import TrajectoryEncoder, durations_ns
from ssm_common.ros_time import stamp_to_s
from ssm_supervisor import input_checks
from ssm_supervisor.capsules import reorder_keypoints
from ssm_supervisor.cycle_data import CycleResult, no_people
from ssm_supervisor.input_checks import InputLimits
from ssm_supervisor.keypoints import NUM_KEYPOINTS
from ssm_supervisor.reference import ReferenceWindow, ReferenceWindowError

STOP_SAMPLE_PERIOD_S = 0.005  # stop trajectory points every 5 ms (exact reconstruction: quintic)


def joint_state_arrays(msg: JointState, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(q, dq) in the robot's ``joint_names`` order from a JointState (names may be in any order);
    ValueError if not."""
    n = len(joint_names)
    if list(msg.name) == list(joint_names):
        q, dq = np.asarray(msg.position, dtype=float), np.asarray(msg.velocity, dtype=float)
    else:
        index = {name: i for i, name in enumerate(msg.name)}
        missing = [name for name in joint_names if name not in index]
        if missing:
            raise ValueError(f"joint state lacks {missing}")
        order = [index[name] for name in joint_names]
        q, dq = np.asarray(msg.position, dtype=float)[order], np.asarray(msg.velocity, dtype=float)[order]
    if q.shape != (n,) or dq.shape != (n,):
        raise ValueError(f"joint state has {q.shape[0]} positions and {dq.shape[0]} velocities, expected {n}")
    return q, dq


def skeleton_arrays(msg: Skeletons) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """(keypoints (n, 18, 3), confidence (n, 18), person ids (n,), bounds (n, 18) or None) from a Skeletons
    message. Bounds (``position_uncertainty_m``): None when no person carries them (older trackers); a
    person without them gets 0 (its capsules do not grow: the global xi covers it)."""
    if not msg.skeletons:
        return (*no_people(), None)
    kps, confs, ids, bounds = [], [], [], []
    for sk in msg.skeletons:
        names = list(sk.keypoint_names)
        points = np.array([(p.x, p.y, p.z) for p in sk.keypoints], dtype=float).reshape(-1, 3)
        kp, conf = reorder_keypoints(names, points, np.asarray(sk.confidence, dtype=float))
        u = np.asarray(getattr(sk, "position_uncertainty_m", ()), dtype=float)
        if u.size:
            u, _ = reorder_keypoints(names, np.repeat(u[:, None], 3, axis=1), np.ones(u.size))
            bounds.append(u[:, 0])  # absent names: NaN (missing keypoint)
        else:
            bounds.append(None)
        kps.append(kp)
        confs.append(conf)
        ids.append(int(sk.person_id))
    bound = None
    if any(b is not None for b in bounds):
        bound = np.stack([np.zeros(NUM_KEYPOINTS) if b is None else b for b in bounds])
    return np.stack(kps), np.stack(confs), np.asarray(ids, dtype=np.int64), bound


def reference_window(msg: JointTrajectory, joint_names: tuple[str, ...]) -> ReferenceWindow:
    """The executor's reference window (absolute times = header stamp + time_from_start)."""
    if list(msg.joint_names) != list(joint_names):
        raise ReferenceWindowError(
            f"reference joint names {list(msg.joint_names)} are not {list(joint_names)}"
        )
    t0 = stamp_to_s(msg.header.stamp)
    times = [t0 + p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points]
    return ReferenceWindow(
        np.asarray(times),
        np.array([p.positions for p in msg.points], dtype=float),
        np.array([p.velocities for p in msg.points], dtype=float),
        np.array([p.accelerations for p in msg.points], dtype=float),
    )


def stop_trajectory_bytes(result: CycleResult, encoder: TrajectoryEncoder) -> bytes:
    """The stop as a serialized JointTrajectory (``ssm_common.cdr_arrays``: no Python message, a tenth
    of the cost on the stop's path): stamp = its start t0 + t_r, points every 5 ms to rest at t_s with the
    exact quintic's position, velocity and acceleration."""
    traj = result.stop_trajectory
    n = max(1, int(math.ceil(traj.stop_time_s / STOP_SAMPLE_PERIOD_S - 1e-9)))
    times = np.minimum(np.arange(n + 1) * STOP_SAMPLE_PERIOD_S, traj.stop_time_s)
    q, dq, ddq = traj.state(times)
    sec, nanosec = ros_time.s_to_sec_nanosec(result.stop_start_s)
    return encoder.encode(sec * ros_time.NS_PER_S + nanosec, durations_ns(times), q, dq, ddq)


def header_stamp_s(data: bytes) -> float:
    """header.stamp [s] of a serialized message whose first field is a std_msgs/Header; 0.0 when it has
    none (``ssm_common.cdr.stamp_ns`` is None: too short, unset or invalid), so that such a sample is
    the oldest one, which the cycle reports as stale."""
    stamp = stamp_ns(data)
    return 0.0 if stamp is None else stamp * 1e-9


def checked_message(data: bytes, msg_type, check, limits: InputLimits):
    """``data`` deserialized as ``msg_type`` if ``check(data, limits)`` passes; else ValueError with its
    reason, or with ``undecodable_error`` (not the DDS layer's text, which may be another topic's)."""
    reason = check(data, limits)
    if reason:
        raise ValueError(reason)
    try:
        return deserialize_message(data, msg_type)
    except Exception:
        raise ValueError(input_checks.undecodable_error(len(data))) from None
