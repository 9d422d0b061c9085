"""The data every skeleton source produces: frames of tracked people (18 keypoints each, COCO-18 order).

A ``SkeletonFrame`` is what one ``ssm_interfaces/Skeletons`` message carries: the people seen in one
camera frame, their keypoints [m] in ``frame_id`` and a confidence per keypoint (0 = missing or invalid;
the position is then NaN). ``status`` says why, with the codes of ``camera.KEYPOINT_STATUS``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from human_tracker.camera import KEYPOINT_STATUS, STATUS
from ssm_supervisor.keypoints import NUM_KEYPOINTS
from ssm_supervisor.topics import BASE_FRAME


class FrameError(ValueError):
    """Keypoint arrays of the wrong shape."""


@dataclass(frozen=True)
class Person:
    """One tracked person: keypoints (18, 3) [m], confidence (18,) in [0, 1], status codes (18,); with
    several cameras (fusion.py) a position bound per keypoint (18,) [m] (None: unknown, the supervisor
    then uses its global Z_d) and the names of the cameras the skeleton used."""

    person_id: int
    keypoints_m: np.ndarray
    confidence: np.ndarray
    status: np.ndarray = field(default_factory=lambda: np.zeros(NUM_KEYPOINTS, dtype=np.uint8))
    position_uncertainty_m: np.ndarray | None = None
    cameras: tuple[str, ...] = ()

    @classmethod
    def checked(cls, person_id: int, keypoints_m, confidence, status=None) -> Person:
        """Validated copy: shapes checked; a keypoint with a non-finite position or confidence, or a
        confidence <= 0, gets confidence 0, a NaN position and (unless a reason is given) "not_detected"."""
        kp = np.array(keypoints_m, dtype=float)
        conf = np.array(confidence, dtype=float)
        if kp.shape != (NUM_KEYPOINTS, 3) or conf.shape != (NUM_KEYPOINTS,):
            raise FrameError(
                f"person {person_id}: keypoints {kp.shape} / confidence {conf.shape}, need (18, 3) / (18,)"
            )
        st = np.zeros(NUM_KEYPOINTS, dtype=np.uint8) if status is None else np.array(status, dtype=np.uint8)
        bad = ~np.isfinite(kp).all(axis=1) | ~np.isfinite(conf) | (conf <= 0.0)
        st[bad & (st == STATUS["ok"])] = STATUS["not_detected"]
        kp[bad] = np.nan
        conf = np.where(bad, 0.0, np.clip(conf, 0.0, 1.0)).astype(np.float32)
        return cls(int(person_id), kp, conf, st)

    def status_names(self) -> list[str]:
        return [KEYPOINT_STATUS[int(s)] for s in self.status]


@dataclass(frozen=True)
class SkeletonFrame:
    """The people of one camera frame at ``t_s`` [s] since the source's start."""

    index: int
    t_s: float
    people: tuple[Person, ...]
    frame_id: str = BASE_FRAME
    diagnostics: tuple[str, ...] = ()  # human-readable problems of this frame (bad input)

    def invalid_counts(self) -> dict[str, int]:
        """Number of keypoints per non-ok status over all people of the frame."""
        counts: dict[str, int] = {}
        for p in self.people:
            for s in p.status:
                if s != STATUS["ok"]:
                    name = KEYPOINT_STATUS[int(s)]
                    counts[name] = counts.get(name, 0) + 1
        return counts


def frame_bounds(people) -> np.ndarray | None:
    """Per-keypoint bounds (n, 18) [m] of a frame's people, as the supervisor node's conversion of a
    Skeletons message gives them: None when nobody has any, 0 for a person without (the global xi)."""
    bounds = [p.position_uncertainty_m for p in people]
    if all(b is None for b in bounds):
        return None
    return np.stack([np.zeros(NUM_KEYPOINTS) if b is None else np.asarray(b, dtype=float) for b in bounds])
