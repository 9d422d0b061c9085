"""The sim node's pacing and sim-time lockstep rules (``panda_sim_bridge.lockstep``), without DDS."""

from __future__ import annotations

import pytest

from panda_sim_bridge import lockstep as ls

MS = 1_000_000  # ns


def cell(**kw) -> ls.Lockstep:
    config = dict(sim_time=True, period_s=0.05, skeleton_lag_s=0.04, recorder_lag_s=0.25, timeout_s=1.0,
                  skeletons=True, recorders=["recorder", ""])  # fmt: skip
    config.update(kw)
    return ls.Lockstep(ls.LockstepConfig.from_seconds(**config))


def test_ticks_and_pacing() -> None:
    assert ls.tick_every(0.01) == 10 and ls.tick_every(0.0001) == 1 and ls.tick_every(0.005) == 5
    assert ls.ticks_per_sample(1000.0) == 1 and ls.ticks_per_sample(100.0) == 10
    assert (
        ls.uses_sim_time(1.0, False) is False and ls.uses_sim_time(0.0, False) and ls.uses_sim_time(1.0, True)
    )
    assert ls.wall_period_ns(1.0) == MS and ls.wall_period_ns(5.0) == MS / 5 and ls.wall_period_ns(0.0) == 0.0
    assert ls.pace(10 * MS, 9 * MS) == (MS, False)  # ahead: sleep to the deadline
    assert ls.pace(10 * MS, 10 * MS + MS // 2) == (0.0, False)  # a little late: no sleep, no catch-up
    assert ls.pace(10 * MS, 12 * MS) == (0.0, True)  # more than a tick late: a catch-up tick


def test_config_without_sim_time_is_no_lockstep() -> None:
    c = ls.LockstepConfig.from_seconds(False, 0.05, 0.04, 0.25, 1.0, True, ["recorder"])
    assert c.period_ns == 0 and not c.skeletons and c.recorders == ()
    assert cell().config.recorders == ("recorder",)  # empty names dropped
    assert not ls.Lockstep(c).engaged


def test_behind_the_supervisor_skeletons_and_recorders() -> None:
    lk = cell()
    assert not lk.engaged and not lk.on_status(0)  # an unstamped status does not engage the lockstep
    assert lk.on_status(1000 * MS) and lk.engaged
    # the status of the cycle that began at or before stamp - period must have come
    assert lk.behind(1050 * MS) == []
    assert lk.behind(1051 * MS) == ["supervisor"]
    # skeletons and recorders count once they first reported
    assert lk.behind(1040 * MS) == []
    lk.on_skeletons(1000 * MS)
    lk.on_progress("recorder", 800 * MS)
    assert lk.behind(1040 * MS) == []
    assert lk.behind(1041 * MS) == ["skeletons"]
    assert lk.behind(951 * MS + 1) == []
    lk.on_status(2000 * MS)
    assert lk.behind(1051 * MS) == ["skeletons", "recorder"]
    assert not lk.on_skeletons(None) and lk.latest_skeleton_ns == 1000 * MS
    lk.on_skeletons(900 * MS)  # an older frame does not move the newest back
    assert lk.latest_skeleton_ns == 1000 * MS


def test_silent_inputs_are_left_out_until_they_publish_again() -> None:
    lk = cell()
    lk.on_status(1000 * MS)
    lk.on_skeletons(1000 * MS)
    lk.on_progress("recorder", 1000 * MS)
    lk.leave_out(["supervisor", "skeletons", "recorder"])
    assert lk.behind(5000 * MS) == []
    lk.on_status(1100 * MS)
    lk.on_skeletons(1100 * MS)
    lk.on_progress("recorder", 1100 * MS)
    assert lk.behind(5000 * MS) == ["supervisor", "skeletons", "recorder"]


def test_wait_times_out_skeletons_first_and_alone_then_the_rest() -> None:
    lk = cell()
    lk.on_status(1000 * MS)
    lk.on_skeletons(1000 * MS)
    wait = ls.LockstepWait(lk, 1051 * MS, now_s=10.0)
    assert wait.poll(10.0) == ls.WaitDecision(0.05)  # at most one poll period, then look again
    assert wait.poll(10.98).wait_s == pytest.approx(0.02)
    d = wait.poll(11.0)  # timed out with the supervisor and the skeletons behind: the skeletons go first
    assert d.left_out == ("skeletons",) and d.wait_s == 0.0 and lk.skeletons_silent and not lk.status_silent
    assert wait.poll(11.5).wait_s == 0.05  # a new timeout for the supervisor
    d = wait.poll(12.0)
    assert d == ls.WaitDecision(None, ("supervisor",)) and lk.status_silent
    assert wait.poll(12.0) == ls.WaitDecision(None)


def test_wait_ends_as_soon_as_the_cell_caught_up() -> None:
    lk = cell(skeletons=False)
    lk.on_status(1000 * MS)
    wait = ls.LockstepWait(lk, 1051 * MS, now_s=0.0)
    assert wait.poll(0.1).wait_s == 0.05
    lk.on_status(1050 * MS)
    assert wait.poll(0.2) == ls.WaitDecision(None)
    assert not lk.status_silent


def test_start_barrier_and_unrecorded_topics() -> None:
    assert not ls.cell_is_up(-1, 1000, False, 0, [])
    assert ls.cell_is_up(1000, 1000, False, 0, [])
    assert not ls.cell_is_up(1000, 1000, True, 0, [])
    assert ls.cell_is_up(1000, 1000, True, 1, [])
    assert not ls.cell_is_up(1000, 1000, True, 1, ["recorder: /joint_states"])
    subscribers = {
        "/joint_states": ["recorder", "supervisor"],
        "/ssm/status": ["sim"],
        "/rosout": [],
        "/recorder/progress": ["sim"],
    }
    progress = lambda name: f"/{name}/progress"  # noqa: E731
    assert ls.topics_not_recorded(["recorder"], subscribers, progress) == ["recorder: /ssm/status"]
    assert ls.topics_not_recorded([], subscribers, progress) == []


def test_history_depth_keeps_the_stall_time_of_each_rate() -> None:
    assert ls.history_depth(1000.0, 1.0, 10) == 1000  # 1 s of /joint_states
    assert ls.history_depth(20.0, 1.0, 10) == 20
    assert ls.history_depth(1.0, 1.0, 10) == 10  # never below the minimum
    assert ls.history_depth(1000.0, 0.0, 10) == 10
