"""Approach 5's pure parts: body-region limits (ISO/TS 15066 Annex A), zones cut at t_perm, the contact rule."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ssm_supervisor.body_regions import (
    PACKAGED_LIMITS,
    BodyRegionError,
    ContactParams,
    capsule_limits,
    load_body_regions,
    permissible_speed_m_s,
)
from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES
from ssm_supervisor.params import ParameterError, bringup_config_file, load_params, with_values
from ssm_supervisor.pfl_zones import cut_zones, horizon_speeds, permitted_times
from ssm_supervisor.zones import StopKinematics, ZoneParams, size_zones, stop_quadrature

PANDA_MOVING_MASS_KG = 16.822132  # the example-robot-data URDF with Gaz et al.'s inertials (robot_model)
QUASI_STATIC = ContactParams("", 0.0, False, 2.0, 1.0, 0.1)


@pytest.fixture(scope="module")
def pfl_params():
    return load_params(bringup_config_file("pfl_scaling.yaml"))


def test_permissible_speeds_follow_annex_a() -> None:
    """v = min(F, p A) / sqrt(mu K), mu = (1/m_H + 1/m_R)^-1, m_R = M/2 (A.4): the chest by its pressure."""
    limits = capsule_limits(QUASI_STATIC, PANDA_MOVING_MASS_KG)
    m_r = PANDA_MOVING_MASS_KG / 2
    chest_mu = 1.0 / (1.0 / 40.0 + 1.0 / m_r)
    assert limits.robot_mass_kg == pytest.approx(m_r)
    regions, speeds = limits.of(("trunk", "left_hand", "head"))
    assert regions == ("chest", "hand_fingers", "skull_forehead")
    assert speeds[0] == pytest.approx(120.0 / math.sqrt(chest_mu * 25e3))  # 120 N/cm^2 x 1 cm^2 < 140 N
    hand_mu = 1.0 / (1.0 / 0.6 + 1.0 / m_r)
    assert speeds[1] == pytest.approx(140.0 / math.sqrt(hand_mu * 75e3))  # force-limited
    assert speeds[2] == 0.0  # no contact with the head while moving
    assert limits.unmapped == ()


def test_transient_limits_and_payload_change_the_speed_as_annex_a_says() -> None:
    regions, _ = load_body_regions(PACKAGED_LIMITS)
    chest = regions["chest"]
    base = permissible_speed_m_s(chest, 8.0, QUASI_STATIC)
    transient = ContactParams("", 0.0, True, 2.0, 1.0, 0.1)
    assert permissible_speed_m_s(chest, 8.0, transient) == pytest.approx(2.0 * base)
    assert permissible_speed_m_s(chest, 12.0, QUASI_STATIC) < base  # heavier robot: slower


def _write(folder: Path, mutate) -> Path:
    data = yaml.safe_load(PACKAGED_LIMITS.read_text())
    mutate(data)
    path = folder / "limits.yaml"
    path.write_text(yaml.safe_dump(data))
    load_body_regions.cache_clear()
    return path


@pytest.mark.parametrize(
    ("mutate", "named"),
    [
        (lambda d: d["regions"].pop("chest"), "region 'chest' is missing"),
        (
            lambda d: d["regions"]["abdomen"].update(spring_n_mm=0.0),
            "regions.abdomen.spring_n_mm must be > 0",
        ),
        (lambda d: d["regions"]["face"].update(mass_kg=-1.0), "regions.face.mass_kg must be > 0"),
        (lambda d: d["regions"]["neck"].update(force_n=0), "regions.neck.force_n must be > 0"),
        (lambda d: d["regions"]["neck"].pop("pressure_n_cm2"), "regions.neck.pressure_n_cm2 is missing"),
    ],
)
def test_a_bad_limits_file_is_a_parameter_error_naming_the_field(tmp_path, pfl_params, mutate, named) -> None:
    path = _write(tmp_path, mutate)
    with pytest.raises(BodyRegionError, match=named):
        load_body_regions(path)
    with pytest.raises(ParameterError, match=f"contact.limits_file: .*{named}"):
        with_values(pfl_params, {"contact.limits_file": str(path)})


def test_a_negative_payload_is_a_parameter_error(pfl_params) -> None:
    with pytest.raises(ParameterError, match="contact.payload_kg must be >= 0"):
        with_values(pfl_params, {"contact.payload_kg": -1.0})


def test_a_capsule_without_region_is_a_no_contact_capsule(tmp_path) -> None:
    path = _write(tmp_path, lambda d: d["capsules"].pop("left_hand"))
    limits = capsule_limits(ContactParams(str(path), 0.0, False, 2.0, 1.0, 0.1), PANDA_MOVING_MASS_KG)
    assert limits.unmapped == ("left_hand",)
    assert limits.of(("left_hand",)) == (("none",), (0.0,))
    assert set(limits.names) == set(HUMAN_CAPSULE_NAMES)


# ----- zones cut at t_perm -----------------------------------------------------------------------------
LEAD_S, STOP_S, NODES = 0.1, 0.3, 8


def _horizon(lead_speed: float, stop_speeds):
    """One robot capsule, two human capsules along +x; the stop's nodes moving at ``stop_speeds`` along +x."""
    times, weights = stop_quadrature(STOP_S, NODES)
    velocity = np.zeros((NODES, 1, 2, 3))
    velocity[:, 0, :, 0] = np.asarray(stop_speeds, dtype=float)[:, None]
    kin = StopKinematics(velocity[0], times, weights, velocity)
    directions = np.zeros((1, 2, 3))
    directions[0, :, 0] = 1.0
    lead_w = np.full(NODES, LEAD_S / NODES)
    horizon = horizon_speeds(LEAD_S, STOP_S, lead_w, np.full((NODES, 1), lead_speed), kin, directions)
    return horizon, kin, directions


def _zone_params() -> ZoneParams:
    return ZoneParams(1.6, 2.0, 0.0, NODES, 3.2, True, True, True)


def test_t_perm_is_the_first_node_after_the_last_fast_one() -> None:
    speeds = np.linspace(1.0, 0.0, NODES)  # slowing down along the stop
    horizon, _, _ = _horizon(1.0, speeds)
    t_perm, index = permitted_times(horizon, np.array([0.5, 0.0]))
    last_fast = NODES + int(np.flatnonzero(speeds > 0.5)[-1])
    assert index[0, 0] == last_fast + 1 and t_perm[0, 0] == pytest.approx(horizon.node_s[last_fast + 1])
    assert index[0, 1] == 2 * NODES - 1  # v_perm 0: after the last moving node (cut_zones keeps the whole)
    assert horizon.end_s == LEAD_S + STOP_S


def test_cut_zones_keep_approach_1_where_no_contact_and_shrink_where_slow() -> None:
    horizon, kin, directions = _horizon(1.0, np.linspace(1.0, 0.0, NODES))
    r_v = np.array([0.125])
    full = size_zones(
        "pfl_scaling", _zone_params(), r_v, LEAD_S, STOP_S, 0.4, kin, directions, np.array([0.1])
    )
    zones = cut_zones(full, horizon, np.array([0.5, 0.0]), 0.1, 1.6, 0.0, r_v)
    assert zones.radius_m[0, 1] == full.radius_m[0, 1]  # the head pair: Approach 1 bit for bit
    assert zones.radius_m[0, 0] < full.radius_m[0, 1]
    assert zones.permitted_time_s[0, 1] == LEAD_S + STOP_S
    slow, _, _ = _horizon(0.2, np.full(NODES, 0.2))  # always below v_perm: no zone beyond r_v + xi
    zones = cut_zones(full, slow, np.array([0.5, 0.0]), 0.1, 1.6, 0.0, r_v)
    assert zones.permitted_time_s[0, 0] == slow.node_s[0]
    assert zones.radius_m[0, 0] == pytest.approx(r_v[0] + 1.6 * slow.node_s[0] + 0.2 * LEAD_S / NODES)


def test_the_margin_applies_to_the_permissible_speed() -> None:
    horizon, _, _ = _horizon(0.46, np.full(NODES, 0.46))
    assert permitted_times(horizon, np.array([0.9 * 0.5]))[1][0, 0] == 2 * NODES  # 0.46 > (1 - 0.1) 0.5
    assert permitted_times(horizon, np.array([0.5]))[1][0, 0] == 0
