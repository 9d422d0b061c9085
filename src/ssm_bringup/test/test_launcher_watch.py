"""How the launcher's watch loop ends a cell, with stand-ins for the watcher (topics) and the processes."""

from __future__ import annotations

import types

from ssm_bringup import launcher
from ssm_bringup.launcher import EXIT_HUMAN_ENDED, EXIT_OK, CellReport


class FakeWatcher:
    """Topics flow at once; the task runs (``done`` after ``done_after`` polls, never if None)."""

    def __init__(self, done_after: int | None) -> None:
        self.polls = 0
        self.done_after = done_after
        self.task = None
        self.safety = types.SimpleNamespace(state_name="fault")

    def silent_topics(self) -> list[str]:
        return []

    def spin_for(self, duration_s: float) -> None:
        self.polls += 1
        done = self.done_after is not None and self.polls >= self.done_after
        self.task = types.SimpleNamespace(
            state_name="stopped", done=done, elapsed_s=12.5, progress=0.4, stops=2
        )


class FakeProcesses:
    """No node dies; the replay has played its bag (exit 0) when ``replay_finished``."""

    def __init__(self, replay_finished: bool) -> None:
        self.replay_finished = replay_finished

    def first_dead(self, may_finish=()):
        return None

    def finished(self, names):
        return ["replay"] if self.replay_finished and "replay" in names else []


def watch(watcher, procs) -> CellReport:
    report = CellReport(EXIT_OK, None, None, "")
    return launcher._watch(watcher, procs, time_limit_s=30.0, say=lambda *a, **k: None, report=report)


def test_a_replay_that_ended_before_the_task_ends_the_cell_with_exit_4(monkeypatch) -> None:
    monkeypatch.setattr(launcher, "HUMAN_END_GRACE_S", 0.0)
    report = watch(FakeWatcher(done_after=None), FakeProcesses(replay_finished=True))
    assert report.exit_code == EXIT_HUMAN_ENDED and not report.done
    assert "replayed skeletons ended before the task" in report.message and "40.0 %" in report.message


def test_a_task_done_within_the_grace_time_after_the_replay_is_a_normal_end(monkeypatch) -> None:
    monkeypatch.setattr(launcher, "HUMAN_END_GRACE_S", 60.0)
    report = watch(FakeWatcher(done_after=3), FakeProcesses(replay_finished=True))
    assert report.exit_code == EXIT_OK and report.done
