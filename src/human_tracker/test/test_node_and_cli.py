"""The ``tracker`` node (over DDS), its parameters, and the two command-line tools."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from human_tracker import calibrate_cli, record_cli
from human_tracker.calibration import load_calibration
from human_tracker.sources import RecordedSkeletonSource
from human_tracker.tracker_params import TrackerParameterError, build_source, default_params


def _tracker() -> str:
    return str(Path(sys.executable).parent / "tracker")


def test_parameters_are_checked_and_build_the_source(tmp_path) -> None:
    src = build_source(default_params(participant=2, path="test_B"))
    assert src.name == "synthetic" and src.path.name == "test_B"
    empty = build_source(default_params(source="none"))
    assert empty.frame_at(1.0).people == () and empty.frame_at(1.0).index == 30
    with pytest.raises(TrackerParameterError, match="source must be"):
        default_params(source="kinect")
    with pytest.raises(TrackerParameterError, match="'file'"):
        default_params(source="recorded_skeleton")
    with pytest.raises(TrackerParameterError, match="calibration_file"):
        default_params(source="recorded_depth", file="x.mcap")
    with pytest.raises(TrackerParameterError, match="rate_hz"):
        default_params(rate_hz=0.0)
    with pytest.raises(ValueError, match="does not exist"):
        build_source(default_params(source="recorded_skeleton", file=str(tmp_path / "none.csv")))


def test_help_prints_every_parameter() -> None:
    out = subprocess.run([_tracker(), "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    for name in ("source", "participant", "path", "seed", "calibration_file", "camera_pipeline", "file",
                 "stop_publishing_after_s", "/human/skeletons"):  # fmt: skip
        assert name in out.stdout


def test_record_cli_writes_every_format(tmp_path) -> None:
    assert record_cli.main(["--all", str(tmp_path), "--duration", "0.05", "--path", "test_B"]) == 0
    files = sorted(p.name for p in tmp_path.iterdir())
    assert len([f for f in files if f.endswith((".csv", ".json", ".mcap"))]) == 4
    assert any(f.endswith(".calibration.yaml") for f in files)
    assert RecordedSkeletonSource(tmp_path / "test_B_p0_csv.csv").frame_count == 2
    assert record_cli.main(["--duration", "1"]) == 2  # no output given


def test_calibrate_cli_example_and_refusal(tmp_path, capsys) -> None:
    assert calibrate_cli.main(["--example", str(tmp_path / "ex")]) == 0
    out = capsys.readouterr().out
    assert "error against" in out
    err_mm = float(out.split("error against")[1].split(":")[1].split("mm")[0])
    assert err_mm < 10.0
    calib = load_calibration(tmp_path / "ex" / "calibration.yaml")
    assert calib.t_base_cam.shape == (4, 4)
    # a blank image: the marker is not found, the calibration is refused and nothing is written
    import cv2

    cv2.imwrite(str(tmp_path / "blank.png"), np.full((720, 1280), 128, np.uint8))
    args = ["--image", str(tmp_path / "blank.png"), "--intrinsics", "915,915,640,360",
            "--touches", str(tmp_path / "ex" / "touches.yaml"),
            "--out", str(tmp_path / "refused.yaml")]  # fmt: skip
    assert calibrate_cli.main(args) == 2
    assert "not found" in capsys.readouterr().err and not (tmp_path / "refused.yaml").exists()


@pytest.mark.ros
def test_node_publishes_skeletons_at_the_camera_rate_and_stops_on_request(ros_node, spin, processes) -> None:
    from ssm_interfaces.msg import Skeletons
    from visualization_msgs.msg import MarkerArray

    got: list = []
    markers: list = []
    ros_node.create_subscription(Skeletons, "/human/skeletons", got.append, 50)
    ros_node.create_subscription(MarkerArray, "/human/markers", markers.append, 50)
    proc = processes.start(
        _tracker(), "--ros-args", "-p", "path:=test_B", "-p", "participant:=5",
        "-p", "stop_publishing_after_s:=4.0", name="tracker",
    )  # fmt: skip
    assert spin(ros_node, lambda: len(got) >= 10, 20.0), processes.output(proc)
    msg = got[-1]
    assert msg.header.frame_id == "panda_link0" and len(msg.skeletons) == 1
    sk = msg.skeletons[0]
    assert len(sk.keypoints) == 18 and sk.keypoint_names[1] == "neck" and all(c == 1.0 for c in sk.confidence)
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got])
    frames = np.diff(stamps) * 30.0  # capture times: whole camera frames apart (a late timer skips one)
    assert np.allclose(frames, np.round(frames), atol=1e-4) and np.median(frames) == pytest.approx(1.0)
    assert markers and markers[-1].markers[0].header.frame_id == "panda_link0"
    # after stop_publishing_after_s the node goes silent (fault injection for the supervisor's tests)
    last = {"n": len(got), "t": time.monotonic()}

    def silent_for_1s() -> bool:
        if len(got) != last["n"]:
            last["n"], last["t"] = len(got), time.monotonic()
        return time.monotonic() - last["t"] > 1.0

    assert spin(ros_node, silent_for_1s, 20.0)
    assert "stopped publishing" in processes.output(proc)
    assert len(got) <= 4.0 * 30 + 1 and proc.poll() is None  # still running, just silent


@pytest.mark.ros
def test_node_replays_a_recording_with_missing_keypoints(tmp_path, ros_node, spin, processes) -> None:
    from ssm_interfaces.msg import Skeletons

    path = tmp_path / "walk.csv"
    record_cli.main(["--format", "csv", "--out", str(path), "--duration", "0.5"])
    lines = path.read_text().splitlines()
    header = lines[1].split(",")
    for i in range(2, len(lines)):
        row = lines[i].split(",")
        row[header.index("left_wrist_x_m")] = ""
        lines[i] = ",".join(row)
    path.write_text("\n".join(lines) + "\n")
    got: list = []
    ros_node.create_subscription(Skeletons, "/human/skeletons", got.append, 50)
    processes.start(
        _tracker(), "--ros-args", "-p", "source:=recorded_skeleton", "-p", f"file:={path}", name="replay"
    )
    assert spin(ros_node, lambda: len(got) >= 5, 20.0)
    sk = got[-1].skeletons[0]
    k = list(sk.keypoint_names).index("left_wrist")
    assert sk.confidence[k] == 0.0 and math.isnan(sk.keypoints[k].x)
    assert sum(c > 0 for c in sk.confidence) == 17


@pytest.mark.ros
def test_node_exits_with_a_clear_message_on_a_corrupt_recording(tmp_path, processes) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    proc = processes.start(_tracker(), "--ros-args", "-p", "source:=recorded_skeleton", "-p", f"file:={bad}")
    assert proc.wait(timeout=30) == 2
    assert "cannot start" in processes.output(proc) and "bad.mcap" in processes.output(proc)


def test_skeleton_message_and_mcap_carry_bounds_and_cameras(tmp_path: Path) -> None:
    from builtin_interfaces.msg import Time

    from human_tracker.mcap_recordings import write_skeletons_mcap
    from human_tracker.node import skeletons_msg
    from human_tracker.participants import participant
    from human_tracker.sources import SyntheticSource

    src = SyntheticSource(participant(0), "test_A", camera_pipeline=True, cameras=2)
    frame = src.frame(10)
    msg = skeletons_msg(frame, Time())
    sk = msg.skeletons[0]
    assert list(sk.cameras) == list(frame.people[0].cameras) and len(sk.position_uncertainty_m) == 18
    assert np.allclose(
        np.array(sk.position_uncertainty_m), frame.people[0].position_uncertainty_m, equal_nan=True
    )
    path = tmp_path / "fused.mcap"
    write_skeletons_mcap(path, [src.frame(k) for k in range(5)])
    back = RecordedSkeletonSource(path).frame(2)
    p = back.people[0]
    assert p.cameras == src.frame(2).people[0].cameras
    assert np.allclose(
        p.position_uncertainty_m, src.frame(2).people[0].position_uncertainty_m, equal_nan=True
    )
    old = SyntheticSource(participant(0), "test_A", camera_pipeline=True)  # the single camera: no bounds
    assert len(skeletons_msg(old.frame(3), Time()).skeletons[0].position_uncertainty_m) == 0
