"""RealSense-D435-like camera: pinhole projection, aligned depth with noise and holes, and back-projection.

Paper section 3.2: the skeleton SDK finds 18 keypoints in pixels and converts them to 3D in the camera
frame with the aligned depth; the camera-to-base transform (``calibration.py``) then puts them in
panda_link0. This module models both halves:

*Camera* (ground truth side)
- pinhole: u = fx X / Z + cx, v = fy Y / Z + cy (frame camera_color_optical_frame: x right, y down,
  z forward); pixel (u, v) integer = pixel centre (OpenCV convention);
- depth of pixel (u, v) = Z of the first surface hit by its ray: the people's capsules (``body.py``), the
  table (a box) and the floor (a plane); no hit -> 0 (no return);
- measured depth = Z + sigma(Z) (sqrt(1 - rho) n_pixel + sqrt(rho) n_cell), sigma(Z) = c Z^2 (stereo error
  dZ = Z^2 dd / (f B); c from the datasheet's 2 % RMS at 2 m), n_cell shared by a 16 x 16 px patch; holes:
  isolated pixels and whole 24 x 24 px patches with depth 0; outside [min, max] -> 0; quantised to 1 mm;
- 2D detector: the projected joint centres plus N(0, 1.5 px) noise; score 0.9 when the joint is visible;
  when the first surface on its ray lies a gap g in front of the joint's own surface (occluded), the score
  falls linearly from 0.9 to 0.3 at g = 0.3 m (g is also the depth error the back-projection will make);
  0 when off the image or dropped.

*Tracker* (what the SDK does with an image)
- median of the valid depths in a 5 x 5 window around the keypoint; fewer than 30 % valid -> confidence 0;
- X = (u - cx) Z / fx, Y = (v - cy) Z / fy, optionally moved along the ray by the nominal surface-to-joint
  depth of the keypoint (``body.yaml``).

Determinism: every random number is a hash of (seed, frame, pixel or keypoint, salt) (splitmix64, normals
by Irwin-Hall of 4 uniforms: arithmetic only), so a pixel's measured depth does not depend on which other
pixels are computed. The full image (``render_depth_image``) and the fast path that traces only the 5 x 5
windows (``window_depths_from_scene``) give bit-identical numbers for the same seed (tested).

One module past 600 lines: the camera side and the tracker side share the intrinsics, the hash noise and
the depth model above, and the bit-identical image and window paths are only checked as one model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import yaml

from ssm_supervisor.keypoints import NUM_KEYPOINTS

DATA_FILE = Path(__file__).parent / "data" / "camera.yaml"
NEAR_M = 0.01  # rays start this far in front of the optical centre

# Per-keypoint status codes of the tracker (uint8), with their names.
KEYPOINT_STATUS: tuple[str, ...] = (
    "ok",
    "occluded",  # detected, but behind another surface: depth is the occluder's (reduced confidence)
    "outside_image",
    "not_detected",  # missing keypoint (dropped by the detector, NaN, or absent from a recording)
    "zero_depth",  # too few valid depth pixels around the keypoint
    "inconsistent",  # fusion (fusion.py): every observation rejected (faster than a body part can move)
)
STATUS = {name: np.uint8(i) for i, name in enumerate(KEYPOINT_STATUS)}


class CameraError(ValueError):
    """Invalid camera parameters, pose, image or keypoint arrays."""


# ----- parameters ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of the color stream [px]."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    def __post_init__(self):
        vals = (self.width_px, self.height_px, self.fx_px, self.fy_px, self.cx_px, self.cy_px)
        if not all(np.isfinite(vals)) or min(self.width_px, self.height_px, self.fx_px, self.fy_px) <= 0:
            raise CameraError(f"invalid intrinsics {vals}")

    @property
    def matrix(self) -> np.ndarray:
        """K (3, 3)."""
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    @classmethod
    def from_matrix(cls, k, width_px: int, height_px: int) -> Intrinsics:
        """From a 3x3 K (or the 9 numbers of sensor_msgs/CameraInfo.k)."""
        k = np.asarray(k, dtype=float).reshape(3, 3)
        return cls(
            int(width_px), int(height_px), float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2])
        )


@dataclass(frozen=True)
class DepthModel:
    unit_m: float = 0.001
    min_m: float = 0.28
    max_m: float = 10.0
    rms_fraction_at_2m: float = 0.02
    correlated_fraction: float = 0.5
    correlated_cell_px: int = 16
    hole_fraction: float = 0.02
    hole_cell_fraction: float = 0.01
    hole_cell_px: int = 24

    @property
    def noise_c_per_m(self) -> float:
        """c of sigma_z = c z^2: rms_fraction * 2 m / (2 m)^2."""
        return self.rms_fraction_at_2m / 2.0

    def sigma_m(self, z_m):
        """RMS depth error c z^2 [m]."""
        return self.noise_c_per_m * np.square(z_m)


@dataclass(frozen=True)
class DetectorModel:
    noise_px: float = 1.5
    visible_score: float = 0.9
    occluded_score: float = 0.3
    occlusion_margin_m: float = 0.03
    occlusion_full_m: float = 0.30
    miss_probability: float = 0.01


@dataclass(frozen=True)
class BackprojectionParams:
    window_px: int = 5
    min_valid_fraction: float = 0.3
    surface_compensation: bool = True
    foreground_band_m: float = 0.15
    foreground_band_sigmas: float = 4.0

    def __post_init__(self):
        if self.window_px < 1 or self.window_px % 2 == 0:
            raise CameraError(f"window_px must be odd and >= 1, got {self.window_px}")


@dataclass(frozen=True)
class CameraModel:
    """Everything of ``camera.yaml`` except the pose."""

    intrinsics: Intrinsics
    fps: float = 30.0
    frame_id: str = "camera_color_optical_frame"
    depth: DepthModel = field(default_factory=DepthModel)
    detector: DetectorModel = field(default_factory=DetectorModel)
    backprojection: BackprojectionParams = field(default_factory=BackprojectionParams)


def _parse_camera(doc: dict) -> tuple[CameraModel, np.ndarray]:
    try:
        intr = Intrinsics(
            int(doc["width_px"]),
            int(doc["height_px"]),
            float(doc["fx_px"]),
            float(doc["fy_px"]),
            float(doc["cx_px"]),
            float(doc["cy_px"]),
        )
        model = CameraModel(
            intrinsics=intr,
            fps=float(doc.get("fps", 30.0)),
            frame_id=str(doc.get("frame_id", "camera_color_optical_frame")),
            depth=DepthModel(**doc.get("depth", {})),
            detector=DetectorModel(**doc.get("detector", {})),
            backprojection=BackprojectionParams(**doc.get("backprojection", {})),
        )
        pose = doc["pose"]
        if "look_at_m" in pose:
            t_base_cam = look_at(pose["position_m"], pose["look_at_m"])
        else:
            t_base_cam = pose_matrix(pose["position_m"], pose["rotation_xyzw"])
    except (KeyError, TypeError) as e:
        raise CameraError(f"invalid camera file: missing or malformed entry {e}") from e
    return model, t_base_cam


@cache
def _load_default() -> tuple[CameraModel, np.ndarray]:
    with open(DATA_FILE, encoding="utf-8") as f:
        return _parse_camera(yaml.safe_load(f))


def load_camera(path: str | None = None) -> tuple[CameraModel, np.ndarray]:
    """Camera model and its (true) pose T_base_cam (4, 4) from ``camera.yaml`` or another file."""
    if path is None:
        model, t = _load_default()
        return model, t.copy()
    with open(path, encoding="utf-8") as f:
        return _parse_camera(yaml.safe_load(f))


# ----- rigid transforms --------------------------------------------------------------------------------
def look_at(position_m, target_m, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """T_base_cam (4, 4) of an optical frame at ``position_m`` whose z axis points at ``target_m``.

    z = (target - position) / |.|, x = z x up / |.| (image right), y = z x x (image down).
    """
    p, q, up = (np.asarray(v, dtype=float).reshape(3) for v in (position_m, target_m, up))
    z = q - p
    if np.linalg.norm(z) < 1e-9:
        raise CameraError("look_at: target equals position")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise CameraError("look_at: viewing direction parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, y, z, p
    return t


def quaternion_to_matrix(xyzw) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w) (normalised first)."""
    x, y, z, w = np.asarray(xyzw, dtype=float).reshape(4) / np.linalg.norm(xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(r) -> np.ndarray:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd's method)."""
    r = np.asarray(r, dtype=float)
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s])
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.empty(4)
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def pose_matrix(position_m, rotation_xyzw) -> np.ndarray:
    """(4, 4) homogeneous transform from a translation and a quaternion (x, y, z, w)."""
    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(rotation_xyzw)
    t[:3, 3] = np.asarray(position_m, dtype=float).reshape(3)
    return t


def invert_transform(t) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform: [R^T, -R^T p]."""
    t = np.asarray(t, dtype=float)
    inv = np.eye(4)
    inv[:3, :3] = t[:3, :3].T
    inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return inv


def transform_points(t, points) -> np.ndarray:
    """Apply a (4, 4) transform to points (..., 3) (element-wise products, shape independent)."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(points, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.stack([t[i, 0] * x + t[i, 1] * y + t[i, 2] * z + t[i, 3] for i in range(3)], axis=-1)


# ----- projection -----------------------------------------------------------------------------------
def project(points_cam, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (..., 2) and depths Z (..., ) of points in the camera frame (NaN where Z <= NEAR_M)."""
    p = np.asarray(points_cam, dtype=float)
    z = p[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intrinsics.fx_px * p[..., 0] / z + intrinsics.cx_px
        v = intrinsics.fy_px * p[..., 1] / z + intrinsics.cy_px
    uv = np.stack([u, v], axis=-1)
    uv[z <= NEAR_M] = np.nan
    return uv, z


def in_image(uv, intrinsics: Intrinsics) -> np.ndarray:
    """True where the pixel (rounded to the nearest pixel centre) lies inside the image."""
    uv = np.asarray(uv, dtype=float)
    with np.errstate(invalid="ignore"):
        u, v = np.round(uv[..., 0]), np.round(uv[..., 1])
        return (u >= 0) & (u <= intrinsics.width_px - 1) & (v >= 0) & (v <= intrinsics.height_px - 1)


# ----- deterministic noise -----------------------------------------------------------------------------
_K = [np.uint64(k) for k in (0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB, 0xD6E8FEB86659FD93)]


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser (Steele, Lea, Flood 2014), uint64 -> uint64, wrapping arithmetic."""
    with np.errstate(over="ignore"):
        x = x + _K[0]
        x = (x ^ (x >> np.uint64(30))) * _K[1]
        x = (x ^ (x >> np.uint64(27))) * _K[2]
        return x ^ (x >> np.uint64(31))


def hash64(seed: int, frame, a, b, salt: int) -> np.ndarray:
    """Hash of (seed, frame, a, b, salt) for arrays of integers (broadcast) -> uint64."""
    with np.errstate(over="ignore"):
        h = _splitmix64(np.asarray(seed, dtype=np.uint64) ^ (np.uint64(salt) * _K[3]))
        h = _splitmix64(h ^ np.asarray(frame, dtype=np.int64).astype(np.uint64))
        h = _splitmix64(h ^ np.asarray(a, dtype=np.int64).astype(np.uint64))
        return _splitmix64(h ^ np.asarray(b, dtype=np.int64).astype(np.uint64))


def uniform01(h: np.ndarray) -> np.ndarray:
    """Uniform [0, 1) from the top 53 bits of a hash."""
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def normal_from_hash(h: np.ndarray) -> np.ndarray:
    """Approximately standard normal: Irwin-Hall sum of the hash's four 16-bit uniforms, (S - 2) sqrt(3)."""
    s = np.zeros(h.shape, dtype=np.float64)
    for k in range(4):
        s = s + ((h >> np.uint64(16 * k)) & np.uint64(0xFFFF)).astype(np.float64) * (1.0 / 65536.0)
    return (s - 2.0 + 2.0 / 65536.0) * np.sqrt(3.0)


# ----- scene and ray casting ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scene:
    """What the camera sees over F frames, in panda_link0 [m].

    capsules_m (F, C, 2, 3) and radii (C,) of every person's surface; the table box (x0, x1, y0, y1,
    floor_z, top_z) or None; the floor height; the true camera pose T_base_cam (4, 4); frame_ids (F,) the
    camera frame numbers (noise keys).
    """

    capsules_m: np.ndarray
    capsule_radii_m: np.ndarray
    t_base_cam: np.ndarray
    frame_ids: np.ndarray
    floor_z_m: float | None = None
    table_box_m: tuple[float, float, float, float, float, float] | None = None


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _ray_dirs_base(u, v, intrinsics: Intrinsics, r_base_cam: np.ndarray) -> np.ndarray:
    """Ray directions (..., 3) in the base frame with unit camera-z component (t = depth Z)."""
    xn = (np.asarray(u, dtype=float) - intrinsics.cx_px) / intrinsics.fx_px
    yn = (np.asarray(v, dtype=float) - intrinsics.cy_px) / intrinsics.fy_px
    r = r_base_cam
    return np.stack([r[i, 0] * xn + r[i, 1] * yn + r[i, 2] for i in range(3)], axis=-1)


def _sphere_t(bq, dd, cq):
    """First t > NEAR of dd t^2 + 2 bq t + cq = 0 (ray against a sphere; inf if none)."""
    h = bq * bq - dd * cq
    with np.errstate(invalid="ignore"):
        t = (-bq - np.sqrt(h)) / dd
    return np.where((h >= 0.0) & (t > NEAR_M), t, np.inf)


def _capsule_t(o, d, dd, a, b, r):
    """First hit t of rays o + t d (d: (..., 3), dd = d.d) with capsules [a, b] radius r; inf if none.

    Cylinder: |(oa + t d) x ba|^2 = r^2 |ba|^2 with 0 < (oa + t d) . ba < |ba|^2 (oa = o - a, ba = b - a).
    A ray that misses the infinite cylinder misses the capsule; one hitting it outside [a, b] can only hit
    the cap sphere at that end: a (d.oa) or b (d.(o - b) = d.oa - d.ba) (after I. Quilez's capsule test).
    """
    ba = b - a
    oa = o - a
    baba = _dot(ba, ba)
    bard = _dot(ba, d)
    baoa = _dot(ba, oa)
    rdoa = _dot(d, oa)
    oaoa = _dot(oa, oa)
    r2 = r * r
    qa = baba * dd - bard * bard
    qb = baba * rdoa - baoa * bard
    qc = baba * oaoa - baoa * baoa - r2 * baba
    h = qb * qb - qa * qc
    with np.errstate(invalid="ignore", divide="ignore"):
        t_cyl = (-qb - np.sqrt(h)) / qa
        y = baoa + t_cyl * bard
    parallel = qa <= 1e-12  # ray along the axis (or a zero-length capsule: a sphere)
    body = ~parallel & (h >= 0.0) & (t_cyl > NEAR_M) & (y > 0.0) & (y < baba)
    at_a = np.where(parallel, baoa <= 0.5 * baba, y <= 0.0)
    bq = np.where(at_a, rdoa, rdoa - bard)
    cq = np.where(at_a, oaoa, oaoa - 2.0 * baoa + baba) - r2  # |o - a|^2 or |o - b|^2, minus r^2
    t_cap = _sphere_t(bq, dd, cq)
    t = np.where(body, t_cyl, np.where(parallel | (h >= 0.0), t_cap, np.inf))
    if np.any(parallel):  # along the axis both caps can face the ray: take the nearer one
        t_other = _sphere_t(
            np.where(at_a, rdoa - bard, rdoa), dd, np.where(at_a, oaoa - 2.0 * baoa + baba, oaoa) - r2
        )
        t = np.where(parallel, np.minimum(t, t_other), t)
    return t


def _box_t(o, d, box):
    """First hit t > NEAR of rays with an axis-aligned box (x0, x1, y0, y1, z0, z1); inf if none."""
    lo = np.array([box[0], box[2], box[4]])
    hi = np.array([box[1], box[3], box[5]])
    t_near = np.full(d.shape[:-1], -np.inf)
    t_far = np.full(d.shape[:-1], np.inf)
    for i in range(3):
        di = d[..., i]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo[i] - o[i]) / di
            t2 = (hi[i] - o[i]) / di
        parallel = di == 0.0
        inside = (o[i] >= lo[i]) & (o[i] <= hi[i])
        t1 = np.where(parallel, -np.inf if inside else np.inf, t1)
        t2 = np.where(parallel, np.inf if inside else -np.inf, t2)
        t_near = np.maximum(t_near, np.minimum(t1, t2))
        t_far = np.minimum(t_far, np.maximum(t1, t2))
    hit = (t_near <= t_far) & (t_near > NEAR_M)
    return np.where(hit, t_near, np.inf)


def _floor_t(o, d, floor_z):
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (floor_z - o[2]) / d[..., 2]
    return np.where((d[..., 2] < 0.0) & (t > NEAR_M), t, np.inf)


def true_depth_m(scene: Scene, frames: np.ndarray, u, v, intrinsics: Intrinsics) -> np.ndarray:
    """Depth Z [m] of the first surface along the rays of pixels (u, v) in the given scene frames.

    ``frames`` (F,) indexes scene frames; u, v (F, N) (integers for pixels, floats allowed). 0 = no hit.
    """
    r = scene.t_base_cam[:3, :3]
    o = scene.t_base_cam[:3, 3]
    d = _ray_dirs_base(u, v, intrinsics, r)  # (F, N, 3)
    dd = _dot(d, d)
    t = np.full(d.shape[:-1], np.inf)
    caps = scene.capsules_m[frames]  # (F, C, 2, 3)
    for c in range(caps.shape[1]):
        a = caps[:, c, 0, None, :]
        b = caps[:, c, 1, None, :]
        t = np.minimum(t, _capsule_t(o, d, dd, a, b, scene.capsule_radii_m[c]))
    if scene.table_box_m is not None:
        t = np.minimum(t, _box_t(o, d, scene.table_box_m))
    if scene.floor_z_m is not None:
        t = np.minimum(t, _floor_t(o, d, scene.floor_z_m))
    return np.where(np.isfinite(t), t, 0.0)


# salts of the hash streams
_SALT_PIXEL, _SALT_CELL, _SALT_HOLE, _SALT_HOLE_CELL, _SALT_KP_U, _SALT_KP_V, _SALT_MISS = range(1, 8)


def measured_depth_units(z_m, frame_ids, u, v, seed: int, depth: DepthModel) -> np.ndarray:
    """Measured depth (uint16, units of ``depth.unit_m``) of true depths z_m at integer pixels (u, v).

    z + c z^2 (sqrt(1 - rho) n_pixel + sqrt(rho) n_cell); holes and out-of-range values -> 0.
    """
    z = np.asarray(z_m, dtype=float)
    fr = np.broadcast_to(np.asarray(frame_ids)[..., None] if np.ndim(frame_ids) else frame_ids, z.shape)
    ui = np.asarray(u, dtype=np.int64)
    vi = np.asarray(v, dtype=np.int64)
    rho = depth.correlated_fraction
    cell = depth.correlated_cell_px
    n_pix = normal_from_hash(hash64(seed, fr, ui, vi, _SALT_PIXEL))
    n_cell = normal_from_hash(hash64(seed, fr, ui // cell, vi // cell, _SALT_CELL))
    zm = z + depth.sigma_m(z) * (np.sqrt(1.0 - rho) * n_pix + np.sqrt(rho) * n_cell)
    hole = uniform01(hash64(seed, fr, ui, vi, _SALT_HOLE)) < depth.hole_fraction
    hc = depth.hole_cell_px
    hole |= uniform01(hash64(seed, fr, ui // hc, vi // hc, _SALT_HOLE_CELL)) < depth.hole_cell_fraction
    valid = (z > 0.0) & ~hole & (zm >= depth.min_m) & (zm <= depth.max_m)
    units = np.floor(zm / depth.unit_m + 0.5)
    return np.where(valid, np.clip(units, 0, 65535), 0).astype(np.uint16)


def _window_offsets(window_px: int) -> tuple[np.ndarray, np.ndarray]:
    h = window_px // 2
    dv, du = np.mgrid[-h : h + 1, -h : h + 1]
    return du.ravel(), dv.ravel()


def window_pixels(uv, intrinsics: Intrinsics, window_px: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integer pixels (..., W^2) of the window around each keypoint and a mask of those inside the image.

    Keypoints with NaN coordinates get the window of pixel (0, 0), all masked out.
    """
    uv = np.asarray(uv, dtype=float)
    finite = np.isfinite(uv).all(axis=-1)
    uc = np.where(finite, np.round(np.nan_to_num(uv[..., 0])), -1e6)
    vc = np.where(finite, np.round(np.nan_to_num(uv[..., 1])), -1e6)
    uc = np.clip(uc, -1e6, 1e6).astype(np.int64)
    vc = np.clip(vc, -1e6, 1e6).astype(np.int64)
    du, dv = _window_offsets(window_px)
    uu = uc[..., None] + du
    vv = vc[..., None] + dv
    inside = (
        (uu >= 0) & (uu < intrinsics.width_px) & (vv >= 0) & (vv < intrinsics.height_px) & finite[..., None]
    )
    return np.where(inside, uu, 0), np.where(inside, vv, 0), inside


def window_depths_from_image(image, uv, intrinsics: Intrinsics, window_px: int) -> np.ndarray:
    """Depth values (..., W^2) (uint16; 0 = invalid or outside) around keypoints uv (..., 2) in one image."""
    img = np.asarray(image)
    if img.shape != (intrinsics.height_px, intrinsics.width_px):
        raise CameraError(
            f"depth image is {img.shape}, the camera is {intrinsics.height_px} x {intrinsics.width_px}"
        )
    uu, vv, inside = window_pixels(uv, intrinsics, window_px)
    return np.where(inside, img[vv, uu], 0).astype(np.uint16)


def _capsule_image_bounds(scene: Scene, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Conservative image footprint of every capsule in every frame: projected end points (F, C, 2, 2),
    a radius around the projected segment [px] (F, C), and a flag (F, C) for capsules too close to the
    camera to bound (always traced).

    A point s + delta (|delta| <= r) of a sphere centred at s (depth Z, direction tangents tx = X / Z,
    ty = Y / Z) projects within f r sqrt(1 + tx^2 + ty^2) / (Z - r) of s's projection (the largest singular
    value of [[1, 0, -tx], [0, 1, -ty]]); along a segment tx and ty are monotonic, so the end points'
    largest tx^2 and ty^2 bound every sphere of the capsule. 5 % and 2 px of margin on top.
    """
    t_cam_base = invert_transform(scene.t_base_cam)
    ends = transform_points(t_cam_base, scene.capsules_m)  # (F, C, 2, 3)
    z = ends[..., 2]
    zmin = z.min(axis=-1)
    r = np.asarray(scene.capsule_radii_m)[None, :]
    near = zmin < r + 0.1
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack(
            [
                intrinsics.fx_px * ends[..., 0] / z + intrinsics.cx_px,
                intrinsics.fy_px * ends[..., 1] / z + intrinsics.cy_px,
            ],
            axis=-1,
        )
        tan2 = np.max(np.square(ends[..., 0] / z), axis=-1) + np.max(np.square(ends[..., 1] / z), axis=-1)
        gain = 1.05 * max(intrinsics.fx_px, intrinsics.fy_px) * np.sqrt(1.0 + tan2)
        radius = gain * r / np.maximum(zmin - r, 1e-6) + 2.0
    uv = np.where(near[..., None, None], 0.0, uv)
    return uv, np.where(near, np.inf, radius), near


def _point_segment_distance_2d(p, a, b):
    """Distance from points p (..., 2) to segments [a, b] (..., 2)."""
    ab = b - a
    ap = p - a
    den = ab[..., 0] ** 2 + ab[..., 1] ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(den > 0, (ap[..., 0] * ab[..., 0] + ap[..., 1] * ab[..., 1]) / den, 0.0)
    s = np.clip(s, 0.0, 1.0)
    q = a + s[..., None] * ab
    return np.hypot(p[..., 0] - q[..., 0], p[..., 1] - q[..., 1])


def window_depths_from_scene(
    scene: Scene, uv, intrinsics: Intrinsics, depth: DepthModel, window_px: int, seed: int
) -> np.ndarray:
    """Fast path: the measured depth (uint16) of only the window pixels, traced in the scene.

    uv (F, ..., 2) per scene frame. Each window is traced only against the capsules whose conservative
    image footprint reaches it. Bit-identical to ``window_depths_from_image`` on ``render_depth_image`` of
    the same frame and seed (tested).
    """
    uv = np.asarray(uv, dtype=float)
    n_frames = uv.shape[0]
    uu, vv, inside = window_pixels(uv, intrinsics, window_px)
    shape = uu.shape
    n_win = int(np.prod(shape[1:-1])) if len(shape) > 2 else 1
    uu2 = uu.reshape(n_frames, n_win, -1)
    vv2 = vv.reshape(n_frames, n_win, -1)
    r = scene.t_base_cam[:3, :3]
    o = scene.t_base_cam[:3, 3]
    d = _ray_dirs_base(uu2, vv2, intrinsics, r)  # (F, K, W2, 3)
    dd = _dot(d, d)
    t = np.full(d.shape[:-1], np.inf)
    if scene.table_box_m is not None:
        t = np.minimum(t, _box_t(o, d, scene.table_box_m))
    if scene.floor_z_m is not None:
        t = np.minimum(t, _floor_t(o, d, scene.floor_z_m))
    ends_uv, radius, _ = _capsule_image_bounds(scene, intrinsics)
    centre = np.stack([uu2[..., window_px * window_px // 2], vv2[..., window_px * window_px // 2]], axis=-1)
    reach = radius[:, None, :] + (window_px // 2) * np.sqrt(2.0) + 1.0  # (F, 1, C)
    dist = _point_segment_distance_2d(
        centre[:, :, None, :], ends_uv[:, None, :, 0, :], ends_uv[:, None, :, 1, :]
    )
    candidate = ~(dist > reach)  # (F, K, C); NaN distances (degenerate projections) count as candidates
    caps = scene.capsules_m
    for c in range(caps.shape[1]):
        f_idx, k_idx = np.nonzero(candidate[:, :, c])
        if len(f_idx) == 0:
            continue
        a = caps[f_idx, c, 0][:, None, :]
        b = caps[f_idx, c, 1][:, None, :]
        t_c = _capsule_t(o, d[f_idx, k_idx], dd[f_idx, k_idx], a, b, scene.capsule_radii_m[c])
        t[f_idx, k_idx] = np.minimum(t[f_idx, k_idx], t_c)
    z = np.where(np.isfinite(t), t, 0.0).reshape(n_frames, -1)
    out = measured_depth_units(
        z, scene.frame_ids, uu2.reshape(n_frames, -1), vv2.reshape(n_frames, -1), seed, depth
    )
    return np.where(inside, out.reshape(shape), 0).astype(np.uint16)


def render_depth_image(
    scene: Scene, frame: int, intrinsics: Intrinsics, depth: DepthModel, seed: int
) -> np.ndarray:
    """Full aligned depth image (H, W) uint16 of scene frame ``frame`` (the complete, slower path).

    Floor and table are traced on every pixel, each capsule on the bounding box of its conservative image
    footprint (the same bound as the fast path).
    """
    w, h = intrinsics.width_px, intrinsics.height_px
    vv, uu = np.mgrid[0:h, 0:w]
    r = scene.t_base_cam[:3, :3]
    o = scene.t_base_cam[:3, 3]
    d = _ray_dirs_base(uu, vv, intrinsics, r)  # (H, W, 3)
    dd = _dot(d, d)
    t = np.full((h, w), np.inf)
    if scene.table_box_m is not None:
        t = np.minimum(t, _box_t(o, d, scene.table_box_m))
    if scene.floor_z_m is not None:
        t = np.minimum(t, _floor_t(o, d, scene.floor_z_m))
    ends_uv, radius, near = _capsule_image_bounds(scene, intrinsics)
    for c in range(scene.capsules_m.shape[1]):
        if near[frame, c] or not np.all(np.isfinite(ends_uv[frame, c])):
            u0, u1, v0, v1 = 0, w, 0, h
        else:
            rad = radius[frame, c] + 1.0
            u0 = int(max(np.floor(ends_uv[frame, c, :, 0].min() - rad), 0))
            u1 = int(min(np.ceil(ends_uv[frame, c, :, 0].max() + rad) + 1, w))
            v0 = int(max(np.floor(ends_uv[frame, c, :, 1].min() - rad), 0))
            v1 = int(min(np.ceil(ends_uv[frame, c, :, 1].max() + rad) + 1, h))
        if u0 >= u1 or v0 >= v1:
            continue
        a = scene.capsules_m[frame, c, 0]
        b = scene.capsules_m[frame, c, 1]
        t_c = _capsule_t(o, d[v0:v1, u0:u1], dd[v0:v1, u0:u1], a, b, scene.capsule_radii_m[c])
        t[v0:v1, u0:u1] = np.minimum(t[v0:v1, u0:u1], t_c)
    z = np.where(np.isfinite(t), t, 0.0)
    fid = np.asarray(scene.frame_ids)[frame]
    return measured_depth_units(z, fid, uu, vv, seed, depth)


# ----- 2D detector ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Detections:
    """2D keypoints of F frames x P people: pixels (F, P, 18, 2) (NaN = not detected), scores, status."""

    uv_px: np.ndarray
    score: np.ndarray
    status: np.ndarray


def detect_keypoints(
    scene: Scene,
    keypoints_base_m: np.ndarray,
    surface_to_joint_m: np.ndarray,
    intrinsics: Intrinsics,
    detector: DetectorModel,
    seed: int,
) -> Detections:
    """Simulated 2D skeleton detector on the true keypoints (F, P, 18, 3) of the scene's frames."""
    kp = np.asarray(keypoints_base_m, dtype=float)
    n_frames, n_people = kp.shape[:2]
    kp_cam = transform_points(invert_transform(scene.t_base_cam), kp)
    uv_true, z = project(kp_cam, intrinsics)
    fr = np.asarray(scene.frame_ids)[:, None, None]
    idx = np.arange(n_people)[None, :, None] * NUM_KEYPOINTS + np.arange(NUM_KEYPOINTS)[None, None, :]
    nu = normal_from_hash(hash64(seed, fr, idx, 0, _SALT_KP_U))
    nv = normal_from_hash(hash64(seed, fr, idx, 0, _SALT_KP_V))
    uv = uv_true + detector.noise_px * np.stack([nu, nv], axis=-1)
    # visibility: first surface along the ray of the true projection vs the keypoint's own surface
    uvt = np.nan_to_num(uv_true.reshape(n_frames, -1, 2), nan=0.0)
    t_hit = true_depth_m(scene, np.arange(n_frames), uvt[..., 0], uvt[..., 1], intrinsics)
    t_hit = t_hit.reshape(n_frames, n_people, NUM_KEYPOINTS)
    own = z - np.asarray(surface_to_joint_m)[None, None, :]
    occluded = (t_hit > 0.0) & (t_hit < own - detector.occlusion_margin_m)
    missed = uniform01(hash64(seed, fr, idx, 1, _SALT_MISS)) < detector.miss_probability
    inside = in_image(uv, intrinsics) & np.isfinite(uv).all(axis=-1) & (z > NEAR_M)
    status = np.full(z.shape, STATUS["ok"], dtype=np.uint8)
    status[occluded] = STATUS["occluded"]
    status[missed] = STATUS["not_detected"]
    status[~inside] = STATUS["outside_image"]
    # occluded: the score falls linearly with how far in front the occluder is (which is the depth error of
    # the back-projected keypoint), from the visible score to the occluded score at occlusion_full_m
    gap = np.clip((own - t_hit) / detector.occlusion_full_m, 0.0, 1.0)
    hidden = detector.visible_score - (detector.visible_score - detector.occluded_score) * gap
    score = np.where(status == STATUS["ok"], detector.visible_score, 0.0)
    score = np.where(status == STATUS["occluded"], np.maximum(hidden, detector.occluded_score), score)
    uv = np.where((score > 0.0)[..., None], uv, np.nan)
    return Detections(uv, score.astype(np.float32), status)


# ----- tracker: back-projection -----------------------------------------------------------------------
@dataclass(frozen=True)
class Backprojected:
    """3D keypoints in the camera frame (..., 18, 3) [m], confidence (..., 18), status codes (..., 18)."""

    points_m: np.ndarray
    confidence: np.ndarray
    status: np.ndarray


def window_median(values: np.ndarray, band_units=None) -> tuple[np.ndarray, np.ndarray]:
    """Median of the valid (non-zero) values along the last axis, and the count of valid values.

    With ``band_units`` (broadcast to values.shape[:-1]), only values within that band of the window's
    nearest valid value count for the median (the foreground surface: a keypoint at a silhouette's edge
    must not take the depth of the background behind it). Even counts average the two middle values.
    """
    v = np.asarray(values).astype(np.float64)
    valid = v > 0
    count = valid.sum(axis=-1)
    keep = valid
    if band_units is not None:
        nearest = np.min(np.where(valid, v, np.inf), axis=-1)
        keep = valid & (v <= (nearest + np.asarray(band_units))[..., None])
    n = keep.sum(axis=-1)
    s = np.sort(np.where(keep, v, np.inf), axis=-1)
    lo = np.clip((n - 1) // 2, 0, v.shape[-1] - 1)
    hi = np.clip(n // 2, 0, v.shape[-1] - 1)
    m = 0.5 * (
        np.take_along_axis(s, lo[..., None], -1)[..., 0] + np.take_along_axis(s, hi[..., None], -1)[..., 0]
    )
    return np.where(n > 0, m, 0.0), count


def backproject(
    uv_px,
    score,
    window_values,
    intrinsics: Intrinsics,
    depth_unit_m: float,
    params: BackprojectionParams,
    surface_to_joint_m: np.ndarray | None = None,
    status_in: np.ndarray | None = None,
    noise_c_per_m: float = 0.0,
) -> Backprojected:
    """Keypoints from pixels + depth windows, as the skeleton SDK does (paper section 3.2).

    Z = median of the valid window depths within band_m + k sigma(Z_nearest) of the nearest one
    (sigma = noise_c_per_m Z^2) (+ the surface-to-joint depth / |d| along the ray
    d = ((u - cx) / fx, (v - cy) / fy, 1)), P = Z d. Confidence = detector score where the keypoint was
    detected, lies inside the image and has enough valid depth; 0 otherwise, with the status saying why.
    """
    uv = np.asarray(uv_px, dtype=float)
    sc = np.asarray(score, dtype=float)
    if uv.shape[:-1] != sc.shape or uv.shape[-1] != 2:
        raise CameraError(f"keypoint pixels {uv.shape} and scores {sc.shape} do not match")
    status = (
        np.full(sc.shape, STATUS["ok"], dtype=np.uint8)
        if status_in is None
        else np.array(status_in, np.uint8)
    )
    detected = np.isfinite(uv).all(axis=-1) & np.isfinite(sc) & (sc > 0.0)
    status[~detected & (status <= STATUS["occluded"])] = STATUS["not_detected"]
    inside = in_image(uv, intrinsics)
    status[detected & ~inside] = STATUS["outside_image"]
    wv = np.asarray(window_values)
    nearest_m = np.min(np.where(wv > 0, wv, np.iinfo(np.uint16).max), axis=-1) * depth_unit_m
    band_m = params.foreground_band_m + params.foreground_band_sigmas * noise_c_per_m * nearest_m**2
    med, count = window_median(wv, band_m / depth_unit_m if params.foreground_band_m > 0 else None)
    need = int(np.ceil(params.min_valid_fraction * params.window_px**2))
    enough = count >= max(need, 1)
    status[detected & inside & ~enough] = STATUS["zero_depth"]
    good = detected & inside & enough
    xn = (np.nan_to_num(uv[..., 0]) - intrinsics.cx_px) / intrinsics.fx_px
    yn = (np.nan_to_num(uv[..., 1]) - intrinsics.cy_px) / intrinsics.fy_px
    z = med * depth_unit_m
    if params.surface_compensation and surface_to_joint_m is not None:
        z = z + np.asarray(surface_to_joint_m) / np.sqrt(xn * xn + yn * yn + 1.0)
    pts = np.stack([xn * z, yn * z, z], axis=-1)
    pts = np.where(good[..., None], pts, np.nan)
    conf = np.where(good, np.clip(np.nan_to_num(sc), 0.0, 1.0), 0.0).astype(np.float32)
    return Backprojected(pts, conf, status)
