"""The robot workspace of C-ACT-WS and the test "the human is at least partly inside it".

The paper (section 3.5, after Hoffman 2019 and its ref. [31]) counts the time "robot and human are both
active in the robot workspace, out of which the human intrudes at least partially", without giving the
region. Here the workspace is a vertical cylinder about the base z axis (``panda_link0``):

    inside(p, r) = ||p_xy - c_xy|| < R + r  and  z_min - r <= p_z <= z_max + r

with R = 0.855 m (Panda reach) + 0.125 m (robot capsule radius) = 0.98 m, z in [0, 1.5] m by default
(``data/metrics.yaml``). The human is the set of its capsules (head, trunk, upper arms, forearms;
docs/parameters.md "Capsules"): a capsule intrudes when any of ``capsule_samples`` points along its axis, inflated
by its radius r, is inside; the human is inside when any capsule intrudes. Capsule end points are means of
keypoints (e.g. mid-ears); an end point with a missing keypoint (confidence <= threshold) disables that
capsule for that frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Workspace:
    """Vertical cylinder about the base z axis [m]."""

    radius_m: float = 0.98  # Panda reach 0.855 m + r_v 0.125 m
    z_min_m: float = 0.0
    z_max_m: float = 1.5
    center_xy_m: tuple[float, float] = (0.0, 0.0)

    def contains(self, points: np.ndarray, margin_m: np.ndarray | float = 0.0) -> np.ndarray:
        """Bool array (...,): points (..., 3) [m], each inflated by ``margin_m`` (broadcast), inside."""
        points = np.asarray(points, dtype=float)
        margin = np.asarray(margin_m, dtype=float)
        dx = points[..., 0] - self.center_xy_m[0]
        dy = points[..., 1] - self.center_xy_m[1]
        z = points[..., 2]
        with np.errstate(invalid="ignore"):
            radial = np.hypot(dx, dy) < self.radius_m + margin
            vertical = (z >= self.z_min_m - margin) & (z <= self.z_max_m + margin)
        return radial & vertical


@dataclass(frozen=True)
class HumanCapsule:
    """A human body capsule: end points a, b are means of the named keypoints; radius [m]."""

    name: str
    a: tuple[str, ...]
    b: tuple[str, ...]
    radius_m: float


class WorkspaceError(ValueError):
    """Keypoint arrays and names do not fit (unknown keypoint name, wrong shape)."""


def _endpoint(keypoints: np.ndarray, valid: np.ndarray, index: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Mean of some keypoints (..., 3) and whether all of them are valid (...)."""
    return keypoints[..., index, :].mean(axis=-2), valid[..., index].all(axis=-1)


def human_inside(
    keypoints: np.ndarray,
    confidence: np.ndarray,
    keypoint_names: tuple[str, ...],
    capsules: tuple[HumanCapsule, ...],
    workspace: Workspace,
    *,
    min_confidence: float = 0.0,
    samples: int = 5,
) -> np.ndarray:
    """Per frame: is any human capsule at least partly inside the workspace? Bool (n,).

    ``keypoints`` (n, people, K, 3) [m] and ``confidence`` (n, people, K) as in ``traces.HumanTrace``.
    """
    keypoints = np.asarray(keypoints, dtype=float)
    confidence = np.asarray(confidence, dtype=float)
    if keypoints.ndim != 4 or keypoints.shape[-1] != 3 or confidence.shape != keypoints.shape[:-1]:
        raise WorkspaceError(
            f"keypoints {keypoints.shape} / confidence {confidence.shape} do not fit (n,P,K,3)"
        )
    n = keypoints.shape[0]
    if keypoints.shape[1] == 0 or keypoints.shape[2] == 0:
        return np.zeros(n, dtype=bool)
    index = {name: i for i, name in enumerate(keypoint_names)}
    valid = (confidence > min_confidence) & np.all(np.isfinite(keypoints), axis=-1)
    s = np.linspace(0.0, 1.0, max(int(samples), 2))[:, None]  # (S, 1)
    inside = np.zeros(n, dtype=bool)
    for capsule in capsules:
        try:
            ia = [index[k] for k in capsule.a]
            ib = [index[k] for k in capsule.b]
        except KeyError as err:
            raise WorkspaceError(f"capsule {capsule.name}: keypoint {err} not in {keypoint_names}") from None
        a, valid_a = _endpoint(keypoints, valid, ia)  # (n, P, 3), (n, P)
        b, valid_b = _endpoint(keypoints, valid, ib)
        axis_points = a[..., None, :] + s * (b - a)[..., None, :]  # (n, P, S, 3)
        hit = workspace.contains(axis_points, capsule.radius_m).any(axis=-1) & valid_a & valid_b
        inside |= hit.any(axis=-1)
    return inside
