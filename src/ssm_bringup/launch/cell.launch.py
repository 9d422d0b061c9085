"""The SSM cell on a ROS 2 Jazzy install: the same nodes, executables and parameter files as ``ssm-cell``.

    ros2 launch ssm_bringup cell.launch.py approach:=optimal test:=A participant:=7 rate:=1.0

Both this file and the launcher build the node list from ``ssm_bringup.cell.cell_nodes`` (a test checks
that they agree). The recorder writes the bag to ``bag:=<folder>`` (default ``cell_bag``).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from ssm_bringup.cell import CellOptions, cell_nodes

ARGUMENTS = {
    "approach": ("optimal", "optimal | linear_search | static | speed_scaling | pfl_scaling"),
    "solver": ("exact", "Approach 1's solver: exact | ipopt"),
    "robot": ("panda", "panda | a robot with a layer in config/robots (ur10)"),
    "test": ("A", "A (Table III task, straight path) | B (Table IV task, around the table)"),
    "participant": ("7", "index in the 27-participant cohort"),
    "seed": ("0", "seed of the run"),
    "rate": ("1.0", "1.0 = real time; other values run in sim time on the robot's /clock (0 = max)"),
    "mode": ("kinematic", "arm simulation: kinematic | dynamic"),
    "bag": ("cell_bag", "folder of the recorded bag"),
}


def _nodes(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    options = CellOptions(
        approach=value["approach"],
        solver=value["solver"],
        robot=value["robot"],
        test=value["test"],
        participant=int(value["participant"]),
        seed=int(value["seed"]),
        rate=float(value["rate"]),
        mode=value["mode"],
        bag_dir=Path(value["bag"]),
    )
    config = Path(get_package_share_directory("ssm_bringup")) / "config"
    return [
        Node(
            package=spec.package,
            executable=spec.executable,
            name=spec.name,
            output="screen",
            parameters=[str(config / f) for f in spec.params_files] + [spec.parameters],
        )
        for spec in cell_nodes(options)
    ]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(name, default_value=d, description=text)
            for name, (d, text) in ARGUMENTS.items()
        ]
        + [OpaqueFunction(function=_nodes)]
    )
