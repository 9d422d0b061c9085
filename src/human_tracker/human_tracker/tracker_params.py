"""Parameters of the ``tracker`` node and the source they build (pure: no rclpy, testable).

The pattern of every node (``ssm_common.node_params``, as the supervisor's): ``TrackerParams`` holds
every parameter, typed, each with its help text (the node declares them typed and prints them for
``--help``), and no defaults: their values, each with its source, are in the packaged ``data/tracker.yaml``,
used when no params file is given (``default_params``). ``check_params`` names the offending parameter;
``build_source`` turns a ``TrackerParams`` into a ``SkeletonSource``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from human_tracker import camera as cam
from human_tracker.participants import participant
from human_tracker.sources import SOURCE_KINDS, SkeletonSource, SourceError, make_source
from ssm_common.node_params import ParameterError, load, packaged_file, param

NODE_NAME = "tracker"


class TrackerParameterError(ParameterError):
    """A parameter value that cannot work; the message names the parameter."""


@dataclass(frozen=True)
class TrackerParams:
    source: str = param(
        f"skeleton source: one of {', '.join(SOURCE_KINDS)} (none: empty Skeletons, nobody in view)"
    )
    participant: int = param("synthetic: index of the participant in the cohort (0-based)")
    cohort_seed: int = param("synthetic: seed of the participant cohort")
    path: str = param("synthetic: human path of data/paths.yaml (test_A, test_B, test_A_across)")
    seed: int = param("synthetic: seed of the camera noise (and of a simulated calibration)")
    camera_pipeline: bool = param(
        "synthetic: true = through the camera model (2D detection, depth, back-projection)"
    )
    camera_file: str = param("camera model and true pose YAML ('' = the package's data/camera.yaml)")
    cameras: int = param(
        "synthetic camera pipeline: 0 = the one camera of camera_file (the paper's); N >= 1 = the first N"
        " cameras of data/cameras.yaml, each calibrated, fused, with per-keypoint bounds (calibration_file:"
        " '' = each camera's simulated ArUco calibration, 'truth', or one YAML per camera, comma-separated)"
    )
    calibration_file: str = param(
        "camera-to-base calibration YAML (human-tracker-calibrate); synthetic: '' = true pose, 'synthetic' ="
        " simulated ArUco calibration; required for recorded_depth"
    )
    file: str = param("recorded sources: the recording (.csv, .json, .mcap)")
    loop: bool = param("recorded sources: start again at the end (false: stop publishing at the end)")
    rate_hz: float = param("publishing rate [Hz] (the camera's frame rate)")
    publish_markers: bool = param("also publish the skeletons as a MarkerArray on /human/markers")
    stop_publishing_after_s: float = param(
        "fault injection: stop publishing this long after the start (< 0: never)"
    )

    def validate(self) -> None:
        check_params(self)


def tracker_file() -> Path:
    """The packaged ``data/tracker.yaml``: every parameter's default, with its source."""
    return packaged_file("human_tracker", NODE_NAME)


def default_params(**changes) -> TrackerParams:
    """The packaged defaults (``data/tracker.yaml``), with some parameters changed (validated)."""
    defaults = load(TrackerParams, tracker_file(), NODE_NAME)
    return check_params(dataclasses.replace(defaults, **changes)) if changes else defaults


def check_params(p: TrackerParams) -> TrackerParams:
    """Validate; TrackerParameterError naming the parameter."""
    if p.source not in SOURCE_KINDS:
        raise TrackerParameterError(f"source must be one of {SOURCE_KINDS}, got {p.source!r}")
    if p.participant < 0:
        raise TrackerParameterError(f"participant must be >= 0, got {p.participant}")
    if p.cohort_seed < 0 or p.seed < 0:
        raise TrackerParameterError("cohort_seed and seed must be >= 0")
    if not (math.isfinite(p.rate_hz) and 0.0 < p.rate_hz <= 1000.0):
        raise TrackerParameterError(f"rate_hz must be in (0, 1000], got {p.rate_hz}")
    if not math.isfinite(p.stop_publishing_after_s):
        raise TrackerParameterError("stop_publishing_after_s must be finite (< 0 disables it)")
    if p.source in ("recorded_skeleton", "recorded_depth") and not p.file:
        raise TrackerParameterError(f"source {p.source} needs the parameter 'file'")
    if p.cameras < 0:
        raise TrackerParameterError(f"cameras must be >= 0, got {p.cameras}")
    if p.source == "recorded_depth" and p.calibration_file in ("", "synthetic"):
        raise TrackerParameterError("source recorded_depth needs 'calibration_file' (a calibration YAML)")
    return p


def _synthetic_setup(p: TrackerParams) -> dict:
    """The synthetic source's arguments: the participant and path, then the rig of ``p.cameras`` cameras (each
    calibration file, comma-separated, or each camera's ArUco calibration), or with 0 the paper's one camera
    (``camera_file``, its pose) with its calibration."""
    setup = {
        "participants": participant(p.participant, p.cohort_seed),
        "path": p.path,
        "seed": p.seed,
        "camera_pipeline": p.camera_pipeline,
    }
    if p.cameras > 0:
        files = [f.strip() for f in p.calibration_file.split(",")] if "," in p.calibration_file else None
        return {
            **setup,
            "cameras": p.cameras,
            "calibration": files if files is not None else (p.calibration_file or None),
        }
    camera, pose = cam.load_camera(p.camera_file or None)
    return {**setup, "camera": camera, "t_base_cam": pose, "calibration": p.calibration_file or None}


def build_source(p: TrackerParams) -> SkeletonSource:
    """The source the parameters describe; raises ValueError subclasses with a clear message."""
    check_params(p)
    try:
        if p.source == "synthetic":
            return make_source("synthetic", **_synthetic_setup(p))
        if p.source == "none":
            return make_source("none", fps=p.rate_hz)
        if p.source == "recorded_skeleton":
            return make_source(
                "recorded_skeleton", path=p.file, calibration=p.calibration_file or None, loop=p.loop
            )
        return make_source("recorded_depth", path=p.file, calibration=p.calibration_file, loop=p.loop)
    except OSError as e:
        raise SourceError(f"cannot open {e.filename}: {e.strerror}") from e
