"""Fusion of several cameras' skeletons into one skeleton per person, in panda_link0 (pure, no rclpy).

Each camera's tracker gives people with 18 keypoints in panda_link0 (its own calibration applied), a
confidence, a status and the keypoint's depth z in that camera. Per frame:

1. **Association.** Camera c's person i and camera d's person j are the same person when the median
   distance of the keypoints both see is <= ``association.gate_m``; pairs are matched by the smallest
   median distance (``scipy.optimize.linear_sum_assignment``). A person seen by one camera only is a
   person of its own.
2. **Expected error** of observation i: sigma_i^2 = (c z_i^2)^2 + (s_px z_i / f)^2 + s0^2 + g_i^2: the
   depth model's sigma(z), the detector's pixel noise at that depth, a floor s0, and for an occluded
   keypoint the gap g_i to its occluder that its score tells (camera.py: the score falls linearly from
   the visible to the occluded score as g goes from 0 to ``occlusion_full_m``).
3. **Rejection.** An observation farther than v_max dt + k sigma_i + band from the person's last fused
   keypoint (dt since it was fused) is inconsistent with physical speed: rejected (after
   ``MAX_REJECTED_FRAMES`` frames in a row the keypoint starts afresh, so a wrong first fix cannot lock a
   keypoint out). Of the remaining, with three or more an observation farther than k sqrt(sigma_i^2 +
   sigma_m^2) + band from the weighted median of the others is rejected.
4. **Fusion.** x = sum w_i x_i / sum w_i, w_i = 1 / sigma_i^2 (the minimum-variance estimate;
   sigma_fused = (sum w_i)^-1/2), confidence = max of the used confidences. Two observations that still
   disagree (|x_a - x_b| > k sqrt(sigma_a^2 + sigma_b^2) + band) are both kept: x is their midpoint and
   ``disagreement_m`` = |x_a - x_b| / 2 is added to the keypoint's bound, so the bound covers both.
5. **Output**: one ``FusedPerson`` per person with the cameras it used (any keypoint).

A camera whose frames stop simply contributes no view: the others go on (the skeleton's camera list says
which were used). Parameters: ``data/fusion.yaml``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import linear_sum_assignment

from human_tracker import camera as cam
from ssm_supervisor.keypoints import NUM_KEYPOINTS

DATA_FILE = Path(__file__).parent / "data" / "fusion.yaml"
MAX_REJECTED_FRAMES = 3  # a keypoint rejected by the speed test this many frames in a row starts afresh


class FusionError(ValueError):
    """Invalid fusion parameters or views of the wrong shape."""


@dataclass(frozen=True)
class FusionParams:
    """``data/fusion.yaml`` plus the camera model's noise (module docstring)."""

    gate_m: float = 0.60
    floor_m: float = 0.02
    sigmas: float = 3.0
    band_m: float = 0.10
    max_speed_m_s: float = 3.0
    noise_c_per_m: float = 0.01
    noise_px: float = 1.5
    focal_px: float = 915.0
    visible_score: float = 0.9
    occluded_score: float = 0.3
    occlusion_full_m: float = 0.30


def load_fusion_params(model: cam.CameraModel | None = None, path: str | None = None) -> FusionParams:
    """Fusion parameters of ``data/fusion.yaml`` (or ``path``) with the camera model's noise."""
    model = model or cam.load_camera()[0]
    doc = _default_doc() if path is None else _read(path)
    try:
        p = FusionParams(
            gate_m=float(doc["association"]["gate_m"]),
            floor_m=float(doc["expected_error"]["floor_m"]),
            sigmas=float(doc["consistency"]["sigmas"]),
            band_m=float(doc["consistency"]["band_m"]),
            max_speed_m_s=float(doc["consistency"]["max_speed_m_s"]),
            noise_c_per_m=model.depth.noise_c_per_m,
            noise_px=model.detector.noise_px,
            focal_px=0.5 * (model.intrinsics.fx_px + model.intrinsics.fy_px),
            visible_score=model.detector.visible_score,
            occluded_score=model.detector.occluded_score,
            occlusion_full_m=model.detector.occlusion_full_m,
        )
    except (KeyError, TypeError, ValueError) as e:
        raise FusionError(f"invalid fusion file: missing or malformed entry {e}") from e
    if min(p.gate_m, p.floor_m, p.sigmas, p.max_speed_m_s) <= 0 or p.band_m < 0:
        raise FusionError("fusion parameters must be > 0 (band_m >= 0)")
    return p


def _read(path) -> dict:
    with open(path, encoding="utf-8") as f:
        return yaml.safe_load(f)


@cache
def _default_doc() -> dict:
    return _read(DATA_FILE)


@dataclass(frozen=True)
class View:
    """One camera's people in one frame: keypoints (P, 18, 3) [m] in panda_link0 (NaN = missing),
    confidence (P, 18), status (P, 18), depth z in that camera (P, 18) [m], person ids (P,)."""

    camera: int
    keypoints_m: np.ndarray
    confidence: np.ndarray
    status: np.ndarray
    depth_m: np.ndarray
    person_ids: np.ndarray


@dataclass(frozen=True)
class FusedPerson:
    """One person of a fused frame; per keypoint (18,): position, confidence, status, the depth of its
    nearest used camera, the number of cameras used, the half-disagreement added to its bound, and the
    expected SD of the fused estimate."""

    person_id: int
    keypoints_m: np.ndarray
    confidence: np.ndarray
    status: np.ndarray
    depth_m: np.ndarray
    n_cameras: np.ndarray
    disagreement_m: np.ndarray
    sigma_m: np.ndarray
    cameras: tuple[int, ...]


@dataclass
class _Track:
    keypoints_m: np.ndarray  # (18, 3) last fused (NaN: never)
    t_s: np.ndarray  # (18,) when
    rejected: np.ndarray  # (18,) frames rejected in a row


@dataclass
class FusionState:
    """Last fused keypoints per person id (the speed test); notes of the latest frame."""

    tracks: dict[int, _Track] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def expected_sigma_m(depth_m, confidence, params: FusionParams, status=None) -> np.ndarray:
    """sigma_i [m] of observations (module docstring, step 2); inf where the confidence is 0."""
    z = np.asarray(depth_m, dtype=float)
    s = np.asarray(confidence, dtype=float)
    base2 = (
        (params.noise_c_per_m * z * z) ** 2 + (params.noise_px * z / params.focal_px) ** 2 + params.floor_m**2
    )
    # an occluded keypoint's depth is the occluder's: its error is the gap g, which the detector's score
    # tells (camera.py: score falls linearly from visible to occluded score as g goes 0 -> occlusion_full)
    drop = np.clip((params.visible_score - s) / (params.visible_score - params.occluded_score), 0.0, 1.0)
    gap = drop * params.occlusion_full_m
    if status is not None:
        gap = np.where(np.asarray(status) == cam.STATUS["occluded"], gap, 0.0)
    out = np.sqrt(base2 + gap**2)
    return np.where((s > 0) & np.isfinite(out), out, np.inf)


def associate(views: Sequence[View], gate_m: float) -> list[list[tuple[int, int]]]:
    """Groups of (view index, person index) that are one person (module docstring, step 1); the first
    view's people first, in order."""
    groups: list[list[tuple[int, int]]] = []
    for v, view in enumerate(views):
        n = view.keypoints_m.shape[0]
        if not groups:
            groups = [[(v, i)] for i in range(n)]
            continue
        if n == 0:
            continue
        cost = np.full((len(groups), n), np.inf)
        for g, grp in enumerate(groups):
            ref = _group_mean(views, grp)
            d = np.linalg.norm(view.keypoints_m - ref[None], axis=2)  # (n, 18)
            for j in range(n):
                both = d[j][np.isfinite(d[j])]
                cost[g, j] = float(np.median(both)) if both.size else np.inf
        big = np.where(np.isfinite(cost), cost, 1e9)
        rows, cols = linear_sum_assignment(big) if len(groups) and n else ([], [])
        used = set()
        for r, c in zip(rows, cols, strict=True):
            if cost[r, c] <= gate_m:
                groups[r].append((v, int(c)))
                used.add(int(c))
        groups += [[(v, i)] for i in range(n) if i not in used]
    return groups


def _group_mean(views: Sequence[View], grp) -> np.ndarray:
    pts = np.stack([views[v].keypoints_m[i] for v, i in grp])
    ok = np.isfinite(pts).all(axis=2)  # (G, 18)
    n = ok.sum(axis=0)
    total = np.where(ok[..., None], pts, 0.0).sum(axis=0)
    return np.where((n > 0)[:, None], total / np.maximum(n, 1)[:, None], np.nan)


def fuse_frame(
    views: Sequence[View],
    t_s: float,
    params: FusionParams,
    state: FusionState | None = None,
    shared_ids: bool = False,
) -> tuple[list[FusedPerson], FusionState]:
    """The fused people of one frame from the views of the cameras that delivered it (module docstring).

    ``shared_ids``: the cameras' person ids name the same person (the synthetic cameras): groups the
    association split but with one id are merged (their keypoints then fuse or cover both)."""
    state = state or FusionState()
    state.notes = []
    people = []
    groups = associate(views, params.gate_m)
    if shared_ids:
        merged: dict[int, list] = {}
        for grp in groups:
            merged.setdefault(int(views[grp[0][0]].person_ids[grp[0][1]]), []).extend(grp)
        if len(merged) < len(groups):
            state.notes.append("association: a person split between cameras, merged by its id")
        groups = list(merged.values())
    for grp in groups:
        pid = int(views[grp[0][0]].person_ids[grp[0][1]])
        people.append(_fuse_person(views, grp, pid, float(t_s), params, state))
    return people, state


def _fuse_person(views, grp, pid: int, t_s: float, params: FusionParams, state: FusionState) -> FusedPerson:
    x = np.stack([views[v].keypoints_m[i] for v, i in grp])  # (C, 18, 3)
    conf = np.stack([views[v].confidence[i] for v, i in grp]).astype(float)
    status = np.stack([views[v].status[i] for v, i in grp])
    depth = np.stack([views[v].depth_m[i] for v, i in grp]).astype(float)
    cams = np.array([views[v].camera for v, _ in grp])
    valid = (conf > 0) & np.isfinite(x).all(axis=2)
    sigma = np.where(valid, expected_sigma_m(depth, conf, params, status), np.inf)
    k, band = params.sigmas, params.band_m
    tr = state.tracks.get(pid)
    if tr is not None:  # speed test against the person's last fused keypoint
        dt = np.maximum(t_s - tr.t_s, 0.0)  # (18,)
        dist = np.linalg.norm(x - tr.keypoints_m[None], axis=2)
        limit = params.max_speed_m_s * dt[None] + k * sigma + band
        fresh = ~np.isfinite(tr.keypoints_m).all(axis=1) | (tr.rejected >= MAX_REJECTED_FRAMES)
        too_fast = valid & ~fresh[None] & ~(dist <= limit)
        if too_fast.any():
            state.notes.append(
                f"person {pid}: {int(too_fast.sum())} observation(s) faster than "
                f"{params.max_speed_m_s:.1f} m/s from the last fused keypoint: rejected"
            )
        valid = valid & ~too_fast
    if x.shape[0] >= 3:
        valid = _reject_outliers(x, sigma, valid, k, band)
    w = np.where(valid, 1.0 / np.square(np.where(valid, sigma, 1.0)), 0.0)  # (C, 18)
    wsum = w.sum(axis=0)
    used = wsum > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        fused = np.einsum("ck,ckd->kd", w, np.nan_to_num(x)) / wsum[:, None]
    disagree = np.zeros(NUM_KEYPOINTS)
    if x.shape[0] == 2:
        both = valid.all(axis=0)
        gap = np.linalg.norm(np.nan_to_num(x[0] - x[1]), axis=1)
        apart = both & (gap > k * np.sqrt(np.square(np.where(both, sigma, 0.0)).sum(axis=0)) + band)
        fused[apart] = 0.5 * (x[0, apart] + x[1, apart])
        disagree[apart] = 0.5 * gap[apart]
        if apart.any():
            state.notes.append(
                f"person {pid}: {int(apart.sum())} keypoint(s) where the cameras disagree beyond their "
                "bounds: midpoint, bound covering both"
            )
    fused[~used] = np.nan
    conf_out = np.where(used, np.where(valid, conf, 0.0).max(axis=0), 0.0).astype(np.float32)
    best = np.argmin(np.where(valid, sigma, np.inf), axis=0)  # the most precise used observation
    cols = np.arange(NUM_KEYPOINTS)
    st = status[best, cols].copy()
    # a keypoint none of whose observations survived: the first camera's reason (or rejected: inconsistent)
    lost = ~used & (conf > 0).any(axis=0)
    st[lost] = cam.STATUS["inconsistent"]
    st[~used & ~lost] = status[0, ~used & ~lost]
    n_used = valid.sum(axis=0)
    z_best = np.where(used, depth[best, cols], np.nan)
    with np.errstate(divide="ignore"):
        sigma_f = np.where(used, 1.0 / np.sqrt(np.where(used, wsum, 1.0)), np.inf)
    _update_track(state, pid, fused, used, t_s, lost)
    cameras = tuple(sorted({int(c) for c in cams[valid.any(axis=1)]}))
    return FusedPerson(pid, fused, conf_out, st, z_best, n_used, disagree, sigma_f, cameras)


def _reject_outliers(x, sigma, valid, k: float, band: float) -> np.ndarray:
    """Three or more observations: drop those farther than k sqrt(s_i^2 + s_m^2) + band from the
    coordinate-wise median of the valid ones."""
    pts = np.where(valid[..., None], x, np.nan)
    with np.errstate(all="ignore"):
        med = np.nanmedian(pts, axis=0)  # (18, 3)
        s_med = np.nanmin(np.where(valid, sigma, np.nan), axis=0)
        d = np.linalg.norm(x - med[None], axis=2)
    ok = d <= k * np.sqrt(np.square(sigma) + np.square(s_med)[None]) + band
    keep = valid & ok
    return np.where(keep.any(axis=0)[None], keep, valid)


def _update_track(state: FusionState, pid: int, fused, used, t_s: float, lost) -> None:
    tr = state.tracks.get(pid)
    if tr is None:
        tr = _Track(
            np.full((NUM_KEYPOINTS, 3), np.nan), np.zeros(NUM_KEYPOINTS), np.zeros(NUM_KEYPOINTS, int)
        )
        state.tracks[pid] = tr
    tr.keypoints_m[used] = fused[used]
    tr.t_s[used] = t_s
    tr.rejected[used] = 0
    tr.rejected[lost] += 1


@dataclass(frozen=True)
class FusedArrays:
    """``fuse_frame`` over F frames of P people seen by C cameras (the synthetic source's blocks): per
    keypoint (F, P, 18) position (…, 3), confidence, status, depth of the nearest used camera, cameras used,
    half-disagreement and bound (NaN without bound tables); per person (F, P, C) the cameras used."""

    keypoints_m: np.ndarray
    confidence: np.ndarray
    status: np.ndarray
    depth_m: np.ndarray
    n_cameras: np.ndarray
    disagreement_m: np.ndarray
    uncertainty_m: np.ndarray
    camera_used: np.ndarray


def fuse_arrays(per_camera, t_s, params: FusionParams, bounds=None, state: FusionState | None = None):
    """Fuse per-camera blocks ``(keypoints (F, P, 18, 3), confidence, status, depth (F, P, 18))`` frame by
    frame (person p of every camera carries id p: ``shared_ids``); ``bounds`` (``keypoint_bound``) gives
    each keypoint its bound. Returns ``FusedArrays``."""
    n_cam = len(per_camera)
    f_n, p_n = per_camera[0][1].shape[:2]
    kp = np.full((f_n, p_n, NUM_KEYPOINTS, 3), np.nan)
    conf = np.zeros((f_n, p_n, NUM_KEYPOINTS), np.float32)
    status = np.full((f_n, p_n, NUM_KEYPOINTS), cam.STATUS["not_detected"], np.uint8)
    depth = np.full((f_n, p_n, NUM_KEYPOINTS), np.nan)
    n_used = np.zeros((f_n, p_n, NUM_KEYPOINTS), np.int64)
    gap = np.zeros((f_n, p_n, NUM_KEYPOINTS))
    used = np.zeros((f_n, p_n, n_cam), bool)
    state = state or FusionState()
    ids = np.arange(p_n)
    for f in range(f_n):
        views = [View(c, k[f], cf[f], st[f], d[f], ids) for c, (k, cf, st, d) in enumerate(per_camera)]
        people, state = fuse_frame(views, float(t_s[f]), params, state, shared_ids=True)
        for person in people:
            p = person.person_id
            kp[f, p], conf[f, p], status[f, p] = person.keypoints_m, person.confidence, person.status
            depth[f, p], n_used[f, p], gap[f, p] = person.depth_m, person.n_cameras, person.disagreement_m
            used[f, p, list(person.cameras)] = True
    unc = np.full(conf.shape, np.nan) if bounds is None else bounds.bound_m(depth, status, n_used, conf, gap)
    return FusedArrays(kp, conf, status, depth, n_used, gap, unc, used)


__all__ = [
    "FusedArrays",
    "fuse_arrays",
    "FusedPerson",
    "FusionError",
    "FusionParams",
    "FusionState",
    "View",
    "associate",
    "expected_sigma_m",
    "fuse_frame",
    "load_fusion_params",
]
