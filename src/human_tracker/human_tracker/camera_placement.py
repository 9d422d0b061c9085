"""Coverage search for a camera's stand position (how the poses of ``data/cameras.yaml`` were chosen).

A candidate pose is a stand position (x, y) on a grid at a fixed height, looking at a fixed point. It is
scored on the true joint centres of a few participants walking Tests A and B (``body.Walker``, 30 fps):

- *coverage*: share of the frames in which every upper-body keypoint (nose, neck, shoulders, elbows,
  wrists, hips) of the walker lies inside the image, counted over the frames in which the walker is
  ``near_m`` or closer to the table (where the zones are decided); occlusion is not modelled here (the
  camera pipeline does that), only the field of view;
- *distance*: the median distance from the camera to the walker's neck over those frames (the depth error
  grows as z^2, so nearer is better), which must lie in ``[min_distance_m, max_distance_m]``;
- *calibration*: the ArUco marker of ``calibration.yaml`` must cover ``checks.min_marker_size_px`` or more in
  the image (sqrt of its projected area).

The chosen pose is the nearest (smallest median distance) of the candidates with coverage >= ``min_coverage``
and a marker large enough; ``search`` returns every candidate with its scores, best first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from human_tracker import camera as cam
from human_tracker.body import Walker
from human_tracker.calibration import CalibrationConfig, load_calibration_config
from human_tracker.participants import Participant
from human_tracker.paths import FloorPlan, load_floor_plan
from ssm_supervisor.keypoints import KEYPOINT_INDEX

UPPER_BODY = tuple(
    KEYPOINT_INDEX[k]
    for k in (
        "nose",
        "neck",
        "left_shoulder",
        "right_shoulder",
        "left_elbow",
        "right_elbow",
        "left_wrist",
        "right_wrist",
        "left_hip",
        "right_hip",
    )
)


@dataclass(frozen=True)
class Candidate:
    """One stand position and its scores."""

    position_m: tuple[float, float, float]
    look_at_m: tuple[float, float, float]
    coverage: float  # share of near frames with the whole upper body in the image
    median_distance_m: float  # camera to neck, near frames
    marker_px: float  # sqrt of the marker's image area (0: not in view)

    def feasible(self, min_coverage: float, min_marker_px: float, lo_m: float, hi_m: float) -> bool:
        return (
            self.coverage >= min_coverage
            and self.marker_px >= min_marker_px
            and lo_m <= self.median_distance_m <= hi_m
        )


def marker_size_px(t_base_cam: np.ndarray, intrinsics: cam.Intrinsics, config: CalibrationConfig) -> float:
    """sqrt of the image area [px] of the marker's square (0 when a corner is behind or outside the image)."""
    corners = cam.transform_points(config.t_base_marker, config.marker.object_points())
    uv, z = cam.project(cam.transform_points(cam.invert_transform(t_base_cam), corners), intrinsics)
    if not (np.all(z > 0) and np.all(cam.in_image(uv, intrinsics))):
        return 0.0
    x, y = uv[:, 0], uv[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))  # shoelace
    return float(np.sqrt(area))


def walker_keypoints(
    participants: Sequence[Participant], paths: Sequence[str], duration_s: float, plan: FloorPlan
) -> np.ndarray:
    """True keypoints (N, 18, 3) of every participant on every path, 30 fps over ``duration_s``."""
    t = np.arange(0.0, duration_s, 1.0 / 30.0)
    out = [
        Walker(p, plan.path(name), plan.floor_z_m).state(t).keypoints_m
        for p in participants
        for name in paths
    ]
    return np.concatenate(out, axis=0)


def in_region(keypoints_m: np.ndarray, region_xy_m: Sequence[float]) -> np.ndarray:
    """(N,) True where the walker's neck lies in the floor box (x_min, x_max, y_min, y_max) [m]."""
    x0, x1, y0, y1 = (float(v) for v in region_xy_m)
    neck = keypoints_m[:, KEYPOINT_INDEX["neck"], :2]
    return (neck[:, 0] >= x0) & (neck[:, 0] <= x1) & (neck[:, 1] >= y0) & (neck[:, 1] <= y1)


def score(t_base_cam: np.ndarray, keypoints_m: np.ndarray, intrinsics: cam.Intrinsics) -> tuple[float, float]:
    """(coverage, median camera-to-neck distance [m]) of a pose over keypoints (N, 18, 3)."""
    kp_cam = cam.transform_points(cam.invert_transform(t_base_cam), keypoints_m[:, UPPER_BODY])
    uv, z = cam.project(kp_cam, intrinsics)
    seen = (cam.in_image(uv, intrinsics) & (z > 0)).all(axis=1)
    dist = np.linalg.norm(keypoints_m[:, KEYPOINT_INDEX["neck"]] - t_base_cam[:3, 3], axis=1)
    return float(seen.mean()) if len(seen) else 0.0, float(np.median(dist)) if len(dist) else float("nan")


def search(
    xs_m: Sequence[float],
    ys_m: Sequence[float],
    height_m: float,
    look_at_m: Sequence[float],
    participants: Sequence[Participant],
    *,
    paths: Sequence[str] = ("test_A", "test_B"),
    duration_s: float = 20.0,
    region_xy_m: Sequence[float] = (-1.5, 1.5, -2.1, -0.8),
    intrinsics: cam.Intrinsics | None = None,
    config: CalibrationConfig | None = None,
    plan: FloorPlan | None = None,
) -> list[Candidate]:
    """Every grid stand position (x in xs_m, y in ys_m, z = height_m) scored (module docstring), nearest
    first among those with full coverage, then by coverage."""
    plan = plan or load_floor_plan()
    config = config or load_calibration_config()
    intrinsics = intrinsics or cam.load_camera()[0].intrinsics
    kp = walker_keypoints(participants, paths, duration_s, plan)
    kp = kp[in_region(kp, region_xy_m)]
    out = []
    for x in xs_m:
        for y in ys_m:
            pos = (float(x), float(y), float(height_m))
            t = cam.look_at(pos, look_at_m)
            cov, dist = score(t, kp, intrinsics)
            out.append(
                Candidate(
                    pos, tuple(float(v) for v in look_at_m), cov, dist, marker_size_px(t, intrinsics, config)
                )
            )
    return sorted(out, key=lambda c: (-round(c.coverage, 3), c.median_distance_m))


__all__ = ["Candidate", "UPPER_BODY", "marker_size_px", "in_region", "score", "search", "walker_keypoints"]
