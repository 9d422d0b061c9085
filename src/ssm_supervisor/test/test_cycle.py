"""The supervisory cycle: decisions, timing model, fault paths, and the state machine between cycles."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import PAPER_TEST_A_WAYPOINTS, SEGMENT_TIME_S, load, standing_person

from ssm_supervisor.cycle import supervise
from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_FAULT, DECISION_STOP, CycleInputs, no_people
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K
from ssm_supervisor.params import PAPER_CHECK, with_values
from ssm_supervisor.quintic import Quintic
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.stop_time import make_strategy
from ssm_supervisor.supervisor import Supervisor, SupervisorState, advance

TASK_START_S = 1.0  # the robot rests at waypoint 1 before this time
W = PAPER_TEST_A_WAYPOINTS


def nominal_state(t: float):
    """Test A task (paper Table III): rest until TASK_START_S, then quintic segments of 2.5 s."""
    if t <= TASK_START_S:
        return W[0].copy(), np.zeros(7), np.zeros(7)
    tau = t - TASK_START_S
    i = min(int(tau // SEGMENT_TIME_S), 3)
    return Quintic.rest_to_rest(W[i], W[(i + 1) % 4], SEGMENT_TIME_S).state(tau - i * SEGMENT_TIME_S)


def reference_window(t0: float) -> ReferenceWindow:
    """What the executor published last: 0.25 s from t0 - 4 ms, every 5 ms."""
    times = t0 - 0.004 + np.arange(51) * 0.005
    states = [nominal_state(t) for t in times]
    return ReferenceWindow(times, *(np.array([s[i] for s in states]) for i in range(3)))


def walking_y(t0: float) -> float:
    """A person walking toward the robot along x = 0.1 m from y = -3 m at 1.2 m/s (from t = 1 s), who
    stops at y = -0.8 m, next to the robot's working area of Test A."""
    return -max(3.0 - 1.2 * max(0.0, t0 - 1.0), 0.8)


def inputs_at(t0: float, person_x=None, person_y=-0.3, **changes) -> CycleInputs:
    q, dq, _ = nominal_state(t0 - 0.001)
    if person_x is None:
        kp, conf, ids = no_people()
    else:
        kp1, conf1 = standing_person(person_x, person_y)
        kp, conf, ids = kp1[None], conf1[None], np.array([0])
    base = dict(
        t0_s=t0,
        q_rad=q,
        dq_rad_s=dq,
        joint_state_stamp_s=t0 - 0.001,
        keypoints_m=kp,
        confidence=conf,
        person_ids=ids,
        skeleton_stamp_s=t0 - 0.02,
        reference=reference_window(t0),
    )
    base.update(changes)
    return CycleInputs(**base)


def resting_inputs(t0: float, **changes) -> CycleInputs:
    """The robot at rest at waypoint 1 at any time t0 (an executor that waits for clear_to_resume)."""
    stamp = changes.pop("skeleton_stamp_s", t0 - 0.02)
    base = inputs_at(0.0, person_x=4.0, **changes)
    return replace(base, t0_s=t0, joint_state_stamp_s=t0 - 0.001, skeleton_stamp_s=stamp, reference=None)


@pytest.fixture(scope="module")
def model():
    return PandaModel()


@pytest.fixture(scope="module")
def setups(model):
    out = {}
    for approach in ("optimal", "linear_search", "static"):
        params = load(approach)
        out[approach] = (params, make_strategy(params.strategy_name, model, params.stop_time))
    return out


def no_time() -> float:
    """A driven clock for the cycle budget: every cycle takes 0 s, so no decision depends on the load."""
    return 0.0


class DrivenSupervisor(Supervisor):
    """The Supervisor with the driven clock (the budget check has its own test)."""

    def step(self, inputs, clock=no_time):
        return super().step(inputs, clock)


def run(setups, model, approach, inputs, prev=0.2, **kw):
    params, strategy = setups[approach]
    kw.setdefault("clock", no_time)
    return supervise(inputs, params, model, strategy, prev, **kw)


# ----- decisions and the timing model --------------------------------------------------------------------


def test_far_person_is_clear(setups, model):
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=4.0))
    assert res.decision == DECISION_CLEAR and res.people == 1 and res.violations == 0
    assert res.prediction == "reference" and res.fallback is False and res.feasible
    assert res.zone_radius_m.shape == (4,) and np.all(res.zone_radius_m < 1.0)
    assert res.min_zone_margin_m > 0 and res.closest is not None
    c = res.closest
    assert c.zone_margin_m == pytest.approx(res.min_zone_margin_m)
    assert c.distance_m == pytest.approx(np.linalg.norm(c.point_human_m - c.point_robot_m))
    assert res.min_clearance_m == pytest.approx((res.pair_distance_m - 0.125 - res.humans.radii_m).min())


def test_nobody_in_view(setups, model):
    res = run(setups, model, "optimal", inputs_at(2.2))
    assert res.decision == DECISION_CLEAR and "nobody in view" in res.reason
    assert res.min_distance_m == float("inf") and res.closest is None
    z = res.zones
    np.testing.assert_allclose(res.zone_radius_m, z.capsule_radius_m)


def test_static_zone_radius_in_the_cycle(setups, model):
    params, strategy = setups["static"]
    paper = with_values(params, PAPER_CHECK)
    res = supervise(inputs_at(2.2, person_x=4.0), paper, model, strategy, 0.2, clock=no_time)
    np.testing.assert_allclose(res.zone_radius_m, 1.745, atol=1e-12)  # Table I
    assert res.stop_time_s == 0.4 and res.solver == ""
    # valid until the next cycle: r_v + v_h (T + t_r + t_s,wc) + v_r (T + t_r) + v_r t_s,wc
    res = run(setups, model, "static", inputs_at(2.2, person_x=4.0))
    np.testing.assert_allclose(res.zone_radius_m, 0.125 + 1.6 * 0.5 + 2.0 * 0.1 + 2.0 * 0.4, atol=1e-12)


def test_zones_valid_until_the_next_cycle_cover_the_next_stop_and_the_motion_before_it(setups, model):
    """Approach 1: S_r is the capsules' motion over [t0, t0 + T + t_r] along the reference, S_s the stop
    planned from the reference state at t0 + T + t_r, S_h = v_h (T + t_r + t_s')."""
    params, strategy = setups["optimal"]
    t0 = 2.2
    res = run(setups, model, "optimal", inputs_at(t0))  # nobody: direction-free radii
    state = nominal_state(t0 + 0.1)
    nxt = strategy.solve(*state, 0.2)
    assert res.zone_stop_time_s == pytest.approx(nxt.stop_time_s)
    z = res.zones
    assert z.s_h_m == pytest.approx(1.6 * (0.1 + nxt.stop_time_s))
    times = np.linspace(t0, t0 + 0.1, 2001)
    speeds = [
        np.linalg.norm(model.capsule_points_and_velocities(*nominal_state(t)[:2])[1], axis=-1).max(axis=-1)
        for t in times
    ]
    np.testing.assert_allclose(z.s_r_m, np.trapezoid(np.array(speeds), times, axis=0), atol=1e-4)
    paper = supervise(inputs_at(t0), with_values(params, PAPER_CHECK), model, strategy, 0.2, clock=no_time)
    assert np.all(res.zone_radius_m > paper.zone_radius_m)


def test_prediction_and_stop_start(setups, model):
    t0 = 2.2
    res = run(setups, model, "optimal", inputs_at(t0, person_x=4.0))
    assert res.stop_start_s == pytest.approx(t0 + 0.05)
    q, dq, ddq = nominal_state(t0 + 0.05)
    np.testing.assert_allclose(res.predicted_state[0], q, atol=1e-9)
    np.testing.assert_allclose(res.predicted_state[1], dq, atol=1e-7)
    tr = res.stop_trajectory
    np.testing.assert_allclose(tr.q_i, q, atol=1e-9)
    np.testing.assert_allclose(tr.dq_i, dq, atol=1e-7)
    np.testing.assert_allclose(tr.ddq_i, ddq, atol=1e-5)
    assert res.stop_time_s == tr.stop_time_s == res.stop_result.stop_time_s


def test_person_walking_in_stops_in_first_violating_cycle(setups, model):
    """Test A motion; a person walks toward the robot at 1.2 m/s; the first violating cycle stops."""
    sup = DrivenSupervisor(load("optimal"), model=model, strategy=setups["optimal"][1])
    first = None
    outputs = []
    for k in range(90):
        t0 = 0.05 * k
        out = sup.step(inputs_at(t0, person_x=0.1, person_y=walking_y(t0)))
        outputs.append(out)
        if out.result.violations and first is None:
            first = k
    assert first is not None and outputs[first - 1].result.decision == DECISION_CLEAR
    assert outputs[first - 1].clear_to_resume and outputs[first - 1].state_name == "clear"
    out = outputs[first]
    res = out.result
    assert res.decision == DECISION_STOP and out.stop_requested and out.state_name == "stop"
    assert res.min_zone_margin_m < 0 <= outputs[first - 1].result.min_zone_margin_m
    assert res.stop_start_s == pytest.approx(res.t0_s + 0.05)
    q, dq, _ = nominal_state(res.t0_s + 0.05)
    np.testing.assert_allclose(res.stop_trajectory.q_i, q, atol=1e-9)
    np.testing.assert_allclose(res.stop_trajectory.dq_i, dq, atol=1e-7)
    assert np.linalg.norm(dq) > 0.1  # the robot is moving when the stop is planned
    assert "zone violated" in res.reason
    # Later violating cycles keep the engaged stop: exactly one stop trajectory is requested.
    assert sum(o.stop_requested for o in outputs) == 1 and outputs[-1].stops_requested == 1
    assert all(not o.clear_to_resume for o in outputs[first:])


def test_approaches_stop_in_order_of_their_zones(setups, model):
    first = {}
    for approach in ("optimal", "linear_search", "static"):
        for k in range(60):
            t0 = 1.0 + 0.05 * k
            res = run(setups, model, approach, inputs_at(t0, person_x=0.1, person_y=walking_y(t0)))
            if res.decision != DECISION_CLEAR:
                assert res.decision == DECISION_STOP
                first[approach] = t0
                break
    assert first["static"] < first["linear_search"] <= first["optimal"]


# ----- fault paths ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes, text",
    [
        (dict(skeleton_stamp_s=None), "no skeleton received"),
        (dict(skeleton_stamp_s=2.2 - 0.11), "no skeleton for 2 cycles"),
        (dict(skeleton_stamp_s=2.2 + 0.2), "in the future"),
        (dict(skeleton_error="3 keypoint names, 2 points"), "malformed skeleton"),
        (dict(keypoints_m=np.zeros((1, 17, 3))), "malformed skeleton"),
        (dict(joint_state_stamp_s=None), "no joint state"),
        (dict(joint_state_stamp_s=2.2 - 0.01), "joint state stale"),
        (dict(q_rad=np.full(7, np.nan)), "joint state invalid"),
        (dict(dq_rad_s=np.array([0.0, np.inf, 0, 0, 0, 0, 0])), "joint state invalid"),
        (dict(q_rad=np.zeros(6)), "joint state invalid"),
        (dict(q_rad=np.array([0.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0])), "joint 4 position"),
    ],
)
def test_unsafe_inputs_fault_with_worst_case_stop(setups, model, changes, text):
    params, strategy = setups["optimal"]
    paper = with_values(params, PAPER_CHECK)
    res = supervise(inputs_at(2.2, person_x=4.0, **changes), paper, model, strategy, 0.4, clock=no_time)
    assert res.decision == DECISION_FAULT and text in res.reason
    assert res.stop_time_s == 0.4
    assert res.stop_trajectory is not None and res.stop_trajectory.stop_time_s == 0.4
    q, _, _ = nominal_state(2.25)
    np.testing.assert_allclose(res.stop_trajectory.q_i, q, atol=1e-9)  # still from the predicted state
    # the project's default: the fault stop is the strategy's feasible stop (the one the zones assumed)
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=4.0, **changes))
    assert res.decision == DECISION_FAULT and text in res.reason
    assert res.stop_result is not None and res.stop_result.feasible and not res.stop_result.fallback
    assert res.stop_time_s == res.stop_result.stop_time_s < 0.4
    np.testing.assert_allclose(res.stop_trajectory.q_i, q, atol=1e-9)


def test_skeleton_age_within_two_cycles_is_fine(setups, model):
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=4.0, skeleton_stamp_s=2.2 - 0.09))
    assert res.decision == DECISION_CLEAR and res.skeleton_age_s == pytest.approx(0.09)


def test_too_few_capsules_is_unknown_without_tracking(setups, model):
    params, strategy = setups["optimal"]
    kp, conf = standing_person(4.0)
    conf[[K["left_elbow"], K["right_elbow"], K["right_wrist"]]] = 0.0
    inp = inputs_at(2.2, keypoints_m=kp[None], confidence=conf[None], person_ids=np.array([5]))
    res = supervise(inp, with_values(params, PAPER_CHECK), model, strategy, 0.4, clock=no_time)
    assert res.decision == DECISION_FAULT and "unknown skeleton: person 5" in res.reason
    assert res.humans.count == 2 and len(res.dropped) == 4 and res.people == 0


def test_unseen_parts_of_a_new_person_are_bounded_by_their_reach(setups, model):
    params, _ = setups["optimal"]
    kp, conf = standing_person(4.0)
    conf[[K["left_elbow"], K["right_elbow"], K["right_wrist"]]] = 0.0
    inp = inputs_at(2.2, keypoints_m=kp[None], confidence=conf[None], person_ids=np.array([5]))
    res = run(setups, model, "optimal", inp)
    assert res.decision == DECISION_CLEAR and res.people == 1
    assert res.humans.count == 8  # head, trunk seen; the six arm parts as spheres around the neck
    reach = params.capsules.reach_m() + params.capsules.radii_m()
    arms = [i for i, n in enumerate(res.humans.names) if n not in ("head", "trunk")]
    np.testing.assert_allclose(sorted(res.humans.radii_m[arms]), sorted(reach[2:]))


def test_missing_reference_falls_back_to_measured_state(setups, model):
    t0 = 2.2
    res = run(setups, model, "optimal", inputs_at(t0, person_x=4.0, reference=None))
    assert res.decision == DECISION_CLEAR and res.prediction == "measured"
    assert "no reference" in res.reason
    q, dq, _ = nominal_state(t0 - 0.001)
    np.testing.assert_allclose(res.stop_trajectory.q_i, q + dq * 0.051, atol=1e-12)
    np.testing.assert_allclose(res.stop_trajectory.ddq_i, 0.0)
    old = reference_window(t0 - 0.1)
    res = run(setups, model, "optimal", inputs_at(t0, person_x=4.0, reference=old))
    assert res.prediction == "measured" and "ms old" in res.reason
    short = reference_window(t0 - 0.26)
    res = run(setups, model, "optimal", inputs_at(t0, person_x=4.0, reference=short))
    assert res.prediction == "measured"


def test_no_state_at_all(setups, model):
    inp = inputs_at(2.2, person_x=4.0, q_rad=np.full(7, np.nan), reference=None)
    res = run(setups, model, "optimal", inp)
    assert res.decision == DECISION_FAULT and res.stop_trajectory is None
    assert "no robot state" in res.reason


class FailingStrategy:
    name = "failing"

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s):
        raise RuntimeError("solver exploded")


class FallbackStrategy:
    name = "fallback"

    def __init__(self, inner):
        self.inner = inner

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s):
        res = self.inner.solve(q_i, dq_i, ddq_i, prev_stop_time_s)
        return replace(res, fallback=True, reason="fallback to t_s,wc: test")


def test_strategy_failure_and_fallback_are_faults(setups, model):
    params, strategy = setups["optimal"]
    res = supervise(inputs_at(2.2, person_x=4.0), params, model, FailingStrategy(), 0.2, clock=no_time)
    assert res.decision == DECISION_FAULT and "solver exploded" in res.reason
    assert res.stop_time_s == 0.4 and res.stop_trajectory is not None
    res = supervise(
        inputs_at(2.2, person_x=4.0), params, model, FallbackStrategy(strategy), 0.2, clock=no_time
    )
    assert res.decision == DECISION_FAULT and "fell back" in res.reason


def test_overrun_is_a_fault(setups, model):
    params, strategy = setups["optimal"]
    ticks = iter(np.arange(0.0, 100.0, 0.1))
    paper = with_values(params, PAPER_CHECK)
    res = supervise(inputs_at(2.2, person_x=4.0), paper, model, strategy, 0.2, clock=lambda: next(ticks))
    assert res.decision == DECISION_FAULT and "overran" in res.reason and res.stop_time_s == 0.4


@pytest.mark.parametrize(
    "changes",
    [dict(t0_s=float("nan")), dict(q_rad="seven"), dict(person_ids="abc"), dict(confidence=None)],
)
def test_garbage_never_raises(setups, model, changes):
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=4.0, **changes))
    assert res.decision == DECISION_FAULT and res.reason


# ----- state between cycles ------------------------------------------------------------------------------


def test_startup_holds_then_clears_and_resume_hysteresis(setups, model):
    params = load("optimal")
    sup = DrivenSupervisor(params, model=model, strategy=setups["optimal"][1])
    # robot at rest: start-up HOLD for the hold time (0.5 s = 10 cycles after the first), then CLEAR
    names = [sup.step(resting_inputs(0.05 * k)).state_name for k in range(12)]
    assert names[:10] == ["hold"] * 10 and names[10:] == ["clear", "clear"]
    # a fault while cleared requests a stop (state fault), then the check passes again: HOLD 0.5 s, CLEAR
    out = sup.step(resting_inputs(0.6, skeleton_stamp_s=None))
    assert out.state_name == "fault" and out.stop_requested and out.stops_requested == 1
    names = [sup.step(resting_inputs(0.65 + 0.05 * k)).state_name for k in range(12)]
    assert names[:10] == ["hold"] * 10 and names[10] == "clear"
    # a new fault while cleared: a second stop; a fault during HOLD resets the timer, without a new stop
    assert sup.step(resting_inputs(1.3, skeleton_stamp_s=None)).stop_requested
    outs = [sup.step(resting_inputs(1.35 + 0.05 * k)) for k in range(3)]
    out = sup.step(resting_inputs(1.5, skeleton_stamp_s=None))
    assert out.state_name == "fault" and not out.stop_requested
    outs = [sup.step(resting_inputs(1.55 + 0.05 * k)) for k in range(11)]
    assert [o.state_name for o in outs] == ["hold"] * 10 + ["clear"]
    assert outs[5].held_for_s == pytest.approx(0.25)
    assert sup.state.stops_requested == 2


def test_advance_publishes_when_engaged_without_stop_and_moving(setups, model):
    params = load("optimal")
    res = run(setups, model, "optimal", inputs_at(2.2, person_x=0.1, person_y=-0.8))  # moving, person close
    assert res.decision == DECISION_STOP
    state = SupervisorState.initial(params)  # engaged since start-up, no stop sent
    out = advance(state, res, np.full(7, 0.3))
    assert out.stop_requested and out.state.stop_sent
    out2 = advance(out.state, res, np.full(7, 0.3))
    assert not out2.stop_requested and out2.stops_requested == 1
    at_rest = advance(state, res, np.zeros(7))
    assert not at_rest.stop_requested and at_rest.state_name == "stop"


def test_prev_stop_time_carried(setups, model):
    params = load("optimal")
    sup = DrivenSupervisor(params, model=model, strategy=setups["optimal"][1])
    assert sup.state.prev_stop_time_s == 0.4
    out = sup.step(inputs_at(2.2, person_x=4.0))
    assert sup.state.prev_stop_time_s == out.result.stop_time_s < 0.4
    out = sup.step(inputs_at(2.25, person_x=4.0, skeleton_stamp_s=None))  # a fault: the stop is planned
    assert sup.state.prev_stop_time_s == out.result.stop_time_s
    sup = DrivenSupervisor(with_values(params, PAPER_CHECK), model=model, strategy=setups["optimal"][1])
    out = sup.step(inputs_at(2.2, person_x=4.0))
    sup.step(inputs_at(2.25, person_x=4.0, skeleton_stamp_s=None))  # paper: fault, strategy not run
    assert sup.state.prev_stop_time_s == out.result.stop_time_s
