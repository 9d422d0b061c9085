"""A bag of one batch run, in the recorder's format (``fluency_logger.bag_writer``), written without rclpy.

The messages are built from the run's recorded traces and serialised to CDR with ``mcap_ros2``'s encoder
generated from the same message definitions the recorder stores (``ssm_common.message_definitions``), so
``fluency_logger.bag_reader.read_bag`` and the metrics read the bag like one recorded from the cell. Topics
(names from ``ssm_supervisor.topics``):

- ``/joint_states`` (sensor_msgs/JointState) at 1 kHz, positions and velocities;
- ``/ssm/status`` (SafetyStatus) and ``/panda/task_status`` (TaskStatus) once per supervisor cycle (20 Hz;
  the sim node publishes its task status at 50 Hz);
- ``/human/skeletons`` (Skeletons) at every camera frame, stamped with its capture time;
- ``/ssm/stop_trajectory`` (JointTrajectory) for every stop published: header.stamp = start time t0 + t_r,
  points every 5 ms to rest, as the supervisor node sends them.

Stamps are sim time + 1 s (the sim node's ``sim_start_time_s``: a zero stamp reads as "time not set");
log time = stamp. ``mcap_ros2._dynamic.serialize_dynamic`` is that package's (internal) encoder factory,
used by its public writer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap_ros2._dynamic import serialize_dynamic

from fluency_logger.bag_writer import BagWriter
from fluency_logger.traces import RunArrays
from ssm_common.message_definitions import load_definition
from ssm_common.ros_time import ns_to_stamp
from ssm_supervisor import topics
from ssm_supervisor.keypoints import KEYPOINT_NAMES

STAMP_OFFSET_S = 1.0  # panda_sim_bridge node parameter sim_start_time_s
STOP_SAMPLE_S = 0.005  # points of a stop trajectory message (DESIGN, topics)
STATE_NAMES = ("clear", "stop", "hold", "fault")
TASK_STATE_NAMES = ("running", "stopping", "stopped", "resuming", "done", "error")

TYPES = {
    topics.JOINT_STATES: "sensor_msgs/msg/JointState",
    topics.SAFETY_STATUS: "ssm_interfaces/msg/SafetyStatus",
    topics.TASK_STATUS: "ssm_interfaces/msg/TaskStatus",
    topics.SKELETONS: "ssm_interfaces/msg/Skeletons",
    topics.STOP_TRAJECTORY: "trajectory_msgs/msg/JointTrajectory",
}


def _ns(t_s: float) -> int:
    return int(round((float(t_s) + STAMP_OFFSET_S) * 1e9))


def _header(t_s: float, frame: str = "") -> dict:
    return {"stamp": ns_to_stamp(_ns(t_s)), "frame_id": frame}


def _duration(t_s: float) -> dict:
    return ns_to_stamp(round(t_s * 1e9))


def _encoders() -> dict:
    out = {}
    for type_name in TYPES.values():
        d = load_definition(type_name)
        out[type_name] = serialize_dynamic(d.type_name, d.text)[d.type_name]
    return out


def write_run_bag(folder: Path, arrays: RunArrays, published: list, params, result) -> Path:
    """Write the run's bag into the new folder ``folder``; returns it."""
    enc = _encoders()
    meta = {k: str(v) for k, v in result.spec.items()}
    meta["approach"] = params.approach
    with BagWriter(folder, run_metadata=meta) as bag:
        ch = {name: bag.add_topic(name, type_name) for name, type_name in TYPES.items()}

        def put(topic: str, msg: dict, t_s: float) -> None:
            bag.write(ch[topic], enc[TYPES[topic]](msg), _ns(t_s), _ns(t_s))

        j = arrays.joints
        for t, q, dq in zip(j.t_s, j.position, j.velocity, strict=True):
            put(
                topics.JOINT_STATES,
                {
                    "header": _header(t),
                    "name": list(j.names),  # the robot's joints (its description)
                    "position": q.tolist(),
                    "velocity": dq.tolist(),
                    "effort": [],
                },
                t,
            )
        _safety(put, arrays, params)
        _task(put, arrays)
        _skeletons(put, arrays)
        for t0, trajectory in published:
            put(
                topics.STOP_TRAJECTORY,
                _stop_message(t0 + params.timing.reaction_time_s, trajectory, j.names),
                t0,
            )
    return folder


def _safety(put, arrays: RunArrays, params) -> None:
    s = arrays.safety
    for i in range(len(s)):
        state = int(s.state[i])
        put(
            topics.SAFETY_STATUS,
            {
                "header": _header(s.t_s[i], topics.BASE_FRAME),
                "approach": params.approach,
                "solver": params.solver if params.approach == "optimal" else "",
                "state": state,
                "state_name": STATE_NAMES[state],
                "stop_requested": bool(s.stop_requested[i]),
                "clear_to_resume": state == 0,
                "stops_requested": int(s.stops_requested[i]),
                "stop_time_s": float(s.stop_time_s[i]),
                "reaction_time_s": params.timing.reaction_time_s,
                "capsule_names": list(s.capsule_names),
                "zone_radius_m": s.zone_radius_m[i].tolist(),
                "separation_m": s.separation_m[i].tolist(),
                "people": int(s.people[i]),
                "min_distance_m": float(s.min_distance_m[i]),
                "min_clearance_m": float(s.min_clearance_m[i]),
                "min_zone_margin_m": float(s.min_zone_margin_m[i]),
                "closest_permissible_speed_m_s": _at(s.closest_permissible_speed_m_s, i, 0.0),
                "closest_robot_speed_m_s": _at(s.closest_robot_speed_m_s, i, float("nan")),
                "closest_robot_capsule": "",
                "closest_human_capsule": "",
                "closest_person_id": -1,
                "closest_point_robot": {"x": 0.0, "y": 0.0, "z": 0.0},
                "closest_point_human": {"x": 0.0, "y": 0.0, "z": 0.0},
                "solve_time_ms": float(s.solve_time_ms[i]),
                "cycle_time_ms": float(s.cycle_time_ms[i]),
                "skeleton_age_ms": float("nan"),
                "joint_state_age_ms": 0.0,
                "reaction_ms": float("nan"),
                "reaction_budget_exceeded": False,
                "binding_limit": "",
                "reason": "",
            },
            s.t_s[i],
        )


def _at(column, i: int, default: float) -> float:
    """Row ``i`` of an optional SafetyTrace column (``default`` when the trace has none)."""
    return float(column[i]) if len(column) > i else default


def _task(put, arrays: RunArrays) -> None:
    k = arrays.task
    for i in range(len(k)):
        state = int(k.state[i])
        put(
            topics.TASK_STATUS,
            {
                "header": _header(k.t_s[i]),
                "task_name": k.task_name,
                "state": state,
                "state_name": TASK_STATE_NAMES[state],
                "progress": float(k.progress[i]),
                "nominal_time_s": float(k.nominal_time_s[i]),
                "elapsed_s": float(k.elapsed_s[i]),
                "stops": int(k.stops[i]),
                "watchdog_stops": int(k.watchdog_stops[i]),
                "late_stops": int(k.late_stops[i]),
                "tracking_error_rad": 0.0,
                "done": bool(k.done[i]),
                "error": "",
            },
            k.t_s[i],
        )


def _skeletons(put, arrays: RunArrays) -> None:
    h = arrays.human
    names = list(KEYPOINT_NAMES)
    for i in range(len(h)):
        people = []
        for p in range(h.person_id.shape[1]):
            if h.person_id[i, p] < 0:
                continue
            kp = np.nan_to_num(h.keypoints[i, p])
            people.append(
                {
                    "header": _header(h.t_s[i], topics.BASE_FRAME),
                    "person_id": int(h.person_id[i, p]),
                    "keypoint_names": names,
                    "keypoints": [{"x": float(x), "y": float(y), "z": float(z)} for x, y, z in kp],
                    "confidence": h.confidence[i, p].astype(float).tolist(),
                    "position_uncertainty_m": []
                    if h.position_uncertainty_m is None
                    else h.position_uncertainty_m[i, p].astype(float).tolist(),
                    "cameras": [],
                }
            )
        put(topics.SKELETONS, {"header": _header(h.t_s[i], topics.BASE_FRAME), "skeletons": people}, h.t_s[i])


def _stop_message(start_s: float, trajectory, joint_names) -> dict:
    times = trajectory.sample_times(STOP_SAMPLE_S)
    q, dq, ddq = trajectory.state(times)
    return {
        "header": _header(start_s, topics.BASE_FRAME),
        "joint_names": list(joint_names),
        "points": [
            {
                "positions": q[i].tolist(),
                "velocities": dq[i].tolist(),
                "accelerations": ddq[i].tolist(),
                "effort": [],
                "time_from_start": _duration(float(t)),
            }
            for i, t in enumerate(times)
        ],
    }
