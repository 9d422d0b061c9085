"""Executor time scaling (issue 14): the speed override alpha, its bounds, stops and the watchdog."""

from __future__ import annotations

import math

import numpy as np
import pytest

from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.scaled import DEFAULT_LIMITS
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_supervisor.robot_model import PandaModel, load_limits
from ssm_supervisor.time_scaling import AlphaTransition, retarget, within_limits

FACTOR = 0.8  # lab code toll: the scaled trajectory must stay within 0.8 x Table II (issue 14)
DT = 0.001


@pytest.fixture(scope="module")
def model():
    return PandaModel()


def free_config(**kw) -> ExecutorConfig:
    base = dict(
        watchdog_timeout_s=None,
        missing_stop_timeout_s=None,
        wait_for_clear_to_start=False,
        speed_override=True,
        override_timeout_s=None,
    )
    base.update(kw)
    return ExecutorConfig(**base)


def worst_instants(task) -> dict[str, float]:
    """Nominal times of the peak speed (largest |q'| / dq_max) and of the least acceleration headroom for a
    rate change ((0.8 ddq_max - |q''|) / |q'|, where alpha_dot binds)."""
    lim = load_limits()
    s = np.arange(0.0, task.duration_s, 0.001)
    _, q1, q2, _ = task.evaluate(s, 3)
    speed = (np.abs(q1) / lim.dq_max).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        headroom = np.where(np.abs(q1) > 1e-9, (FACTOR * lim.ddq_max - np.abs(q2)) / np.abs(q1), np.inf).min(
            axis=1
        )
    return {"peak_speed": float(s[np.argmax(speed)]), "least_headroom": float(s[np.argmin(headroom)])}


def use_of_limits(trace, model) -> dict[str, float]:
    """Highest |value| / (0.8 x Table II) of the commands sampled at 1 kHz (finite differences as the arm's
    libfranka-like monitor; torque by RNEA, torque rate as its backward difference)."""
    lim = load_limits()
    q = trace.q_cmd
    v = np.diff(q, axis=0) / DT
    a = np.diff(v, axis=0) / DT
    j = np.diff(a, axis=0) / DT
    tau = model.rnea_batch_unchecked(trace.q_cmd, trace.dq_cmd, trace.ddq_cmd)
    dtau = np.diff(tau, axis=0) / DT
    return {
        "velocity": float((np.abs(v) / (FACTOR * lim.dq_max)).max()),
        "acceleration": float((np.abs(a) / (FACTOR * lim.ddq_max)).max()),
        "jerk": float((np.abs(j) / (FACTOR * lim.dddq_max)).max()),
        "torque": float((np.abs(tau) / (FACTOR * lim.tau_max)).max()),
        "torque_rate": float((np.abs(dtau) / (FACTOR * lim.dtau_max)).max()),
    }


@pytest.mark.parametrize("task_name", ["test_A", "test_B"])
@pytest.mark.parametrize("instant", ["peak_speed", "least_headroom"])
def test_full_slow_down_and_speed_up_at_the_worst_instants_stay_within_0p8_table_ii(
    task_name, instant, model
):
    """1 -> 0 at the worst instant, then a reversal 0 -> 1 half-way (the largest alpha_ddot), then 1 -> 0.3:
    every sampled command stays within 0.8 x Table II, and the path is the nominal one."""
    task = load_task(task_name)
    s_star = worst_instants(task)[instant]
    start = max(s_star - 0.05, 0.0)
    sim = RobotSim(task, executor_config=free_config(), start_s=start)
    sim.push_override(0.0, 0.05)  # the slow-down starts at s_star
    traces = [sim.advance(300, record=True)]
    sim.push_override(1.0)  # reversal while decelerating
    traces.append(sim.advance(700, record=True))
    sim.push_override(0.3)
    traces.append(sim.advance(800, record=True))
    assert not sim.in_error, sim.violation
    trace = type(traces[0])(
        *(np.concatenate([getattr(t, f) for t in traces]) for f in traces[0].__dataclass_fields__)
    )
    use = use_of_limits(trace, model)
    assert max(use.values()) <= 1.0, use
    q_path = task.evaluate(trace.nominal_time_s, 0)[0]
    assert np.abs(trace.q_cmd - q_path).max() < 1e-9
    assert sim.executor.counters.stops == 0  # slow-downs are not stops (R-STOPS)


def test_transitions_respect_the_alpha_bounds_exactly():
    lim = DEFAULT_LIMITS
    rng = np.random.default_rng(3)
    current = AlphaTransition.constant(0.0, 0.0, 1.0)
    t = 0.0
    for _ in range(200):
        t += float(rng.uniform(0.0, 0.3))
        current = retarget(current, t, float(rng.uniform(0.0, 1.0)), lim)
        assert within_limits(current.coeffs, current.duration_s, lim) or current.duration_s == 0.0
        ts = np.linspace(current.t_start_s, current.t_end_s, 101)
        a, ad, add = current.state(ts)
        assert (a >= -1e-9).all() and (a <= 1 + 1e-9).all()
        assert np.abs(ad).max() <= lim.rate_max_1_s + 1e-9
        assert np.abs(add).max() <= lim.accel_max_1_s2 + 1e-9


def test_path_time_is_the_integral_of_alpha():
    tr = retarget(AlphaTransition.constant(0.0, 2.0, 1.0), 0.1, 0.2, DEFAULT_LIMITS)
    ts = np.linspace(0.1, 1.5, 14001)
    a = tr.state(ts)[0]
    numeric = 2.0 + 0.1 + np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(ts))))
    assert np.abs(tr.path_time(ts) - numeric).max() < 1e-7


def test_reference_window_is_the_scaled_future():
    sim = RobotSim("test_A", executor_config=free_config(), start_s=6.0)
    sim.push_override(0.4, 0.05)
    window = sim.reference_window()
    trace = sim.advance(250, record=True)
    assert np.abs(window.q[1:] - trace.q_cmd[4::5]).max() < 1e-12
    assert np.abs(window.dq[1:] - trace.dq_cmd[4::5]).max() < 1e-12


def test_preview_matches_what_is_commanded():
    sim = RobotSim("test_B", executor_config=free_config(), start_s=3.0)
    sim.push_override(0.5, 0.05)
    preview = sim.scaling_preview()
    trace = sim.advance(400, record=True)
    assert np.abs(preview.path_time(trace.time_s) - trace.nominal_time_s).max() < 1e-12


def test_stop_from_a_scaled_state_rests_on_the_path_and_resumes():
    task = load_task("test_A")
    sim = RobotSim(task, executor_config=free_config(), start_s=5.0)
    sim.push_override(0.5, 0.05)
    sim.advance(200)
    sim.push_stop(_stop(sim, 0.4), start_time_s=sim.time_s + 0.05)
    sim.advance(50)
    s_i = sim.executor.nominal_time_s
    sim.advance(500)
    assert sim.mode == "stopped"
    assert np.abs(sim.command()[0] - task.state(s_i)[0]).max() < 1e-9
    assert sim.executor.counters.stops == 1
    sim.push_status(True, sim.time_s)
    sim.advance(3000)
    assert sim.mode == "running" and not sim.in_error
    assert sim.status().speed_override == pytest.approx(0.5)  # back to the commanded override after the ramp


def _stop(sim, t_s):
    """A stop of t_s from the last commanded state (the executor re-plans it from its own state at the start)."""
    from ssm_supervisor.stop_trajectory import StopTrajectory

    return StopTrajectory.plan(*sim.command(), t_s)


def test_nan_override_clamps_to_zero_with_a_reason():
    sim = RobotSim("test_A", executor_config=free_config(), start_s=6.0)
    sim.push_override(math.nan)
    sim.advance(1000)
    status = sim.status()
    assert status.speed_override == 0.0 and "NaN" in status.override_note
    assert np.linalg.norm(sim.command()[1]) < 1e-9  # at rest on the path
    sim.push_override(7.0)
    sim.advance(10)
    assert "outside [0, 1]" in sim.status().override_note


def test_missing_override_stops_the_robot():
    sim = RobotSim("test_A", executor_config=free_config(override_timeout_s=0.1), start_s=6.0)
    sim.push_override(0.7)
    sim.advance(100)  # the deadline: 0.1 s after the last override
    assert sim.mode == "stopping"
    assert sim.executor.counters.watchdog_stops == 1
    sim.advance(1000)
    sim.push_status(True, sim.time_s)
    sim.advance(100)
    assert sim.mode == "stopped"  # a clear status alone does not resume without a fresh override
    sim.push_override(1.0)
    sim.push_status(True, sim.time_s)
    sim.advance(1)
    assert sim.mode in ("resuming", "running")


def test_override_ignored_without_speed_override():
    sim = RobotSim("test_A", executor_config=free_config(speed_override=False), start_s=6.0)
    sim.push_override(0.0)
    sim.advance(500)
    assert sim.status().speed_override == 1.0
