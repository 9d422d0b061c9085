"""Skeleton sources behind one interface: synthetic walkers, recorded skeletons, recorded depth streams.

Every source produces ``SkeletonFrame`` objects (people with 18 keypoints in panda_link0, a confidence
and a status per keypoint) at camera frames; the node publishes them and the in-process study reads them.

- ``SyntheticSource``: participants (``participants.py``) walking a path (``paths.py``) with the body
  model (``body.py``); either the true joint centres (confidence 1), or through the camera pipeline
  (``camera.py``): 2D detection -> depth windows -> back-projection -> calibration into the base frame.
  Frames are computed in vectorised chunks (default 2 s), deterministic for a seed.
- ``RecordedSkeletonSource``: a CSV, JSON (``skeleton_files.py``) or MCAP (``mcap_recordings.py``) file of
  timestamped keypoints; positions in the camera frame are put in the base frame with the calibration.
- ``RecordedDepthSource``: an MCAP of aligned depth images, camera info and 2D keypoints, run through the
  same back-projection and calibration as the synthetic camera pipeline.
- ``EmptySource`` ("none"): frames with nobody in view (a cell without a human).

Times: ``frame(k)`` is the k-th frame; ``frame_at(t_s)`` the latest frame at or before t_s [s] since the
source's start (None before the first frame, and after the end of a recording unless ``loop``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from human_tracker import camera as cam
from human_tracker.body import Walker, surface_to_joint_m
from human_tracker.calibration import CalibrationError, load_calibration, simulate_calibration
from human_tracker.cameras import CameraSpec, RigError, load_rig, resolve_rig_calibration
from human_tracker.frames import Person, SkeletonFrame
from human_tracker.fusion import FusedArrays, FusionParams, fuse_arrays, load_fusion_params
from human_tracker.keypoint_bound import KeypointBounds, load_keypoint_bounds
from human_tracker.mcap_recordings import read_depth_mcap, read_skeletons_mcap
from human_tracker.participants import Participant
from human_tracker.paths import FloorPlan, HumanPath, load_floor_plan
from human_tracker.skeleton_files import RecordingError, SkeletonRecording, read_csv, read_json
from ssm_supervisor.keypoints import NUM_KEYPOINTS
from ssm_supervisor.topics import BASE_FRAME, CAMERA_FRAME, SKELETONS

SOURCE_KINDS = ("synthetic", "recorded_skeleton", "recorded_depth", "none")


class SourceError(ValueError):
    """A source that cannot be built from the given parameters."""


class SkeletonSource(ABC):
    """Interface of every skeleton source."""

    name: str = ""
    frame_period_s: float = 1.0 / 30.0
    notes: tuple[str, ...] = ()  # problems found when opening (skipped input, truncation)

    @property
    @abstractmethod
    def frame_count(self) -> int | None:
        """Number of frames (None: endless)."""

    @abstractmethod
    def frame(self, index: int) -> SkeletonFrame:
        """The frame of that index (0-based)."""

    @abstractmethod
    def frame_index_at(self, t_s: float) -> int | None:
        """Index of the latest frame at or before ``t_s`` (None if there is none)."""

    def frame_at(self, t_s: float) -> SkeletonFrame | None:
        """The latest frame at or before ``t_s`` [s] since the start (None if there is none)."""
        if not math.isfinite(t_s):
            raise SourceError(f"frame_at: time must be finite, got {t_s}")
        k = self.frame_index_at(t_s)
        return None if k is None else self.frame(k)

    def frames_between(self, t0_s: float, t1_s: float) -> list[SkeletonFrame]:
        """Frames with t0_s < t <= t1_s (each frame once, in order)."""
        k0 = self.frame_index_at(t0_s)
        k1 = self.frame_index_at(t1_s)
        if k1 is None:
            return []
        start = 0 if k0 is None else k0 + 1
        return [self.frame(k) for k in range(start, k1 + 1)]


# ----- synthetic -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrameArrays:
    """A block of consecutive frames as arrays (F frames x P people)."""

    index: np.ndarray  # (F,)
    t_s: np.ndarray  # (F,)
    keypoints_m: np.ndarray  # (F, P, 18, 3) in panda_link0, NaN where confidence is 0
    confidence: np.ndarray  # (F, P, 18)
    status: np.ndarray  # (F, P, 18) uint8, camera.KEYPOINT_STATUS
    truth_m: np.ndarray  # (F, P, 18, 3) the true joint centres
    # several cameras (``cameras``): per keypoint the bound [m] (keypoint_bound.py; NaN: unknown), the depth
    # of its nearest used camera [m], how many cameras were used; per person (F, P, C) which cameras
    uncertainty_m: np.ndarray | None = None
    depth_m: np.ndarray | None = None
    n_cameras: np.ndarray | None = None
    camera_used: np.ndarray | None = None


@lru_cache(maxsize=16)
def _cached_synthetic_calibration(pose_key: tuple, seed: int) -> np.ndarray:
    t_true = np.array(pose_key).reshape(4, 4)
    model, _ = cam.load_camera()
    return simulate_calibration(t_true, model.intrinsics, seed).t_base_cam


def resolve_calibration(spec, t_base_cam_true: np.ndarray, seed: int = 0) -> np.ndarray:
    """T_base_cam to use: an array, "truth" (the true pose), "synthetic" (a simulated ArUco calibration of
    the true pose, cached), or the path of a calibration YAML."""
    if isinstance(spec, np.ndarray):
        t = np.asarray(spec, dtype=float)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            raise SourceError("calibration must be a finite (4, 4) transform")
        return t
    if spec in (None, "", "truth"):
        return np.asarray(t_base_cam_true, dtype=float).copy()
    if spec == "synthetic":
        return _cached_synthetic_calibration(
            tuple(np.asarray(t_base_cam_true, float).ravel()), int(seed)
        ).copy()
    try:
        return load_calibration(spec).t_base_cam
    except CalibrationError as e:
        raise SourceError(str(e)) from e


def _explicit_calibration(spec) -> np.ndarray:
    """A recorded source's calibration: a (4, 4) array or a calibration YAML path (no ground truth)."""
    if isinstance(spec, str) and spec in ("", "truth", "synthetic"):
        raise SourceError(f"a recorded source needs a calibration file or matrix, not {spec!r}")
    return resolve_calibration(spec, np.eye(4))


def camera_keypoints(
    truth_m: np.ndarray,
    scene: cam.Scene,
    camera: cam.CameraModel,
    t_base_cam_est: np.ndarray,
    surface_to_joint_m: np.ndarray,
    seed: int,
    with_depth: bool = False,
):
    """The camera pipeline on true keypoints (F, P, 18, 3) in panda_link0: the 2D detector, the depth
    window around each keypoint, back-projection, then the calibrated pose T_base_cam (the estimate, not the
    truth). Returns keypoints (F, P, 18, 3) [m], confidence (F, P, 18) and status codes (F, P, 18) (and,
    ``with_depth``, each keypoint's measured depth z in the camera (F, P, 18) [m])."""
    det = cam.detect_keypoints(scene, truth_m, surface_to_joint_m, camera.intrinsics, camera.detector, seed)
    bp_params = camera.backprojection
    win = cam.window_depths_from_scene(
        scene, det.uv_px, camera.intrinsics, camera.depth, bp_params.window_px, seed
    )
    bp = cam.backproject(
        det.uv_px,
        det.score,
        win,
        camera.intrinsics,
        camera.depth.unit_m,
        bp_params,
        surface_to_joint_m,
        det.status,
        camera.depth.noise_c_per_m,
    )
    kp = cam.transform_points(t_base_cam_est, bp.points_m)
    if with_depth:
        return kp, bp.confidence, bp.status, bp.points_m[..., 2]
    return kp, bp.confidence, bp.status


CAMERA_SEED_STRIDE = 1_000_003  # camera c of a rig draws its noise with seed + c x stride (independent)


def rig_keypoints(
    truth_m: np.ndarray,
    scene: cam.Scene,
    camera: cam.CameraModel,
    specs: Sequence[CameraSpec],
    t_ests: Sequence[np.ndarray],
    surface_to_joint_m: np.ndarray,
    seed: int,
    t_s: np.ndarray,
    params: FusionParams,
    bounds: KeypointBounds | None = None,
    stop_s: Sequence[float] | None = None,
) -> FusedArrays:
    """``camera_keypoints`` through every camera of the rig (each its true pose in the scene, its own
    calibration and noise seed), then fused frame by frame (``fusion.fuse_frame``; one fusion state over
    the block) and bounded (``keypoint_bound``). ``stop_s`` (one per camera, < 0: never): camera c delivers
    no frame at or after stop_s[c] (fault injection: a camera whose frames stop)."""
    per = [
        camera_keypoints(
            truth_m,
            replace(scene, t_base_cam=spec.t_base_cam),
            camera,
            t_est,
            surface_to_joint_m,
            seed + CAMERA_SEED_STRIDE * c,
            with_depth=True,
        )
        for c, (spec, t_est) in enumerate(zip(specs, t_ests, strict=True))
    ]
    for c, stop in enumerate(stop_s or ()):
        if stop >= 0:
            gone = np.asarray(t_s) >= stop  # no frame from that camera: no observation at all
            kp, conf, status, depth = per[c]
            conf = np.where(gone[:, None, None], 0.0, conf).astype(conf.dtype)
            per[c] = (np.where(gone[:, None, None, None], np.nan, kp), conf, status, depth)
    return fuse_arrays(per, t_s, params, bounds)


class SyntheticSource(SkeletonSource):
    """Participants walking a path, optionally seen through the camera pipeline."""

    name = "synthetic"

    def __init__(
        self,
        participants: Participant | Sequence[Participant],
        path: str | HumanPath = "test_A",
        *,
        seed: int = 0,
        camera_pipeline: bool = False,
        camera: cam.CameraModel | None = None,
        t_base_cam: np.ndarray | None = None,
        calibration=None,
        floor_plan: FloorPlan | None = None,
        chunk_frames: int = 60,
        cameras: int | Sequence[CameraSpec] | None = None,
        camera_stop_s: Sequence[float] | None = None,
    ):
        people = [participants] if isinstance(participants, Participant) else list(participants)
        if not people:
            raise SourceError("synthetic source needs at least one participant")
        self.floor_plan = floor_plan or load_floor_plan()
        try:
            self.path = path if isinstance(path, HumanPath) else self.floor_plan.path(path)
        except ValueError as e:
            raise SourceError(str(e)) from e
        default_cam, default_pose = cam.load_camera()
        self.camera = camera or default_cam
        self.t_base_cam_true = default_pose if t_base_cam is None else np.asarray(t_base_cam, dtype=float)
        self.camera_pipeline = bool(camera_pipeline)
        self.seed = int(seed)
        self.t_base_cam_est = resolve_calibration(
            calibration if cameras is None else None, self.t_base_cam_true, self.seed
        )
        # several cameras (cameras.yaml): each calibrated from its own ArUco view unless told otherwise
        self.rig: tuple[CameraSpec, ...] = ()
        self.rig_t_est: list[np.ndarray] = []
        if cameras is not None and self.camera_pipeline:  # true keypoints need no camera
            try:
                self.rig = load_rig().select(cameras) if isinstance(cameras, int) else tuple(cameras)
                self.rig_t_est = resolve_rig_calibration(self.rig, calibration, self.seed)
            except RigError as e:
                raise SourceError(str(e)) from e
            self.t_base_cam_true = self.rig[0].t_base_cam
            self.t_base_cam_est = self.rig_t_est[0]
            self._fusion = load_fusion_params(self.camera)
            self._bounds = load_keypoint_bounds()
        self.camera_stop_s = tuple(float(s) for s in (camera_stop_s or ()))
        if len(self.camera_stop_s) > len(self.rig):
            raise SourceError(f"camera_stop_s: {len(self.camera_stop_s)} values for {len(self.rig)} cameras")
        self.frame_period_s = 1.0 / self.camera.fps
        self.walkers = [Walker(p, self.path, self.floor_plan.floor_z_m) for p in people]
        self.participants = tuple(people)
        self.chunk_frames = int(chunk_frames)
        self._surface = surface_to_joint_m()
        t = self.floor_plan.table
        self._table_box = (t.x_min_m, t.x_max_m, t.y_min_m, t.y_max_m, self.floor_plan.floor_z_m, t.top_z_m)
        self._chunks: dict[int, FrameArrays] = {}

    @property
    def frame_count(self) -> int | None:
        return None

    def frame_index_at(self, t_s: float) -> int | None:
        if t_s < 0:
            return None
        return int(math.floor(t_s / self.frame_period_s + 1e-9))

    def truth_and_scene(self, k0: int, k1: int) -> tuple[np.ndarray, cam.Scene]:
        """True keypoints (F, P, 18, 3) and the camera's scene of frames k0 .. k1 - 1."""
        if k0 < 0 or k1 <= k0:
            raise SourceError(f"frames: need 0 <= k0 < k1, got {k0}, {k1}")
        idx = np.arange(k0, k1)
        states = [w.state(idx * self.frame_period_s) for w in self.walkers]
        truth = np.stack([s.keypoints_m for s in states], axis=1)
        scene = cam.Scene(
            np.concatenate([s.capsules_m for s in states], axis=1),
            np.concatenate([s.capsule_radii_m for s in states]),
            self.t_base_cam_true,
            idx,
            self.floor_plan.floor_z_m,
            self._table_box,
        )
        return truth, scene

    def detect(self, truth: np.ndarray, scene: cam.Scene) -> cam.Detections:
        """The simulated 2D detector on these frames."""
        return cam.detect_keypoints(
            scene, truth, self._surface, self.camera.intrinsics, self.camera.detector, self.seed
        )

    def arrays(self, k0: int, k1: int) -> FrameArrays:
        """Frames k0 .. k1 - 1 as arrays (computed in one vectorised pass)."""
        truth, scene = self.truth_and_scene(k0, k1)
        idx = np.asarray(scene.frame_ids)
        t = idx * self.frame_period_s
        if not self.camera_pipeline:
            conf = np.ones(truth.shape[:3], dtype=np.float32)
            status = np.zeros(truth.shape[:3], dtype=np.uint8)
            return FrameArrays(idx, t, truth.copy(), conf, status, truth)
        if self.rig:
            fused = rig_keypoints(
                truth,
                scene,
                self.camera,
                self.rig,
                self.rig_t_est,
                self._surface,
                self.seed,
                t,
                self._fusion,
                self._bounds,
                self.camera_stop_s,
            )
            return FrameArrays(
                idx,
                t,
                fused.keypoints_m,
                fused.confidence,
                fused.status,
                truth,
                fused.uncertainty_m,
                fused.depth_m,
                fused.n_cameras,
                fused.camera_used,
            )
        kp, conf, status = camera_keypoints(
            truth, scene, self.camera, self.t_base_cam_est, self._surface, self.seed
        )
        return FrameArrays(idx, t, kp, conf, status, truth)

    def _chunk(self, c: int) -> FrameArrays:
        arr = self._chunks.get(c)
        if arr is None:
            arr = self.arrays(c * self.chunk_frames, (c + 1) * self.chunk_frames)
            if len(self._chunks) >= 2:
                self._chunks.pop(next(iter(self._chunks)))
            self._chunks[c] = arr
        return arr

    def frame(self, index: int) -> SkeletonFrame:
        if index < 0:
            raise SourceError(f"frame index must be >= 0, got {index}")
        c, i = divmod(int(index), self.chunk_frames)
        a = self._chunk(c)
        names = tuple(spec.name for spec in self.rig)
        people = tuple(
            Person(
                p,
                a.keypoints_m[i, p],
                a.confidence[i, p],
                a.status[i, p],
                None if a.uncertainty_m is None else a.uncertainty_m[i, p],
                ()
                if a.camera_used is None
                else tuple(n for n, u in zip(names, a.camera_used[i, p], strict=True) if u),
            )
            for p in range(a.keypoints_m.shape[1])
        )
        stopped = tuple(
            f"camera {spec.name}: no frames since {stop:.2f} s (the other cameras go on)"
            for spec, stop in zip(self.rig, self.camera_stop_s, strict=False)
            if 0 <= stop <= a.t_s[i]
        )
        return SkeletonFrame(int(index), float(a.t_s[i]), people, BASE_FRAME, stopped)

    def ground_truth(self, index: int) -> np.ndarray:
        """True joint centres (P, 18, 3) of frame ``index``."""
        c, i = divmod(int(index), self.chunk_frames)
        return self._chunk(c).truth_m[i].copy()


class EmptySource(SkeletonSource):
    """Nobody in view: frames without people at the camera rate (a cell without a human)."""

    name = "none"

    def __init__(self, fps: float = 30.0):
        if not (math.isfinite(fps) and fps > 0):
            raise SourceError(f"fps must be > 0, got {fps}")
        self.frame_period_s = 1.0 / fps

    @property
    def frame_count(self) -> int | None:
        return None

    def frame_index_at(self, t_s: float) -> int | None:
        return None if t_s < 0 else int(math.floor(t_s / self.frame_period_s + 1e-9))

    def frame(self, index: int) -> SkeletonFrame:
        return SkeletonFrame(int(index), index * self.frame_period_s, (), BASE_FRAME)


# ----- recorded ------------------------------------------------------------------------------------------
class _RecordedSource(SkeletonSource):
    """Frames held in memory with their (relative) times; optional looping."""

    def __init__(self, frames: Sequence[SkeletonFrame], loop: bool, notes: Sequence[str]):
        if not frames:
            raise SourceError(f"{self.name}: the recording has no frames")
        self._frames = tuple(frames)
        self._t = np.array([f.t_s for f in frames])
        dt = np.diff(self._t)
        self.frame_period_s = float(np.median(dt)) if len(dt) else 1.0 / 30.0
        self.loop = bool(loop)
        self.notes = tuple(notes)
        self._span = float(self._t[-1] + self.frame_period_s)

    @property
    def frame_count(self) -> int | None:
        return len(self._frames)

    @property
    def duration_s(self) -> float:
        """Duration of one pass (last frame time + one frame period)."""
        return self._span

    def frame_index_at(self, t_s: float) -> int | None:
        if t_s < 0:
            return None
        laps = 0
        if self.loop:
            laps = int(t_s // self._span)
            t_s = t_s - laps * self._span
        elif t_s >= self._span:
            return None
        k = int(np.searchsorted(self._t, t_s + 1e-9, side="right")) - 1
        return None if k < 0 else k + laps * len(self._frames)

    def frame(self, index: int) -> SkeletonFrame:
        n = len(self._frames)
        if index < 0 or (index >= n and not self.loop):
            raise SourceError(f"frame index {index} outside the recording (0..{n - 1})")
        lap, k = divmod(int(index), n)
        f = self._frames[k]
        return f if lap == 0 else replace(f, index=int(index), t_s=f.t_s + lap * self._span)


def _to_base(rec: SkeletonRecording, calibration: np.ndarray | None, src: str) -> list[SkeletonFrame]:
    if rec.frame_id == BASE_FRAME:
        return list(rec.frames)
    if rec.frame_id != CAMERA_FRAME:
        raise RecordingError(
            f"{src}: keypoints in frame {rec.frame_id!r}: need {BASE_FRAME} or {CAMERA_FRAME}"
        )
    if calibration is None:
        raise RecordingError(f"{src}: keypoints are in {CAMERA_FRAME}: a calibration file is needed")
    out = []
    for f in rec.frames:
        people = tuple(
            replace(p, keypoints_m=cam.transform_points(calibration, p.keypoints_m)) for p in f.people
        )
        out.append(replace(f, people=people, frame_id=BASE_FRAME))
    return out


class RecordedSkeletonSource(_RecordedSource):
    """Timestamped keypoints from a CSV, JSON or MCAP file (format from the suffix)."""

    name = "recorded_skeleton"

    def __init__(self, path, *, calibration=None, loop: bool = False, topic: str = SKELETONS):
        src = str(path)
        suffix = Path(src).suffix.lower()
        if not Path(src).is_file():
            raise RecordingError(f"recording {src} does not exist")
        if suffix == ".csv":
            rec = read_csv(src)
        elif suffix == ".json":
            rec = read_json(src)
        elif suffix == ".mcap":
            rec = read_skeletons_mcap(src, topic)
        else:
            raise RecordingError(f"{src}: unknown recording format {suffix!r} (.csv, .json or .mcap)")
        calib = None if calibration is None else _explicit_calibration(calibration)
        super().__init__(_to_base(rec, calib, src), loop, rec.notes)
        self.start_stamp_s = rec.start_stamp_s


class RecordedDepthSource(_RecordedSource):
    """Depth images + camera info + 2D keypoints from an MCAP, back-projected and calibrated."""

    name = "recorded_depth"

    def __init__(
        self,
        path,
        *,
        calibration,
        loop: bool = False,
        backprojection: cam.BackprojectionParams | None = None,
        noise_c_per_m: float | None = None,
        topics: tuple[str, str, str] | None = None,
    ):
        src = str(path)
        if not Path(src).is_file():
            raise RecordingError(f"recording {src} does not exist")
        if calibration is None:
            raise SourceError(f"{src}: a depth recording needs a calibration (camera pose in {BASE_FRAME})")
        t_base_cam = _explicit_calibration(calibration)
        default_model, _ = cam.load_camera()
        params = backprojection or default_model.backprojection
        c = default_model.depth.noise_c_per_m if noise_c_per_m is None else float(noise_c_per_m)
        surface = surface_to_joint_m()
        results: list[tuple[int, tuple[Person, ...]]] = []
        cache: dict = {}

        def on_frame(fr, info) -> None:
            if "intr" not in cache:
                cache["intr"] = cam.Intrinsics.from_matrix(info.k, info.width_px, info.height_px)
            intr = cache["intr"]
            win = cam.window_depths_from_image(fr.depth, fr.uv_px, intr, params.window_px)
            distorted = info.d.size > 0 and np.any(np.abs(info.d) > 0)
            uv_ray = _undistort(fr.uv_px, info) if distorted else fr.uv_px
            bp = cam.backproject(uv_ray, fr.score, win, intr, fr.depth_unit_m, params, surface, None, c)
            kp = cam.transform_points(t_base_cam, bp.points_m)
            people = tuple(
                Person(pid, kp[j], bp.confidence[j], bp.status[j]) for j, pid in enumerate(fr.person_ids)
            )
            results.append((fr.stamp_ns, people))

        _, info, notes = read_depth_mcap(src, *(() if topics is None else (topics,)), on_frame=on_frame)
        results.sort(key=lambda r: r[0])
        t0 = results[0][0]
        frames = [
            SkeletonFrame(i, (ns - t0) * 1e-9, people, BASE_FRAME) for i, (ns, people) in enumerate(results)
        ]
        intr = cache["intr"]
        super().__init__(frames, loop, notes)
        self.intrinsics = intr
        self.start_stamp_s = t0 * 1e-9


def _undistort(uv: np.ndarray, info) -> np.ndarray:
    """Ideal (undistorted) pixels of distorted keypoint pixels (OpenCV's plumb-bob model)."""
    import cv2

    flat = np.asarray(uv, dtype=np.float64).reshape(-1, 1, 2)
    ok = np.isfinite(flat).all(axis=-1).ravel()
    out = np.full(flat.shape, np.nan)
    if ok.any():
        out[ok] = cv2.undistortPoints(flat[ok], info.k, info.d, P=info.k)
    return out.reshape(np.shape(uv))


def make_source(kind: str, **kwargs) -> SkeletonSource:
    """Build a source by name ("synthetic", "recorded_skeleton", "recorded_depth", "none") with its keywords."""
    if kind == "synthetic":
        return SyntheticSource(**kwargs)
    if kind == "recorded_skeleton":
        return RecordedSkeletonSource(**kwargs)
    if kind == "recorded_depth":
        return RecordedDepthSource(**kwargs)
    if kind == "none":
        return EmptySource(**kwargs)
    raise SourceError(f"unknown source {kind!r}; one of {SOURCE_KINDS}")


__all__ = [
    "SOURCE_KINDS",
    "EmptySource",
    "FrameArrays",
    "NUM_KEYPOINTS",
    "RecordedDepthSource",
    "RecordedSkeletonSource",
    "SkeletonSource",
    "SourceError",
    "SyntheticSource",
    "make_source",
    "resolve_calibration",
]
