"""The one definition of a violation (``fluency_logger.contact_rule``): strict for Approaches 1-4, power and
force limiting for Approach 5."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluency_logger.contact_rule import contact_speed_ratio, violation_gap_m


def test_the_contact_rule_strict_and_pfl() -> None:
    gap = np.array([[-0.01, 0.2, -0.02]])  # pairs: trunk in contact, hand clear, head in contact
    speed = np.array([[0.2, 0.9, 0.0]])
    v_perm = np.array([0.288, 0.683, 0.0])
    assert violation_gap_m(gap, speed, None)[0] == -0.02  # strict: every contact
    assert violation_gap_m(gap, speed, v_perm)[0] == -0.02  # the head (v_perm 0) is a violation
    # the trunk's contact is permitted; the fast hand would violate, but it is 0.2 m away
    assert violation_gap_m(gap[:, :2], speed[:, :2], v_perm[:2])[0] == 0.2
    assert violation_gap_m(gap[:, :1], speed[:, :1], v_perm[:1])[0] == math.inf
    assert contact_speed_ratio(gap[:, :2], speed[:, :2], v_perm[:2])[0] == pytest.approx(0.2 / 0.288)
    fast = np.array([[0.3, 0.9]])
    assert violation_gap_m(gap[:, :2], fast, v_perm[:2])[0] == -0.01  # 0.3 m/s > 0.288 m/s on the trunk
    assert violation_gap_m(gap[:, :2], np.array([[np.nan, 0.0]]), v_perm[:2])[0] == -0.01  # unknown: unsafe
