"""Approach 4, speed_scaling: the override search, its hysteresis, the stop fallback and the parameters."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import PAPER_TEST_A_WAYPOINTS, SEGMENT_TIME_S, config_path, load, standing_person

from ssm_supervisor.cycle import DECISION_CLEAR, DECISION_STOP, CycleInputs, Supervisor, no_people
from ssm_supervisor.params import ParameterError, load_params, with_values
from ssm_supervisor.quintic import Quintic
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.speed_scaling import PathPreview, _CandidateCheck, candidate_reference
from ssm_supervisor.time_scaling import AlphaTransition, retarget

W = PAPER_TEST_A_WAYPOINTS


def path(s: np.ndarray):
    """The Test A path (paper Table III) at nominal times s: (q, dq/ds, d2q/ds2), each (n, 7)."""
    out = [np.empty((np.size(s), 7)) for _ in range(3)]
    for k, sk in enumerate(np.atleast_1d(s)):
        i = min(int(sk // SEGMENT_TIME_S), 3)
        state = Quintic.rest_to_rest(W[i], W[(i + 1) % 4], SEGMENT_TIME_S).state(sk - i * SEGMENT_TIME_S)
        for j in range(3):
            out[j][k] = state[j]
    return tuple(out)


def inputs_at(t0: float, s0: float, alpha: float, person=None, dq_scale=None) -> CycleInputs:
    """The robot on the Test A path at nominal time s0 at t0, running at the steady rate alpha."""
    schedule = AlphaTransition.constant(t0, s0, alpha)
    preview = PathPreview(schedule, path)
    ref = candidate_reference(preview, schedule, t0 - 0.004, 0.25)
    q, q1, _ = path(np.array([s0 + alpha * -0.001]))
    if person is None:
        kp, conf, ids = no_people()
    else:
        kp1, conf1 = standing_person(*person)
        kp, conf, ids = kp1[None], conf1[None], np.array([0])
    return CycleInputs(
        t0_s=t0,
        q_rad=q[0],
        dq_rad_s=q1[0] * alpha,
        joint_state_stamp_s=t0 - 0.001,
        keypoints_m=kp,
        confidence=conf,
        person_ids=ids,
        skeleton_stamp_s=t0 - 0.02,
        reference=ReferenceWindow(ref.times_s, ref.q, ref.dq, ref.ddq),
        path_preview=preview,
    )


def no_time() -> float:
    return 0.0


@pytest.fixture(scope="module")
def model():
    return PandaModel()


@pytest.fixture(scope="module")
def params():
    return load("speed_scaling")


def scaler_step(params, model, inputs, alpha_before=1.0):
    sup = Supervisor(params, model=model)
    sup.state = replace(sup.state, engaged=False)  # running, cleared
    sup.scaler.alpha = alpha_before
    return sup, sup.step(inputs, clock=no_time)


def candidate_check(sup, params, model, inputs):
    """check(alpha) of the search, as SpeedScaler runs it."""
    from ssm_supervisor.cycle import supervise

    base = replace(params, approach="optimal")
    prev = sup.state.prev_stop_time_s

    def run(reference, p):
        return supervise(replace(inputs, reference=reference), p, model, sup.strategy, prev, no_time)

    return _CandidateCheck(inputs, base, params.speed_scaling, run, DECISION_CLEAR)


def test_nobody_in_view_runs_at_the_nominal_rate_with_one_check(params, model):
    sup, out = scaler_step(params, model, inputs_at(10.0, 1.25, 1.0))
    assert out.result.decision == DECISION_CLEAR and out.speed_override == 1.0
    assert sup.scaler.checks == 1  # (b) passed with nobody in view: (a) cannot fail


def test_far_person_full_speed(params, model):
    _, out = scaler_step(params, model, inputs_at(10.0, 1.25, 1.0, person=(0.1, -3.5)))
    assert out.result.decision == DECISION_CLEAR and out.speed_override == 1.0


def test_person_nearer_slows_down_to_the_largest_passing_override(params, model):
    inputs = inputs_at(10.0, 1.25, 1.0, person=(0.1, -2.6))
    sup, out = scaler_step(params, model, inputs)
    alpha = out.speed_override
    assert 0.0 < alpha < 1.0 and out.result.decision == DECISION_CLEAR and not out.stop_requested
    check = candidate_check(sup, params, model, inputs)
    assert check(alpha).decision == DECISION_CLEAR
    resolution = 1.0 / 2**params.speed_scaling.bisection_steps  # (prev - alpha_min) / 2^steps, prev = 1
    assert check(alpha + resolution).decision != DECISION_CLEAR  # exact to one bisection step
    assert check(1.0).decision != DECISION_CLEAR


def test_no_passing_override_stops_as_approaches_1_to_3(params, model):
    _, out = scaler_step(params, model, inputs_at(10.0, 1.25, 1.0, person=(0.1, -0.9)))
    assert out.result.decision == DECISION_STOP and out.stop_requested
    assert out.speed_override == 0.0
    assert out.result.stop_trajectory is not None


def test_at_rest_at_override_zero_a_violation_needs_no_stop(params, model):
    inputs = inputs_at(10.0, 1.25, 0.0, person=(0.1, -0.5))
    sup, out = scaler_step(params, model, inputs, alpha_before=0.0)
    assert out.result.decision == DECISION_CLEAR and not out.stop_requested
    assert out.speed_override == 0.0
    assert "held at rest" in out.result.reason and "zone violated" in out.result.reason


def test_override_rises_only_after_the_hold_time_and_by_steps(params, model):
    sp = params.speed_scaling
    sup = Supervisor(params, model=model)
    sup.state = replace(sup.state, engaged=False)
    sup.scaler.alpha = 0.4
    t0, s0, alphas = 10.0, 1.25, []
    for _ in range(12):
        out = sup.step(inputs_at(t0, s0, sup.scaler.alpha, person=(0.1, -4.0)), clock=no_time)
        alphas.append(round(out.speed_override, 6))
        s0 += 0.05 * sup.scaler.alpha
        t0 += 0.05
    hold_cycles = int(round(sp.raise_hold_time_s / params.timing.period_s))
    assert alphas[:hold_cycles] == [0.4] * hold_cycles
    rises = np.diff([0.4] + alphas[hold_cycles:])
    assert np.all(rises <= sp.raise_step + 1e-9) and alphas[-1] == 1.0


def test_without_preview_it_is_approach_1(params, model):
    from ssm_supervisor.cycle import supervise
    from ssm_supervisor.stop_time import make_strategy

    inputs = replace(inputs_at(10.0, 1.25, 1.0, person=(0.1, -2.0)), path_preview=None)
    _, out = scaler_step(params, model, inputs)
    optimal = load("optimal")
    strategy = make_strategy(optimal.strategy_name, model, optimal.stop_time)
    ref = supervise(inputs, optimal, model, strategy, params.stop_time.t_s_wc_s, no_time)
    assert out.result.decision == ref.decision
    assert out.result.min_zone_margin_m == pytest.approx(ref.min_zone_margin_m)
    assert out.speed_override == (1.0 if ref.decision == DECISION_CLEAR else 0.0)


def test_candidate_reference_follows_the_executor_law():
    schedule = AlphaTransition.constant(0.0, 1.0, 1.0)
    preview = PathPreview(schedule, path)
    limits = load("speed_scaling").speed_scaling.limits
    slow = retarget(schedule, 0.05, 0.2, limits)
    ref = candidate_reference(preview, slow, 0.0, 0.5)
    s = slow.path_time(ref.times_s)
    q, q1, q2 = path(s)
    a, ad, _ = slow.state(ref.times_s)
    assert np.allclose(ref.q, q) and np.allclose(ref.dq, q1 * a[:, None])
    assert np.allclose(ref.ddq, q2 * (a**2)[:, None] + q1 * ad[:, None])


# ----- parameters -------------------------------------------------------------------------------------------


def test_the_file_differs_from_optimal_only_in_approach():
    a = load("optimal").to_ros_parameters()
    b = load("speed_scaling").to_ros_parameters()
    assert {k for k in a if a[k] != b[k]} == {"approach"}
    assert load("speed_scaling").strategy_name == "optimal_exact"


@pytest.mark.parametrize(
    "values, name",
    [
        ({"speed_scaling.alpha_min": 0.8, "speed_scaling.alpha_max": 0.5}, "speed_scaling.alpha_max"),
        ({"speed_scaling.alpha_min": -0.1}, "speed_scaling.alpha_min"),
        ({"speed_scaling.rate_max_1_s": 0.0}, "speed_scaling.rate_max_1_s"),
        ({"speed_scaling.bisection_steps": 0}, "speed_scaling.bisection_steps"),
        ({"solver": "ipopt"}, "solver"),
    ],
)
def test_bad_values_name_the_parameter(values, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        with_values(load("speed_scaling"), values)


def test_inverted_bounds_in_a_file(tmp_path):
    text = config_path("speed_scaling").read_text()
    bad = text.replace("      alpha_min: 0.0 ", "      alpha_min: 1.0 ").replace(
        "      alpha_max: 1.0 ", "      alpha_max: 0.5 "
    )
    path_ = tmp_path / "speed_scaling.yaml"
    path_.write_text(bad)
    with pytest.raises(ParameterError, match=r"speed_scaling\.alpha_max"):
        load_params(path_)


def test_a_broken_preview_never_raises_and_sends_the_slowest_override(params, model):
    inputs = inputs_at(10.0, 1.25, 1.0, person=(0.1, -3.5))
    broken = replace(inputs, path_preview=PathPreview(inputs.path_preview.schedule, lambda s: 1 / 0))
    _, out = scaler_step(params, model, broken)
    assert out.speed_override == 0.0 and "speed scaling failed" in out.result.reason
