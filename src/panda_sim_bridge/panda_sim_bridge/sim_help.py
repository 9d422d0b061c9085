"""What ``sim --help`` prints and the ROS parameters describe: every parameter with its packaged value and
help text (the ``sim`` section of ssm_bringup's ``cell.yaml``, ``sim_params``), and the node's topics.

Pure (no rclpy): ``tools/param_tables.py`` reads ``PARAMETERS`` for docs/parameters.md.
"""

from __future__ import annotations

from panda_sim_bridge.sim_params import (
    NODE_NAME,
    ParameterError,
    packaged_file,
    packaged_values,
    parameter_help,
)
from ssm_supervisor.params import parameter_notes


def parameter_table() -> tuple[tuple[str, object, str], ...]:
    """(name, packaged value, help) of every parameter (``sim --help``, docs/parameters.md)."""
    try:
        values = packaged_values()
    except ParameterError:
        values = {}
    return tuple((name, values.get(name, "?"), text) for name, text in parameter_help().items())


PARAMETERS = parameter_table()


def described() -> dict[str, str]:
    """{name: help text and the packaged value's source} (the ROS parameters' descriptions)."""
    try:
        notes = parameter_notes(packaged_file(), NODE_NAME)
    except (ParameterError, OSError):
        notes = {}
    return {
        name: f"{text} (packaged: {notes[name]})" if notes.get(name) else text
        for name, text in parameter_help().items()
    }


TOPICS = (
    (
        "publishes",
        "/joint_states",
        "sensor_msgs/JointState",
        "1 kHz, panda_joint1..7, position velocity effort",
    ),
    ("publishes", "/panda/reference", "trajectory_msgs/JointTrajectory", "next 0.25 s every 5 ms, 100 Hz"),
    ("publishes", "/panda/task_status", "ssm_interfaces/TaskStatus", "50 Hz"),
    ("publishes", "/clock", "rosgraph_msgs/Clock", "every clock_period_s of sim time (sim-time runs only)"),
    (
        "publishes",
        "/panda/scaling_preview",
        "ssm_interfaces/ScalingPreview",
        "speed_override only: on change, at least once per supervisor period",
    ),
    (
        "subscribes",
        "/ssm/stop_trajectory",
        "trajectory_msgs/JointTrajectory",
        "header.stamp = start t0 + t_r",
    ),
    ("subscribes", "/ssm/status", "ssm_interfaces/SafetyStatus", "watchdog and clear_to_resume"),
)


def print_help() -> None:
    print("sim: the simulated Franka Emika Panda (panda_sim_bridge)\n")
    print("usage: sim [--ros-args [--params-file FILE] -p name:=value ...]\n")
    print("Without a parameter file the values below (the sim section of ssm_bringup's cell.yaml) are used;")
    print("a parameter file given must hold every parameter.\n\nparameters (name, packaged value, meaning):")
    for name, default, text in PARAMETERS:
        print(f"  {name:<24} {default!r:<12} {text}")
    print("\ntopics:")
    for kind, topic, msg_type, text in TOPICS:
        print(f"  {kind:<10} {topic:<22} {msg_type:<32} {text}")
