"""The scaling preview the sim node publishes for Approach 4 (``panda_sim_bridge.preview``, issue 14)."""

from __future__ import annotations

import numpy as np
import pytest

from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.preview import PreviewCadence, message_fields, path_samples, scaling_preview
from panda_sim_bridge.sim_params import load_sim_params, supervisor_timing
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_supervisor.candidate_window import REFERENCE_STEP_S
from ssm_supervisor.path_preview_msg import preview_horizon_s
from ssm_supervisor.time_scaling import MAX_DURATION_S

HORIZON_S = preview_horizon_s(0.05, 0.05)  # the packaged files: 20 Hz, t_r = 50 ms


def scaled_sim(task: str = "test_A", ticks: int = 3400, **config) -> RobotSim:
    """A running sim following overrides, slowed to 0.4 at ``ticks`` ms, with one more override pending."""
    base = dict(watchdog_timeout_s=None, missing_stop_timeout_s=None, wait_for_clear_to_start=False,
                speed_override=True, override_timeout_s=None)  # fmt: skip
    sim = RobotSim(task, executor_config=ExecutorConfig(**{**base, **config}))
    sim.advance(ticks)
    sim.push_override(0.4, sim.time_s)
    sim.advance(100)  # mid-transition
    sim.push_override(0.7, sim.time_s + 0.05)  # pending: the preview's schedule has a previous
    return sim


def test_the_horizon_is_the_supervisors_largest_ask_from_its_file() -> None:
    timing = supervisor_timing(load_sim_params())
    assert timing.preview_horizon_s == pytest.approx(HORIZON_S)
    # its age (2 periods), t_r + T to the next cycle's command, the longest transition, 2 reference steps
    assert HORIZON_S == pytest.approx(2 * 0.05 + 0.05 + 0.05 + MAX_DURATION_S + 2 * REFERENCE_STEP_S)


@pytest.mark.parametrize("name", ["test_A", "test_B"])
def test_samples_are_the_knots_around_the_horizon(name) -> None:
    task = load_task(name)
    for s0 in (0.0, 1.3, 2.5, 7.49, task.duration_s - 3.0, task.duration_s - 1e-3):
        s, ends = path_samples(task, s0, HORIZON_S)
        assert s.shape[0] >= 2 and np.all(np.diff(s) > 0)
        assert np.all(np.isin(s, task.knots_s))  # every interval is one quintic segment of the task
        assert s[0] <= s0 < s[1]
        assert s[-1] >= min(s0 + HORIZON_S, task.duration_s)
        assert ends == (s[-1] == task.duration_s)
        assert s.shape[0] <= HORIZON_S / np.diff(task.knots_s).min() + 3  # a handful: 6 on Test A


def test_running_preview_is_the_executors_plan_and_the_task_at_the_samples() -> None:
    sim = scaled_sim()
    preview = scaling_preview(sim.executor, HORIZON_S)
    schedule = sim.scaling_preview()
    assert preview.running and preview.time_s == sim.time_s
    for a, b in ((preview.schedule, schedule), (preview.schedule.previous, schedule.previous)):
        assert (a.t_start_s, a.s_start_s, a.duration_s, a.target) == (b.t_start_s, b.s_start_s, b.duration_s,
                                                                      b.target)  # fmt: skip
        assert np.array_equal(a.coeffs, b.coeffs)
    assert preview.schedule.previous is not None  # the pending override of 0.7
    q, dq, ddq = sim.task.evaluate(preview.s, 2)
    assert np.array_equal(preview.q, q) and np.array_equal(preview.dq_ds, dq)
    assert np.array_equal(preview.d2q_ds2, ddq)
    s_now = float(schedule.path_time(sim.time_s))
    assert preview.s[0] <= s_now and preview.s[-1] >= s_now + HORIZON_S


def test_no_preview_when_not_running_or_not_following_overrides() -> None:
    waiting = RobotSim("test_A", executor_config=ExecutorConfig(speed_override=True))
    assert not scaling_preview(waiting.executor, HORIZON_S).running  # stopped, waiting for the first clear
    nominal = scaled_sim(speed_override=False)
    assert not scaling_preview(nominal.executor, HORIZON_S).running
    fields = message_fields(scaling_preview(nominal.executor, HORIZON_S), 1.0)
    assert fields["running"] is False and fields["s"] == [] and fields["schedule"] is None


def test_message_fields_are_on_the_headers_clock_and_row_major() -> None:
    sim = scaled_sim()
    preview = scaling_preview(sim.executor, HORIZON_S)
    fields = message_fields(preview, 1.0)
    t_start, s_start, coeffs, duration, target = fields["schedule"]
    assert t_start == preview.schedule.t_start_s + 1.0 and s_start == preview.schedule.s_start_s
    assert coeffs == preview.schedule.coeffs.tolist() and (duration, target) == (
        preview.schedule.duration_s,
        preview.schedule.target,
    )
    assert fields["previous"][0] == preview.schedule.previous.t_start_s + 1.0
    m = preview.s.shape[0]
    assert (
        len(fields["s"]) == m and len(fields["q"]) == len(fields["dq_ds"]) == len(fields["d2q_ds2"]) == 7 * m
    )
    assert fields["q"][7:14] == preview.q[1].tolist()
    assert message_fields(preview, 0.0)["schedule"][0] == preview.schedule.t_start_s


def test_cadence_publishes_on_change_and_once_per_period() -> None:
    cadence = PreviewCadence(period_ticks=50)
    due = [k for k in range(200) if cadence.due(k, ("running", 0 if k < 120 else 1))]
    assert due == [0, 50, 100, 120, 170]
    cadence = PreviewCadence(period_ticks=50)
    assert cadence.due(0, ("stopped", 0)) and not cadence.due(1, ("stopped", 0))
    assert cadence.due(2, ("resuming", 0))  # a mode change: at once
