"""The node's own parameters that are not supervisor parameters: the sim-time lockstep and the input
limits, declared on the node with their defaults (``SupervisorNode``; a node module: it uses rclpy)."""

from __future__ import annotations

import dataclasses

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from ssm_supervisor.input_buffer import LockstepParams
from ssm_supervisor.input_checks import InputLimits

INPUT_LIMIT_PARAMETERS = (  # the largest input converted (input_checks.InputLimits); larger: an input fault
    # 16: the people bench/supervisor.py sizes the distance computation for (p99 <= 0.2 ms)
    ("max_skeleton_people", 16, "people per Skeletons message; more: malformed skeleton"),
    # 32: the 18 COCO keypoints (keypoints.py) with room for a body model with a few more
    ("max_skeleton_keypoints", 32, "keypoint names, points, confidences per Skeleton; more: malformed"),
    # 32: the Panda's 7 joints (9 with the fingers), the UR10's 6, with room; also the values per reference point
    ("max_joint_state_joints", 32, "names and values per JointState and per reference point"),
    # 256: the executor's 0.25 s window (51 points, panda_sim_bridge executor) even at 1 ms steps; the
    # scaling preview sends the task's knots in its 10 s horizon (6 on Test A's 2.5 s segments)
    (
        "max_reference_points",
        256,
        "points per /panda/reference window and samples per /panda/scaling_preview;"
        " more: the window or the preview is ignored",
    ),
)


def lockstep_parameters(node: Node) -> LockstepParams:
    """The sim-time lockstep parameters (``input_buffer.LockstepParams``), declared on the node with their
    defaults (the cell passes the simulated robot's values). Not supervisor parameters: a real-time
    supervisor never waits for an input. ``ParameterError`` (exit status 2) for a value that is not a
    number >= 0."""
    values = {}
    for f in dataclasses.fields(LockstepParams):
        descriptor = ParameterDescriptor(description=f.metadata["help"], dynamic_typing=True)
        values[f.name] = node.declare_parameter(f.metadata["name"], f.default, descriptor).value
    return LockstepParams(**values)


def input_limits(node: Node) -> InputLimits:
    """The input limits (``INPUT_LIMIT_PARAMETERS``), declared on the node like the lockstep parameters:
    they bound what the node converts, not a safety decision, and default to the values above.
    ``ParameterError`` (exit status 2) for a value that is not an integer >= 1."""
    values = {
        name: node.declare_parameter(
            name, default, ParameterDescriptor(description=text, dynamic_typing=True)
        ).value
        for name, default, text in INPUT_LIMIT_PARAMETERS
    }
    return InputLimits(**values)
