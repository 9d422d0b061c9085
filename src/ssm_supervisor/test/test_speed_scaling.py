"""Approach 4, speed_scaling: the override search, its hysteresis, the stop fallback and the parameters."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import PAPER_TEST_A_WAYPOINTS, SEGMENT_TIME_S, config_path, load, standing_person

from ssm_supervisor.candidate_window import PathPreview, candidate_reference
from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_STOP, CycleInputs, no_people
from ssm_supervisor.params import ParameterError, load_params, with_values
from ssm_supervisor.quintic import Quintic
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.speed_scaling import _CandidateCheck
from ssm_supervisor.supervisor import Supervisor
from ssm_supervisor.time_scaling import AlphaTransition, ScalingLimits, retarget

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


def test_a_missing_preview_holds_the_last_override_never_raises_it(params, model):
    """Live cell, preview missing or stale while the task may run: Approach 1's check on the executor's own
    reference (the motion at the last override) holds that override when it passes; a stop when it fails."""
    far = replace(
        inputs_at(10.0, 1.25, 0.4, person=(0.1, -3.0)), path_preview=None, path_preview_missing=True
    )
    _, out = scaler_step(params, model, far, alpha_before=0.4)
    assert out.result.decision == DECISION_CLEAR and out.speed_override == pytest.approx(0.4)
    not_running = replace(far, path_preview_missing=False)
    assert scaler_step(params, model, not_running, alpha_before=0.4)[1].speed_override == 1.0
    near = replace(
        inputs_at(10.0, 1.25, 0.4, person=(0.1, -0.6)), path_preview=None, path_preview_missing=True
    )
    _, out = scaler_step(params, model, near, alpha_before=0.4)
    assert out.result.decision != DECISION_CLEAR and out.speed_override == 0.0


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


def _run_inputs(schedule: AlphaTransition, t0: float, person, stale_skeleton: bool = False) -> CycleInputs:
    """The cycle inputs at t0 of a robot that follows the Test A path at the rate ``schedule``."""
    preview = PathPreview(schedule, path)
    ref = candidate_reference(preview, schedule, t0 - 0.004, 0.25)
    s, (a, _, _) = schedule.path_time(t0 - 0.001), schedule.state(t0 - 0.001)
    q, q1, _ = path(np.array([float(s)]))
    kp, conf = standing_person(*person)
    return CycleInputs(
        t0_s=t0,
        q_rad=q[0],
        dq_rad_s=q1[0] * float(a),
        joint_state_stamp_s=t0 - 0.001,
        keypoints_m=kp[None],
        confidence=conf[None],
        person_ids=np.array([0]),
        skeleton_stamp_s=t0 - (1.0 if stale_skeleton else 0.02),
        reference=ReferenceWindow(ref.times_s, ref.q, ref.dq, ref.ddq),
        path_preview=preview,
    )


@pytest.mark.parametrize("reaction_time_s", [None, 0.033])  # 0.033: t0 + t_r between reference samples
def test_shared_steps_decide_as_a_whole_cycle_per_candidate(params, model, reaction_time_s):
    """The candidates reuse the steps no alpha changes (``_SharedStepsCycle``: input checks, human capsules
    and tracking, this cycle's stop, robot capsules and distances) and size only what alpha changes: on a
    short in-process run (a person walks toward the robot on Test A and away again, the executor follows the
    commanded override with its own law, two cycles with a stale skeleton) every cycle gives the result of a
    whole ``cycle.supervise`` per candidate (``reuse=False``), bit for bit: the same override, decision,
    reasons, stop, zones and margins, and the same checks. With t0 + t_r off the 5 ms grid of the candidates'
    references the prediction is remembered per candidate samples (``speed_scaling._memo_key``)."""
    if reaction_time_s is not None:
        params = with_values(params, {"timing.reaction_time_s": reaction_time_s})
    fast, full = Supervisor(params, model=model), Supervisor(params, model=model)
    full.scaler.reuse = False
    limits, t_r = params.speed_scaling.limits, params.timing.reaction_time_s
    schedule, t0 = AlphaTransition.constant(10.0, 1.0, 1.0), 10.0
    ys = np.concatenate((np.linspace(-4.0, -1.6, 15), np.full(5, -0.8), np.linspace(-1.6, -4.0, 40)))
    overrides, decisions, checks = [], [], []
    for k, y in enumerate(ys):
        inputs = _run_inputs(schedule, t0, (0.1, float(y)), stale_skeleton=k in (40, 41))
        a, b = fast.step(inputs, clock=no_time), full.step(inputs, clock=no_time)
        ra, rb = a.result, b.result
        assert (ra.decision, ra.reasons, ra.fault_codes) == (rb.decision, rb.reasons, rb.fault_codes), k
        assert a.speed_override == b.speed_override and fast.scaler.checks == full.scaler.checks
        assert (a.state_name, a.stop_requested, a.stops_requested) == (
            b.state_name,
            b.stop_requested,
            b.stops_requested,
        )
        assert ra.stop_time_s == rb.stop_time_s and ra.zone_stop_time_s == rb.zone_stop_time_s
        for name in ("pair_zone_margin_m", "pair_zone_radius_m", "zone_radius_m", "separation_m"):
            assert np.array_equal(getattr(ra, name), getattr(rb, name)), (k, name)
        assert all(np.array_equal(x, y) for x, y in zip(ra.predicted_state, rb.predicted_state, strict=True))
        assert np.array_equal(ra.stop_trajectory.q_i, rb.stop_trajectory.q_i)
        assert fast.scaler.passing_since_s == full.scaler.passing_since_s
        overrides.append(a.speed_override)
        decisions.append(ra.decision)
        checks.append(fast.scaler.checks)
        schedule = retarget(schedule, t0 + t_r, a.speed_override, limits)  # the executor's law
        t0 += params.timing.period_s
    # the run exercised the whole search: full speed, slowing down (bisection), the stop, faults, raising again
    assert 1.0 in overrides and 0.0 in overrides and any(0.0 < x < 1.0 for x in overrides)
    assert {"clear", "stop", "fault"} <= set(decisions) and max(checks) >= 6


def test_candidate_window_interpolates_bit_for_bit_as_the_reference_window():
    from ssm_supervisor.candidate_window import CandidateWindow

    rng = np.random.default_rng(0)
    for _ in range(40):
        m = int(rng.integers(2, 60))
        times = rng.uniform(0.0, 500.0) + 0.005 * np.arange(m)
        q, dq, ddq = (rng.normal(size=(m, 7)) * scale for scale in (1.0, 2.0, 50.0))
        a, b = ReferenceWindow(times, q, dq, ddq), CandidateWindow(times, q, dq, ddq)
        for t in [*rng.uniform(times[0], times[-1], 10), *times]:
            assert all(np.array_equal(x, y) for x, y in zip(a.state_at(t), b.state_at(t), strict=True))
    with pytest.raises(ValueError, match="outside the reference window"):
        b.state_at(times[-1] + 1.0)


def test_the_quick_rejection_of_within_limits_changes_no_answer():
    """``time_scaling.within_limits`` rejects transitions clearly beyond a bound at samples before the exact
    extrema (roots): the same answer as the exact test alone, on transitions as ``retarget`` tries them."""
    from ssm_supervisor import time_scaling as ts
    from ssm_supervisor.quintic import quintic_coefficients

    limits, tol = ScalingLimits(6.0, 100.0), ts.TOLERANCE

    def exact(c, d):
        lo, hi = ts._range(c, d)
        rate = ts._extreme_abs(c[1:] * np.arange(1, 6), d)
        accel = ts._extreme_abs(c[2:] * np.array([2.0, 6.0, 12.0, 20.0]), d)
        return lo >= -tol and hi <= 1 + tol and rate <= 6.0 * (1 + tol) and accel <= 100.0 * (1 + tol)

    rng, answers = np.random.default_rng(1), []
    for _ in range(3000):
        a, ad, add = rng.uniform(0, 1), rng.uniform(-6, 6), rng.uniform(-100, 100)
        target = float(rng.choice([0.0, rng.uniform(0, 1)]))
        d = ts.first_duration_s(target - a, limits) * 1.25 ** int(rng.integers(0, 20))
        c = quintic_coefficients(a, ad, add, target, 0.0, 0.0, d)
        answers.append(exact(c, d))
        assert ts.within_limits(c, d, limits) == answers[-1]
    assert 0.1 < np.mean(answers) < 0.9  # both answers tested


def test_the_lean_numpy_steps_of_time_scaling_give_numpys_values():
    """``_roots``, ``_extreme_abs``/``_range`` and ``_polyval`` (``AlphaTransition.state``, ``path_time``)
    skip numpy's argument handling: bit for bit np.roots, the original extrema and np.polyval."""
    from ssm_supervisor import time_scaling as ts

    def extreme_abs(c, d):  # the original: np.trim_zeros, np.roots, a list of points
        c = np.trim_zeros(np.asarray(c, dtype=float), "b")
        if c.size == 0:
            return 0.0
        points = [0.0, d]
        if c.size > 2:
            roots = np.roots((c[1:] * np.arange(1, c.size))[::-1])
            points += [r.real for r in roots if abs(r.imag) < 1e-9 and 0.0 < r.real < d]
        return float(np.max(np.abs(np.polyval(c[::-1], np.array(points)))))

    rng = np.random.default_rng(2)
    for i in range(400):
        c = rng.normal(size=6) * 10.0 ** rng.integers(-2, 3, 6)
        c[rng.integers(0, 6, i % 4)] = 0.0
        d = float(rng.uniform(0.01, 3.0))
        assert np.array_equal(ts._roots(c[::-1]), np.roots(c[::-1]))
        for poly in (c, c[1:] * np.arange(1, 6), c[2:] * np.array([2.0, 6.0, 12.0, 20.0])):
            assert ts._extreme_abs(poly, d) == extreme_abs(poly, d)
        x = rng.uniform(-1.0, 4.0, 7)
        assert np.array_equal(ts._polyval(c[::-1], x), np.polyval(c[::-1], x))
        assert ts._polyval(c[::-1], np.float64(x[0])) == np.polyval(c[::-1], x[0])


def test_the_window_shortcuts_give_the_values_of_a_fresh_window():
    """A candidate's window from the cycle's ``SampleGrid``, its ``prefix`` (the (a) check of a schedule
    (b) already sampled) and its ``prepare`` (all the times the cycle reads, at once) give, bit for bit,
    what a window computed on its own gives at every time."""
    from ssm_supervisor.candidate_window import CandidateWindow, SampleGrid

    limits, t0 = ScalingLimits(6.0, 100.0), 10.0
    preview = PathPreview(AlphaTransition.constant(t0, 1.0, 1.0), path)
    slow = retarget(retarget(preview.schedule, t0 + 0.05, 0.3, limits), t0 + 0.1, 0.0, limits)
    grid, rng = SampleGrid(t0), np.random.default_rng(3)
    for horizon in (0.37, 0.12, 0.5):  # the grid grows, and serves a shorter window from its first samples
        fresh = candidate_reference(preview, slow, t0, horizon)
        window = candidate_reference(preview, slow, t0, horizon, grid)
        short = window.prefix(window.times_s.shape[0] - 9)
        times = [t0 + 0.05, *rng.uniform(t0, t0 + horizon - 0.05, 12), t0 + horizon - 0.05]
        for w in (window, short):
            w.prepare(times)
            for t in times:
                fresh_state = fresh.state_at(t)
                for _ in range(2):  # prepared, then computed
                    assert all(np.array_equal(x, y) for x, y in zip(w.state_at(t), fresh_state, strict=True))
        ref = ReferenceWindow(short.times_s, short.q, short.dq, short.ddq)
        assert all(
            np.array_equal(getattr(ref, n), getattr(fresh, n)[: ref.times_s.shape[0]])
            for n in "q dq ddq".split()
        )
        assert isinstance(short, CandidateWindow)


def test_the_scalar_and_stacked_steps_of_time_scaling_give_numpys_values():
    """``state_at``/``path_time_at`` (Python floats, ``retarget``), ``path_time_and_rate`` (one stacked Horner
    pass, the candidates' windows) and ``_rate_quintic`` give the values of ``state``, ``path_time`` and
    ``quintic_coefficients`` bit for bit."""
    from dataclasses import replace as replaced

    from ssm_supervisor import time_scaling as ts
    from ssm_supervisor.quintic import quintic_coefficients

    rng, limits = np.random.default_rng(4), ScalingLimits(6.0, 100.0)
    for i in range(300):
        s = AlphaTransition.constant(rng.uniform(0, 50), rng.uniform(0, 50), rng.uniform(0, 1))
        for _ in range(i % 4):
            s = retarget(
                s, s.t_start_s + rng.uniform(0, 0.4), float(rng.choice([0.0, 1.0, rng.uniform()])), limits
            )
        s = replaced(s, previous=None) if i % 5 == 0 else s
        t = np.concatenate((s.t_start_s + rng.uniform(-0.5, 1.0, 20), [s.t_start_s, s.t_end_s]))
        stacked = s.path_time_and_rate(t)
        for x, y in zip(stacked, (s.path_time(t), *s.state(t)[:2]), strict=True):
            assert x.tobytes() == y.tobytes()
        for tk in t:
            assert [v.hex() for v in s.state_at(tk)] == [float(v).hex() for v in s.state(tk)]
            assert s.path_time_at(tk).hex() == float(s.path_time(tk)).hex()
        a, ad, add, target = rng.uniform(0, 1), rng.uniform(-6, 6), rng.uniform(-100, 100), rng.uniform(0, 1)
        d = 0.01 * 1.25 ** (i % 30)
        c = quintic_coefficients(a, ad, add, target, 0.0, 0.0, d)
        assert ts._rate_quintic(a, ad, add, target, d).tobytes() == c.tobytes()
