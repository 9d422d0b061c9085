"""bag_reader: arrays equal to what was written, every decoder path, and clear errors for bad bags."""

from __future__ import annotations

import hashlib
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap_ros2._dynamic import generate_dynamic

from fluency_logger.bag_reader import BagError, iter_raw_messages, message_counts, read_bag, resolve_mcap_path
from fluency_logger.bag_writer import BagWriter
from fluency_logger.cdr_decoder import compile_decoder
from ssm_common.cdr import CdrError, set_stamp, stamp_ns
from ssm_common.message_definitions import load_definition

sys.path.insert(0, str(Path(__file__).parent))
import logger_messages as lm

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def _cell_bag(folder: Path, chunk_size_bytes: int = 1024 * 1024) -> dict:
    """A small bag with every decoded topic; returns what went in."""
    rng = np.random.default_rng(0)
    truth = {"q": [], "dq": [], "t": [], "people": []}
    metadata = {"approach": "linear_search", "participant": "12"}
    with BagWriter(folder, run_metadata=metadata, chunk_size_bytes=chunk_size_bytes) as bag:
        js = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        sk = bag.add_topic("/human/skeletons", "ssm_interfaces/msg/Skeletons")
        st = bag.add_topic("/ssm/status", "ssm_interfaces/msg/SafetyStatus")
        ts = bag.add_topic("/panda/task_status", "ssm_interfaces/msg/TaskStatus")
        stop = bag.add_topic("/ssm/stop_trajectory", "trajectory_msgs/msg/JointTrajectory")
        ref = bag.add_topic("/panda/reference", "trajectory_msgs/msg/JointTrajectory")
        for i in range(400):
            stamp = T0 + i * MS
            q, dq = rng.normal(size=7), rng.normal(size=7)
            frame = "panda_link0" if i < 200 else ""  # a second layout half way
            bag.write(js, lm.joint_state(stamp, q, dq, np.zeros(7), frame_id=frame), stamp + 50_000)
            truth["q"].append(q)
            truth["dq"].append(dq)
            truth["t"].append(stamp * 1e-9)
            if i % 33 == 0:
                n_people = (i // 33) % 3
                people = [
                    (p, rng.normal(size=(18, 3)).tolist(), rng.uniform(size=18).tolist())
                    for p in range(n_people)
                ]
                truth["people"].append(people)
                bag.write(sk, lm.skeletons(stamp, people), stamp + 1000)
            if i % 50 == 0:
                bag.write(
                    st,
                    lm.safety_status(stamp, state=1, stop_requested=i == 100, min_clearance_m=0.5 - i * 1e-3),
                    stamp,
                )
                bag.write(ref, lm.stop_trajectory(stamp, 0.25, 50), stamp)
            if i % 20 == 0:
                bag.write(ts, lm.task_status(stamp, elapsed_s=i * 1e-3, stops=i // 100, done=i == 380), stamp)
            if i == 100:
                bag.write(stop, lm.stop_trajectory(stamp + 50 * MS, 0.17), stamp + 2 * MS)
    return truth


def test_arrays_equal_what_was_written(tmp_path: Path) -> None:
    truth = _cell_bag(tmp_path / "cell")
    run = read_bag(tmp_path / "cell")
    assert run.run_metadata == {"approach": "linear_search", "participant": "12"}
    assert run.topics["/joint_states"] == ("sensor_msgs/msg/JointState", 400)
    assert run.topics["/panda/reference"][1] == 8  # listed, not decoded
    j = run.joints
    assert j.names == tuple(lm.JOINT_NAMES)
    assert np.array_equal(j.position, np.array(truth["q"]))
    assert np.array_equal(j.velocity, np.array(truth["dq"]))
    assert np.allclose(j.t_s, truth["t"], rtol=0, atol=1e-6)
    assert np.allclose(j.t_log_s - j.t_s, 50e-6, atol=1e-6)
    h = run.human
    assert h.keypoints.shape == (len(truth["people"]), 2, 18, 3)
    assert h.keypoint_names == tuple(lm.KEYPOINT_NAMES)
    for i, people in enumerate(truth["people"]):
        for p, (pid, points, conf) in enumerate(people):
            assert h.person_id[i, p] == pid
            assert np.array_equal(h.keypoints[i, p], np.array(points))
            assert np.allclose(h.confidence[i, p], conf, atol=1e-7)
        assert np.all(np.isnan(h.keypoints[i, len(people) :])) and np.all(h.person_id[i, len(people) :] == -1)
    s = run.safety
    assert len(s) == 8 and s.capsule_names == ("base", "upper_arm", "forearm", "hand")
    assert np.array_equal(s.zone_radius_m, np.tile([0.5, 0.6, 0.6, 0.6], (8, 1)))
    assert s.stop_requested.tolist() == [False, False, True] + [False] * 5
    assert np.allclose(s.min_clearance_m, 0.5 - np.arange(0, 400, 50) * 1e-3)
    assert s.approach == "optimal" and np.all(s.state == 1)
    t = run.task
    assert len(t) == 20 and t.task_name == "test_A"
    assert t.done.tolist() == [False] * 19 + [True] and t.stops[-1] == 3
    assert np.allclose(t.elapsed_s, np.arange(0, 400, 20) * 1e-3)
    assert len(run.stops) == 1
    assert run.stops.start_s[0] == pytest.approx((T0 + 150 * MS) * 1e-9)
    assert run.stops.duration_s[0] == pytest.approx(0.17)


def test_joint_order_and_missing_velocities(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b") as bag:
        js = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for i in range(10):
            names = lm.JOINT_NAMES if i < 5 else lm.JOINT_NAMES[::-1]
            q = np.arange(7.0) * i
            bag.write(js, lm.joint_state(T0 + i * MS, q if i < 5 else q[::-1], [], names=names), T0 + i * MS)
    j = read_bag(tmp_path / "b").joints
    assert np.array_equal(j.position, np.arange(10)[:, None] * np.arange(7.0))  # reordered by name
    assert np.allclose(j.velocity, np.arange(7.0) * 1000.0)  # no velocities sent: finite differences


def test_raw_messages_and_counts(tmp_path: Path) -> None:
    _cell_bag(tmp_path / "cell")
    raw = list(iter_raw_messages(tmp_path / "cell", ["/ssm/status"]))
    assert len(raw) == 8 and all(m.type_name == "ssm_interfaces/msg/SafetyStatus" for m in raw)
    assert [m.publish_time_ns for m in raw] == [stamp_ns(m.data) for m in raw]
    assert message_counts(tmp_path / "cell")["/human/skeletons"][1] == 13
    assert resolve_mcap_path(tmp_path / "cell") == tmp_path / "cell" / "cell_0.mcap"
    direct = read_bag(tmp_path / "cell" / "cell_0.mcap")  # the .mcap alone works too
    assert len(direct.joints) == 400


@pytest.mark.parametrize(
    "type_name, data",
    [
        (
            "ssm_interfaces/msg/SafetyStatus",
            lm.safety_status(T0, reason="zone violated", stop_requested=True),
        ),
        ("ssm_interfaces/msg/TaskStatus", lm.task_status(T0, stops=4, done=True, error="x")),
        ("ssm_interfaces/msg/Skeletons", lm.skeletons(T0, [(3, [(1, 2, 3)] * 18, [0.5] * 18)] * 2)),
        ("trajectory_msgs/msg/JointTrajectory", lm.stop_trajectory(T0, 0.3)),
        ("visualization_msgs/msg/MarkerArray", lm.marker_array(4)),
        ("sensor_msgs/msg/JointState", lm.joint_state(T0, [1] * 7, [2] * 7)),
        ("rosgraph_msgs/msg/Clock", lm.clock(T0)),
    ],
)
def test_compiled_decoder_matches_mcap_ros2(type_name: str, data: bytes) -> None:
    text = load_definition(type_name).text
    fast = compile_decoder(type_name, text)(data)
    slow = generate_dynamic(type_name, text)[type_name](data)

    from fluency_logger.trace_decoding import (
        flatten_message as _flatten,  # mcap_ros2's message as the flat dict of cdr_decoder
    )

    expected = _flatten(slow)

    def same(a, b) -> bool:
        if isinstance(a, list) and a and isinstance(a[0], dict):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        if isinstance(a, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        if isinstance(a, float) and math.isnan(a):
            return math.isnan(b)
        if isinstance(a, (bytes, bytearray)):
            return bytes(a) == bytes(b)
        if isinstance(a, (list, tuple)):
            return list(a) == list(b)
        return a == b

    assert same(fast, expected)


def test_cdr_stamps() -> None:
    data = lm.joint_state(T0 + 7, [0] * 7, [0] * 7)
    assert stamp_ns(data) == T0 + 7
    assert stamp_ns(set_stamp(data, 123_456)) == 123_456
    assert stamp_ns(lm.joint_state(0, [0] * 7, [0] * 7)) is None  # unset stamp: use the receive time
    assert stamp_ns(b"\x00\x01") is None
    with pytest.raises(CdrError):
        compile_decoder("sensor_msgs/msg/JointState", load_definition("sensor_msgs/msg/JointState").text)(
            data[:20]
        )


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_bad_bags_raise_bag_error_and_stay_untouched(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no bag"):
        read_bag(tmp_path / "missing")
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(BagError, match="no .mcap"):
        read_bag(tmp_path / "empty_dir")
    (tmp_path / "zero.mcap").write_bytes(b"")
    with pytest.raises(BagError, match="empty"):
        read_bag(tmp_path / "zero.mcap")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all" * 10)
    with pytest.raises(BagError, match="not an MCAP"):
        read_bag(tmp_path / "junk.mcap")
    BagWriter(tmp_path / "nothing").close()
    with pytest.raises(BagError, match="no messages"):
        read_bag(tmp_path / "nothing")

    _cell_bag(tmp_path / "good", chunk_size_bytes=8192)
    mcap = (tmp_path / "good" / "good_0.mcap").read_bytes()
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "cut.mcap").write_bytes(mcap[: len(mcap) // 2])
    before = _digest(tmp_path / "cut")
    with pytest.raises(BagError, match="truncated"):
        read_bag(tmp_path / "cut")
    assert len(read_bag(tmp_path / "cut", allow_truncated=True).joints) > 0
    assert _digest(tmp_path / "cut") == before

    # a valid file holding only a cut message: skipped and counted (test_logger_undecodable), no trace
    with BagWriter(tmp_path / "bad_message") as bag:
        status = bag.add_topic("/ssm/status", "ssm_interfaces/msg/SafetyStatus")
        bag.write(status, lm.safety_status(T0)[:40], T0)
    arrays = read_bag(tmp_path / "bad_message")
    assert arrays.safety is None and arrays.undecodable == {"/ssm/status": 1}
    with BagWriter(tmp_path / "bad_joint") as bag:
        joints = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        bag.write(joints, lm.joint_state(T0, [0] * 7, [0] * 7)[:30], T0)
    arrays = read_bag(tmp_path / "bad_joint")
    assert arrays.joints is None and arrays.undecodable == {"/joint_states": 1}

    corrupt = bytearray(mcap)
    chunk_at = mcap.index(b"zstd") + 40  # inside the first chunk's compressed records
    corrupt[chunk_at] ^= 0xFF
    (tmp_path / "corrupt.mcap").write_bytes(bytes(corrupt))
    with pytest.raises(BagError, match="corrupt|CRC"):
        read_bag(tmp_path / "corrupt.mcap")


def test_skeleton_bounds_are_read_and_bags_without_them_have_none(tmp_path: Path) -> None:
    """Skeleton.position_uncertainty_m (issue 24) comes through read_bag; a bag whose messages carry none
    gives None (the supervisor then uses its global Z_d)."""
    people = [(0, [(1.0, 2.0, 3.0)] * 18, [0.9] * 18), (4, [(0.0, 0.0, 1.0)] * 18, [0.8] * 18)]
    bounds = [[0.01 * k for k in range(18)], [0.2] * 18]
    with BagWriter(tmp_path / "with", chunk_size_bytes=1024 * 1024) as bag:
        sk = bag.add_topic("/human/skeletons", "ssm_interfaces/msg/Skeletons")
        for i in range(3):
            bag.write(sk, lm.skeletons(T0 + i * MS, people, bounds=bounds), T0 + i * MS)
    h = read_bag(tmp_path / "with").human
    assert np.allclose(h.position_uncertainty_m[:, 0], [0.01 * k for k in range(18)], atol=1e-7)
    assert np.allclose(h.position_uncertainty_m[:, 1], 0.2)
    _cell_bag(tmp_path / "cell")
    assert read_bag(tmp_path / "cell").human.position_uncertainty_m is None
