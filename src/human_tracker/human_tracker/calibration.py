"""ArUco calibration of the camera in the robot base frame (paper section 3.2).

T_base_cam = T_base_marker T_marker_cam, with

- T_cam_marker from the marker's four corners in the image: ``cv2.aruco`` detection (sub-pixel corner
  refinement), corners averaged over the frames of a static camera, ``cv2.solvePnPGeneric`` with
  ``SOLVEPNP_IPPE_SQUARE`` (the lower-error of its two solutions) refined by ``solvePnPRefineLM``;
- T_base_marker from the corners touched with a calibration tip on the flange: tip = T_base_flange(q)
  (0, 0, tip_offset, 1) with the Panda's forward kinematics (``ssm_supervisor.robot_model.PandaModel``),
  touches of a corner averaged, then the least-squares rigid fit (Kabsch / Umeyama without scale:
  R = V diag(1, 1, det(V U^T)) U^T of the SVD of the cross-covariance) of the marker's corner coordinates
  onto the touched points.

Marker frame (OpenCV's ArUco convention): origin at the centre, x to the right, y up, z out of the
printed face towards the viewer; corners in the order top-left, top-right, bottom-right, bottom-left at
(-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0).

For tests and the synthetic source, ``render_marker_image`` draws the marker (``generateImageMarker``,
warped with ``warpPerspective`` and area-averaged from 3x supersampling) seen from a known pose, and
``touch_configurations`` solves a damped-least-squares inverse kinematics for the joint configurations
that put the tip on each corner (plus the operator's placement error), so the calibration runs through
the same forward kinematics as on the real robot.

One module past 600 lines: the calibration and the synthetic views it is tested on (marker image, touch
configurations) share the marker's frame and corner conventions above, which must not drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import cache
from pathlib import Path

import cv2
import numpy as np
import yaml

from human_tracker.camera import (
    Intrinsics,
    invert_transform,
    matrix_to_quaternion,
    pose_matrix,
    transform_points,
)

DATA_FILE = Path(__file__).parent / "data" / "calibration.yaml"
CALIBRATION_FORMAT = "human_tracker.calibration"
TOUCHES_FORMAT = "human_tracker.touches"
CORNER_NAMES = ("top_left", "top_right", "bottom_right", "bottom_left")
# The Panda's usual "ready" pose: flange pointing down (Franka's documented start configuration)
READY_Q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


class CalibrationError(ValueError):
    """A calibration that cannot be trusted: it is refused (nothing is written)."""


class MarkerNotFoundError(CalibrationError):
    """The marker of the given dictionary and id is not in the image."""


# ----- configuration ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MarkerSpec:
    dictionary: str = "DICT_4X4_50"
    marker_id: int = 0
    size_m: float = 0.20

    def __post_init__(self):
        if not hasattr(cv2.aruco, self.dictionary):
            raise CalibrationError(f"unknown ArUco dictionary {self.dictionary!r}")
        if not (np.isfinite(self.size_m) and self.size_m > 0):
            raise CalibrationError(f"marker size must be > 0 m, got {self.size_m}")

    def cv_dictionary(self):
        return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))

    def object_points(self) -> np.ndarray:
        """Corners (4, 3) in the marker frame, in ArUco order (TL, TR, BR, BL)."""
        h = 0.5 * self.size_m
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True)
class CalibrationChecks:
    max_touch_rms_m: float = 0.005
    max_reprojection_rms_px: float = 2.0
    max_corner_spread_px: float = 3.0
    min_marker_size_px: float = 30.0
    min_alternative_error_px: float = 0.75


@dataclass(frozen=True)
class SyntheticProcedure:
    frames: int = 30
    corner_noise_px: float = 0.5
    touches_per_corner: int = 3
    touch_noise_m: float = 0.001
    image_noise_grey: float = 2.0
    supersampling: int = 3


@dataclass(frozen=True)
class CalibrationConfig:
    marker: MarkerSpec = field(default_factory=MarkerSpec)
    t_base_marker: np.ndarray = field(default_factory=lambda: np.eye(4))  # where the marker lies (synthetic)
    tip_offset_m: float = 0.150
    checks: CalibrationChecks = field(default_factory=CalibrationChecks)
    synthetic: SyntheticProcedure = field(default_factory=SyntheticProcedure)


def marker_pose(position_m, yaw_rad: float) -> np.ndarray:
    """T_base_marker of a marker lying flat (z up) at ``position_m``, x axis at ``yaw_rad`` from base x."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    t = np.eye(4)
    t[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    t[:3, 3] = np.asarray(position_m, dtype=float).reshape(3)
    return t


@cache
def _load_default_config() -> CalibrationConfig:
    return _parse_config(DATA_FILE)


def _parse_config(path) -> CalibrationConfig:
    with open(path, encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    try:
        m = doc["marker"]
        marker = MarkerSpec(str(m["dictionary"]), int(m["id"]), float(m["size_m"]))
        return CalibrationConfig(
            marker=marker,
            t_base_marker=marker_pose(m["position_m"], np.deg2rad(float(m.get("yaw_deg", 0.0)))),
            tip_offset_m=float(doc["tool"]["tip_offset_m"]),
            checks=CalibrationChecks(**doc.get("checks", {})),
            synthetic=SyntheticProcedure(**doc.get("synthetic", {})),
        )
    except (KeyError, TypeError) as e:
        raise CalibrationError(f"invalid calibration config {path}: missing or malformed entry {e}") from e


def load_calibration_config(path: str | None = None) -> CalibrationConfig:
    """``data/calibration.yaml`` (default) or another file with the same keys."""
    return _load_default_config() if path is None else _parse_config(path)


# ----- synthetic marker image -------------------------------------------------------------------------------
def render_marker_image(
    intrinsics: Intrinsics,
    t_cam_marker: np.ndarray,
    marker: MarkerSpec,
    supersampling: int = 3,
    noise_grey: float = 0.0,
    seed: int = 0,
    background_grey: int = 110,
) -> np.ndarray:
    """8-bit grey image of the marker (on white paper, a one-module margin) seen from ``t_cam_marker``.

    Homography of the marker plane z = 0: [u v 1]^T ~ K [r1 r2 t] [X Y 1]^T, with the printed sheet's
    pixel (x, y) at X = (x + 0.5) S / P - S / 2, Y = S / 2 - (y + 0.5) S / P; rendered at ``supersampling``
    times the resolution (K scaled about pixel centres) and area-averaged down.
    """
    t = np.asarray(t_cam_marker, dtype=float)
    if t[2, 3] <= 0 or t[:3, 2] @ t[:3, 3] >= 0:
        raise CalibrationError("render: the marker is behind the camera or faces away from it (its z axis)")
    bits = marker.cv_dictionary().markerSize + 2  # modules across, with the 1-module black border
    module_px = 40
    inner = cv2.aruco.generateImageMarker(
        marker.cv_dictionary(), marker.marker_id, bits * module_px, borderBits=1
    )
    sheet = cv2.copyMakeBorder(
        inner, module_px, module_px, module_px, module_px, cv2.BORDER_CONSTANT, value=255
    )
    sheet = np.clip(sheet.astype(np.float32) * (215.0 / 255.0) + 20.0, 0, 255).astype(np.uint8)  # ink/paper
    p_px = sheet.shape[0]
    side_m = marker.size_m * (bits + 2) / bits
    a = np.array(
        [
            [side_m / p_px, 0.0, side_m / (2 * p_px) - side_m / 2],
            [0.0, -side_m / p_px, side_m / 2 - side_m / (2 * p_px)],
            [0, 0, 1.0],
        ]
    )
    ss = int(supersampling)
    k = intrinsics.matrix.copy()
    k[0, 0] *= ss
    k[1, 1] *= ss
    k[0, 2] = ss * (k[0, 2] + 0.5) - 0.5
    k[1, 2] = ss * (k[1, 2] + 0.5) - 0.5
    h_mat = k @ np.column_stack([t[:3, 0], t[:3, 1], t[:3, 3]]) @ a
    big = cv2.warpPerspective(
        sheet,
        h_mat,
        (intrinsics.width_px * ss, intrinsics.height_px * ss),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=background_grey,
    )
    img = cv2.resize(big, (intrinsics.width_px, intrinsics.height_px), interpolation=cv2.INTER_AREA).astype(
        float
    )
    if noise_grey > 0:
        img += np.random.default_rng(seed).normal(0.0, noise_grey, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


# ----- camera to marker -------------------------------------------------------------------------------------
def refine_corners_on_edges(image, corners, search_px: float = 4.0, samples: int = 40, margin: float = 0.15):
    """Corners (4, 2) re-estimated as intersections of lines fitted to the marker's outer edges.

    Along each side (its middle 70 %), the grey profile across the edge (bilinear samples over
    +-search_px) gives the sub-pixel point where it crosses the mid-level between the black border and the
    white margin (unbiased for a symmetric blur); a total-least-squares line through those points per side,
    and adjacent lines intersect at the corners. cornerSubPix alone is biased by about 0.2 px on these
    corners (measured on rendered markers); this brings it to about 0.02 px. Returns None if a side has
    too few edge points (low contrast, occlusion), so the caller keeps the sub-pixel corners.
    """
    from scipy.ndimage import map_coordinates

    img = np.asarray(image, dtype=float)
    c = np.asarray(corners, dtype=float)
    centre = c.mean(axis=0)
    offs = np.linspace(-search_px, search_px, int(8 * search_px) + 1)
    lines = []
    for i in range(4):
        a, b = c[i], c[(i + 1) % 4]
        length = float(np.linalg.norm(b - a))
        if length < 8.0:
            return None
        d = (b - a) / length
        n = np.array([-d[1], d[0]])
        if np.dot(n, a - centre) < 0:
            n = -n  # outwards: from the black border to the white margin
        base = a + np.linspace(margin, 1.0 - margin, samples)[:, None] * length * d
        pts = base[:, None, :] + offs[None, :, None] * n
        prof = map_coordinates(img, [pts[..., 1].ravel(), pts[..., 0].ravel()], order=1, mode="nearest")
        prof = prof.reshape(pts.shape[:2])
        dark, bright = prof[:, :4].mean(axis=1), prof[:, -4:].mean(axis=1)
        rel = prof - 0.5 * (dark + bright)[:, None]
        edge = []
        for k in range(samples):
            idx = np.nonzero((rel[k, :-1] < 0) & (rel[k, 1:] >= 0))[0]
            if len(idx) != 1 or bright[k] - dark[k] < 20.0:
                continue
            j = idx[0]
            f = -rel[k, j] / (rel[k, j + 1] - rel[k, j])
            edge.append(base[k] + (offs[j] + f * (offs[j + 1] - offs[j])) * n)
        if len(edge) < samples // 2:
            return None
        e = np.array(edge)
        m = e.mean(axis=0)
        lines.append((m, np.linalg.svd(e - m)[2][0]))
    out = []
    for i in range(4):
        (p1, d1), (p2, d2) = lines[(i - 1) % 4], lines[i]
        a_mat = np.column_stack([d1, -d2])
        if abs(np.linalg.det(a_mat)) < 1e-6:
            return None
        out.append(p1 + np.linalg.solve(a_mat, p2 - p1)[0] * d1)
    out = np.array(out)
    return out if np.abs(out - c).max() < search_px else None


def detect_marker_corners(image, marker: MarkerSpec, refine_edges: bool = True) -> np.ndarray:
    """Corners (4, 2) [px] of ``marker`` in an 8-bit image; MarkerNotFoundError if absent.

    ArUco detection with sub-pixel corner refinement, then (``refine_edges``) the edge-line refinement.
    """
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.ndim != 2 or img.size == 0:
        raise CalibrationError(f"calibration image must be a grey or color image, got shape {img.shape}")
    if img.dtype != np.uint8:
        img = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(marker.cv_dictionary(), params)
    corners, ids, _ = detector.detectMarkers(img)
    found = [] if ids is None else [int(i) for i in ids.ravel()]
    if marker.marker_id not in found:
        others = f" (found ids {sorted(found)})" if found else ""
        raise MarkerNotFoundError(
            f"ArUco marker id {marker.marker_id} of {marker.dictionary} not found{others}"
        )
    if found.count(marker.marker_id) > 1:
        raise CalibrationError(
            f"ArUco marker id {marker.marker_id} seen {found.count(marker.marker_id)} times"
        )
    c = np.asarray(corners[found.index(marker.marker_id)], dtype=float).reshape(4, 2)
    if refine_edges:
        refined = refine_corners_on_edges(img, c)
        if refined is not None:
            return refined
    return c


def camera_to_marker(
    corners_px,
    intrinsics: Intrinsics,
    marker: MarkerSpec,
    dist_coeffs=None,
    checks: CalibrationChecks | None = None,
) -> tuple[np.ndarray, float]:
    """T_cam_marker (4, 4) and the reprojection RMS [px] from corners (4, 2) or (frames, 4, 2).

    The frames' corners are averaged (static camera; their spread must stay within the check). Refused when
    the marker is too small in the image or when IPPE's second solution also fits (the planar ambiguity of
    a small or far marker: it flips the pose by tens of degrees).
    """
    checks = checks or CalibrationChecks()
    c = np.asarray(corners_px, dtype=float)
    if c.ndim == 2:
        c = c[None]
    if c.ndim != 3 or c.shape[1:] != (4, 2) or not np.all(np.isfinite(c)):
        raise CalibrationError(f"corners must be finite (frames, 4, 2) pixels, got shape {c.shape}")
    mean = c.mean(axis=0)
    spread = float(np.abs(c - mean).max())
    if spread > checks.max_corner_spread_px:
        raise CalibrationError(
            f"marker corners move by {spread:.1f} px between frames (> {checks.max_corner_spread_px} px):"
            " the camera or the marker moved"
        )
    x, y = mean[:, 0], mean[:, 1]
    size_px = float(np.sqrt(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))))  # sqrt(area)
    if size_px < checks.min_marker_size_px:
        raise CalibrationError(
            f"the marker covers only {size_px:.0f} x {size_px:.0f} px equivalent in the image"
            f" (< {checks.min_marker_size_px:.0f} px): too far or too oblique for a reliable pose; move the"
            " camera closer or use a larger marker"
        )
    obj = marker.object_points()
    dist = np.zeros(5) if dist_coeffs is None else np.asarray(dist_coeffs, dtype=float)
    n, rvecs, tvecs, errs = cv2.solvePnPGeneric(
        obj, mean.reshape(4, 1, 2), intrinsics.matrix, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE
    )
    if n < 1:
        raise CalibrationError("solvePnP (IPPE_SQUARE) found no marker pose")
    errs = np.asarray(errs).ravel()
    best = int(np.argmin(errs))
    if n > 1 and np.sort(errs)[1] < checks.min_alternative_error_px:
        raise CalibrationError(
            f"ambiguous marker pose: the two IPPE solutions reproject within {np.sort(errs)[1]:.2f} px"
            f" (< {checks.min_alternative_error_px} px); view the marker less obliquely or from closer"
        )
    rvec, tvec = cv2.solvePnPRefineLM(
        obj, mean.reshape(4, 1, 2), intrinsics.matrix, dist, rvecs[best], tvecs[best]
    )
    proj, _ = cv2.projectPoints(obj, rvec, tvec, intrinsics.matrix, dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - mean) ** 2, axis=1))))
    if rms > checks.max_reprojection_rms_px:
        raise CalibrationError(f"marker reprojection RMS {rms:.2f} px > {checks.max_reprojection_rms_px} px")
    t = np.eye(4)
    t[:3, :3] = cv2.Rodrigues(rvec)[0]
    t[:3, 3] = np.asarray(tvec).ravel()
    if t[2, 3] <= 0:
        raise CalibrationError("marker pose behind the camera")
    return t, rms


# ----- marker to base ---------------------------------------------------------------------------------------
def tip_positions(model, q, tip_offset_m: float) -> np.ndarray:
    """Tip positions (..., 3) in panda_link0: T_base_flange(q) (0, 0, tip_offset, 1)."""
    qs = np.asarray(q, dtype=float)
    flat = qs.reshape(-1, qs.shape[-1])
    tips = np.array([model.flange_pose(qi) @ np.array([0.0, 0.0, tip_offset_m, 1.0]) for qi in flat])[:, :3]
    return tips.reshape(qs.shape[:-1] + (3,))


def fit_rigid(src, dst) -> tuple[np.ndarray, float]:
    """Least-squares rigid transform T (dst = R src + t) and its RMS residual [m] (Kabsch / Umeyama).

    H = sum (s_i - s_bar)(d_i - d_bar)^T = U S V^T, R = V diag(1, 1, det(V U^T)) U^T, t = d_bar - R s_bar.
    """
    s = np.asarray(src, dtype=float)
    d = np.asarray(dst, dtype=float)
    if s.shape != d.shape or s.ndim != 2 or s.shape[1] != 3 or s.shape[0] < 3:
        raise CalibrationError(f"rigid fit needs two (N >= 3, 3) point sets, got {s.shape} and {d.shape}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(d))):
        raise CalibrationError("rigid fit: non-finite points")
    sm, dm = s.mean(axis=0), d.mean(axis=0)
    u, _, vt = np.linalg.svd((s - sm).T @ (d - dm))
    v = vt.T
    r = v @ np.diag([1.0, 1.0, np.sign(np.linalg.det(v @ u.T))]) @ u.T
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = dm - r @ sm
    rms = float(np.sqrt(np.mean(np.sum((s @ r.T + t[:3, 3] - d) ** 2, axis=1))))
    return t, rms


def marker_to_base(
    tips_m, marker: MarkerSpec, checks: CalibrationChecks | None = None
) -> tuple[np.ndarray, float]:
    """T_base_marker from the touched corners: (4, 3) or (4, touches, 3) in ArUco corner order.

    Refused (CalibrationError) when the touches do not form the marker's square within the RMS check
    (a wrong corner order, a wrong marker size, a missed corner).
    """
    checks = checks or CalibrationChecks()
    tips = np.asarray(tips_m, dtype=float)
    if tips.ndim == 3:
        tips = tips.mean(axis=1)
    if tips.shape != (4, 3):
        raise CalibrationError(f"need the four corners' touches (4, 3) or (4, n, 3), got {np.shape(tips_m)}")
    t, rms = fit_rigid(marker.object_points(), tips)
    if rms > checks.max_touch_rms_m:
        sides = np.linalg.norm(tips - np.roll(tips, -1, axis=0), axis=1)
        raise CalibrationError(
            f"touched corners do not fit a {marker.size_m:.3f} m square (RMS {1000 * rms:.1f} mm > "
            f"{1000 * checks.max_touch_rms_m:.1f} mm; sides {np.round(sides, 3).tolist()} m): check the"
            " corner order (top-left, top-right, bottom-right, bottom-left), the marker size, the tip offset"
        )
    return t, rms


def camera_to_base(t_base_marker, t_cam_marker) -> np.ndarray:
    """T_base_cam = T_base_marker T_cam_marker^-1."""
    return np.asarray(t_base_marker, dtype=float) @ invert_transform(t_cam_marker)


# ----- result files -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CalibrationResult:
    t_base_cam: np.ndarray
    t_cam_marker: np.ndarray | None = None
    t_base_marker: np.ndarray | None = None
    touch_rms_m: float = float("nan")
    reprojection_rms_px: float = float("nan")
    frames: int = 0
    touches: int = 0
    marker: MarkerSpec | None = None
    parent_frame: str = "panda_link0"
    child_frame: str = "camera_color_optical_frame"


def save_calibration(path, result: CalibrationResult) -> None:
    """Write the result as YAML (translation [m] + quaternion xyzw of the camera in the base frame)."""
    t = np.asarray(result.t_base_cam, dtype=float)
    doc = {
        "format": CALIBRATION_FORMAT,
        "version": 1,
        "parent_frame": result.parent_frame,
        "child_frame": result.child_frame,
        "translation_m": [float(x) for x in t[:3, 3]],
        "rotation_xyzw": [float(x) for x in matrix_to_quaternion(t[:3, :3])],
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "quality": {
            "touch_rms_mm": float(1000 * result.touch_rms_m),
            "reprojection_rms_px": float(result.reprojection_rms_px),
            "frames": int(result.frames),
            "touches": int(result.touches),
        },
    }
    if result.marker is not None:
        doc["marker"] = {
            "dictionary": result.marker.dictionary,
            "id": result.marker.marker_id,
            "size_m": result.marker.size_m,
        }
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write("# Camera pose in the robot base frame from ArUco calibration (human_tracker.calibration).\n")
        yaml.safe_dump(doc, f, sort_keys=False)


def load_calibration(path) -> CalibrationResult:
    """Read a calibration YAML written by ``save_calibration``; CalibrationError on any problem."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise CalibrationError(f"cannot read calibration file {path}: {e}") from e
    except yaml.YAMLError as e:
        raise CalibrationError(f"calibration file {path} is not valid YAML: {e}") from e
    if not isinstance(doc, dict) or doc.get("format") != CALIBRATION_FORMAT:
        raise CalibrationError(f"{path} is not a {CALIBRATION_FORMAT} file")
    try:
        tr = np.asarray(doc["translation_m"], dtype=float)
        q = np.asarray(doc["rotation_xyzw"], dtype=float)
    except (KeyError, TypeError, ValueError) as e:
        raise CalibrationError(f"{path}: missing or malformed translation_m / rotation_xyzw ({e})") from e
    if tr.shape != (3,) or q.shape != (4,) or not (np.all(np.isfinite(tr)) and np.all(np.isfinite(q))):
        raise CalibrationError(f"{path}: translation_m must be 3 numbers and rotation_xyzw 4 numbers")
    if abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise CalibrationError(
            f"{path}: rotation_xyzw is not a unit quaternion (norm {np.linalg.norm(q):.4f})"
        )
    quality = doc.get("quality", {}) or {}
    return CalibrationResult(
        t_base_cam=pose_matrix(tr, q),
        touch_rms_m=float(quality.get("touch_rms_mm", float("nan"))) / 1000.0,
        reprojection_rms_px=float(quality.get("reprojection_rms_px", float("nan"))),
        frames=int(quality.get("frames", 0)),
        touches=int(quality.get("touches", 0)),
        parent_frame=str(doc.get("parent_frame", "panda_link0")),
        child_frame=str(doc.get("child_frame", "camera_color_optical_frame")),
    )


def save_touches(path, q_per_corner, tip_offset_m: float) -> None:
    """Touches file: per touch its corner (0..3, ArUco order) and the joint configuration q [rad]."""
    q = np.asarray(q_per_corner, dtype=float)
    touches = [
        {"corner": int(c), "q": [float(x) for x in q[c, k]]}
        for c in range(q.shape[0])
        for k in range(q.shape[1])
    ]
    doc = {
        "format": TOUCHES_FORMAT,
        "version": 1,
        "tip_offset_m": float(tip_offset_m),
        "corner_order": list(CORNER_NAMES),
        "touches": touches,
    }
    with open(path, "w", encoding="utf-8") as f:
        f.write("# Calibration-tip touches of the ArUco marker's corners (human_tracker.calibration).\n")
        yaml.safe_dump(doc, f, sort_keys=False)


def load_touches(path, model=None, tip_offset_m: float | None = None) -> tuple[np.ndarray, int]:
    """Tip positions per corner (4, 3) (averaged) and the number of touches, from a touches file.

    A touch gives either ``q`` (7 joint angles: the tip is computed by forward kinematics with the file's
    or the given tip offset) or ``tip_m`` (a position in panda_link0 measured otherwise).
    """
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise CalibrationError(f"cannot read touches file {path}: {e}") from e
    if (
        not isinstance(doc, dict)
        or doc.get("format") != TOUCHES_FORMAT
        or not isinstance(doc.get("touches"), list)
    ):
        raise CalibrationError(f"{path} is not a {TOUCHES_FORMAT} file with a list of touches")
    offset = float(tip_offset_m if tip_offset_m is not None else doc.get("tip_offset_m", np.nan))
    per_corner: dict[int, list[np.ndarray]] = {0: [], 1: [], 2: [], 3: []}
    for i, touch in enumerate(doc["touches"]):
        try:
            corner = int(touch["corner"])
            if corner not in per_corner:
                raise ValueError(f"corner {corner} not in 0..3")
            if "tip_m" in touch:
                tip = np.asarray(touch["tip_m"], dtype=float).reshape(3)
            else:
                if model is None:
                    from ssm_supervisor.robot_model import PandaModel

                    model = PandaModel()
                if not np.isfinite(offset):
                    raise ValueError("a q touch needs tip_offset_m")
                tip = tip_positions(model, np.asarray(touch["q"], dtype=float).reshape(7), offset)
        except (KeyError, TypeError, ValueError) as e:
            raise CalibrationError(f"{path}: touch {i} is malformed: {e}") from e
        if not np.all(np.isfinite(tip)):
            raise CalibrationError(f"{path}: touch {i} is not finite")
        per_corner[corner].append(tip)
    missing = [CORNER_NAMES[c] for c, v in per_corner.items() if not v]
    if missing:
        raise CalibrationError(f"{path}: no touch of corner(s) {missing}")
    tips = np.array([np.mean(per_corner[c], axis=0) for c in range(4)])
    return tips, sum(len(v) for v in per_corner.values())


# ----- synthetic touches: inverse kinematics ----------------------------------------------------------------
def _tip_down_rotation(yaw_rad: float) -> np.ndarray:
    """Flange orientation with its z axis pointing down, rotated by ``yaw_rad`` about the base z."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # x forward, z down
    return rz @ down


def solve_tip_ik(
    model, target_tip_m, tip_offset_m: float, q0=None, max_iter: int = 300, tol_m: float = 1e-7
) -> np.ndarray:
    """Joint configuration (7,) that puts the tip at ``target_tip_m`` with the flange pointing down.

    Damped least squares on the 6D error [p* - p_tip; 1/2 sum r_i x r*_i]: dq = J^T (J J^T + l^2 I)^-1 e,
    J = [J_v - [tip]x J_w; J_w] (LOCAL_WORLD_ALIGNED flange Jacobian), q clipped to the joint limits.
    """
    target = np.asarray(target_tip_m, dtype=float).reshape(3)
    yaw = float(np.arctan2(target[1], target[0]))
    r_star = _tip_down_rotation(yaw)
    q = READY_Q.copy() if q0 is None else np.asarray(q0, dtype=float).copy()
    if q0 is None:
        q[0] = yaw
    lo, hi = model.limits.q_min, model.limits.q_max
    for _ in range(max_iter):
        pose = model.flange_pose(q)
        r = pose[:3, :3]
        tip_vec = tip_offset_m * r[:, 2]
        e_p = target - (pose[:3, 3] + tip_vec)
        e_r = 0.5 * sum(np.cross(r[:, i], r_star[:, i]) for i in range(3))
        if np.linalg.norm(e_p) < tol_m and np.linalg.norm(e_r) < 1e-6:
            return q
        jac = model.frame_jacobian(q, "panda_link8")
        skew = np.array(
            [[0, -tip_vec[2], tip_vec[1]], [tip_vec[2], 0, -tip_vec[0]], [-tip_vec[1], tip_vec[0], 0]]
        )
        j = np.vstack([jac[:3] - skew @ jac[3:], jac[3:]])
        e = np.concatenate([e_p, e_r])
        dq = j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(6), e)
        q = np.clip(q + dq, lo + 1e-3, hi - 1e-3)
    raise CalibrationError(f"inverse kinematics did not reach the tip target {target.round(3).tolist()}")


def touch_configurations(
    model,
    corners_base_m,
    tip_offset_m: float,
    touch_noise_m: float,
    touches_per_corner: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Joint configurations (4, k, 7) with the tip on each corner plus the operator's placement error."""
    corners = np.asarray(corners_base_m, dtype=float)
    qs = np.empty((4, touches_per_corner, 7))
    q_prev = None
    for c in range(4):
        for k in range(touches_per_corner):
            target = corners[c] + rng.normal(0.0, touch_noise_m, 3)
            q_prev = solve_tip_ik(model, target, tip_offset_m, q_prev)
            qs[c, k] = q_prev
    return qs


def pose_error(t_est, t_true) -> tuple[float, float]:
    """Translation error [m] and rotation angle error [rad] between two (4, 4) poses."""
    a, b = np.asarray(t_est, dtype=float), np.asarray(t_true, dtype=float)
    c = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(np.arccos(np.clip(c, -1.0, 1.0)))


def simulate_calibration(
    t_base_cam_true,
    intrinsics: Intrinsics,
    seed: int,
    config: CalibrationConfig | None = None,
    model=None,
) -> CalibrationResult:
    """The whole procedure on synthetic data: images of the marker from the true camera pose (detected,
    plus corner noise), IK touches with placement noise, then the same estimation as for real data."""
    config = config or load_calibration_config()
    proc = config.synthetic
    if model is None:
        from ssm_supervisor.robot_model import PandaModel

        model = PandaModel()
    rng = np.random.default_rng([int(seed), 1523])
    t_cam_marker_true = invert_transform(t_base_cam_true) @ config.t_base_marker
    corners = []
    for f in range(proc.frames):
        img = render_marker_image(
            intrinsics,
            t_cam_marker_true,
            config.marker,
            proc.supersampling,
            proc.image_noise_grey,
            seed * 1000 + f,
        )
        detected = detect_marker_corners(img, config.marker)
        corners.append(detected + rng.normal(0.0, proc.corner_noise_px, detected.shape))
    t_cam_marker, rms_px = camera_to_marker(
        np.array(corners), intrinsics, config.marker, checks=config.checks
    )
    corners_base = transform_points(config.t_base_marker, config.marker.object_points())
    qs = touch_configurations(
        model, corners_base, config.tip_offset_m, proc.touch_noise_m, proc.touches_per_corner, rng
    )
    tips = tip_positions(model, qs, config.tip_offset_m)
    t_base_marker, touch_rms = marker_to_base(tips, config.marker, config.checks)
    return CalibrationResult(
        t_base_cam=camera_to_base(t_base_marker, t_cam_marker),
        t_cam_marker=t_cam_marker,
        t_base_marker=t_base_marker,
        touch_rms_m=touch_rms,
        reprojection_rms_px=rms_px,
        frames=proc.frames,
        touches=4 * proc.touches_per_corner,
        marker=config.marker,
    )
