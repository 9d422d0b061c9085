"""Names of the cell's topics and frames: the one place that defines them (see the top-level README).

Message types are given next to each name. The nodes import these constants; users remap them with
``--ros-args -r old:=new`` as usual.
"""

from __future__ import annotations

JOINT_STATES = (
    "/joint_states"  # sensor_msgs/JointState, 1 kHz, the robot's joints (position, velocity, effort)
)
SKELETONS = "/human/skeletons"  # ssm_interfaces/Skeletons, camera rate (30 Hz), frame panda_link0
SKELETON_MARKERS = "/human/markers"  # visualization_msgs/MarkerArray, the tracked skeletons
SAFETY_STATUS = "/ssm/status"  # ssm_interfaces/SafetyStatus, 20 Hz (every supervisor cycle)
STOP_TRAJECTORY = "/ssm/stop_trajectory"  # trajectory_msgs/JointTrajectory, header.stamp = start t0 + t_r
SSM_MARKERS = "/ssm/markers"  # visualization_msgs/MarkerArray: capsules, zones, closest pair
REFERENCE = "/panda/reference"  # trajectory_msgs/JointTrajectory: the executor's reference, next window
SPEED_OVERRIDE = "/ssm/speed_override"  # std_msgs/Float64, transient local, 20 Hz: alpha (Approach 4)
TASK_STATUS = "/panda/task_status"  # ssm_interfaces/TaskStatus, 50 Hz
# ssm_interfaces/ScalingPreview (Approach 4: speed_override sims only): on change and at least at 20 Hz
SCALING_PREVIEW = "/panda/scaling_preview"
CLOCK = "/clock"  # rosgraph_msgs/Clock, published by the simulated robot in sim-time runs


def recorder_progress(recorder_name: str) -> str:
    """std_msgs/Header on the recorder node's ``~/progress``: stamp = newest instant it recorded (the
    sim-time lockstep waits for it; not recorded)."""
    return f"/{recorder_name}/progress"


BASE_FRAME = "panda_link0"
CAMERA_FRAME = "camera_color_optical_frame"
