"""The cell's cameras (``data/cameras.yaml``): each one's name, frame, true pose and ArUco calibration view.

Every camera has the model of ``camera.yaml`` (intrinsics, depth noise, detector, back-projection); the rig
file gives, per camera, its pose in panda_link0 (the ground truth of synthetic runs) and, optionally, its
own marker (size, position, yaw) for the ArUco calibration (``calibration.py``; default: the marker of
``calibration.yaml``). ``count`` is how many cameras are used by default: the first ``count`` of the list
(1 = the paper's one camera).

``calibrate(spec, intrinsics, seed)`` runs the simulated ArUco procedure from the camera's true pose with
its own marker (``calibration.simulate_calibration``) and caches the result: synthetic and study runs put
each camera's keypoints in panda_link0 with that estimate, not with the truth.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import yaml

from human_tracker import camera as cam
from human_tracker.calibration import (
    CalibrationConfig,
    CalibrationError,
    CalibrationResult,
    load_calibration,
    load_calibration_config,
    marker_pose,
    pose_error,
    simulate_calibration,
)

DATA_FILE = Path(__file__).parent / "data" / "cameras.yaml"


class RigError(ValueError):
    """An invalid cameras file, camera count or per-camera calibration (the message names the camera)."""


@dataclass(frozen=True)
class CameraSpec:
    """One camera of the rig: its name, optical frame id, true pose T_base_cam (4, 4), calibration view."""

    name: str
    frame_id: str
    t_base_cam: np.ndarray
    calibration: CalibrationConfig


@dataclass(frozen=True)
class Rig:
    """The cameras of ``cameras.yaml`` and how many are used by default."""

    cameras: tuple[CameraSpec, ...]
    count: int

    def select(self, count: int | None = None) -> tuple[CameraSpec, ...]:
        """The first ``count`` cameras (default: the file's count); RigError outside 1..len(cameras)."""
        n = self.count if count is None else int(count)
        if not 1 <= n <= len(self.cameras):
            raise RigError(f"camera count must be 1..{len(self.cameras)}, got {n}")
        return self.cameras[:n]


def _camera_spec(entry: dict, base: CalibrationConfig, index: int) -> CameraSpec:
    name = str(entry.get("name", f"camera{index}"))
    try:
        pose = entry["pose"]
        if "look_at_m" in pose:
            t = cam.look_at(pose["position_m"], pose["look_at_m"])
        else:
            t = cam.pose_matrix(pose["position_m"], pose["rotation_xyzw"])
        config = base
        if "marker" in entry:
            m = entry["marker"]
            marker = dataclasses.replace(base.marker, size_m=float(m.get("size_m", base.marker.size_m)))
            where = base.t_base_marker
            if "position_m" in m:
                where = marker_pose(m["position_m"], np.deg2rad(float(m.get("yaw_deg", 0.0))))
            config = dataclasses.replace(base, marker=marker, t_base_marker=where)
        return CameraSpec(name, str(entry.get("frame_id", f"{name}_color_optical_frame")), t, config)
    except (KeyError, TypeError, ValueError, CalibrationError) as e:
        raise RigError(f"camera {name}: invalid entry in the cameras file: {e}") from e


def _parse_rig(doc, src: str) -> Rig:
    if not isinstance(doc, dict) or not isinstance(doc.get("cameras"), list) or not doc["cameras"]:
        raise RigError(f"{src}: needs a non-empty 'cameras' list")
    base = load_calibration_config()
    specs = tuple(_camera_spec(e, base, i) for i, e in enumerate(doc["cameras"]))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise RigError(f"{src}: camera names must be unique, got {names}")
    rig = Rig(specs, int(doc.get("count", len(specs))))
    rig.select()  # validates count
    return rig


@cache
def _default_rig() -> Rig:
    with open(DATA_FILE, encoding="utf-8") as f:
        return _parse_rig(yaml.safe_load(f), str(DATA_FILE))


def load_rig(path: str | None = None) -> Rig:
    """The rig of ``data/cameras.yaml`` (default) or of another file with the same keys."""
    if path is None:
        return _default_rig()
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise RigError(f"cameras file {path}: {e}") from e
    return _parse_rig(doc, str(path))


_CALIBRATIONS: dict[tuple, CalibrationResult] = {}  # (camera, pose, marker, seed) -> result


def calibrate(spec: CameraSpec, seed: int = 0) -> CalibrationResult:
    """The simulated ArUco calibration of ``spec`` from its true pose with its marker (cached per camera,
    pose, marker and seed); RigError naming the camera when the procedure refuses (marker too small, ...)."""
    marker = spec.calibration.marker
    key = (
        spec.name,
        spec.t_base_cam.tobytes(),
        marker.size_m,
        spec.calibration.t_base_marker.tobytes(),
        seed,
    )
    if key not in _CALIBRATIONS:
        model, _ = cam.load_camera()
        try:
            _CALIBRATIONS[key] = simulate_calibration(
                spec.t_base_cam, model.intrinsics, int(seed), spec.calibration
            )
        except CalibrationError as e:
            raise RigError(f"camera {spec.name}: calibration refused: {e}") from e
    return _CALIBRATIONS[key]


def calibration_errors(spec: CameraSpec, seed: int = 0) -> tuple[float, float]:
    """(position error [m], rotation error [rad]) of ``calibrate(spec, seed)`` against the true pose."""
    return pose_error(calibrate(spec, seed).t_base_cam, spec.t_base_cam)


def resolve_rig_calibration(specs: tuple[CameraSpec, ...], calibration, seed: int = 0) -> list[np.ndarray]:
    """T_base_cam estimate (4, 4) of each camera: ``calibration`` is None or "synthetic" (each camera's
    simulated ArUco calibration), "truth" (the true poses), or a sequence with one entry per camera (a
    (4, 4) array, "truth", "synthetic" or a calibration YAML path). A file that fails to load raises
    RigError naming the camera."""
    if calibration is None or isinstance(calibration, str):
        entries = [calibration] * len(specs)
    else:
        entries = list(calibration)
        if len(entries) != len(specs):
            raise RigError(f"{len(specs)} cameras but {len(entries)} calibrations")
    out = []
    for spec, entry in zip(specs, entries, strict=True):
        if entry in (None, "", "synthetic"):
            out.append(calibrate(spec, seed).t_base_cam.copy())
        elif isinstance(entry, str) and entry == "truth":
            out.append(spec.t_base_cam.copy())
        elif isinstance(entry, np.ndarray):
            t = np.asarray(entry, dtype=float)
            if t.shape != (4, 4) or not np.all(np.isfinite(t)):
                raise RigError(f"camera {spec.name}: calibration must be a finite (4, 4) transform")
            out.append(t)
        else:
            try:
                out.append(load_calibration(entry).t_base_cam)
            except CalibrationError as e:
                raise RigError(f"camera {spec.name}: {e}") from e
    return out


__all__ = [
    "CameraSpec",
    "Rig",
    "RigError",
    "calibrate",
    "calibration_errors",
    "load_rig",
    "resolve_rig_calibration",
]
