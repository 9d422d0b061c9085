"""The safety suite's own human body model: COCO-18 keypoints and two hands from stature, pure numpy.

Independent of ``human_tracker.body`` on purpose (the suite checks the supervisor with a model of its own).
Segment proportions after R. Drillis and R. Contini, "Body segment parameters", Report 1166-03, New York
University (1966), as tabulated in D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.,
Wiley 2009, Fig. 4.1 (fractions of stature H; the numbers are in ``data/safety.yaml``, ``body``): shoulder
height 0.818 H, hip 0.530 H, knee 0.285 H, ankle 0.039 H, eyes 0.936 H, upper arm 0.186 H, forearm 0.146 H,
hand 0.108 H, shoulder width 0.259 H, hip width 0.191 H.

Pose (vectorised over n instants): the root on the floor below the mid-hip point at ``root_xy`` (n, 2) with
heading psi (n,) (forward f = (cos psi, sin psi, 0), left l = z x f); the upper body leans forward by beta
about the hip axis: up' = cos(beta) z + sin(beta) f, forward' = cos(beta) f - sin(beta) z. Then

    mid-hip M = root + hip_height z,  hips = M +- (hip_width spacing / 2) l,
    neck N = M + (shoulder_height - hip_height) up',  shoulders S = N +- (shoulder_width / 2) l,
    mid-ears = N + (eye_height - shoulder_height) up' (ears +- head_breadth / 2 along l), eyes and nose
    in front of them,

and each arm either by its angles (shoulder flexion alpha from hanging, elbow flexion eps, in the sagittal
plane of the upper body: upper arm u = sin(alpha) f' - cos(alpha) up', forearm the same with alpha + eps)
or by the directions of its two links in upper-body coordinates (``Pose.arm_dirs``: elbow = shoulder + a u,
wrist = elbow + b v). A reach (safety_scenarios) interpolates those directions from the arm's start pose to
the inverse kinematics of its target (``arm_by_target``: two links a = upper arm, b = forearm, the angle at
the shoulder from the law of cosines cos(theta) = (a^2 + d^2 - b^2) / (2 a d); a target beyond
0.98 (a + b) is reached at that stretch toward it). The hand continues the forearm: tip = wrist + hand
(wrist - elbow) / |wrist - elbow|.

Legs swing straight (thigh angle A sin(phase)); they are for completeness (no supervisor capsule uses them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES
from ssm_supervisor.keypoints import KEYPOINT_INDEX, NUM_KEYPOINTS

SIX_CAPSULE_NAMES: tuple[str, ...] = HUMAN_CAPSULE_NAMES[:6]
"""The paper's six capsules, in the supervisor's order (head, trunk, upper arms, forearms)."""
TRUE_CAPSULE_NAMES: tuple[str, ...] = (*SIX_CAPSULE_NAMES, "left_hand", "right_hand")
"""The true body of the contact check: the supervisor's six capsules, then the two hands."""

ARMS = ("right", "left")  # index 0 = right, 1 = left (side sign: right -1, left +1 along l)
_SIDE = np.array([-1.0, 1.0])
_K = KEYPOINT_INDEX


class BodyError(ValueError):
    """A stature outside the accepted range or malformed proportions."""


@dataclass(frozen=True)
class Body:
    """Lengths [m] of one person, from stature and the proportions of ``data/safety.yaml`` (module doc)."""

    stature_m: float
    shoulder_height_m: float
    shoulder_width_m: float
    hip_height_m: float
    hip_spacing_m: float
    knee_height_m: float
    ankle_height_m: float
    eye_height_m: float
    upper_arm_m: float
    forearm_m: float
    hand_m: float
    head_breadth_m: float
    eye_forward_m: float
    nose_below_eye_m: float

    @classmethod
    def from_stature(cls, stature_m: float, body: dict, limits: dict) -> Body:
        """Every length = its fraction of H (Drillis & Contini via Winter, module docstring) x H."""
        h = float(stature_m)
        lo, hi = float(limits["stature_min_m"]), float(limits["stature_max_m"])
        if not (np.isfinite(h) and lo - 1e-9 <= h <= hi + 1e-9):
            raise BodyError(f"stature must be in [{lo}, {hi}] m, got {stature_m!r}")
        b = body
        return cls(
            stature_m=h,
            shoulder_height_m=b["shoulder_height"] * h,
            shoulder_width_m=b["shoulder_width"] * h,
            hip_height_m=b["hip_height"] * h,
            hip_spacing_m=b["hip_width"] * b["hip_joint_spacing"] * h,
            knee_height_m=b["knee_height"] * h,
            ankle_height_m=b["ankle_height"] * h,
            eye_height_m=b["eye_height"] * h,
            upper_arm_m=b["upper_arm"] * h,
            forearm_m=b["forearm"] * h,
            hand_m=b["hand"] * h,
            head_breadth_m=b["head_breadth"] * h,
            eye_forward_m=b["eye_forward"] * h,
            nose_below_eye_m=b["nose_below_eye"] * h,
        )


@dataclass(frozen=True)
class Pose:
    """Inputs of ``keypoints`` for n instants. Arm arrays are (n, 2) (right, left); ``arm_dirs`` is NaN
    where the arm is posed by its angles instead of by its link directions."""

    root_xy_m: np.ndarray  # (n, 2)
    heading_rad: np.ndarray  # (n,)
    lean_rad: np.ndarray  # (n,)
    shoulder_flexion_rad: np.ndarray  # (n, 2)
    elbow_flexion_rad: np.ndarray  # (n, 2)
    arm_dirs: np.ndarray  # (n, 2, 2, 3) unit upper-arm and forearm directions in (forward', left, up')
    leg_swing_rad: np.ndarray  # (n,) left thigh angle (the right one is its negative)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def _frames(pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World vectors (n, 3): forward f, left l, and the leaning upper body's forward' and up' (module doc)."""
    c, s = np.cos(pose.heading_rad), np.sin(pose.heading_rad)
    z0 = np.zeros_like(c)
    f = np.stack([c, s, z0], axis=-1)
    left = np.stack([-s, c, z0], axis=-1)
    cb, sb = np.cos(pose.lean_rad)[:, None], np.sin(pose.lean_rad)[:, None]
    z = np.array([0.0, 0.0, 1.0])
    return f, left, cb * f - sb * z, cb * z + sb * f


def arm_by_angles(body: Body, shoulder, fwd, up, left, alpha, eps, side) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist (n, 3) from shoulder flexion alpha and elbow flexion eps (module docstring)."""
    abduction = 0.1 * side  # proposed: 6 deg outward, so that hanging arms clear the trunk capsule
    out = np.sin(abduction) * left
    upper = np.cos(abduction) * (np.sin(alpha)[:, None] * fwd - np.cos(alpha)[:, None] * up) + out
    fore = np.cos(abduction) * (np.sin(alpha + eps)[:, None] * fwd - np.cos(alpha + eps)[:, None] * up) + out
    elbow = shoulder + body.upper_arm_m * _unit(upper)
    return elbow, elbow + body.forearm_m * _unit(fore)


def arm_by_target(body: Body, shoulder, target, hint) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist (n, 3) reaching for ``target`` (n, 3): two-link IK, law of cosines (module doc); the
    elbow lies in the plane of shoulder, target and ``hint`` (n, 3, world), on the hint's side."""
    a, b = body.upper_arm_m, body.forearm_m
    d = target - shoulder
    e = _unit(d)
    dist = np.clip(np.linalg.norm(d, axis=-1), abs(a - b) + 1e-6, 0.98 * (a + b))
    cos_t = np.clip((a * a + dist**2 - b * b) / (2.0 * a * dist), -1.0, 1.0)
    normal = hint - np.sum(hint * e, axis=-1, keepdims=True) * e
    normal = _unit(normal)
    elbow = shoulder + a * (cos_t[:, None] * e + np.sqrt(1.0 - cos_t**2)[:, None] * normal)
    return elbow, shoulder + dist[:, None] * e


def _world(v: np.ndarray, fwd, left, up) -> np.ndarray:
    """Upper-body coordinates (n, 3) -> world vectors (n, 3)."""
    return v[:, :1] * fwd + v[:, 1:2] * left + v[:, 2:] * up


def upper_body_axes(pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward', left, up') world vectors (n, 3) of the leaning upper body."""
    _, left, fwd, up = _frames(pose)
    return fwd, left, up


def body_frame_of(pose: Pose, vectors: np.ndarray) -> np.ndarray:
    """World vectors (n, 3) in the leaning upper body's (forward', left, up') coordinates (n, 3)."""
    _, left, fwd, up = _frames(pose)
    return np.stack([np.sum(vectors * a, axis=-1) for a in (fwd, left, up)], axis=-1)


def keypoints(body: Body, pose: Pose, floor_z_m: float) -> tuple[np.ndarray, np.ndarray]:
    """COCO-18 keypoints (n, 18, 3) and hand tips (n, 2, 3) (right, left) in panda_link0 [m]."""
    n = pose.heading_rad.shape[0]
    f, left, fwd, up = _frames(pose)
    root = np.concatenate([pose.root_xy_m, np.full((n, 1), floor_z_m)], axis=1)
    z = np.array([0.0, 0.0, 1.0])
    mid_hip = root + body.hip_height_m * z
    neck = mid_hip + (body.shoulder_height_m - body.hip_height_m) * up
    mid_ears = neck + (body.eye_height_m - body.shoulder_height_m) * up
    kp = np.empty((n, NUM_KEYPOINTS, 3))
    kp[:, _K["neck"]] = neck
    half_head = 0.5 * body.head_breadth_m
    kp[:, _K["right_ear"]], kp[:, _K["left_ear"]] = mid_ears - half_head * left, mid_ears + half_head * left
    eyes = mid_ears + body.eye_forward_m * fwd
    kp[:, _K["right_eye"]], kp[:, _K["left_eye"]] = (
        eyes - 0.5 * half_head * left,
        eyes + 0.5 * half_head * left,
    )
    kp[:, _K["nose"]] = eyes + 0.2 * body.eye_forward_m * fwd - body.nose_below_eye_m * up
    tips = np.empty((n, 2, 3))
    for i, side_name in enumerate(ARMS):
        side = _SIDE[i]
        shoulder = neck + side * 0.5 * body.shoulder_width_m * left
        elbow, wrist = arm_by_angles(
            body, shoulder, fwd, up, left, pose.shoulder_flexion_rad[:, i], pose.elbow_flexion_rad[:, i], side
        )
        dirs = pose.arm_dirs[:, i]  # (n, 2, 3)
        by_dirs = np.isfinite(dirs).all(axis=(1, 2))
        if by_dirs.any():
            u, v = (_world(dirs[:, j], fwd, left, up) for j in (0, 1))
            elbow[by_dirs] = (shoulder + body.upper_arm_m * u)[by_dirs]
            wrist[by_dirs] = (shoulder + body.upper_arm_m * u + body.forearm_m * v)[by_dirs]
        kp[:, _K[f"{side_name}_shoulder"]] = shoulder
        kp[:, _K[f"{side_name}_elbow"]] = elbow
        kp[:, _K[f"{side_name}_wrist"]] = wrist
        tips[:, i] = wrist + body.hand_m * _unit(wrist - elbow)
        hip = mid_hip + side * 0.5 * body.hip_spacing_m * left
        thigh = pose.leg_swing_rad * side * -1.0  # the left thigh swings with +A sin(phase)
        leg = _unit(np.sin(-thigh)[:, None] * f - np.cos(thigh)[:, None] * z)
        knee = hip + (body.hip_height_m - body.knee_height_m) * leg
        kp[:, _K[f"{side_name}_hip"]] = hip
        kp[:, _K[f"{side_name}_knee"]] = knee
        kp[:, _K[f"{side_name}_ankle"]] = knee + (body.knee_height_m - body.ankle_height_m) * leg
    return kp, tips


def true_capsules(kp: np.ndarray, hand_tips: np.ndarray) -> np.ndarray:
    """Segments (n, 8, 2, 3) of ``TRUE_CAPSULE_NAMES`` from complete true keypoints (n, 18, 3).

    End points as ``ssm_supervisor.capsules`` takes them when every keypoint is seen: head = mid-ears ->
    neck, trunk = neck -> mid-hip, upper arm = shoulder -> elbow, forearm = elbow -> wrist; hand = wrist ->
    tip. No sanity-length limit: the true body is never dropped.
    """
    n = kp.shape[0]
    seg = np.empty((n, len(TRUE_CAPSULE_NAMES), 2, 3))
    seg[:, 0, 0] = 0.5 * (kp[:, _K["left_ear"]] + kp[:, _K["right_ear"]])
    seg[:, 0, 1] = kp[:, _K["neck"]]
    seg[:, 1, 0] = kp[:, _K["neck"]]
    seg[:, 1, 1] = 0.5 * (kp[:, _K["left_hip"]] + kp[:, _K["right_hip"]])
    for j, (a, b) in enumerate(
        (
            ("left_shoulder", "left_elbow"),
            ("right_shoulder", "right_elbow"),
            ("left_elbow", "left_wrist"),
            ("right_elbow", "right_wrist"),
        )
    ):
        seg[:, 2 + j, 0], seg[:, 2 + j, 1] = kp[:, _K[a]], kp[:, _K[b]]
    seg[:, 6, 0], seg[:, 6, 1] = kp[:, _K["left_wrist"]], hand_tips[:, 1]
    seg[:, 7, 0], seg[:, 7, 1] = kp[:, _K["right_wrist"]], hand_tips[:, 0]
    return seg


def true_capsule_radii(capsule_params, hand_radius_m: float) -> np.ndarray:
    """Radii (8,) [m]: the supervisor's six (the first six of ``CapsuleParams.radii_m``) and the hand
    radius twice."""
    six = np.asarray(capsule_params.radii_m(), dtype=float)[:6]
    return np.concatenate([six, [hand_radius_m, hand_radius_m]])


BODY_POINTS = tuple(_K[k] for k in ("neck", "right_ear", "left_ear", "right_hip", "left_hip", "nose"))
ARM_POINTS = tuple(
    _K[k] for k in ("right_elbow", "left_elbow", "right_wrist", "left_wrist")
)  # plus the hand tips
