"""timing.trigger: the frame trigger's decision, the periods it sets (lead time, watchdog) and its parameters."""

import sys
from dataclasses import replace
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import load
from test_cycle import resting_inputs

from ssm_supervisor.cycle import supervise
from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_FAULT
from ssm_supervisor.cycle_trigger import DUE_DEADLINE, DUE_FRAME, FrameTrigger
from ssm_supervisor.faults import FaultCode
from ssm_supervisor.params import ParameterError, with_values
from ssm_supervisor.robot_model import PandaModel
from ssm_supervisor.stop_time import make_strategy

FRAME = {"timing.trigger": "frame"}


def frame_params(fps: float = 30.0, jitter_s: float = 0.002, approach: str = "optimal"):
    return with_values(
        load(approach), {**FRAME, "timing.frame_rate_hz": fps, "timing.frame_jitter_s": jitter_s}
    )


# ----- parameters --------------------------------------------------------------------------------------------
def test_timer_is_the_default_and_keeps_the_paper_period():
    p = load()
    assert p.timing.trigger == "timer"
    assert p.timing.period_s == 1.0 / 20.0 and p.timing.skeleton_max_age_s == 2 / 20.0
    assert p.lead_time_s == 0.05 + 1.0 / 20.0


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_frame_trigger_periods_follow_the_camera(fps):
    p = frame_params(fps)
    t_f = 1.0 / fps
    assert p.timing.frame_period_s == pytest.approx(t_f)
    assert p.timing.period_s == pytest.approx(t_f + 0.002)  # T: the longest gap between two cycles
    assert p.lead_time_s == pytest.approx(0.05 + t_f + 0.002)  # L = t_r + T
    assert p.timing.skeleton_max_age_s == pytest.approx(2 * t_f)  # the watchdog: 2 frame periods
    assert p.lead_time_s < load().lead_time_s  # what the option buys


def test_frame_trigger_without_the_next_cycle_allowance_is_table_one():
    p = with_values(frame_params(), {"zones.valid_until_next_cycle": False})
    assert p.lead_time_s == 0.05


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"timing.trigger": "camera"}, "timing.trigger"),
        ({"timing.frame_rate_hz": 0.0}, "timing.frame_rate_hz"),
        ({"timing.frame_rate_hz": 30}, "timing.frame_rate_hz"),  # int for a double
        ({"timing.frame_jitter_s": -0.001}, "timing.frame_jitter_s"),
        ({"timing.frame_jitter_s": 0.04}, "timing.frame_jitter_s"),  # more than a frame period
    ],
)
def test_bad_trigger_parameters_are_named(changes, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        with_values(load(), changes)


# ----- the decision ---------------------------------------------------------------------------------------------
def test_first_cycle_is_due_at_once():
    trig = FrameTrigger(0.035, 0.001)
    assert trig.due(0.0, None, 0, None) == DUE_FRAME
    assert trig.due(0.0, None, None, None) == DUE_DEADLINE


def test_a_new_frame_triggers_a_cycle():
    trig = FrameTrigger(0.035, 0.001)
    assert trig.due(0.010, 0.0, 0, 0) is None  # the frame already used
    assert trig.due(0.034, 0.0, 1, 0) == DUE_FRAME


def test_deadline_is_met_at_the_last_tick_before_it():
    trig = FrameTrigger(1 / 30 + 0.002, 0.001)  # deadline 35.3 ms after the last cycle
    assert trig.due(0.034, 0.0, 0, 0) is None
    assert trig.due(0.035, 0.0, 0, 0) == DUE_DEADLINE  # the tick after (36 ms) would be late
    assert FrameTrigger(0.035).due(0.035, 0.0, 0, 0) == DUE_DEADLINE  # a timer: at the deadline


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_cycles_on_a_1khz_grid_are_never_further_apart_than_the_period(fps):
    """Frames at k / fps, one missing every 7: the cycles (on 1 ms ticks) come on every frame, and within
    T of each other whatever the frames do."""
    p = frame_params(fps)
    trig = FrameTrigger(p.timing.period_s, 0.001)
    last_cycle, used, cycles = None, None, []
    for tick in range(2000):
        t = tick * 0.001
        k = int(t * fps + 1e-9)
        newest = max(i for i in range(k + 1) if i % 7 != 3)  # frame 3, 10, 17, ... never comes
        if trig.due(t, last_cycle, newest, used):
            last_cycle, used = t, newest
            cycles.append((t, newest))
    times = [t for t, _ in cycles]
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    assert max(gaps) <= p.timing.period_s + 1e-9
    assert {k for _, k in cycles} == {k for k in range(int(2.0 * fps)) if k % 7 != 3}
    ages = [t - k / fps for t, k in cycles]
    assert max(ages) < p.timing.skeleton_max_age_s  # one missing frame: no watchdog fault


def test_bad_trigger_values():
    with pytest.raises(ValueError):
        FrameTrigger(0.0)
    with pytest.raises(ValueError):
        FrameTrigger(0.035, 0.05)


# ----- the cycle with the frame trigger ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def frame_setup():
    model = PandaModel()
    params = frame_params()
    return params, model, make_strategy(params.strategy_name, model, params.stop_time)


def test_watchdog_fires_after_two_frame_periods(frame_setup):
    """With the frame trigger the skeleton may be 2 frame periods old (66.7 ms at 30 fps), not 2 timer
    cycles (100 ms): older is the fault the robot stops on."""
    params, model, strategy = frame_setup
    t0 = 2.0
    ok = supervise(resting_inputs(t0, skeleton_stamp_s=t0 - 0.06), params, model, strategy, 0.4)
    assert ok.decision == DECISION_CLEAR
    late = supervise(resting_inputs(t0, skeleton_stamp_s=t0 - 0.07), params, model, strategy, 0.4)
    assert late.decision == DECISION_FAULT and FaultCode.SKELETON_STALE in late.fault_codes
    timer = load()  # the same skeleton is fine for the 20 Hz timer (limit 100 ms)
    timer_strategy = make_strategy(timer.strategy_name, model, timer.stop_time)
    same = supervise(
        replace(resting_inputs(t0, skeleton_stamp_s=t0 - 0.07)), timer, model, timer_strategy, 0.4
    )
    assert same.decision == DECISION_CLEAR


def test_the_node_trigger_is_none_for_the_timer_and_refused_in_sim_time():
    from ssm_supervisor.cycle_trigger import frame_trigger

    assert frame_trigger(load().timing, sim_time=True) is None  # the timer: as before
    assert frame_trigger(frame_params().timing).max_gap_s == pytest.approx(1 / 30 + 0.002)
    with pytest.raises(ParameterError, match=r"timing\.trigger"):
        frame_trigger(frame_params().timing, sim_time=True)
