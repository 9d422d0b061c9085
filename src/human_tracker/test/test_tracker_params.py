"""The tracker's parameters (the pattern of ``ssm_common.node_params``): the packaged defaults, and over
DDS: no arguments start it, a params file lacking a parameter or giving an invalid one exits 2 naming it."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

from human_tracker.tracker_params import NODE_NAME, TrackerParams, default_params, tracker_file
from ssm_common.node_params import parameter_specs


def _tracker() -> str:
    return str(Path(sys.executable).parent / "tracker")


def test_packaged_defaults_give_every_parameter_with_its_source() -> None:
    p = default_params()
    assert (
        p.source == "synthetic" and p.rate_hz == 30.0 and p.publish_markers and p.stop_publishing_after_s < 0
    )
    assert all(s.help for s in parameter_specs(TrackerParams))
    body = [line for line in tracker_file().read_text().splitlines() if line.startswith("    ")]
    assert len(body) == len(parameter_specs(TrackerParams)) and all("#" in line for line in body)
    assert default_params(participant=3).participant == 3


@pytest.mark.ros
def test_tracker_starts_without_arguments(ros_node, spin, processes) -> None:
    from ssm_interfaces.msg import Skeletons

    got: list = []
    ros_node.create_subscription(Skeletons, "/human/skeletons", got.append, 10)
    proc = processes.start(_tracker(), name="tracker")
    assert spin(ros_node, lambda: len(got) >= 3, 30.0), processes.output(proc)
    assert len(got[-1].skeletons) == 1  # participant 0 of the study's cohort, walking Test A's path
    assert processes.stop(proc) == 0


@pytest.mark.ros
def test_tracker_exits_2_naming_a_missing_or_invalid_parameter(processes, tmp_path: Path) -> None:
    doc = yaml.safe_load(tracker_file().read_text())
    del doc[NODE_NAME]["ros__parameters"]["rate_hz"]
    lacking = tmp_path / "tracker.yaml"
    lacking.write_text(yaml.safe_dump(doc))
    cases = [
        (["--params-file", str(lacking)], "missing parameter(s): rate_hz"),
        (["--params-file", str(tracker_file()), "-p", "rate_hz:=0.0"], "rate_hz must be in (0, 1000]"),
        (["-p", "participant:=two"], "participant: expected integer"),
        (["-p", "source:=kinect"], "source must be one of"),
    ]
    for args, text in cases:
        proc = processes.start(_tracker(), "--ros-args", *args, name="tracker")
        assert proc.wait(timeout=60) == 2, processes.output(proc)
        out = processes.output(proc)
        assert text in out and "Traceback" not in out and len(out.strip().splitlines()) == 1, out
