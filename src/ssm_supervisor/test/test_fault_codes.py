"""Every fault of a cycle carries its stable code (``ssm_supervisor.faults``), one per fault, in order."""

import functools
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import load, standing_person
from test_cycle import FailingStrategy, FallbackStrategy, inputs_at, no_time

from ssm_supervisor.cycle import supervise
from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_FAULT
from ssm_supervisor.faults import Fault, FaultCode, fault_code, fault_text
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K
from ssm_supervisor.params import PAPER_CHECK, with_values
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.stop_time import make_strategy

C = FaultCode


@functools.cache
def _optimal():
    """(params, strategy, model) of Approach 1, built once."""
    model = PandaModel()
    params = load("optimal")
    return params, make_strategy(params.strategy_name, model, params.stop_time), model


@pytest.fixture
def setups():
    params, strategy, _ = _optimal()
    return {"optimal": (params, strategy)}


@pytest.fixture
def model():
    return _optimal()[2]


@pytest.mark.parametrize(
    "changes, code",
    [
        (dict(skeleton_stamp_s=None), C.SKELETON_MISSING),
        (dict(skeleton_stamp_s=2.2 - 0.11), C.SKELETON_STALE),
        (dict(skeleton_stamp_s=2.2 + 0.2), C.SKELETON_FUTURE),
        (dict(skeleton_error="3 keypoint names, 2 points"), C.SKELETON_MALFORMED),
        (dict(keypoints_m=np.zeros((1, 17, 3))), C.SKELETON_MALFORMED),
        (dict(joint_state_stamp_s=None), C.JOINT_STATE_MISSING),
        (dict(joint_state_stamp_s=2.2 - 0.01), C.JOINT_STATE_STALE),
        (dict(joint_state_stamp_s=2.2 + 0.2), C.JOINT_STATE_FUTURE),
        (dict(q_rad=np.full(7, np.nan)), C.JOINT_STATE_INVALID),
        (dict(t0_s=float("nan")), C.SUPERVISOR_ERROR),
    ],
)
def test_each_unsafe_input_faults_with_its_code(setups, model, changes, code):
    params, strategy = setups["optimal"]
    res = supervise(inputs_at(2.2, person_x=4.0, **changes), params, model, strategy, 0.4, clock=no_time)
    assert res.decision == DECISION_FAULT and res.fault_code is code
    assert len(res.fault_codes) >= 1 and all(isinstance(c, FaultCode) for c in res.fault_codes)
    assert res.reasons[: len(res.fault_codes)]  # a text for every code, faults first


def test_a_clear_cycle_has_no_code(setups, model):
    params, strategy = setups["optimal"]
    res = supervise(inputs_at(2.2, person_x=4.0), params, model, strategy, 0.2, clock=no_time)
    assert res.decision == DECISION_CLEAR and res.fault_codes == () and res.fault_code is None


def test_strategy_overrun_and_no_state_codes(setups, model):
    params, strategy = setups["optimal"]
    inp = inputs_at(2.2, person_x=4.0)
    assert supervise(inp, params, model, FailingStrategy(), 0.2, clock=no_time).fault_code is C.STRATEGY_ERROR
    res = supervise(inp, params, model, FallbackStrategy(strategy), 0.2, clock=no_time)
    assert res.fault_code is C.STRATEGY_FALLBACK
    ticks = iter(np.arange(0.0, 100.0, 0.1))
    res = supervise(inp, with_values(params, PAPER_CHECK), model, strategy, 0.2, clock=lambda: next(ticks))
    assert res.fault_codes[-1] is C.CYCLE_OVERRUN and "overran" in res.reasons[len(res.fault_codes) - 1]
    no_state = inputs_at(2.2, person_x=4.0, q_rad=np.full(7, np.nan), reference=None)
    res = supervise(no_state, params, model, strategy, 0.2, clock=no_time)
    assert C.NO_ROBOT_STATE in res.fault_codes and res.fault_code is C.JOINT_STATE_INVALID


@pytest.mark.parametrize("tracking", [False, True])
def test_an_unknown_person_is_skeleton_unknown(setups, model, tracking):
    params, strategy = setups["optimal"]
    kp, conf = standing_person(4.0)
    conf[:] = 0.0 if tracking else conf  # tracking: nothing valid to track; without: too few capsules
    if not tracking:
        conf[[K["left_elbow"], K["right_elbow"], K["right_wrist"]]] = 0.0
    inp = inputs_at(2.2, keypoints_m=kp[None], confidence=conf[None], person_ids=np.array([5]))
    check = params if tracking else with_values(params, PAPER_CHECK)
    res = supervise(inp, check, model, strategy, 0.4, clock=no_time)
    assert res.decision == DECISION_FAULT and res.fault_code is C.SKELETON_UNKNOWN


def test_codes_are_stable_strings_and_a_bare_text_is_unclassified():
    assert C.JOINT_STATE_STALE == "joint_state_stale" and str(C.CYCLE_OVERRUN) == "cycle_overrun"
    assert len({c.value for c in C}) == len(C)
    assert fault_code("some text") is C.UNCLASSIFIED and fault_text("some text") == "some text"
    f = Fault(C.SKELETON_MISSING, "no skeleton received")
    assert fault_code(f) is C.SKELETON_MISSING and fault_text(f) == "no skeleton received"
