"""recorder and replay nodes over DDS: every message type of the cell recorded and read back equal;
replaying only the skeleton topic of a bag (restamped, remapped) into a live graph."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fluency_logger.bag_reader import iter_raw_messages, read_bag
from fluency_logger.bag_writer import BagWriter

pytestmark = pytest.mark.ros
N = 15


def _cell_messages() -> dict[str, list]:
    """N distinct messages per topic, of every type the cell uses."""
    from builtin_interfaces.msg import Duration, Time
    from geometry_msgs.msg import Point
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import SafetyStatus, Skeleton, Skeletons, TaskStatus
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from visualization_msgs.msg import Marker, MarkerArray

    names = [f"panda_joint{i}" for i in range(1, 8)]
    topics = ("/joint_states", "/ssm/stop_trajectory", "/ssm/markers", "/clock", "/human/skeletons",
              "/ssm/status", "/panda/task_status")  # fmt: skip
    out: dict[str, list] = {k: [] for k in topics}
    for i in range(N):
        stamp = Time(sec=1000 + i, nanosec=1000 * i)
        js = JointState(name=names, position=[0.1 * i + k for k in range(7)], velocity=[0.01 * i] * 7)
        js.header.stamp = stamp
        out["/joint_states"].append(js)
        traj = JointTrajectory(joint_names=names)
        traj.header.stamp = stamp
        traj.points = [
            JointTrajectoryPoint(
                positions=[float(i)] * 7, time_from_start=Duration(sec=0, nanosec=5_000_000 * k)
            )
            for k in range(3)
        ]
        out["/ssm/stop_trajectory"].append(traj)
        out["/ssm/markers"].append(MarkerArray(markers=[Marker(ns="capsules", id=i, text=f"m{i}")]))
        out["/clock"].append(Clock(clock=stamp))
        person = Skeleton(person_id=i, keypoint_names=["neck", "nose"],
                          keypoints=[Point(x=1.0 * i, y=2.0, z=3.0), Point(x=0.5, y=0.5, z=float(i))],
                          confidence=[0.5, 1.0])  # fmt: skip
        person.header.stamp = stamp
        skeletons = Skeletons(skeletons=[person])
        skeletons.header.stamp = stamp
        out["/human/skeletons"].append(skeletons)
        status = SafetyStatus(approach="optimal", state=i % 4, stop_time_s=0.1 + 0.01 * i,
                              zone_radius_m=[0.4 + 0.01 * i] * 4, reason=f"cycle {i}")  # fmt: skip
        status.header.stamp = stamp
        out["/ssm/status"].append(status)
        task = TaskStatus(task_name="test_A", stops=i, elapsed_s=0.5 * i, done=i == N - 1)
        task.header.stamp = stamp
        out["/panda/task_status"].append(task)
    return out


def _wait_for_subscribers(ros_node, spin, publishers, timeout_s: float = 20.0) -> bool:
    return spin(ros_node, lambda: all(p.get_subscription_count() > 0 for p in publishers), timeout_s)


def test_record_every_cell_type_and_read_back_equal(ros_node, spin, processes, tmp_path: Path) -> None:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message

    messages = _cell_messages()
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    publishers = {
        topic: ros_node.create_publisher(type(msgs[0]), topic, qos) for topic, msgs in messages.items()
    }
    bag = tmp_path / "rec"
    topics = "[" + ",".join(messages) + "]"
    recorder = processes.start(sys.executable, "-m", "fluency_logger.recorder_node", "--ros-args",
                               "-p", f"output:={bag}", "-p", f"topics:={topics}", "-p", "approach:=optimal",
                               "-p", "participant:=4", name="recorder")  # fmt: skip
    assert _wait_for_subscribers(ros_node, spin, publishers.values()), processes.output(recorder)
    spin(ros_node, lambda: False, 0.5)
    for i in range(N):
        for topic, msgs in messages.items():
            publishers[topic].publish(msgs[i])
        spin(ros_node, lambda: False, 0.01)
    spin(ros_node, lambda: False, 1.0)
    assert processes.stop(recorder) == 0, processes.output(recorder)
    assert "closed:" in recorder.log_path.read_text()

    for topic, sent in messages.items():
        raw = list(iter_raw_messages(bag, [topic]))
        got = [deserialize_message(m.data, type(sent[0])) for m in raw]
        assert got == sent, topic
    run = read_bag(bag)
    assert run.run_metadata["approach"] == "optimal" and run.run_metadata["participant"] == "4"
    assert np.allclose(run.joints.position, [m.position for m in messages["/joint_states"]])
    assert np.allclose(run.joints.t_s, [1000 + i + 1e-6 * i for i in range(N)])
    assert run.safety.stop_time_s == pytest.approx([0.1 + 0.01 * i for i in range(N)])
    assert run.task.stops.tolist() == list(range(N)) and run.task.done[-1]
    assert run.human.keypoints[3, 0, 0].tolist() == [3.0, 2.0, 3.0]
    assert len(run.stops) == N and run.stops.duration_s[0] == pytest.approx(0.01)
    clock = list(iter_raw_messages(bag, ["/clock"]))
    assert clock[2].publish_time_ns == 1002 * 1_000_000_000 + 2000  # publish time = the Clock's time


def test_replay_only_skeletons_restamped_and_remapped(ros_node, spin, processes, tmp_path: Path) -> None:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import Skeletons

    messages = _cell_messages()
    with BagWriter(tmp_path / "bag") as bag:
        sk = bag.add_topic("/human/skeletons", "ssm_interfaces/msg/Skeletons")
        js = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for i in range(N):
            log = 1_000_000_000_000 + i * 33_000_000
            bag.write(sk, serialize_message(messages["/human/skeletons"][i]), log)
            bag.write(js, serialize_message(messages["/joint_states"][i]), log)
    received: list = []
    joints: list = []
    ros_node.create_subscription(Skeletons, "/live/skeletons", received.append, 100)
    ros_node.create_subscription(JointState, "/joint_states", joints.append, 100)
    start_ns = time.time_ns()
    replay = processes.start(sys.executable, "-m", "fluency_logger.replay_node", "--ros-args",
                             "-p", f"bag:={tmp_path / 'bag'}", "-p", "topics:=[/human/skeletons]",
                             "-r", "/human/skeletons:=/live/skeletons", "-p", "rate:=2.0",
                             "-p", "start_delay_s:=0.5", "-p", "wait_subscribers:=1",
                             name="replay")  # fmt: skip
    assert spin(ros_node, lambda: len(received) == N, 30.0), processes.output(replay)
    assert joints == []  # filtered out
    for i, msg in enumerate(received):
        original = messages["/human/skeletons"][i]
        assert msg.skeletons[0].person_id == i
        assert msg.skeletons[0].keypoints == original.skeletons[0].keypoints
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        inner = msg.skeletons[0].header.stamp
        assert stamp >= start_ns and inner == msg.header.stamp  # every header restamped to the live clock
    spin(ros_node, lambda: replay.poll() is not None, 10.0)
    assert "replay finished" in processes.output(replay)


def test_sigterm_closes_the_bag_and_discovery_records_new_topics(
    ros_node, spin, processes, tmp_path: Path
) -> None:
    import signal

    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    progress: list = []  # ~/progress: the newest stamp written on progress_topic (a sim-time lockstep waits)
    ros_node.create_subscription(Header, "/recorder/progress", progress.append, 10)
    bag = tmp_path / "all"
    recorder = processes.start(sys.executable, "-m", "fluency_logger.recorder_node", "--ros-args",
                               "-p", f"output:={bag}", "-p", "progress_topic:=/late/joint_states",
                               name="recorder_all")  # fmt: skip
    spin(ros_node, lambda: False, 1.0)  # the recorder is up before the topic exists: discovery must find it
    pub = ros_node.create_publisher(
        JointState, "/late/joint_states", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    )
    assert _wait_for_subscribers(ros_node, spin, [pub]), processes.output(recorder)
    stamps = [ros_node.get_clock().now() for _ in range(10)]
    for i, stamp in enumerate(stamps):
        msg = JointState(name=["j"], position=[float(i)])
        msg.header.stamp = stamp.to_msg()
        pub.publish(msg)
        spin(ros_node, lambda: False, 0.01)
    spin(ros_node, lambda: False, 0.5)
    assert processes.stop(recorder, sig=signal.SIGTERM) == 0
    run = read_bag(bag)  # complete: no allow_truncated needed
    assert not run.truncated and run.joints.position[:, 0].tolist() == [float(i) for i in range(10)]
    assert run.topics["/late/joint_states"] == ("sensor_msgs/msg/JointState", 10)
    assert progress, "no ~/progress from the recorder"
    stamps_ns = [m.stamp.sec * 1_000_000_000 + m.stamp.nanosec for m in progress]
    assert stamps_ns == sorted(stamps_ns) and set(stamps_ns) <= {s.nanoseconds for s in stamps}
    assert "/recorder/progress" not in run.topics  # its own progress is not recorded


def test_parse_remaps() -> None:
    from fluency_logger.replay_node import parse_remaps

    assert parse_remaps(["/a:/b", "/c:=/d"]) == {"/a": "/b", "/c": "/d"}
    with pytest.raises(ValueError):
        parse_remaps(["/a"])
