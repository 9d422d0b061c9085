"""The recorder's and replay's parameters (the pattern of ``ssm_common.node_params``): packaged defaults,
and over DDS: no arguments start, a params file lacking a parameter or giving an invalid one exits 2 with one
line naming it."""

from __future__ import annotations

import shlex
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from fluency_logger.logger_params import (
    RECORDER_NODE,
    REPLAY_NODE,
    RecorderParams,
    ReplayParams,
    recorder_file,
    replay_file,
)
from ssm_common.node_params import ParameterError, load


def _recorder() -> str:
    return str(Path(sys.executable).parent / "recorder")


def _replay() -> str:
    return str(Path(sys.executable).parent / "replay")


def test_packaged_files_give_every_parameter_with_a_comment() -> None:
    recorder = load(RecorderParams, recorder_file(), RECORDER_NODE)
    assert recorder.qos_depth == 1000 and recorder.executor == "events" and recorder.output == ""
    replay = load(ReplayParams, replay_file(), REPLAY_NODE, check=False)
    assert replay.rate == 1.0 and replay.restamp_mode == "all" and replay.bag == ""
    with pytest.raises(ParameterError, match="bag: required"):
        load(ReplayParams, replay_file(), REPLAY_NODE)
    for path in (recorder_file(), replay_file()):
        body = [line for line in path.read_text().splitlines() if line.startswith("    ")]
        assert body and all("#" in line for line in body), f"{path}: a parameter without its source"


def test_replay_restamp_follows_the_clock_options() -> None:
    base = load(ReplayParams, replay_file(), REPLAY_NODE, check=False)
    assert replace(base, publish_clock=True).restamp_mode == "none"
    assert replace(base, follow_clock=True, restamp="all").restamp_mode == "none"
    assert replace(base, restamp="header").restamp_mode == "header"
    with pytest.raises(ParameterError, match="remap"):
        replace(base, bag="b", remap=("/a",)).validate()


def _incomplete_file(tmp_path: Path, node: str, source: Path, drop: str) -> Path:
    doc = yaml.safe_load(source.read_text())
    del doc[node]["ros__parameters"][drop]
    path = tmp_path / f"{node}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.ros
def test_recorder_starts_without_arguments(processes, tmp_path: Path) -> None:
    proc = processes.start("sh", "-c", f"cd {shlex.quote(str(tmp_path))} && exec {shlex.quote(_recorder())}")
    deadline = time.monotonic() + 30.0
    while "recording all topics" not in processes.output(proc) and proc.poll() is None:
        assert time.monotonic() < deadline, processes.output(proc)
        time.sleep(0.1)
    assert proc.poll() is None, processes.output(proc)
    assert processes.stop(proc) == 0, processes.output(proc)
    bags = list(tmp_path.glob("rosbag2_*"))
    assert len(bags) == 1 and (bags[0] / "metadata.yaml").exists()  # the default name, closed cleanly


@pytest.mark.ros
def test_recorder_and_replay_exit_2_naming_a_missing_or_invalid_parameter(processes, tmp_path: Path) -> None:
    cases = [
        (_recorder(), ["--params-file", str(_incomplete_file(tmp_path, "recorder", recorder_file(), "qos_depth"))],
         "missing parameter(s): qos_depth"),
        (_recorder(), ["--params-file", str(recorder_file()), "-p", "qos_depth:=0"], "qos_depth must be >= 1"),
        (_recorder(), ["-p", "flush_period_s:=1"], "flush_period_s: expected double"),
        (_replay(), ["--params-file", str(_incomplete_file(tmp_path, "replay", replay_file(), "rate")),
                     "-p", "bag:=x"], "missing parameter(s): rate"),
        (_replay(), ["-p", "bag:=x", "-p", "restamp:=sometimes"], "restamp must be one of"),
        (_replay(), [], "bag: required"),  # replay has no default bag: nothing to play
    ]  # fmt: skip
    for exe, args, text in cases:
        proc = processes.start(exe, "--ros-args", *args, name=Path(exe).name)
        assert proc.wait(timeout=60) == 2, processes.output(proc)
        out = processes.output(proc)
        assert text in out and "Traceback" not in out and len(out.strip().splitlines()) == 1, out
