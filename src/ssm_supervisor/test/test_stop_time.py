"""Tests of ssm_supervisor.stop_time: the four strategies, optimality (brute force), fallbacks, bad input."""

import numpy as np
import pytest

from ssm_supervisor.quintic import Quintic
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.stop_time import (
    STRATEGY_NAMES,
    InvalidStateError,
    StopTimeParams,
    make_strategy,
)

# Waypoints of paper Tables III and IV (src/ssm_bringup/ssm_bringup/data/paper_results.json, nominal_task).
WAYPOINTS = {
    "A": [
        [-1.846, 0.632, -0.290, -1.626, 0.126, 2.268, -0.036],
        [-1.553, 0.689, 0.497, -1.473, 0.566, 2.746, 0.128],
        [-0.485, 0.763, 0.846, -2.340, 0.512, 2.565, 0.287],
        [-0.974, 0.0174, -0.509, -1.851, -1.591, 1.019, 0.226],
    ],
    "B": [
        [-1.266, 0.937, 0.027, -1.565, -0.033, 2.405, -0.427],
        [-1.318, 0.376, 0.042, -1.608, 0.003, 1.978, 1.222],
        [-1.955, 0.256, -0.388, -1.961, 0.090, 2.273, -0.240],
        [-1.853, 1.092, -0.067, -1.367, 0.109, 2.477, -1.894],
    ],
}
GRID = np.round(np.arange(0.01, 0.40 + 1e-12, 1e-4), 6)  # brute-force scan of [0.01, 0.40] s at 1e-4 s


def task_states(task: str, n: int, seed: int, times=None):
    """States at random times (or at ``times``) of the nominal task: rest-to-rest quintics of 2.5 s through
    the four waypoints and back to the first (paper section 3.3)."""
    wp = np.array(WAYPOINTS[task])
    segments = [Quintic.rest_to_rest(wp[i], wp[(i + 1) % 4], 2.5) for i in range(4)]
    rng = np.random.default_rng(seed)
    out = []
    for t in rng.uniform(0.0, 10.0, n) if times is None else times:
        k = min(int(t // 2.5), 3)
        out.append(segments[k].state(t - 2.5 * k))
    return out


@pytest.fixture(scope="module")
def model():
    return PandaModel()


@pytest.fixture(scope="module")
def strategies(model):
    p = StopTimeParams()
    return {name: make_strategy(name, model, p) for name in STRATEGY_NAMES}


@pytest.fixture(scope="module")
def states():
    return task_states("A", 6, 11) + task_states("B", 6, 12)


def feasible_on_grid(strategy, state):
    return np.array([strategy.checker.ratios(*state, T).max() <= 1.0 for T in GRID])


def assert_smallest_beyond_bound(strategy, state, res) -> None:
    """No t_s <= t_s,max is feasible: the result is feasible, beyond the bound, and the smallest (to 1e-4 s
    for optimal_exact on a 1e-4 s grid of (t_s,max, result])."""
    assert res.feasible and not res.fallback and "beyond t_s,max" in res.reason
    assert 0.40 < res.stop_time_s <= strategy.params.t_s_extend_max_s
    assert strategy.checker.ratios(*state, res.stop_time_s).max() <= 1.0
    below = np.arange(0.4001, res.stop_time_s - 1e-4, 1e-4)
    assert all(strategy.checker.ratios(*state, T).max() > 1.0 for T in below)


def peak_speed_state():
    """Mid-segment 3 of Test A: joint 5 at 1.58 rad/s, no stop of 0.40 s or less is feasible (README)."""
    return task_states("A", 1, 0, times=[6.25])[0]


def test_beyond_the_bound_exact_and_linear_search(strategies):
    state = peak_speed_state()
    exact = strategies["optimal_exact"].solve(*state, 0.4)
    assert_smallest_beyond_bound(strategies["optimal_exact"], state, exact)
    linear = strategies["linear_search"].solve(*state, 0.4)
    assert linear.feasible and not linear.fallback and linear.stop_time_s > 0.40
    assert linear.stop_time_s == pytest.approx(0.40 + 0.05 * round((linear.stop_time_s - 0.40) / 0.05))
    assert linear.stop_time_s - 0.05 < exact.stop_time_s <= linear.stop_time_s
    static = strategies["static"].solve(*state, 0.4)
    assert static.stop_time_s == 0.40 and not static.feasible  # Approach 3 keeps t_s,wc (paper)
    no_room = make_strategy("optimal_exact", strategies["static"].model, StopTimeParams(t_s_extend_max_s=0.4))
    res = no_room.solve(*state, 0.4)
    assert res.fallback and res.stop_time_s == 0.4 and not res.feasible


def test_make_strategy(model):
    p = StopTimeParams()
    for name in STRATEGY_NAMES:
        assert make_strategy(name, model, p).name == name
    with pytest.raises(ValueError):
        make_strategy("fastest", model, p)
    with pytest.raises(ValueError):
        make_strategy("optimal_exact", model, StopTimeParams(friction="gaz"))  # model has friction none
    with pytest.raises(ValueError):
        make_strategy("static", model, StopTimeParams(t_s_min_s=0.5))
    with pytest.raises(ValueError):
        make_strategy("linear_search", model, StopTimeParams(linear_set_s=(0.2, 0.1)))


def test_optimal_exact_is_the_smallest_feasible_stop_time(strategies, states):
    exact = strategies["optimal_exact"]
    for state in states[:8]:
        res = exact.solve(*state, 0.4)
        ok = feasible_on_grid(exact, state)
        if not ok.any():  # beyond the paper's bound: the smallest feasible t_s up to t_s_extend_max_s
            assert_smallest_beyond_bound(exact, state, res)
            continue
        assert res.feasible and not res.fallback
        assert exact.checker.ratios(*state, res.stop_time_s).max() <= 1.0  # never infeasible
        first = GRID[np.argmax(ok)]
        # the smallest feasible t_s is in (first - 1e-4, first]; the result is within tolerance_s above it
        assert abs(res.stop_time_s - first) <= 1e-4 + 1e-9
        # trajectory and result agree
        assert res.trajectory.stop_time_s == res.stop_time_s
        assert np.allclose(res.trajectory.state(0.0)[1], state[1])
        assert res.binding.split()[0] in (
            "position",
            "velocity",
            "acceleration",
            "jerk",
            "torque",
            "torque_rate",
        )


def test_optimal_exact_with_friction_and_exact_mode():
    for friction, mode in (("gaz", "sampled"), ("none", "exact")):
        model = PandaModel(friction=friction)
        exact = make_strategy(
            "optimal_exact", model, StopTimeParams(friction=friction, feasibility_mode=mode)
        )
        for state in task_states("A", 2, 21) + task_states("B", 1, 22):
            res = exact.solve(*state, 0.4)
            ok = feasible_on_grid(exact, state)
            if not ok.any():
                assert_smallest_beyond_bound(exact, state, res)
                continue
            first = GRID[np.argmax(ok)]
            assert res.feasible and abs(res.stop_time_s - first) <= 1e-4 + 1e-9


def test_previous_stop_time_term(model, states):
    """w1 < w0: t_s,prev never matters; w1 > w0: the optimum of J over the feasible grid points."""
    default = make_strategy("optimal_exact", model, StopTimeParams())
    sticky = make_strategy("optimal_exact", model, StopTimeParams(w0=1e5, w1=1e6))
    for state in states[:4]:
        base = default.solve(*state, 0.4)
        if base.fallback or base.stop_time_s > 0.4:  # nothing feasible within the bounds
            continue
        assert default.solve(*state, 0.01).stop_time_s == pytest.approx(base.stop_time_s)
        ok = feasible_on_grid(sticky, state)
        for prev in (0.3, max(base.stop_time_s * 0.5, 0.01), 0.4):
            res = sticky.solve(*state, prev)
            assert res.feasible
            cost = 1e5 * GRID + 1e6 * np.abs(GRID - prev)
            best = cost[ok].min()
            assert 1e5 * res.stop_time_s + 1e6 * abs(res.stop_time_s - prev) <= best + 1.1e6 * 1e-4
            if sticky.checker.ratios(*state, prev).max() <= 1.0:
                assert res.stop_time_s == pytest.approx(prev)  # sticks at the previous t_s


def test_optimal_ipopt_agrees_with_optimal_exact(model, strategies, states):
    """Same sampled constraint set: exact is never later than ipopt by more than 1e-3 s."""
    exact = strategies["optimal_exact"]
    converged = make_strategy("optimal_ipopt", model, StopTimeParams(ipopt_max_iter=100))
    paper = strategies["optimal_ipopt"]  # max_iter 7
    compared = 0
    for state in states:
        e = exact.solve(*state, 0.4)
        for ipopt in (converged, paper):
            r = ipopt.solve(*state, e.stop_time_s)
            if r.fallback:
                assert r.stop_time_s == 0.4 and "ipopt" in r.reason
                continue
            compared += 1
            assert r.feasible and exact.checker.ratios(*state, r.stop_time_s).max() <= 1.0
            assert e.stop_time_s <= r.stop_time_s + 1e-3
            assert abs(e.stop_time_s - r.stop_time_s) < 1e-3  # both find the same optimum here
    assert compared >= len(states) // 2


def test_linear_search(strategies, states):
    ls = strategies["linear_search"]
    for state in states[:6]:
        res = ls.solve(*state, 0.4)
        feasible = [ls.checker.ratios(*state, T).max() <= 1.0 for T in ls.params.linear_set_s]
        if any(feasible):
            assert res.stop_time_s == ls.params.linear_set_s[feasible.index(True)] and not res.fallback
        else:  # the set continued with its spacing beyond t_s,max
            assert not res.fallback and res.feasible and res.stop_time_s > 0.4
            assert ls.checker.ratios(*state, res.stop_time_s - 0.05).max() > 1.0
    custom = make_strategy("linear_search", ls.model, StopTimeParams(linear_set_s=(0.3, 0.4)))
    q, dq, ddq = states[0]
    assert custom.solve(q, np.zeros(7), np.zeros(7), 0.4).stop_time_s == 0.3


def test_static(strategies, states):
    for state in states[:3]:
        res = strategies["static"].solve(*state, 0.1)
        assert res.stop_time_s == 0.4 and not res.fallback and res.trajectory.stop_time_s == 0.4


def test_fallback_when_no_stop_is_feasible(model, states):
    """The paper's check (exempt_initial_state false): nothing from a state beyond the scaled limits."""
    paper = StopTimeParams(exempt_initial_state=False)
    q = states[0][0]
    dq = np.zeros(7)
    dq[4] = 2.2  # within Table II (2.61) but above 0.8 x 2.61 rad/s: no stop meets the scaled limits
    for name in ("optimal_exact", "optimal_ipopt", "linear_search"):
        res = make_strategy(name, model, paper).solve(q, dq, np.zeros(7), 0.2)
        assert res.fallback and res.stop_time_s == 0.4 and not res.feasible
        assert "t_s,wc" in res.reason
        assert res.binding.endswith("joint 5")


@pytest.mark.parametrize("name", STRATEGY_NAMES)
def test_bad_input_raises_invalid_state(strategies, states, name):
    strategy = strategies[name]
    q, dq, ddq = states[0]
    bad = [
        (np.full(7, np.nan), dq, ddq, 0.2),
        (q, np.r_[np.inf, dq[1:]], ddq, 0.2),
        (q[:5], dq, ddq, 0.2),
        (q, dq, np.zeros((7, 1)), 0.2),
        (np.r_[q[:3], 0.5, q[4:]], dq, ddq, 0.2),  # joint 4 above its upper limit -0.0698 rad
        (q, np.r_[dq[:6], 3.0], ddq, 0.2),  # joint 7 beyond 2.61 rad/s
        (q, dq, ddq, float("nan")),
        (q, dq, ddq, None),
    ]
    for args in bad:
        with pytest.raises(InvalidStateError):
            strategy.solve(*args)


def mid_stop_states(model, strategy, task: str) -> list:
    """States of stops planned from the peak-speed instants of a task, sampled 10-40 % into the stop (the
    stop's deceleration peaks there, beyond the 0.8-scaled acceleration limit for the fastest joints)."""
    out = []
    for state in task_states(task, 0, 0, times=[1.25, 3.75, 6.25, 8.75]):
        stop = strategy.solve(*state, 0.4).trajectory
        for u in (0.1, 0.2, 0.3, 0.4):
            q, dq, ddq = stop.state(u * stop.stop_time_s)
            out.append((q, dq, ddq))
    return out


def resume_states(model) -> list:
    """A resume ramp's state: the robot accelerating at 0.9 x Table II on every joint from a low speed."""
    q = np.array(WAYPOINTS["A"][1])
    limits = model.limits
    return [(q, 0.3 * limits.dq_max * s, 0.9 * limits.ddq_max * s) for s in (1.0, -1.0)]


@pytest.mark.parametrize("task", ["A", "B"])
@pytest.mark.parametrize("name", ["optimal_exact", "linear_search"])
def test_replanning_from_beyond_the_scaled_limits_is_feasible(model, strategies, task, name):
    """Mid-stop and mid-resume states exceed 0.8 x Table II; the stop from them is planned (not a t_s,wc
    fallback), meets the scaled limits wherever t_s can change them, and never exceeds its own start."""
    strategy = strategies[name]
    states = mid_stop_states(model, strategies["optimal_exact"], task) + resume_states(model)
    beyond = 0
    for q, dq, ddq in states:
        plain = strategy.checker.ratios(q, dq, ddq, 0.4)
        beyond += int(plain[[1, 2, 4]].max() > 1.0 or plain[:, 0].max() > 1.0)
        res = strategy.solve(q, dq, ddq, 0.2)
        assert res.feasible and not res.fallback, res.reason
        traj = res.trajectory
        t = np.linspace(0.0, traj.stop_time_s, 201)
        _, v, a = traj.state(t)
        lim = model.limits.scaled(0.8)
        assert np.all(np.abs(v) <= np.maximum(lim.dq_max, np.abs(dq)) * (1 + 1e-6) + 1e-9)
        assert np.all(np.abs(a[10:]) <= np.maximum(lim.ddq_max, np.abs(ddq)) * 1.05)
    assert beyond >= 2  # the sample has states the paper's check cannot plan from


def test_replanning_keeps_the_paper_check_within_the_limits(strategies, states):
    """A state within the scaled limits is planned exactly as before (no relaxation)."""
    paper = make_strategy(
        "optimal_exact", strategies["static"].model, StopTimeParams(exempt_initial_state=False)
    )
    for state in states[:6]:
        assert (
            strategies["optimal_exact"].solve(*state, 0.2).stop_time_s == paper.solve(*state, 0.2).stop_time_s
        )
