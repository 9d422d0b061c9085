"""What "safe" means: the one definition of a violation, used by the study, the safety suite and the metrics.

A **contact** is a human capsule of the true body (the supervisor's capsules: head, trunk, upper arms,
forearms and hands) overlapping a robot capsule (clearance = axis distance - r_robot - r_human < 0).
A contact counts only while the robot moves: some joint faster than ``contact_speed_rad_s`` (1e-3 rad/s,
``metrics.MetricParams``); ``metrics.contacts`` applies that.

- Approaches 1-4 (strict SSM, ISO/TS 15066 5.5.4): every contact while moving is a **violation**.
- Approach 5 (SSM with power and force limiting, ISO/TS 15066 5.5.5 and Annex A): a contact of robot
  capsule k with human capsule j while moving is a violation when the capsule's end-point speed v_k exceeds
  the permissible speed v_perm,j of the capsule's body region (``ssm_supervisor.body_regions``), or when
  v_perm,j = 0 (the head: skull, face, neck; no contact while the robot moves). Any other contact while
  moving is a **permitted contact**.

So a run's violations are the episodes of ``violation_gap_m < 0`` while moving (``metrics.contacts`` on
that trace), its permitted contacts the episodes of a contact while moving that is not a violation, and
``contact_speed_ratio`` is the largest v_k / v_perm,j of the contacts (inf for a contact with v_perm = 0;
0 without contact). With ``permissible_speed_m_s`` None (Approaches 1-4) ``violation_gap_m`` is the
clearance itself, so the violations are the contacts.
"""

from __future__ import annotations

import numpy as np


def violating_pairs(robot_speed_m_s, permissible_speed_m_s) -> np.ndarray | bool:
    """Whether a contact of each pair would be a violation: v_perm = 0, or v_k > v_perm (broadcast);
    True for every pair when ``permissible_speed_m_s`` is None (the strict rule)."""
    if permissible_speed_m_s is None:
        return True
    v_perm = np.asarray(permissible_speed_m_s, dtype=float)
    speed = np.asarray(robot_speed_m_s, dtype=float)
    return (v_perm <= 0.0) | ~(speed <= v_perm)  # a NaN speed is a violation (unknown: the safe side)


def violation_gap_m(gap_m, robot_speed_m_s, permissible_speed_m_s, axis=-1) -> np.ndarray:
    """The smallest clearance [m] over the pairs (``axis``) whose contact would be a violation (+inf when no
    pair would): a violation where it is < 0 while the robot moves (module docstring)."""
    gap = np.asarray(gap_m, dtype=float)
    bad = np.broadcast_to(violating_pairs(robot_speed_m_s, permissible_speed_m_s), gap.shape)
    return np.where(bad & ~np.isnan(gap), gap, np.inf).min(axis=axis)


def contact_speed_ratio(gap_m, robot_speed_m_s, permissible_speed_m_s, axis=-1) -> np.ndarray:
    """max over the pairs in contact of v_k / v_perm,j (inf where v_perm = 0 or for every contact when
    ``permissible_speed_m_s`` is None; 0 without contact)."""
    gap = np.asarray(gap_m, dtype=float)
    contact = gap < 0.0
    if permissible_speed_m_s is None:
        ratio = np.full(gap.shape, np.inf)
    else:
        v_perm = np.asarray(permissible_speed_m_s, dtype=float)
        speed = np.broadcast_to(np.asarray(robot_speed_m_s, dtype=float), gap.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(v_perm > 0.0, speed / np.where(v_perm > 0.0, v_perm, 1.0), np.inf)
        ratio = np.where(np.isnan(ratio), np.inf, np.broadcast_to(ratio, gap.shape))
    return np.where(contact, ratio, 0.0).max(axis=axis)
