"""Executor and arm through the offline stepping API: nominal task, stops, resumes, faults, watchdog."""

from __future__ import annotations

import numpy as np
import pytest

from panda_sim_bridge.arm import ArmConfig
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.segments import MODES
from panda_sim_bridge.sim_step import RobotSim, Trace
from panda_sim_bridge.stops import StopRequest, StopRequestError
from panda_sim_bridge.tasks import load_task
from ssm_supervisor.quintic import Quintic
from ssm_supervisor.robot_model import load_limits

LIMITS = load_limits()
DT = 0.001
PERIOD_TICKS = 50  # supervisor at 20 Hz
T_R = 0.05  # reaction time t_r (docs/parameters.md "Supervisory controller")
T_S_WC = 0.40


def mode_is(trace: Trace, name: str) -> np.ndarray:
    return trace.mode == MODES.index(name)


def fd_within_limits(q: np.ndarray) -> bool:
    """Finite differences of commanded positions (as libfranka computes them) within Table II."""
    v = np.diff(q, axis=0) / DT
    a = np.diff(v, axis=0) / DT
    j = np.diff(a, axis=0) / DT
    return bool(
        (np.abs(v) <= LIMITS.dq_max).all()
        and (np.abs(a) <= LIMITS.ddq_max).all()
        and (np.abs(j) <= LIMITS.dddq_max).all()
    )


def stop_from_window(sim: RobotSim, stop_time_s: float) -> tuple[Quintic, float]:
    """What the supervisor does at t0: predict the state at t0 + t_r on the reference and plan the stop."""
    w = sim.reference_window()
    j = int(round(T_R / 0.005))
    zero = np.zeros(7)
    return Quintic.between((w.q[j], w.dq[j], w.ddq[j]), (w.q[j], zero, zero), stop_time_s), float(
        w.times_s[j]
    )


def drive(sim: RobotSim, max_time_s: float, stops=(), not_clear=(), silent=(), after_step=None) -> Trace:
    """Run like the cell: a status every 50 ms (clear unless inside a ``not_clear`` interval, none inside a
    ``silent`` interval), stops pushed at given ticks as (tick, stop_time_s) or (tick, StopRequest)."""
    stops = dict(stops)
    traces = []
    end = int(round(max_time_s / DT))
    while sim.tick < end and not sim.done:
        k = sim.tick
        t = k * DT
        if k % PERIOD_TICKS == 0 and not any(a <= t < b for a, b in silent):
            sim.push_status(not any(a <= t < b for a, b in not_clear), t)
        if k in stops:
            spec = stops[k]
            if isinstance(spec, StopRequest):
                sim.push_stop(spec)
            else:
                sim.push_stop(*stop_from_window(sim, spec))
        n = 1 if after_step is not None else PERIOD_TICKS - k % PERIOD_TICKS
        n = min([n, end - k] + [kk - k for kk in stops if kk > k])
        traces.append(sim.advance(n, record=True))
        if after_step is not None:
            after_step(sim)
    return Trace(*(np.concatenate([getattr(tr, f) for tr in traces]) for f in Trace.__dataclass_fields__))


def on_nominal_path(trace: Trace, task, mask: np.ndarray) -> float:
    """Largest distance of the commanded positions from the nominal path at their nominal time."""
    q_path = task.evaluate(trace.nominal_time_s[mask], order=0)[0]
    return float(np.abs(trace.q_cmd[mask] - q_path).max())


# ----- nominal task -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["test_A", "test_B"])
def test_nominal_task_takes_30_s_through_every_waypoint(name: str) -> None:
    sim = RobotSim(name)
    trace = drive(sim, 40.0)
    task = sim.task
    status = sim.status()
    assert status.done and status.state_name == "done" and status.error == ""
    assert status.elapsed_s == pytest.approx(30.0, abs=DT)  # T-TIME within one period
    assert sim.violation is None and fd_within_limits(trace.q_cmd)
    assert status.stops == status.watchdog_stops == status.late_stops == 0
    # through every waypoint, at rest, at the knot times (ticks fall exactly on the 2.5 s knots)
    for s_knot, q_wp in zip(task.knots_s[1:], task.path_points[1:], strict=True):
        k = int(np.argmin(np.abs(trace.time_s - s_knot)))
        np.testing.assert_allclose(trace.q[k], q_wp, atol=1e-9)
        assert np.abs(trace.dq[k]).max() < 1e-9
    assert on_nominal_path(trace, task, mode_is(trace, "running")) < 1e-12


# ----- stop and resume ----------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_stop_at_an_arbitrary_time_rests_on_the_path_and_the_task_resumes(mode: str) -> None:
    sim = RobotSim("test_A", mode)
    t_s = 0.30  # feasible at this state (the q_f = q_i stop needs about 0.26 s at Table II here)
    start = 7.1234  # not on the 1 ms grid
    request = StopRequest(start, t_s, source="supervisor")
    clear_at = 8.0
    trace = drive(sim, 45.0, stops=[(7050, request)], not_clear=[(7.05, clear_at)])
    task = sim.task
    assert sim.done and sim.violation is None and fd_within_limits(trace.q_cmd)
    c = sim.executor.counters
    assert (c.stops, c.late_stops, c.watchdog_stops, c.resumes, c.adjusted_stops) == (1, 0, 0, 1, 0)

    q_i = task.state(start)[0]  # where the stop starts: on the path at s_i = its start time
    stopping = mode_is(trace, "stopping")
    t_first_stop = trace.time_s[stopping][0]
    assert start < t_first_stop <= start + DT  # switched exactly at the start time
    rest = (trace.time_s >= start + t_s) & (trace.time_s < clear_at)
    assert rest.any() and mode_is(trace, "stopped")[rest].all()
    np.testing.assert_allclose(trace.q_cmd[rest], np.broadcast_to(q_i, trace.q_cmd[rest].shape), atol=1e-12)
    assert not trace.dq_cmd[rest].any()  # at rest within t_s after the start time, at q_f = q_i
    if mode == "kinematic":
        assert not trace.dq[rest].any()
    else:
        assert np.abs(trace.dq[rest][-1]).max() < 1e-3 and sim.max_tracking_error_rad < 1e-3
    assert np.allclose(trace.nominal_time_s[rest], start)  # the executor keeps s_i

    moving = mode_is(trace, "running") | mode_is(trace, "resuming")
    assert on_nominal_path(trace, task, moving) < 1e-9  # resumed along the same path
    ramp = sim.executor.last_resume.ramp
    t_resume = trace.time_s[mode_is(trace, "resuming")][0] - DT
    expected = 30.0 + (t_resume - start) + 0.5 * ramp.duration_s  # time lost: stop + rest + half the ramp
    assert sim.status().elapsed_s == pytest.approx(expected, abs=2 * DT)


def test_stop_from_the_supervisor_prediction_matches_the_commanded_state() -> None:
    sim = RobotSim("test_A")
    drive(sim, 20.0, stops=[(12000, 0.30)], not_clear=[(12.0, 12.6)])
    c = sim.executor.counters
    assert c.stops == 1 and c.late_stops == 0 and c.max_start_mismatch_rad < 1e-12
    assert sim.violation is None


def test_late_stop_starts_at_once_and_is_counted() -> None:
    sim = RobotSim("test_A")
    late = StopRequest(4.0, 0.35)  # arrives at 4.02 s: 20 ms after its start time
    trace = drive(sim, 36.0, stops=[(4020, late)], not_clear=[(4.0, 5.0)])
    c = sim.executor.counters
    assert c.late_stops == 1 and c.max_lateness_s == pytest.approx(0.02, abs=1e-9)
    assert trace.time_s[mode_is(trace, "stopping")][0] == pytest.approx(4.021)  # the very next tick
    assert sim.violation is None and fd_within_limits(trace.q_cmd) and sim.done


def test_infeasible_stop_time_is_raised_to_stay_within_the_limits() -> None:
    sim = RobotSim("test_A")
    trace = drive(sim, 36.0, stops=[(3650, StopRequest(3.7, 0.05))], not_clear=[(3.65, 4.5)])
    c = sim.executor.counters
    assert c.adjusted_stops == 1 and sim.violation is None and fd_within_limits(trace.q_cmd)


def test_stop_while_resuming_starts_from_the_current_state() -> None:
    sim = RobotSim("test_A")
    # first stop at 5.2 s, cleared at 6.0 s (resume ramp of 0.5 s), second stop during the ramp
    stops = [(5150, StopRequest(5.2, 0.35)), (6100, StopRequest(6.2, 0.30))]
    trace = drive(sim, 40.0, stops=stops, not_clear=[(5.15, 6.0), (6.1, 7.0)])
    c = sim.executor.counters
    assert c.stops == 2 and c.resumes == 2 and sim.violation is None and fd_within_limits(trace.q_cmd)
    rest2 = (trace.time_s > 6.5) & (trace.time_s < 7.0)
    s2 = trace.nominal_time_s[rest2]
    assert np.ptp(s2) == 0.0 and 5.2 < s2[0] < 5.45  # it rests on the path, a little past the first stop
    np.testing.assert_allclose(trace.q_cmd[rest2][0], sim.task.state(s2[0])[0], atol=1e-12)
    assert sim.done


def test_stop_while_stopping_is_ignored() -> None:
    sim = RobotSim("test_A")
    stops = [(3000, StopRequest(3.05, 0.35)), (3100, StopRequest(3.15, 0.30))]
    drive(sim, 36.0, stops=stops, not_clear=[(3.0, 4.0)])
    c = sim.executor.counters
    assert c.stops == 1 and c.ignored_stops == 1 and sim.done


def test_reference_window_includes_a_pending_stop_and_is_what_gets_commanded() -> None:
    sim = RobotSim("test_A")
    window = {}

    def grab(s: RobotSim) -> None:
        if s.tick == 9001:
            window["w"] = s.reference_window()

    trace = drive(
        sim, 36.0, stops=[(9000, StopRequest(9.1234, 0.3))], not_clear=[(9.0, 10.0)], after_step=grab
    )
    w = window["w"]
    assert w.q.shape == (51, 7) and w.times_s[0] == pytest.approx(9.001)
    assert w.times_s[-1] - w.times_s[0] == pytest.approx(0.25)
    idx = np.searchsorted(trace.time_s, w.times_s - 1e-9)
    np.testing.assert_allclose(trace.q_cmd[idx], w.q, atol=1e-12)
    np.testing.assert_allclose(trace.dq_cmd[idx], w.dq, atol=1e-12)
    np.testing.assert_allclose(trace.ddq_cmd[idx], w.ddq, atol=1e-9)


# ----- infeasible commands ------------------------------------------------------------------------
def test_position_jump_puts_the_robot_in_error_and_holds_it() -> None:
    sim = RobotSim("test_A")
    drive(sim, 2.0)
    q_before = sim.joint_state().position
    bad = sim.command()[0].copy()
    bad[3] += 0.05
    sim.inject_command(bad)
    sim.advance(100)
    status = sim.status()
    assert sim.in_error and status.state_name == "error" and not status.done
    assert "velocity_limits_violation" in status.error and "joint 4" in status.error
    assert sim.violation.kind == "velocity" and sim.violation.joint == 4 and sim.violation.value > 40.0
    js = sim.joint_state()
    np.testing.assert_allclose(js.position, q_before)  # held where it was, velocity 0
    assert not js.velocity.any()
    sim.push_stop(StopRequest(sim.time_s + 0.05, 0.2))  # inputs after the error do not crash anything
    sim.push_status(True, sim.time_s)
    sim.advance(100)
    assert sim.in_error and np.allclose(sim.joint_state().position, q_before)


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_over_limit_velocity_is_reported_on_the_right_joint(mode: str) -> None:
    sim = RobotSim("test_A", mode)
    drive(sim, 0.5)
    q, dq, _ = sim.command()
    # a smooth velocity ramp of joint 1 to 2.5 rad/s (> 2.175) in 0.6 s: acceleration and jerk stay legal
    ramp_q = Quintic.between(
        (q, dq, np.zeros(7)), (q + 0.75 * np.eye(7)[0], 2.5 * np.eye(7)[0], np.zeros(7)), 0.6
    )
    for k in range(1, 601):
        qc, dqc, ddqc = ramp_q.state(k * DT)
        sim.inject_command(qc, dqc, ddqc)
        sim.step()
        if sim.in_error:
            break
    v = sim.violation
    assert sim.in_error and v is not None and v.kind == "velocity" and v.joint == 1
    assert 2.175 < v.value < 2.2
    frozen = sim.joint_state().position
    sim.advance(50)
    np.testing.assert_allclose(sim.joint_state().position, frozen)
    assert not sim.joint_state().velocity.any()


def test_malformed_stop_request_is_a_clear_error() -> None:
    with pytest.raises(StopRequestError):
        StopRequest(1.0, -0.2)
    with pytest.raises(StopRequestError):
        StopRequest(float("nan"), 0.2)
    with pytest.raises(StopRequestError):
        StopRequest(1.0, 0.2, q_i=np.zeros((2, 3)))
    with pytest.raises(StopRequestError):  # a state of another robot (3 joints instead of the Panda's 7)
        RobotSim("test_A").executor.push_stop(StopRequest(1.0, 0.2, q_i=np.zeros(3)))


# ----- watchdog -----------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_watchdog_stops_the_robot_when_statuses_stop(mode: str) -> None:
    sim = RobotSim("test_A", mode)
    last = 3.0  # last status at 3.0 s; the one due at 3.05 s never comes
    trace = drive(sim, 45.0, silent=[(last + 0.01, 5.0)])
    c = sim.executor.counters
    assert c.watchdog_stops == 1 and c.stops == 1 and c.adjusted_stops == 0 and sim.violation is None
    first_missed = last + 0.05
    stopping = trace.time_s[mode_is(trace, "stopping")]
    assert stopping[0] == pytest.approx(last + 0.1)  # two periods without a status: stop from that instant
    at_rest = trace.time_s >= first_missed + T_R + T_S_WC
    silent = at_rest & (trace.time_s < 5.0)
    assert mode_is(trace, "stopped")[silent].all() and not trace.dq_cmd[silent].any()
    if mode == "kinematic":
        assert not trace.dq[silent].any()
    else:
        assert np.abs(trace.dq[silent][-1]).max() < 1e-3
    # on the path, and it resumes once statuses are back (clear) and finishes the task
    moving = mode_is(trace, "running") | mode_is(trace, "resuming")
    assert on_nominal_path(trace, sim.task, moving) < 1e-9
    assert sim.done and c.resumes == 1


def test_watchdog_stop_at_high_speed_is_lengthened_to_stay_feasible() -> None:
    # at 6.1 s joint 5 moves at 1.5 rad/s: the q_f = q_i quintic needs more than t_s,wc = 0.40 s there
    sim = RobotSim("test_A")
    trace = drive(sim, 8.0, silent=[(6.01, 8.0)])
    c = sim.executor.counters
    assert c.watchdog_stops == 1 and c.adjusted_stops == 1
    assert sim.violation is None and fd_within_limits(trace.q_cmd) and sim.mode == "stopped"


def test_waiting_robot_does_not_start_without_the_supervisor() -> None:
    sim = RobotSim("test_A")
    sim.advance(1000)
    status = sim.status()
    assert status.state_name == "stopped" and status.elapsed_s == 0.0 and status.stops == 0
    np.testing.assert_allclose(sim.joint_state().position, sim.task.q_start)


def test_missing_stop_trajectory_after_a_stop_status_stops_the_robot() -> None:
    sim = RobotSim("test_A")
    trace = drive(sim, 5.0, not_clear=[(2.0, 5.0)])  # "not clear" but no stop trajectory ever arrives
    c = sim.executor.counters
    assert c.watchdog_stops == 1 and sim.mode == "stopped" and sim.violation is None
    assert trace.time_s[mode_is(trace, "stopping")][0] == pytest.approx(2.1)


def test_watchdog_can_be_disabled_for_a_bare_run() -> None:
    config = ExecutorConfig(
        watchdog_timeout_s=None, missing_stop_timeout_s=None, wait_for_clear_to_start=False
    )
    sim = RobotSim(load_task("test_B"), executor_config=config)
    sim.advance(30000)
    assert sim.done and sim.status().elapsed_s == pytest.approx(30.0)


def test_dynamic_arm_with_friction_mismatch_tracks_and_reports_the_error() -> None:
    config = ArmConfig(mode="dynamic", plant_friction="gaz", controller_friction="none")
    sim = RobotSim("test_A", arm_config=config)
    drive(sim, 3.0)
    err = sim.max_tracking_error_rad
    assert 1e-4 < err < 0.05 and sim.status().tracking_error_rad >= 0.0 and sim.violation is None
