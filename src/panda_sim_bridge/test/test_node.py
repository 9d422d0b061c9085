"""The ``sim`` node over DDS: joint states, reference, task status, stops (valid and malformed), sim time."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from panda_sim_bridge.sim_help import print_help


def _sim_executable() -> str:
    return str(Path(sys.executable).parent / "sim")


def test_help_lists_the_parameters(capsys: pytest.CaptureFixture) -> None:
    print_help()
    out = capsys.readouterr().out
    for name in ("task", "mode", "rate", "exit_on_done", "/joint_states", "/ssm/stop_trajectory"):
        assert name in out


@pytest.mark.ros
def test_node_runs_the_task_and_stops_on_a_malformed_stop(ros_node, spin, processes, tmp_path) -> None:
    """Also: a valid stop's delay from its cycle's start (stamp - t_r) to its arrival is in the loop
    statistics (``stop_delays_ms``, what bench/cell.py reports as the reaction latency)."""
    import json

    from builtin_interfaces.msg import Duration
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import SafetyStatus, TaskStatus
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from ssm_common.ros_time import ns_to_sec_nanosec
    from ssm_supervisor.params import load_params, packaged_params_file

    stats = tmp_path / "loop.json"
    proc = processes.start(
        _sim_executable(), "--ros-args", "-p", "realtime_priority:=0", "-p", "task:=test_B",
        "-p", f"loop_stats_file:={stats}", name="sim",
    )  # fmt: skip
    got = {"js": 0, "status": None, "ref": None, "stops_seen": 0}

    def on_js(msg: JointState) -> None:
        got["js"] += 1

    def on_status(msg: TaskStatus) -> None:
        got["status"] = msg

    ros_node.create_subscription(JointState, "/joint_states", on_js, 10)
    ros_node.create_subscription(TaskStatus, "/panda/task_status", on_status, 10)
    ros_node.create_subscription(JointTrajectory, "/panda/reference", lambda m: got.__setitem__("ref", m), 10)
    pub_status = ros_node.create_publisher(SafetyStatus, "/ssm/status", 10)
    pub_stop = ros_node.create_publisher(JointTrajectory, "/ssm/stop_trajectory", 10)

    def publish_clear() -> None:
        msg = SafetyStatus(state=SafetyStatus.STATE_CLEAR, state_name="clear", clear_to_resume=True)
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        pub_status.publish(msg)

    ros_node.create_timer(0.05, publish_clear)
    status = lambda: got["status"]  # noqa: E731
    assert spin(ros_node, lambda: status() is not None and status().state_name == "running", 30.0), (
        processes.output(proc)
    )
    assert spin(ros_node, lambda: got["js"] > 500 and got["ref"] is not None, 10.0)
    ref = got["ref"]
    assert len(ref.points) == 51 and len(ref.points[0].positions) == 7
    assert ref.points[-1].time_from_start.nanosec == 250_000_000
    pub_stop.publish(JointTrajectory())  # malformed: no points -> fail-safe stop with t_s,wc
    assert spin(ros_node, lambda: status().stops >= 1 and status().state_name in ("stopping", "stopped"), 5.0)
    assert spin(ros_node, lambda: status().state_name in ("resuming", "running"), 5.0)  # statuses still clear
    assert status().error == "" and proc.poll() is None
    assert spin(ros_node, lambda: status().state_name == "running", 10.0)
    t_r_s = load_params(packaged_params_file()).timing.reaction_time_s  # the sim's t_r (no params file)
    stop = JointTrajectory(joint_names=[f"panda_joint{i}" for i in range(1, 8)])
    cycle_start_ns = ros_node.get_clock().now().nanoseconds
    stop.header.stamp.sec, stop.header.stamp.nanosec = ns_to_sec_nanosec(cycle_start_ns + int(t_r_s * 1e9))
    q = list(got["ref"].points[0].positions)
    stop.points = [JointTrajectoryPoint(positions=q, time_from_start=Duration(sec=0, nanosec=0)),
                   JointTrajectoryPoint(positions=q, time_from_start=Duration(sec=0, nanosec=300_000_000))]  # fmt: skip
    stops_before = status().stops
    pub_stop.publish(stop)
    assert spin(ros_node, lambda: status().stops > stops_before, 5.0)
    assert processes.stop(proc) == 0
    delays = json.loads(stats.read_text())["stop_delays_ms"]
    assert len(delays) == 1 and 0.0 < delays[0] < 5000.0  # this test's own publish, over DDS


@pytest.mark.ros
def test_node_in_sim_time_publishes_clock_and_exits_when_done(ros_node, spin, processes) -> None:
    from rosgraph_msgs.msg import Clock

    clocks = []
    ros_node.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec), 10)
    args = ["-p", "rate:=0", "-p", "exit_on_done:=true", "-p", "wait_for_clear:=false"]  # 0: ints are doubles
    args += [
        "-p",
        "watchdog_timeout_cycles:=0",
        "-p",
        "missing_stop_timeout_s:=0.0",
        "-p",
        "joint_state_rate_hz:=100.0",
    ]
    proc = processes.start(_sim_executable(), "--ros-args", *args, name="sim_fast")
    assert spin(ros_node, lambda: proc.poll() is not None or len(clocks) > 0, 30.0), processes.output(proc)
    proc.wait(timeout=60)
    assert proc.returncode == 0, processes.output(proc)
    assert "T-TIME 30.000 s" in processes.output(proc)
    assert clocks and max(clocks) >= 1


@pytest.mark.ros
def test_node_starts_without_arguments_and_publishes(ros_node, spin, processes) -> None:
    """No parameter file, no -p: the packaged values (the sim section of ssm_bringup's cell.yaml)."""
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import TaskStatus

    got = {"js": 0, "status": None}
    ros_node.create_subscription(
        JointState, "/joint_states", lambda m: got.__setitem__("js", got["js"] + 1), 10
    )
    ros_node.create_subscription(TaskStatus, "/panda/task_status", lambda m: got.__setitem__("status", m), 10)
    proc = processes.start(_sim_executable(), name="sim_no_args")
    assert spin(
        ros_node, lambda: proc.poll() is not None or (got["js"] > 100 and got["status"] is not None), 30.0
    )
    assert proc.poll() is None, processes.output(proc)
    assert got["status"].task_name == "test_A" and got["status"].state_name == "stopped"  # waits for a clear
    assert processes.stop(proc) in (0, -2), processes.output(proc)


def _sim_file(tmp_path: Path, drop: str = "", replace: tuple[str, str] = ("", "")) -> Path:
    """The packaged sim section as a parameter file, without the line of ``drop`` or with a replacement."""
    from panda_sim_bridge.sim_params import packaged_file

    lines = packaged_file().read_text().splitlines()
    start = lines.index("sim:")
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i] and not lines[i][0].isspace()), len(lines)
    )
    section = [line for line in lines[start:end] if not (drop and line.strip().startswith(drop + ":"))]
    text = "\n".join(section).replace(*replace) if replace[0] else "\n".join(section)
    path = tmp_path / "sim.yaml"
    path.write_text(text + "\n")
    return path


@pytest.mark.parametrize(
    "drop, replace, named",
    [
        ("lockstep_timeout_s", ("", ""), "missing parameter(s): lockstep_timeout_s"),
        ("", ("mode: kinematic", "mode: rigid"), "mode must be one of"),
        ("", ("watchdog_timeout_cycles: 2", "watchdog_timeout_cycles: two"), "watchdog_timeout_cycles"),
    ],
)
def test_incomplete_or_invalid_parameter_file_exits_2_naming_the_parameter(
    tmp_path, processes, drop, replace, named
) -> None:
    proc = processes.start(
        _sim_executable(),
        "--ros-args",
        "--params-file",
        str(_sim_file(tmp_path, drop, replace)),
        name="sim_bad",
    )
    assert proc.wait(timeout=60) == 2, processes.output(proc)
    out = processes.output(proc).strip()
    assert named in out and "Traceback" not in out, out
    assert len(out.splitlines()) == 1, out
