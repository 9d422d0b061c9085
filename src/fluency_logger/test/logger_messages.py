"""Serialized messages for the fluency_logger tests, without rclpy (mcap_ros2's CDR encoder)."""

from __future__ import annotations

import functools

from mcap_ros2._dynamic import serialize_dynamic

from ssm_common.message_definitions import load_definition
from ssm_common.ros_time import ns_to_stamp

JOINT_NAMES = [f"panda_joint{i}" for i in range(1, 8)]
KEYPOINT_NAMES = (
    "nose neck right_shoulder right_elbow right_wrist left_shoulder left_elbow left_wrist right_hip"
    " right_knee right_ankle left_hip left_knee left_ankle right_eye left_eye right_ear left_ear"
).split()


@functools.cache
def _encoder(type_name: str):
    return serialize_dynamic(type_name, load_definition(type_name).text)[type_name]


def encode(type_name: str, message: dict) -> bytes:
    """CDR bytes of a message given as nested dicts (missing fields take their zero value)."""
    return _encoder(type_name)(message)


def header(stamp_ns: int, frame_id: str = "panda_link0") -> dict:
    return {"stamp": ns_to_stamp(stamp_ns), "frame_id": frame_id}


def joint_state(stamp_ns: int, position, velocity, effort=(), names=JOINT_NAMES, frame_id="") -> bytes:
    return encode(
        "sensor_msgs/msg/JointState",
        {
            "header": header(stamp_ns, frame_id),
            "name": list(names),
            "position": list(map(float, position)),
            "velocity": list(map(float, velocity)),
            "effort": list(map(float, effort)),
        },
    )


def skeletons(
    stamp_ns: int, people: list[tuple[int, list, list]], names=KEYPOINT_NAMES, bounds=None
) -> bytes:
    """people: (person_id, keypoints [(x, y, z)] * K, confidence [K]); ``bounds``: per person the
    per-keypoint position bounds [K] (Skeleton.position_uncertainty_m; None: none)."""
    return encode(
        "ssm_interfaces/msg/Skeletons",
        {
            "header": header(stamp_ns),
            "skeletons": [
                {
                    "header": header(stamp_ns),
                    "person_id": pid,
                    "keypoint_names": list(names),
                    "keypoints": [{"x": float(x), "y": float(y), "z": float(z)} for x, y, z in points],
                    "confidence": list(map(float, conf)),
                    "position_uncertainty_m": [] if bounds is None else list(map(float, bounds[i])),
                    "cameras": [] if bounds is None else ["front_right", "left"],
                }
                for i, (pid, points, conf) in enumerate(people)
            ],
        },
    )


def safety_status(stamp_ns: int, **fields) -> bytes:
    message = {
        "header": header(stamp_ns),
        "approach": "optimal",
        "solver": "exact",
        "capsule_names": ["base", "upper_arm", "forearm", "hand"],
        "zone_radius_m": [0.5, 0.6, 0.6, 0.6],
        "separation_m": [0.3, 0.3, 0.3, 0.3],
        "min_clearance_m": 1.0,
        "stop_time_s": 0.2,
        "reaction_ms": float("nan"),
    }
    message.update(fields)
    return encode("ssm_interfaces/msg/SafetyStatus", message)


def task_status(stamp_ns: int, **fields) -> bytes:
    message = {"header": header(stamp_ns), "task_name": "test_A", "state_name": "running"}
    message.update(fields)
    return encode("ssm_interfaces/msg/TaskStatus", message)


def stop_trajectory(stamp_ns: int, duration_s: float, n_points: int = 5) -> bytes:
    points = []
    for i in range(n_points):
        t = duration_s * i / max(n_points - 1, 1)
        points.append(
            {"positions": [0.1] * 7, "velocities": [0.0] * 7, "time_from_start": ns_to_stamp(round(t * 1e9))}
        )
    return encode(
        "trajectory_msgs/msg/JointTrajectory",
        {"header": header(stamp_ns), "joint_names": JOINT_NAMES, "points": points},
    )


def clock(stamp_ns: int) -> bytes:
    return encode("rosgraph_msgs/msg/Clock", {"clock": ns_to_stamp(stamp_ns)})


def marker_array(n: int = 3) -> bytes:
    return encode(
        "visualization_msgs/msg/MarkerArray",
        {
            "markers": [
                {"header": header(0), "ns": "capsules", "id": i, "type": 3, "text": f"m{i}"} for i in range(n)
            ]
        },
    )
