"""The scaling preview message as a ``PathPreview`` (``ssm_supervisor.path_preview_msg``, issue 14), and what
the node's input buffer makes of it; the message content is the simulated robot's (``panda_sim_bridge``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.preview import message_fields, scaling_preview
from panda_sim_bridge.scaled import DEFAULT_LIMITS
from panda_sim_bridge.sim_step import RobotSim
from ssm_supervisor import input_buffer as ib
from ssm_supervisor import path_preview_msg as pm
from ssm_supervisor.candidate_window import PathPreview, candidate_reference
from ssm_supervisor.time_scaling import retarget

PERIOD_S = T_R_S = 0.05
HORIZON_S = pm.preview_horizon_s(PERIOD_S, T_R_S)
# the Hermite quintics of the knot samples are the task's segments: equal to rounding (measured 1e-14)
TOL_Q, TOL_DQ, TOL_DDQ = 1e-10, 1e-10, 1e-9


def scaled_sim(task: str, ticks: int) -> RobotSim:
    """A running sim following overrides, mid-way from 1 to 0.4, with 0.7 pending (a previous schedule)."""
    config = ExecutorConfig(watchdog_timeout_s=None, missing_stop_timeout_s=None, wait_for_clear_to_start=False,
                            speed_override=True, override_timeout_s=None)  # fmt: skip
    sim = RobotSim(task, executor_config=config)
    sim.advance(ticks)
    sim.push_override(0.4, sim.time_s)
    sim.advance(100)
    sim.push_override(0.7, sim.time_s + T_R_S)
    return sim


def convert(sim: RobotSim, offset_s: float = 0.0, status_s: float = 0.0, **changes) -> pm.PreviewSample:
    """The sim's preview through the message fields and back (the node's two conversions, without DDS)."""
    f = {**message_fields(scaling_preview(sim.executor, HORIZON_S), offset_s), **changes}
    return pm.preview_sample(sim.time_s + offset_s, f["running"], status_s, f["schedule"], f["previous"], f["s"],
                             f["q"], f["dq_ds"], f["d2q_ds2"], f["path_ends"], sim.limits.nq)  # fmt: skip


@pytest.mark.parametrize("task, ticks", [("test_A", 3400), ("test_A", 20000), ("test_B", 25000)])
def test_converted_preview_reproduces_the_task_and_the_schedule(task, ticks) -> None:
    sim = scaled_sim(task, ticks)
    sample = convert(sim)
    assert not sample.error and sample.running
    preview, schedule = sample.preview, sim.scaling_preview()
    # the schedule exactly: the same floats, the same polynomial evaluation
    for a, b in ((preview.schedule, schedule), (preview.schedule.previous, schedule.previous)):
        assert (a.t_start_s, a.s_start_s, a.duration_s, a.target) == (b.t_start_s, b.s_start_s, b.duration_s,
                                                                      b.target)  # fmt: skip
        assert np.array_equal(a.coeffs, b.coeffs)
    t = sim.time_s + np.linspace(0.0, 12.0, 2401)
    assert np.array_equal(preview.schedule.path_time(t), schedule.path_time(t))
    assert np.array_equal(np.array(preview.schedule.state(t)), np.array(schedule.state(t)))
    # the path within the stated tolerance over the whole horizon (and past the task's end)
    path = preview.path
    s = np.linspace(float(schedule.path_time(sim.time_s)), path.end_s + (1.0 if path.ends else 0.0), 4001)
    for got, want, tol in zip(path(s), sim.task.evaluate(s, 2), (TOL_Q, TOL_DQ, TOL_DDQ), strict=True):
        assert np.abs(got - want).max() <= tol
    # what speed_scaling asks for at its largest: a candidate slowing to 0 at the latest, over 10.2 s
    t0 = sim.time_s + 2 * PERIOD_S
    slow = retarget(preview.schedule, t0 + T_R_S, 0.0, DEFAULT_LIMITS)
    window_s = HORIZON_S - 2 * PERIOD_S
    live = candidate_reference(preview, slow, t0, window_s)
    direct = candidate_reference(PathPreview(schedule, lambda x: sim.task.evaluate(x, 2)), slow, t0, window_s)
    assert np.abs(live.q - direct.q).max() <= TOL_Q and np.abs(live.ddq - direct.ddq).max() <= TOL_DDQ


def test_times_on_another_clock_shift_the_schedule_only() -> None:
    sim = scaled_sim("test_A", 3400)
    sample = convert(sim, offset_s=1.0)
    t = sim.time_s + np.linspace(0.0, 2.0, 401)
    got = sample.preview.schedule.path_time(t + 1.0)
    assert np.abs(got - sim.scaling_preview().path_time(t)).max() < 1e-12


def test_path_outside_the_samples_is_an_error_unless_the_task_ends_there() -> None:
    sim = scaled_sim("test_A", 3400)
    path = convert(sim).preview.path
    assert not path.ends
    with pytest.raises(pm.PreviewError, match="beyond"):
        path(np.array([path.end_s + 0.01]))
    with pytest.raises(pm.PreviewError, match="before"):
        path(np.array([path.start_s - 0.01]))
    end = convert(scaled_sim("test_A", 25000)).preview.path
    assert end.ends
    q, dq, ddq = end(np.array([end.end_s + 3.0]))
    assert np.array_equal(q[0], sim.task.q_end) and not dq.any() and not ddq.any()


@pytest.mark.parametrize(
    "change, reason",
    [
        (lambda f: {"q": f["q"][:-1]}, "values for"),
        (lambda f: {"dq_ds": [math.nan] + f["dq_ds"][1:]}, "NaN"),
        (lambda f: {"s": f["s"][::-1]}, "not increasing"),
        (lambda f: {"s": f["s"][:1], "q": f["q"][:7], "dq_ds": f["dq_ds"][:7], "d2q_ds2": f["d2q_ds2"][:7]},
         "at least 2"),
        (lambda f: {"schedule": (math.nan, *f["schedule"][1:])}, "NaN"),
        (lambda f: {"schedule": (*f["schedule"][:2], [0.5] * 5, *f["schedule"][3:])}, "coefficients"),
        (lambda f: {"schedule": (*f["schedule"][:4], 1.5)}, "target"),
        (lambda f: {"previous": (*f["previous"][:3], -1.0, f["previous"][4])}, "duration"),
        (lambda f: {"s": [x + 5.0 for x in f["s"]]}, "start at"),  # samples after the preview's path time
    ],
)  # fmt: skip
def test_malformed_or_nan_preview_is_no_preview_with_a_reason(change, reason) -> None:
    sim = scaled_sim("test_A", 3400)
    f = message_fields(scaling_preview(sim.executor, HORIZON_S), 0.0)
    sample = convert(sim, **change(f))
    assert sample.preview is None and reason in sample.error
    preview, why = pm.usable_preview(sample, sim.time_s + 0.01, PERIOD_S, None)
    assert preview is None and "scaling preview ignored" in why


def test_a_cycle_uses_only_a_fresh_preview_with_its_last_override() -> None:
    sim = scaled_sim("test_A", 3400)
    t_p = sim.time_s
    sample = convert(sim, status_s=t_p - 0.02)
    fresh = pm.usable_preview(sample, t_p + 0.03, PERIOD_S, last_status_s=t_p - 0.02)
    assert fresh == (sample.preview, "")
    assert pm.usable_preview(sample, t_p + 0.03, PERIOD_S, last_status_s=None)[0] is sample.preview
    old, why = pm.usable_preview(sample, t_p + 2 * PERIOD_S + 0.01, PERIOD_S, last_status_s=None)
    assert old is None and "ms old" in why
    missed, why = pm.usable_preview(sample, t_p + 0.03, PERIOD_S, last_status_s=t_p)
    assert missed is None and "without the override of the last cycle" in why
    none, why = pm.usable_preview(None, t_p, PERIOD_S, None)
    assert none is None and "no scaling preview" in why
    stopped = pm.PreviewSample(t_p, t_p, running=False)
    assert pm.usable_preview(stopped, t_p + 0.01, PERIOD_S, t_p) == (None, "")  # normal: no warning


def test_input_buffer_passes_the_newest_preview_before_t0() -> None:
    sim = scaled_sim("test_A", 3400)
    t_p = sim.time_s
    buf = ib.InputBuffer(period_s=PERIOD_S)
    older, newer = convert(sim, status_s=t_p - 0.05), convert(sim, status_s=t_p)
    buf.add(ib.PREVIEW, t_p - 0.01, pm.PreviewSample(t_p - 0.01, t_p - 0.05, True, older.preview))
    buf.add(ib.PREVIEW, t_p, newer)
    assert buf.newest_preview_status_s() == t_p
    for sample in buf.select(t_p + PERIOD_S).values():
        buf.install(sample)
    inputs = buf.cycle_inputs(t_p + PERIOD_S, preview=True, last_status_s=t_p)
    assert inputs.path_preview is newer.preview and buf.preview_problem == ""
    assert not inputs.path_preview_missing
    assert buf.cycle_inputs(t_p + PERIOD_S).path_preview is None  # Approaches 1-3: never
    stale = buf.cycle_inputs(t_p + PERIOD_S, preview=True, last_status_s=t_p + PERIOD_S)
    assert stale.path_preview is None and "last cycle" in buf.preview_problem
    assert stale.path_preview_missing  # Approach 4 then holds its last override (speed_scaling)
    buf.install(pm.PreviewSample(t_p + 0.01, t_p, running=False))
    stopped = buf.cycle_inputs(t_p + PERIOD_S, preview=True, last_status_s=t_p)
    assert stopped.path_preview is None and not stopped.path_preview_missing  # not running: normal


def test_lockstep_waits_for_the_preview_with_the_last_status() -> None:
    wait = ib.preview_wait
    assert wait(None, -math.inf, False, 0.0, 0.5) == ib.TAKE  # no cycle yet
    assert wait(1.05, -math.inf, False, 0.0, 0.5) == ib.TAKE  # the robot publishes none
    assert wait(1.05, 1.0, True, 0.1, 0.5) == ib.WAIT
    assert wait(1.05, 1.05, True, 0.1, 0.5) == ib.TAKE
    assert wait(1.05, 1.0, True, 0.6, 0.5) == ib.GIVE_UP


def test_serialized_preview_passes_the_length_checks_unless_too_long() -> None:
    serialization = pytest.importorskip("rclpy.serialization")
    from ssm_interfaces.msg import ScalingPreview

    from ssm_supervisor.input_checks import InputLimits, scaling_preview_error

    limits = InputLimits(max_skeleton_people=16, max_skeleton_keypoints=32, max_joint_state_joints=32,
                         max_reference_points=8)  # fmt: skip
    msg = ScalingPreview(running=True, s=[0.0, 2.5, 5.0], q=[0.1] * 21, dq_ds=[0.0] * 21, d2q_ds2=[0.0] * 21)
    msg.header.frame_id = "panda_link0"
    data = serialization.serialize_message(msg)
    assert scaling_preview_error(data, limits) == ""
    msg.s, msg.q = [0.0] * 9, [0.0] * 63
    assert "scaling preview samples: 9 (limit 8)" in scaling_preview_error(
        serialization.serialize_message(msg), limits
    )
    assert "truncated" in scaling_preview_error(data[:60], limits)


@pytest.mark.parametrize("person", [None, (0.1, -3.5), (0.1, -2.6), (0.1, -0.9)])
def test_the_horizon_covers_every_path_time_the_search_asks_for(person) -> None:
    """A cycle of Approach 4 on the converted preview at its oldest (2 periods), nobody, far, near (the
    bisection) and too near (the stop): no path time beyond the horizon from the preview's path time."""
    import sys
    from dataclasses import replace
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from geometry_fixtures import load, standing_person

    from ssm_supervisor.cycle_data import CycleInputs, no_people
    from ssm_supervisor.reference import ReferenceWindow
    from ssm_supervisor.robot_model import PandaModel
    from ssm_supervisor.supervisor import Supervisor

    sim = scaled_sim("test_A", 11000)
    preview = convert(sim).preview
    asked = []

    def recording(s):
        asked.append(float(np.max(s)))
        return preview.path(s)

    recorded = PathPreview(preview.schedule, recording)
    t0 = sim.time_s + pm.PREVIEW_MAX_AGE_PERIODS * PERIOD_S
    window = candidate_reference(preview, preview.schedule, t0, 0.25)
    kp, conf, ids = no_people()
    if person is not None:
        kp1, conf1 = standing_person(*person)
        kp, conf, ids = kp1[None], conf1[None], np.array([0])
    inputs = CycleInputs(t0, window.q[0], window.dq[0], t0 - 0.001, kp, conf, ids, t0 - 0.02,
                         ReferenceWindow(window.times_s, window.q, window.dq, window.ddq),
                         path_preview=recorded)  # fmt: skip
    sup = Supervisor(load("speed_scaling"), model=PandaModel())
    sup.state = replace(sup.state, engaged=False)  # running, cleared
    out = sup.step(inputs, clock=lambda: 0.0)
    assert "speed scaling failed" not in " ".join(out.result.reasons)
    assert asked and max(asked) - float(preview.schedule.path_time(sim.time_s)) <= HORIZON_S
