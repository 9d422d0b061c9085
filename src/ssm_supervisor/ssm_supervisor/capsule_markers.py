"""Poses of capsule markers: a capsule (sphere-swept segment a-b, radius r) drawn as a cylinder and two spheres.

Pure geometry for the node's MarkerArray: RViz and Foxglove draw a CYLINDER along its local z axis,
centred at its pose, so a segment needs its midpoint, its length and the rotation taking z onto b - a.
"""

from __future__ import annotations

import numpy as np


def z_to_direction_quaternion(direction: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of the shortest rotation taking (0, 0, 1) onto ``direction``.

    q = (z x d, 1 + z . d) normalised; for d = -z any half turn about x; for a zero vector the identity.
    """
    d = np.asarray(direction, dtype=float)
    n = np.linalg.norm(d)
    if n < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    d = d / n
    w = 1.0 + d[2]
    if w < 1e-9:
        return np.array([1.0, 0.0, 0.0, 0.0])
    q = np.array([-d[1], d[0], 0.0, w])  # (z x d, 1 + z.d)
    return q / np.linalg.norm(q)


def contact_label(closest) -> str:
    """Approach 5's marker text of the closest pair (``cycle_data.ClosestPair``): its body region, the region's
    permissible speed and the robot capsule's speed, e.g. "chest: v_perm 0.29 m/s, robot 0.12 m/s"."""
    if closest.permissible_speed_m_s <= 0.0:
        return f"{closest.body_region or closest.human_capsule}: no contact while moving"
    return (
        f"{closest.body_region}: v_perm {closest.permissible_speed_m_s:.2f} m/s, "
        f"robot {closest.robot_speed_m_s:.2f} m/s"
    )


def capsule_cylinder(a_m: np.ndarray, b_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(centre (3,), orientation quaternion (x, y, z, w), length [m]) of the cylinder between a and b."""
    a, b = np.asarray(a_m, dtype=float), np.asarray(b_m, dtype=float)
    return 0.5 * (a + b), z_to_direction_quaternion(b - a), float(np.linalg.norm(b - a))
