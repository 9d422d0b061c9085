"""bag_writer: rosbag2 layout, MCAP content read back by the official mcap reader, crash safety, recovery."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from fluency_logger.bag_metadata import qos_profile
from fluency_logger.bag_reader import BagError, read_bag
from fluency_logger.bag_writer import BagWriteError, BagWriter
from fluency_logger.recovery import recover_bag
from ssm_common.message_definitions import (
    STAMP_HEADER,
    STAMP_NONE,
    STAMP_TIME,
    MessageDefinitionError,
    load_definition,
)

sys.path.insert(0, str(Path(__file__).parent))
import logger_messages as lm

T0 = 1_700_000_000_000_000_000


def _write_sample_bag(folder: Path, n_joint: int = 50) -> dict[str, list[tuple[int, bytes]]]:
    written: dict[str, list[tuple[int, bytes]]] = {}
    qos = [qos_profile(depth=1000)]
    with BagWriter(folder, run_metadata={"approach": "optimal", "participant": 7, "seed": 3}) as bag:
        channels = {
            "/joint_states": bag.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos),
            "/ssm/status": bag.add_topic("/ssm/status", "ssm_interfaces/msg/SafetyStatus", qos),
            "/clock": bag.add_topic("/clock", "rosgraph_msgs/msg/Clock"),
            "/ssm/markers": bag.add_topic("/ssm/markers", "visualization_msgs/msg/MarkerArray"),
        }
        for i in range(n_joint):
            stamp = T0 + i * 1_000_000
            messages = {"/joint_states": lm.joint_state(stamp, np.arange(7) * i, np.ones(7) * i, np.zeros(7))}
            if i % 10 == 0:
                messages["/ssm/status"] = lm.safety_status(stamp, state=i % 4)
                messages["/clock"] = lm.clock(stamp)
                messages["/ssm/markers"] = lm.marker_array(2)
            for topic, data in messages.items():
                bag.write(channels[topic], data, log_time_ns=stamp + 123)
                written.setdefault(topic, []).append((stamp + 123, data))
    return written


def test_message_definitions_follow_rosbag2_layout() -> None:
    definition = load_definition("sensor_msgs/msg/JointState")
    assert definition.type_name == "sensor_msgs/msg/JointState"
    assert definition.text.startswith((Path(sys.prefix) / "share/sensor_msgs/msg/JointState.msg").read_text())
    assert "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n" in definition.text
    assert "\nMSG: builtin_interfaces/Time\n" in definition.text
    assert definition.type_hash.startswith("RIHS01_")
    assert load_definition("sensor_msgs/JointState") == definition  # both spellings
    assert definition.stamp_kind == STAMP_HEADER
    assert load_definition("rosgraph_msgs/msg/Clock").stamp_kind == STAMP_TIME
    assert load_definition("visualization_msgs/msg/MarkerArray").stamp_kind == STAMP_NONE
    assert load_definition("ssm_interfaces/msg/SafetyStatus").stamp_kind == STAMP_HEADER  # constants skipped
    with pytest.raises(MessageDefinitionError):
        load_definition("no_such_pkg/msg/Nothing")
    with pytest.raises(MessageDefinitionError):
        load_definition("not a type")


def test_mcap_content_reads_back_with_the_official_reader(tmp_path: Path) -> None:
    written = _write_sample_bag(tmp_path / "bag")
    mcap_path = tmp_path / "bag" / "bag_0.mcap"
    with mcap_path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(len(v) for v in written.values())
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        assert {s.name for s in summary.schemas.values()} >= {
            "sensor_msgs/msg/JointState",
            "rosgraph_msgs/msg/Clock",
        }
        assert all(c.message_encoding == "cdr" for c in summary.channels.values())
        joint_channel = next(c for c in summary.channels.values() if c.topic == "/joint_states")
        assert joint_channel.metadata["topic_type_hash"].startswith("RIHS01_")
        assert yaml.safe_load(joint_channel.metadata["offered_qos_profiles"])[0]["depth"] == 1000
        assert summary.chunk_indexes and all(ci.compression == "zstd" for ci in summary.chunk_indexes)
        assert all(ci.message_index_offsets for ci in summary.chunk_indexes)
        names = {m.name: m.metadata for m in reader.iter_metadata()}
        assert names["ssm_run"] == {"approach": "optimal", "participant": "7", "seed": "3"}
        serialized = yaml.safe_load(names["rosbag2"]["serialized_metadata"])
        assert serialized["version"] == 9 and serialized["ros_distro"] == "jazzy"
        got: dict[str, list] = {}
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            got.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, message.data, decoded)
            )
    for topic, messages in written.items():
        assert [(log, data) for log, _, data, _ in got[topic]] == messages
    # publish time = header stamp (or Clock time); no stamp -> receive time
    js = got["/joint_states"][5]
    assert js[1] == T0 + 5 * 1_000_000 and js[3].position[6] == pytest.approx(30.0)
    assert got["/clock"][1][1] == T0 + 10 * 1_000_000
    assert got["/ssm/markers"][0][1] == got["/ssm/markers"][0][0]


def test_metadata_yaml_is_rosbag2_version_9(tmp_path: Path) -> None:
    written = _write_sample_bag(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["ros_distro"] == "jazzy"
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["relative_file_paths"] == ["bag_0.mcap"]
    total = sum(len(v) for v in written.values())
    assert info["message_count"] == total and info["files"][0]["message_count"] == total
    assert info["starting_time"]["nanoseconds_since_epoch"] == T0 + 123
    assert info["duration"]["nanoseconds"] == 49 * 1_000_000
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    joint = topics["/joint_states"]
    assert joint["message_count"] == 50
    meta = joint["topic_metadata"]
    assert meta["type"] == "sensor_msgs/msg/JointState" and meta["serialization_format"] == "cdr"
    assert meta["type_description_hash"] == load_definition("sensor_msgs/msg/JointState").type_hash
    profile = meta["offered_qos_profiles"][0]
    assert profile["reliability"] == "reliable" and profile["history"] == "keep_last"
    assert profile["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert topics["/clock"]["topic_metadata"]["offered_qos_profiles"] == []
    assert info["custom_data"]["approach"] == "optimal"


def test_never_overwrites(tmp_path: Path) -> None:
    folder = tmp_path / "bag"
    folder.mkdir()
    keep = folder / "precious.txt"
    keep.write_text("data")
    with pytest.raises(BagWriteError):
        BagWriter(folder)
    assert keep.read_text() == "data" and sorted(p.name for p in folder.iterdir()) == ["precious.txt"]
    bag = BagWriter(tmp_path / "other")
    bag.close()
    with pytest.raises(BagWriteError):
        bag.write(1, b"", 0)
    with pytest.raises(BagWriteError):
        BagWriter(tmp_path / "other")


WRITER_CHILD = textwrap.dedent(
    """
    import sys, time
    sys.path.insert(0, sys.argv[2])
    import logger_messages as lm
    from fluency_logger.bag_writer import BagWriter
    bag = BagWriter(sys.argv[1], flush_period_s=0.1, chunk_size_bytes=65536, run_metadata={"approach": "k"})
    ch = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    i = 0
    while True:
        t = 1_000_000_000 + i * 1_000_000
        bag.write(ch, lm.joint_state(t, [i] * 7, [0.0] * 7), t)
        i += 1
        if i == 300:
            print("ready", flush=True)
        if i % 50 == 0:
            time.sleep(0.002)
    """
)


def test_sigkill_leaves_a_readable_prefix_and_recovery_completes_it(tmp_path: Path) -> None:
    folder = tmp_path / "killed"
    child = subprocess.Popen(
        [sys.executable, "-c", WRITER_CHILD, str(folder), str(Path(__file__).parent)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.6)  # several flush periods
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
    mcap_path = folder / "killed_0.mcap"
    digest = hashlib.sha256(mcap_path.read_bytes()).hexdigest()
    with pytest.raises(BagError, match="truncated"):
        read_bag(folder)
    partial = read_bag(folder, allow_truncated=True)
    assert partial.truncated
    n = len(partial.joints)
    assert n >= 300
    # a prefix of what was written, in order, nothing invented
    assert np.array_equal(partial.joints.position[:, 0], np.arange(n))
    info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert 0 < info["message_count"] <= n  # metadata.yaml rewritten at every flush
    counts = recover_bag(folder, tmp_path / "recovered")
    assert counts == {"/joint_states": n}
    recovered = read_bag(tmp_path / "recovered")  # complete now: no allow_truncated needed
    assert not recovered.truncated and recovered.run_metadata == {"approach": "k"}
    assert np.array_equal(recovered.joints.position, partial.joints.position)
    assert np.array_equal(recovered.joints.t_s, partial.joints.t_s)
    assert hashlib.sha256(mcap_path.read_bytes()).hexdigest() == digest  # source untouched
    with pytest.raises(BagWriteError):
        recover_bag(folder, tmp_path / "recovered")  # never overwrite
