"""Capsules (sphere-swept lines, paper section 2.1 and Fig. 1) of the human body parts.

A capsule is a segment [a, b] plus a radius r: the set of points closer than r to the segment. The paper
encloses each robot part in a capsule of radius r_v and six human body parts in capsules built from the
tracked skeleton keypoints (COCO-18 order of ``ssm_supervisor.keypoints``); this project adds the hands:

=================  =====================================  ============  =============================
capsule            end points                             radius [m]    max length [m]
=================  =====================================  ============  =============================
head               mid-ears -> neck                       0.16          0.118 H_max + noise
trunk              neck -> mid-hip                        0.15          0.288 H_max + noise
left/right         shoulder -> elbow                      0.05          0.186 H_max + noise
upper arm
left/right         elbow -> wrist                         0.06          0.146 H_max + noise
forearm
left/right hand    wrist -> wrist + 0.108 H u             0.05          (derived, not checked)
=================  =====================================  ============  =============================

Radii of the six: reference docs/parameters.md (authors' lab code, radius mapping of its 2024 revision);
they are parameters (``capsules.*`` of the supervisor's parameter file), not constants of this module.

Hands (a choice of this project for safety; ``capsules.hands: false`` gives the paper's six): the paper's
capsules end at the wrists, so a hand reaching over the table is in no capsule. Each hand is a capsule on
the forearm's line beyond the wrist, u = (wrist - elbow) / |wrist - elbow|, of length 0.108 H (hand length
over stature, Drillis and Contini 1966, as tabulated in Winter, Biomechanics and Motor Control of Human
Movement, 4th ed., 2009, Fig. 4.1), H the person's stature estimated from their arm segments
(``stature_estimate_m``), radius ``capsules.hand_radius_m``.

Segment length limits (sanity checks against tracking errors) come from the same table for the tallest
adult body, ``capsules.stature_max_m`` (2.00 m, about the 99th percentile of adult men; 1.45 m, the 1st
percentile of adult women, is ``stature_min_m``), plus ``capsules.length_noise_m`` for the keypoint error of
both end points: SEGMENT_RATIO x H_max + noise. The head segment runs from the ears (about eye height,
0.936 H) to the mid-shoulder neck point (0.818 H): 0.118 H; the trunk from the neck to the hip joints
(0.530 H): 0.288 H.

Derived points, with their fall-backs (a fall-back point stays within the head/trunk radius of the point
it replaces on an adult body):
- mid-ears: mean of both ears; else mean of both eyes; else the nose; else one ear; else one eye;
- neck: keypoint 1 ("neck"); else the mean of both shoulders (the neck of COCO-18 is the mid-shoulder point);
- mid-hip: mean of both hips (no single-hip fall-back: the trunk's lower end would move 0.1 m sideways).

A keypoint is missing when its confidence is below ``min_confidence`` or when its confidence or position is
not finite. A capsule is dropped, with the reason, when one of its end points is missing or when it is longer
than its sanity limit (a tracking error); a hand is dropped with its forearm. A skeleton is *unknown*
(unsafe: the supervisor treats it as a fault) when the trunk is dropped (if ``require_trunk``) or fewer than
``min_valid_capsules`` of the six body capsules remain. With per-person tracking (``person_tracking``) a
dropped part is held from where it was last seen instead, so no part silently leaves the check.

Per-keypoint bounds (``Skeleton.position_uncertainty_m``, issue 24): when the tracker gives each keypoint a
bound u_k on its position error, each capsule's radius grows by max(u_a, u_b) of its end points a, b (an
end point's bound is the largest bound of the keypoints it is the mean of; a hand takes its forearm's);
a NaN or negative bound makes its keypoint missing. Without bounds (older trackers and bags) nothing grows,
and the global xi = C + Z_d + Z_r of the zones covers the sensing error, as in the paper.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ssm_supervisor.keypoints import KEYPOINT_INDEX, KEYPOINT_NAMES, NUM_KEYPOINTS

HUMAN_CAPSULE_NAMES: tuple[str, ...] = (
    "head",
    "trunk",
    "left_upper_arm",
    "right_upper_arm",
    "left_forearm",
    "right_forearm",
    "left_hand",
    "right_hand",
)
"""Order of the human capsules of one person: the paper's six, then the hands (``capsules.hands``)."""
BODY_CAPSULES = 6  # the paper's six capsules come first
HAND_OF_FOREARM = {4: 6, 5: 7}  # forearm capsule index -> hand capsule index
ARM_SPEED_CAPSULES = frozenset(HUMAN_CAPSULE_NAMES[2:])  # approach at the arm speed (zones.v_h_arm_m_s)

# Segment length / stature, Drillis and Contini (1966) via Winter (2009), Fig. 4.1 (module docstring):
# head (ears to mid-shoulders), trunk (mid-shoulders to hip joints), upper arm, forearm, hand.
SEGMENT_RATIO: dict[str, float] = {
    "head": 0.936 - 0.818,
    "trunk": 0.818 - 0.530,
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
}
SHOULDER_HALF_WIDTH_RATIO = 0.259 / 2.0  # shoulder width 0.259 H (same table): neck to shoulder joint

_K = KEYPOINT_INDEX
# Point groups whose mean gives each end point, in order of preference (module docstring).
_HEAD_GROUPS: tuple[tuple[int, ...], ...] = (
    (_K["left_ear"], _K["right_ear"]),
    (_K["left_eye"], _K["right_eye"]),
    (_K["nose"],),
    (_K["left_ear"],),
    (_K["right_ear"],),
    (_K["left_eye"],),
    (_K["right_eye"],),
)
_NECK_GROUPS: tuple[tuple[int, ...], ...] = ((_K["neck"],), (_K["left_shoulder"], _K["right_shoulder"]))
_HIP_GROUPS: tuple[tuple[int, ...], ...] = ((_K["left_hip"], _K["right_hip"]),)
# Limb capsules: (start keypoint, end keypoint), same order as HUMAN_CAPSULE_NAMES[2:].
_LIMBS: tuple[tuple[int, int], ...] = (
    (_K["left_shoulder"], _K["left_elbow"]),
    (_K["right_shoulder"], _K["right_elbow"]),
    (_K["left_elbow"], _K["left_wrist"]),
    (_K["right_elbow"], _K["right_wrist"]),
)
# The 12 end points (capsule c: rows 2c, 2c + 1), each a list of groups.
_ENDPOINT_GROUPS = [_HEAD_GROUPS, _NECK_GROUPS, _NECK_GROUPS, _HIP_GROUPS] + [
    ((k,),) for limb in _LIMBS for k in limb
]


def _group_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """All groups as matrices: mean weights (g, 18), member counts (g,), and per end point (12, gmax) the
    group indices in order of preference, padded with an empty, never-valid group (index g)."""
    groups = sorted({grp for eg in _ENDPOINT_GROUPS for grp in eg})
    weights = np.zeros((len(groups) + 1, NUM_KEYPOINTS))
    for i, grp in enumerate(groups):
        weights[i, list(grp)] = 1.0 / len(grp)
    members = (weights > 0).astype(float)
    sizes = members.sum(axis=1)
    sizes[-1] = np.inf  # the padding group is never complete
    gmax = max(len(eg) for eg in _ENDPOINT_GROUPS)
    table = np.full((len(_ENDPOINT_GROUPS), gmax), len(groups))
    for e, eg in enumerate(_ENDPOINT_GROUPS):
        table[e, : len(eg)] = [groups.index(grp) for grp in eg]
    return weights, members, sizes, table


_GROUP_WEIGHTS, _GROUP_MEMBERS, _GROUP_SIZES, _ENDPOINT_TABLE = _group_tables()


class SkeletonError(ValueError):
    """Malformed skeleton input: wrong array shapes, unknown or duplicated keypoint names."""


@dataclass(frozen=True)
class CapsuleParams:
    """Human capsule radii [m], segment sanity limits [m] and validity rules (parameters ``capsules.*``).

    The robot's capsules and their radii r_v are the robot description's (``robot_description``).
    """

    head_radius_m: float
    trunk_radius_m: float
    upper_arm_radius_m: float
    forearm_radius_m: float
    hand_radius_m: float
    hands: bool  # add the two hand capsules (module docstring); False: the paper's six
    stature_min_m: float  # 1st percentile adult stature: the smallest body the limits are made for
    stature_max_m: float  # 99th percentile adult stature: the sanity limits are made for it
    length_noise_m: float  # keypoint error allowance on a segment length (both end points)
    min_confidence: float
    min_valid_capsules: int
    require_trunk: bool

    @property
    def count(self) -> int:
        """Capsules per person: 8 with hands, else 6."""
        return len(HUMAN_CAPSULE_NAMES) if self.hands else BODY_CAPSULES

    def radii_m(self) -> np.ndarray:
        """Radius per capsule, order of HUMAN_CAPSULE_NAMES, shape (8,) (hands last)."""
        up, fo, ha = self.upper_arm_radius_m, self.forearm_radius_m, self.hand_radius_m
        return np.array([self.head_radius_m, self.trunk_radius_m, up, up, fo, fo, ha, ha], dtype=float)

    def max_lengths_m(self) -> np.ndarray:
        """Sanity length limit of the six body capsules, SEGMENT_RATIO x H_max + noise, shape (6,)."""
        r = SEGMENT_RATIO
        ratios = np.array([r["head"], r["trunk"], r["upper_arm"], r["upper_arm"], r["forearm"], r["forearm"]])
        return ratios * self.stature_max_m + self.length_noise_m

    def reach_m(self) -> np.ndarray:
        """Farthest a point of each capsule can be from the neck point, for the tallest body (8,) [m].

        Head: its segment; trunk: its segment; arm parts: half the shoulder width plus the segments out to
        that part's far end (a part the tracker has not seen lies within this sphere around the neck).
        """
        r, H = SEGMENT_RATIO, self.stature_max_m
        upper = SHOULDER_HALF_WIDTH_RATIO + r["upper_arm"]
        fore = upper + r["forearm"]
        hand = fore + r["hand"]
        ratios = np.array([r["head"], r["trunk"], upper, upper, fore, fore, hand, hand])
        return ratios * H + self.length_noise_m

    def neck_offset_m(self) -> np.ndarray:
        """Farthest the neck point can be from the upper end of each capsule (8,) [m]: 0 for the trunk (whose
        upper end it is), the head's length for the head (its lower end is the neck: 0 there, see
        ``NECK_ANCHORS``), half the shoulder width from a shoulder, plus the upper arm from an elbow, plus the
        forearm from a wrist."""
        r, H = SEGMENT_RATIO, self.stature_max_m
        sh = SHOULDER_HALF_WIDTH_RATIO
        ratios = np.array(
            [r["head"], 0.0, sh, sh, sh + r["upper_arm"], sh + r["upper_arm"]]
            + [sh + r["upper_arm"] + r["forearm"]] * 2
        )
        return ratios * H + np.where(ratios > 0.0, self.length_noise_m, 0.0)

    def elbow_reach_m(self) -> np.ndarray:
        """Farthest a point of each capsule can be from its arm's elbow (8,) [m]; NaN for head, trunk and the
        upper arms (which the elbow ends)."""
        r, H = SEGMENT_RATIO, self.stature_max_m
        fore, hand = r["forearm"], r["forearm"] + r["hand"]
        ratios = np.array([np.nan, np.nan, np.nan, np.nan, fore, fore, hand, hand])
        return ratios * H + self.length_noise_m


@dataclass(frozen=True)
class DroppedCapsule:
    """A human capsule left out of the check, and why."""

    person_id: int
    capsule: str
    reason: str


@dataclass(frozen=True)
class HumanCapsules:
    """The valid human capsules of all people of one frame.

    ``segments_m`` (m, 2, 3) end points [m], ``radii_m`` (m,), ``names`` (m,) capsule names,
    ``person_ids`` (m,) int. Valid capsules of unknown skeletons are included (they are still checked).
    ``unknown`` holds (person_id, reason) of every skeleton with too few valid capsules (unsafe).
    ``seen_s`` (m,): stamp of the frame each capsule was seen in (None: all in the current frame); held
    capsules of the tracker (``person_tracking``) carry older stamps, and the check grows them by their age.
    """

    segments_m: np.ndarray
    radii_m: np.ndarray
    names: tuple[str, ...]
    person_ids: np.ndarray
    dropped: tuple[DroppedCapsule, ...]
    unknown: tuple[tuple[int, str], ...]
    people: int  # skeletons with enough valid capsules
    seen_s: np.ndarray | None = None

    @property
    def count(self) -> int:
        """Number of valid capsules m."""
        return int(self.radii_m.shape[0])


def empty_human_capsules() -> HumanCapsules:
    """No people in view."""
    return HumanCapsules(np.zeros((0, 2, 3)), np.zeros(0), (), np.zeros(0, dtype=np.int64), (), (), 0)


def stature_estimate_m(segments_m: np.ndarray, valid: np.ndarray, params: CapsuleParams) -> np.ndarray:
    """Stature H [m] of each person (n,) from the arm segments (n, >= 6, 2, 3) valid in ``valid`` (n, >= 6).

    H = max over the valid upper arms and forearms of length / SEGMENT_RATIO (the longest estimate: the
    hand is then never short), clipped to [stature_min_m, stature_max_m]; H_max without a valid arm.
    """
    length = np.linalg.norm(segments_m[:, 2:6, 1] - segments_m[:, 2:6, 0], axis=2)
    r = SEGMENT_RATIO
    ratio = np.array([r["upper_arm"], r["upper_arm"], r["forearm"], r["forearm"]])
    est = np.where(valid[:, 2:6], np.nan_to_num(length / ratio, nan=0.0), 0.0).max(axis=1)
    est = np.where(valid[:, 2:6].any(axis=1), est, params.stature_max_m)
    return np.clip(est, params.stature_min_m, params.stature_max_m)


def _with_hands(ends: np.ndarray, valid: np.ndarray, params: CapsuleParams) -> tuple[np.ndarray, np.ndarray]:
    """Segments (n, 8, 2, 3) and validity (n, 8): the six plus a hand beyond each valid forearm."""
    n = ends.shape[0]
    out = np.full((n, len(HUMAN_CAPSULE_NAMES), 2, 3), np.nan)
    out[:, :BODY_CAPSULES] = ends
    ok = np.zeros((n, len(HUMAN_CAPSULE_NAMES)), dtype=bool)
    ok[:, :BODY_CAPSULES] = valid
    hand_m = SEGMENT_RATIO["hand"] * stature_estimate_m(ends, valid, params)  # (n,)
    for fore, hand in HAND_OF_FOREARM.items():
        elbow, wrist = ends[:, fore, 0], ends[:, fore, 1]
        d = wrist - elbow
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        good = valid[:, fore] & (norm[:, 0] > 0.0)
        unit = np.divide(d, norm, out=np.zeros_like(d), where=norm > 0.0)
        out[:, hand, 0] = wrist
        out[:, hand, 1] = wrist + unit * hand_m[:, None]
        ok[:, hand] = good
    return out, ok


def reorder_keypoints(
    names: Sequence[str], keypoints_m: np.ndarray, confidence: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Keypoints given with explicit ``names`` (as in a Skeleton message) in the standard COCO-18 order.

    Returns ``(keypoints (18, 3), confidence (18,))``; keypoints absent from ``names`` get confidence 0 and
    NaN positions. Raises SkeletonError on unknown or duplicated names or mismatched lengths.
    """
    pts = np.asarray(keypoints_m, dtype=float).reshape(-1, 3) if len(names) else np.zeros((0, 3))
    conf = np.asarray(confidence, dtype=float).reshape(-1)
    if pts.shape[0] != len(names) or conf.shape[0] != len(names):
        raise SkeletonError(
            f"skeleton has {len(names)} keypoint names, {pts.shape[0]} points, {conf.shape[0]} confidences"
        )
    out_pts = np.full((NUM_KEYPOINTS, 3), np.nan)
    out_conf = np.zeros(NUM_KEYPOINTS)
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name not in KEYPOINT_INDEX:
            raise SkeletonError(f"unknown keypoint name {name!r} (expected COCO-18 names)")
        if name in seen:
            raise SkeletonError(f"keypoint {name!r} appears twice")
        seen.add(name)
        out_pts[KEYPOINT_INDEX[name]] = pts[i]
        out_conf[KEYPOINT_INDEX[name]] = conf[i]
    return out_pts, out_conf


def _as_batch(keypoints_m, confidence, person_ids) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs as arrays (n, 18, 3), (n, 18), (n,), else SkeletonError."""
    try:
        kp = np.asarray(keypoints_m, dtype=float)
        conf = np.asarray(confidence, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SkeletonError(f"keypoints or confidences are not numeric arrays: {exc}") from exc
    if kp.ndim == 2:
        kp, conf = kp[None], conf[None]
    if kp.ndim != 3 or kp.shape[1:] != (NUM_KEYPOINTS, 3):
        raise SkeletonError(f"keypoints must have shape (n, {NUM_KEYPOINTS}, 3), got {np.shape(keypoints_m)}")
    if conf.shape != kp.shape[:2]:
        raise SkeletonError(f"confidence must have shape {kp.shape[:2]}, got {np.shape(confidence)}")
    ids = np.arange(kp.shape[0]) if person_ids is None else np.asarray(person_ids).reshape(-1)
    if ids.shape[0] != kp.shape[0]:
        raise SkeletonError(f"{kp.shape[0]} skeletons but {ids.shape[0]} person ids")
    if ids.size and not np.issubdtype(ids.dtype, np.integer):
        raise SkeletonError(f"person ids must be integers, got {ids.dtype}")
    return kp, conf, ids.astype(np.int64)


def _end_points(
    kp: np.ndarray, ok: np.ndarray, bound_m: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Capsule end points (n, 6, 2, 3) and their validity (n, 6, 2): for each end point, the mean of the first
    group (in order of preference) whose keypoints are all valid. A few matrix products, no loop. With
    per-keypoint bounds (n, 18), also each end point's bound (n, 6, 2): the largest of its group's members
    (the error of a mean is at most the largest error of its terms)."""
    n = kp.shape[0]
    complete = (ok.astype(float) @ _GROUP_MEMBERS.T) == _GROUP_SIZES  # (n, g + 1)
    candidates = complete[:, _ENDPOINT_TABLE]  # (n, 12, gmax)
    first = candidates.argmax(axis=2)  # first valid group (0 when none: then invalid anyway)
    ends_ok = candidates.any(axis=2)
    chosen = _ENDPOINT_TABLE[np.arange(_ENDPOINT_TABLE.shape[0]), first]  # (n, 12)
    kp0 = np.where(ok[:, :, None], kp, 0.0)  # missing keypoints have weight 0 in every valid group
    ends = np.einsum("nek,nkd->ned", _GROUP_WEIGHTS[chosen], kp0)
    ends[~ends_ok] = np.nan
    ends_u = None
    if bound_m is not None:
        members = _GROUP_MEMBERS[chosen] > 0  # (n, 12, 18)
        u = np.where(ok, np.nan_to_num(bound_m, nan=0.0), 0.0)
        ends_u = np.where(members, u[:, None, :], 0.0).max(axis=2).reshape(n, 6, 2)
    return ends.reshape(n, 6, 2, 3), ends_ok.reshape(n, 6, 2), ends_u


def _missing_reason(capsule: int, end_ok: np.ndarray, kp_ok: np.ndarray, conf: np.ndarray) -> str:
    """Why capsule ``capsule`` of one person has a missing end point."""
    labels = {
        0: ("mid-ears (no valid ear, eye or nose keypoint)", "neck (no neck keypoint nor both shoulders)"),
        1: ("neck (no neck keypoint nor both shoulders)", "mid-hip (needs both hips)"),
    }
    parts = []
    for end in (0, 1):
        if end_ok[end]:
            continue
        if capsule in labels:
            parts.append(labels[capsule][end])
        else:
            k = _LIMBS[capsule - 2][end]
            parts.append(f"{KEYPOINT_NAMES[k]} (confidence {conf[k]:.2f})")
    return "missing keypoint: " + ", ".join(parts)


@dataclass(frozen=True)
class BodyParts:
    """Every capsule of n skeletons, valid or not: the per-person form of ``HumanCapsules``.

    ``segments_m`` (n, P, 2, 3) (NaN where an end point is missing), ``valid`` (n, P), ``person_ids`` (n,),
    P = ``CapsuleParams.count`` in HUMAN_CAPSULE_NAMES order; ``dropped`` and ``unknown`` as in
    ``HumanCapsules``.
    """

    segments_m: np.ndarray
    valid: np.ndarray
    person_ids: np.ndarray
    dropped: tuple[DroppedCapsule, ...]
    unknown: tuple[tuple[int, str], ...]
    inflation_m: np.ndarray | None = None  # (n, P) radius added to each capsule (keypoint bounds), None: 0


def body_parts(
    keypoints_m: np.ndarray,
    confidence: np.ndarray,
    params: CapsuleParams,
    person_ids: np.ndarray | Sequence[int] | None = None,
    position_uncertainty_m: np.ndarray | None = None,
) -> BodyParts:
    """All capsules of n skeletons at once with their validity (see the module docstring for the rules).

    ``keypoints_m`` (n, 18, 3) or (18, 3) [m] in the robot base frame, ``confidence`` (n, 18) or (18,),
    ``person_ids`` (n,) (default 0..n-1). Raises SkeletonError on malformed arrays; missing or non-finite
    keypoints are not errors, they drop capsules. ``position_uncertainty_m`` (n, 18) [m]: each keypoint's
    position bound (``keypoint_bounds``); a NaN or negative bound makes that keypoint missing, and each
    capsule's radius grows by the largest bound of its two end points (``BodyParts.inflation_m``).
    """
    kp, conf, ids = _as_batch(keypoints_m, confidence, person_ids)
    if kp.shape[0] == 0:
        return BodyParts(np.zeros((0, params.count, 2, 3)), np.zeros((0, params.count), bool), ids, (), ())
    bound = checked_bounds(position_uncertainty_m, kp.shape[0])
    with np.errstate(invalid="ignore"):
        kp_ok = np.isfinite(conf) & (conf >= params.min_confidence) & np.isfinite(kp).all(axis=2)
        if bound is not None:
            kp_ok &= np.isfinite(bound) & (bound >= 0.0)
    ends, ends_ok, ends_u = _end_points(kp, kp_ok, bound)
    seg_ok = ends_ok.all(axis=2)
    length = np.linalg.norm(ends[:, :, 1] - ends[:, :, 0], axis=2)
    too_long = seg_ok & ~(length <= params.max_lengths_m())
    valid = seg_ok & ~too_long
    dropped = []
    for p, c in np.argwhere(~valid):
        if too_long[p, c]:
            limit = params.max_lengths_m()[c]
            reason = f"too long: {length[p, c]:.3f} m > {limit:.3f} m (tracking error)"
        else:
            reason = _missing_reason(int(c), ends_ok[p, c], kp_ok[p], conf[p])
        dropped.append(DroppedCapsule(int(ids[p]), HUMAN_CAPSULE_NAMES[c], reason))
    unknown = _unknown_people(valid, ids, params)
    inflation = None if ends_u is None else ends_u.max(axis=2)  # (n, 6)
    if params.hands:
        ends, valid = _with_hands(ends, valid, params)
        if inflation is not None:  # a hand: its forearm's bound (it extends the forearm's line)
            inflation = np.concatenate([inflation, inflation[:, [4, 5]]], axis=1)
    return BodyParts(ends, valid, ids, tuple(dropped), unknown, inflation)


def checked_bounds(position_uncertainty_m, n: int) -> np.ndarray | None:
    """Per-keypoint bounds as an (n, 18) float array (None: none given); SkeletonError on a wrong shape."""
    if position_uncertainty_m is None:
        return None
    try:
        u = np.asarray(position_uncertainty_m, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SkeletonError(f"keypoint bounds are not numeric: {exc}") from exc
    if u.ndim == 1:
        u = u[None]
    if u.shape != (n, NUM_KEYPOINTS):
        raise SkeletonError(f"keypoint bounds must have shape ({n}, {NUM_KEYPOINTS}), got {u.shape}")
    return u


def human_capsules(
    keypoints_m: np.ndarray,
    confidence: np.ndarray,
    params: CapsuleParams,
    person_ids: np.ndarray | Sequence[int] | None = None,
    position_uncertainty_m: np.ndarray | None = None,
) -> HumanCapsules:
    """The valid capsules of n skeletons at once (``body_parts``, flattened to the valid ones)."""
    return valid_capsules(
        body_parts(keypoints_m, confidence, params, person_ids, position_uncertainty_m), params
    )


def valid_capsules(parts: BodyParts, params: CapsuleParams) -> HumanCapsules:
    """The valid capsules of ``parts``, all in the current frame."""
    pi, ci = np.nonzero(parts.valid)
    return HumanCapsules(
        segments_m=parts.segments_m[pi, ci],
        radii_m=params.radii_m()[ci] + (0.0 if parts.inflation_m is None else parts.inflation_m[pi, ci]),
        names=tuple(HUMAN_CAPSULE_NAMES[c] for c in ci),
        person_ids=parts.person_ids[pi],
        dropped=parts.dropped,
        unknown=parts.unknown,
        people=parts.valid.shape[0] - len(parts.unknown),
    )


def _unknown_people(valid: np.ndarray, ids: np.ndarray, params: CapsuleParams) -> tuple:
    """(person_id, reason) for every skeleton that fails the validity rules."""
    counts = valid.sum(axis=1)
    no_trunk = ~valid[:, 1] if params.require_trunk else np.zeros(valid.shape[0], dtype=bool)
    bad = no_trunk | (counts < params.min_valid_capsules)
    unknown = []
    for p in np.flatnonzero(bad):
        if no_trunk[p]:
            reason = f"person {ids[p]}: trunk not tracked ({counts[p]} of 6 capsules valid)"
        else:
            reason = (
                f"person {ids[p]}: only {counts[p]} of 6 capsules valid (minimum {params.min_valid_capsules})"
            )
        unknown.append((int(ids[p]), reason))
    return tuple(unknown)
