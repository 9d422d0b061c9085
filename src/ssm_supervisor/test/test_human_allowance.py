"""The human-side allowance of the check: faster arms and the skeleton's age (zones.human_allowance_m)."""

from __future__ import annotations

import numpy as np
import pytest

from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES
from ssm_supervisor.zones import ZoneParams, human_allowance_m


def params(**kw) -> ZoneParams:
    base = dict(v_h_m_s=1.6, v_r_m_s=2.0, xi_m=0.0, quadrature_nodes=8, v_h_arm_m_s=2.0,
                arm_speed_allowance=True, skeleton_age_allowance=True, valid_until_next_cycle=True)  # fmt: skip
    return ZoneParams(**{**base, **kw})


def test_arms_get_the_extra_speed_over_t_r_plus_t_s_and_everyone_the_age() -> None:
    a = human_allowance_m(params(), HUMAN_CAPSULE_NAMES, 0.05, 0.17, 0.03)
    body = 1.6 * 0.03
    arm = (2.0 - 1.6) * (0.05 + 0.17) + 2.0 * 0.03
    assert a == pytest.approx([body, body] + [arm] * 6)  # arms and hands at the arm speed


def test_each_capsule_grows_by_its_own_age() -> None:
    ages = np.array([0.0, 0.1, 0.2, 0.0, 0.0, 0.0, 0.0, 0.5])
    a = human_allowance_m(params(v_h_arm_m_s=1.6), HUMAN_CAPSULE_NAMES, 0.05, 0.17, ages)
    assert a == pytest.approx(1.6 * ages)


def test_paper_setting_gives_no_allowance() -> None:
    paper = params(v_h_arm_m_s=1.6, skeleton_age_allowance=False)
    assert np.all(human_allowance_m(paper, HUMAN_CAPSULE_NAMES, 0.05, 0.4, 0.03) == 0.0)
    # the switch alone: arms at v_h whatever v_h_arm_m_s says (params.PAPER_CHECK)
    switched = params(arm_speed_allowance=False, skeleton_age_allowance=False)
    assert np.all(human_allowance_m(switched, HUMAN_CAPSULE_NAMES, 0.05, 0.4, 0.03) == 0.0)


def test_the_paper_check_has_the_papers_human_model() -> None:
    """``--check paper`` (params.PAPER_CHECK) on the packaged file: one speed v_h for every part and no
    allowance at all, only Table I's zones."""
    from ssm_supervisor.params import PAPER_CHECK, bringup_config_file, load_params, with_values

    paper = with_values(load_params(bringup_config_file("optimal.yaml")), PAPER_CHECK)
    a = human_allowance_m(paper.zones, HUMAN_CAPSULE_NAMES, 0.05, 0.4, 0.03)
    assert np.all(a == 0.0)


def test_unknown_or_negative_age_adds_nothing() -> None:
    no_arm = params(v_h_arm_m_s=1.6)
    assert np.all(human_allowance_m(no_arm, HUMAN_CAPSULE_NAMES, 0.05, 0.4, float("nan")) == 0.0)
    assert np.all(human_allowance_m(no_arm, HUMAN_CAPSULE_NAMES, 0.05, 0.4, -0.01) == 0.0)
