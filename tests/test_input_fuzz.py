"""A burst of malformed and oversized messages on every input of the supervisor node (issue 16, "Bad input").

A fuzzing publisher sends 10,000 serialized messages on each of /joint_states, /panda/reference and
/human/skeletons (truncated CDR, random bytes, NaN, wrong array lengths, a wrong frame, 500 people,
10,000 keypoints, 10,000 joints, 5,000 reference points, sequence-length bombs) into the fake sim-time cell
of ``test_supervisor_node`` (valid clock, joint states and reference keep coming; the valid skeletons stop).
Asserted, for any scheduling: the node stays up; once the last valid skeleton is stale every status is a
fault with a reason, and the malformed input is named; its memory stays bounded; no log line blames one
topic for another's error; and with valid skeletons back it clears again.
"""

from __future__ import annotations

import random
import struct
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_supervisor_node import stamp_s, start_cell

BURST = 10_000  # messages per input topic
CHUNK = 50  # fuzz messages per topic between two steps of the fake cell
STEP_MS = 5  # sim time per step: the burst spans 200 steps, 1 s, 20 cycles
HUGE_EVERY = 500  # one oversized message in this many (each 0.2-1 MB)
RSS_BOUND_MB = 150.0  # growth of the node's resident memory over the burst (bounded queues: a few MB)
STALE_S = 0.2  # after this the last valid skeleton is stale (2 cycles of 50 ms, and a cycle of slack)
# A JointState whose deserialization fails without an error message of its own: rclpy then reported the
# DDS layer's leftover error, another topic's ("sample of /joint_states dropped: ... Skeletons_").
NO_ERROR_TEXT_JOINT_STATE = bytes.fromhex(
    "0001000000006b0000000000010000000000000001000000020000006100e60001000000000000000000f03f00000000"
    "0000c2000000000000000000"
)


def rss_mb(pid: int) -> float:
    """Resident memory [MB] of a process (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError("no VmRSS")


def _mutations(good: bytes, rng: random.Random) -> list[bytes]:
    """Truncations, random bytes behind a valid CDR header, and bit flips of a valid message."""
    out = [good[:cut] for cut in (0, 3, 4, 11, 15, len(good) // 2, len(good) - 1)]
    out += [b"\x00\x01\x00\x00" + rng.randbytes(n) for n in (8, 40, 300)]
    for _ in range(6):
        flipped = bytearray(good)
        for _ in range(4):
            flipped[rng.randrange(4, len(good))] = rng.randrange(256)
        out.append(bytes(flipped))
    return out


def restamped(data: bytes, t_s: float) -> bytes:
    """A little-endian serialized message with its header stamp set to ``t_s``."""
    sec, nanosec = divmod(round(t_s * 1e9), 1_000_000_000)
    return data[:4] + struct.pack("<iI", sec, nanosec) + data[12:]


def _bomb(good: bytes, offset: int) -> bytes:
    """``good`` with the sequence length at ``offset`` set to 2^31 - 1."""
    return good[:offset] + b"\xff\xff\xff\x7f" + good[offset + 4 :]


def fuzz_payloads(cell, t_s: float) -> dict[str, tuple[list[bytes], list[bytes]]]:
    """topic -> (malformed messages, oversized messages), serialized, stamped ``t_s`` where valid."""
    from geometry_msgs.msg import Point
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import Skeleton
    from trajectory_msgs.msg import JointTrajectoryPoint

    from ssm_supervisor.keypoints import KEYPOINT_NAMES
    from ssm_supervisor.node_outputs import s_to_stamp

    rng = random.Random(16)
    stamp = s_to_stamp(t_s)
    sk = cell._skeletons(stamp)
    good_sk = serialize_message(sk)
    nan_sk, camera, short_names = cell._skeletons(stamp), cell._skeletons(stamp), cell._skeletons(stamp)
    nan_sk.skeletons[0].keypoints = [Point(x=float("nan"), y=0.0, z=1.0)] * 18
    camera.header.frame_id = "camera_color_optical_frame"
    short_names.skeletons[0].keypoint_names = list(KEYPOINT_NAMES[:17])
    crowd, many_points = cell._skeletons(stamp), cell._skeletons(stamp)
    crowd.skeletons = [sk.skeletons[0]] * 500
    many_points.skeletons = [Skeleton(person_id=1, keypoint_names=[KEYPOINT_NAMES[k % 18] for k in range(10_000)],
                                      keypoints=[Point(x=1.0)] * 10_000, confidence=[1.0] * 10_000)]  # fmt: skip
    js = cell.sim.joint_state()
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    good_js = serialize_message(JointState(name=joints, position=js.position.tolist(),
                                           velocity=js.velocity.tolist()))  # fmt: skip
    ref = cell._reference(stamp)
    good_ref = serialize_message(ref)
    nan_ref, wrong_names, long_ref = cell._reference(stamp), cell._reference(stamp), cell._reference(stamp)
    nan_ref.points[0].positions = [float("nan")] * 7
    wrong_names.joint_names = ["a"] * 7
    long_ref.points = [JointTrajectoryPoint(positions=[0.0] * 7, velocities=[0.0] * 7)] * 5_000
    for msg in (nan_sk, camera, short_names, crowd, many_points):
        msg.header.stamp = stamp
    bad_js = [serialize_message(JointState(name=joints, position=[float("nan")] * 7, velocity=[0.0] * 7)),
              serialize_message(JointState(name=joints, position=[0.0] * 3)), NO_ERROR_TEXT_JOINT_STATE]  # fmt: skip
    return {
        "/human/skeletons": (
            _mutations(good_sk, rng)
            + [serialize_message(m) for m in (nan_sk, camera, short_names)]
            + [_bomb(good_sk, 20)],
            [serialize_message(crowd), serialize_message(many_points)],
        ),
        "/joint_states": (
            _mutations(good_js, rng) + bad_js + [_bomb(good_js, 20)],
            [serialize_message(JointState(name=["j"] * 10_000, position=[0.0] * 10_000))],
        ),
        "/panda/reference": (
            _mutations(good_ref, rng) + [serialize_message(m) for m in (nan_ref, wrong_names)],
            [serialize_message(long_ref)],
        ),
    }


@pytest.mark.ros
def test_a_burst_of_bad_messages_faults_with_a_reason_and_the_node_survives(ros_node, processes) -> None:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import Skeletons
    from trajectory_msgs.msg import JointTrajectory

    cell = start_cell(ros_node, processes)
    assert cell.step_until(cell.cleared, 3000), [s.reason for s in cell.statuses[-3:]]
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    types = {"/human/skeletons": Skeletons, "/joint_states": JointState, "/panda/reference": JointTrajectory}
    fuzzers = {topic: ros_node.create_publisher(t, topic, qos) for topic, t in types.items()}
    payloads = fuzz_payloads(cell, cell.t_s)
    cell.step(200 + (-round(cell.t_s * 1e3)) % 50)  # the fuzzers are matched; steps end at the cycles' t0
    rss_before = rss_mb(cell.proc.pid)
    burst_start_s = cell.t_s
    cell.publish_skeletons = False  # the fuzzer replaces the tracker
    for i in range(BURST):
        for topic, (small, huge) in payloads.items():
            pool = huge if i % HUGE_EVERY == 0 else small
            fuzzers[topic].publish(pool[(i // HUGE_EVERY if pool is huge else i) % len(pool)])
        if i % CHUNK == CHUNK - 1:  # last before the step: the newest joint state before a cycle's t0
            fuzzers["/joint_states"].publish(
                restamped(NO_ERROR_TEXT_JOINT_STATE, cell.t_s + 1e-3 * STEP_MS - 5e-4)
            )
            cell.step(STEP_MS)
            assert cell.proc.poll() is None, cell.processes.output(cell.proc)
    cell.step(300)
    burst_end_s = cell.t_s
    assert cell.proc.poll() is None, cell.processes.output(cell.proc)
    rss_after = rss_mb(cell.proc.pid)

    during = [s for s in cell.statuses if burst_start_s + STALE_S <= stamp_s(s.header.stamp) <= burst_end_s]
    assert len(during) >= 10, len(during)
    assert all(s.state_name == "fault" and not s.clear_to_resume and s.reason for s in during), [
        (s.state_name, s.reason) for s in during if s.state_name != "fault"
    ]
    assert any("malformed skeleton" in s.reason for s in during), {s.reason for s in during}
    assert rss_after - rss_before < RSS_BOUND_MB, (rss_before, rss_after)
    log = cell.processes.output(cell.proc)
    misattributed = [line for line in log.splitlines() if "/joint_states" in line and "Skeletons" in line]
    assert not misattributed, misattributed[:3]

    cell.publish_skeletons = True  # the tracker is back: the cell recovers
    assert cell.step_until(cell.cleared, 3000), [s.reason for s in cell.statuses[-3:]]
    assert np.isfinite(cell.statuses[-1].min_zone_margin_m)


@pytest.mark.ros
def test_an_undecodable_sample_is_blamed_on_its_own_topic(ros_node) -> None:
    """A take that deserializes (rclpy's default) drops an undecodable Skeletons sample in the DDS layer and
    leaves its error text set; the next rclpy error without a text of its own reported it, for another
    topic. The node takes every input serialized and words the reason itself."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import Skeletons

    from ssm_supervisor.input_checks import joint_state_error
    from ssm_supervisor.node_declarations import INPUT_LIMIT_PARAMETERS, InputLimits
    from ssm_supervisor.node_inputs import checked_message

    qos = QoSProfile(depth=4, reliability=ReliabilityPolicy.RELIABLE)
    pub = ros_node.create_publisher(Skeletons, "/fuzz/skeletons", qos)
    sub = ros_node.create_subscription(Skeletons, "/fuzz/skeletons", lambda _: None, qos)
    from rclpy.serialization import serialize_message

    good = serialize_message(Skeletons())
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    pub.publish(good)
    pub.publish(b"\x00\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\xff\xff")  # truncated frame_id
    time.sleep(0.2)
    with sub.handle:  # the DDS layer fails to deserialize the second sample and drops it silently
        taken = [sub.handle.take_message(Skeletons, False) for _ in range(3)]
    assert taken[0] is not None and taken[1:] == [None, None]
    limits = InputLimits(**{name: default for name, default, _ in INPUT_LIMIT_PARAMETERS})
    assert "limit" in joint_state_error(NO_ERROR_TEXT_JOINT_STATE, limits)  # the node stops it here
    with pytest.raises(ValueError) as err:  # and past the checks, deserialize_message has no text of its own
        checked_message(NO_ERROR_TEXT_JOINT_STATE, JointState, lambda *_: "", limits)
    assert str(err.value) == f"undecodable CDR ({len(NO_ERROR_TEXT_JOINT_STATE)} bytes)"
