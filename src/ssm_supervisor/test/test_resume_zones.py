"""Spatial hysteresis of resuming: a stopped robot resumes only once the person has also left the zones it
had when the stop was engaged (``resume.keep_stop_zones``, supervisor.advance)."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from geometry_fixtures import load
from test_cycle import inputs_at, run

from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_STOP
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.stop_time import make_strategy
from ssm_supervisor.supervisor import SupervisorState, advance


@pytest.fixture(scope="module")
def model():
    return PandaModel()


@pytest.fixture(scope="module")
def setups(model):
    params = load("optimal")
    return {"optimal": (params, make_strategy(params.strategy_name, model, params.stop_time))}


def engaged_by_a_violation(setups, model):
    params = load("optimal")
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=0.1, person_y=-0.8))  # moving, person close
    assert res.decision == DECISION_STOP
    cleared = replace(SupervisorState.initial(params), engaged=False)
    out = advance(cleared, res, np.full(7, 0.3))
    assert out.stop_requested and out.state.stop_zone_radius_m == tuple(res.zone_radius_m)
    return params, out.state, res


def test_person_inside_the_stopped_motion_zones_keeps_the_robot_stopped(setups, model) -> None:
    params, state, moving = engaged_by_a_violation(setups, model)
    # at rest, a person just outside the (small) zones of a robot at rest but inside the stop's zones
    for x in np.linspace(0.1, 3.0, 60):
        rest = run(setups, model, "optimal", inputs_at(0.5, person_x=float(x), person_y=-0.8))
        if rest.decision == DECISION_CLEAR:
            break
    assert rest.decision == DECISION_CLEAR and rest.min_zone_margin_m < float(np.max(moving.zone_radius_m))
    out = advance(state, rest, np.zeros(7))
    assert out.state_name == "stop" and not out.clear_to_resume and "stopped motion" in out.hold_reason
    free = replace(state.gate.params, keep_stop_zones=False)
    paper = advance(replace(state, gate=replace(state.gate, params=free)), rest, np.zeros(7))
    assert paper.state_name == "hold" and paper.hold_reason == ""


def test_person_outside_the_stop_zones_lets_it_hold_then_clear(setups, model) -> None:
    params, state, _ = engaged_by_a_violation(setups, model)
    far = run(setups, model, "optimal", inputs_at(0.5, person_x=4.0, person_y=-0.8))
    out = advance(state, far, np.zeros(7))
    assert out.state_name == "hold" and out.hold_reason == ""
    for k in range(1, 12):
        far_k = run(setups, model, "optimal", inputs_at(0.5 + 0.05 * k, person_x=4.0, person_y=-0.8))
        out = advance(out.state, far_k, np.zeros(7))
    assert out.state_name == "clear" and out.state.stop_zone_radius_m is None
