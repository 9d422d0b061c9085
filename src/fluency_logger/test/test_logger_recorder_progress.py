"""recorder_progress: the recorder's ~/progress is the newest stamp written on its progress topic, so a
recorder that falls behind never reports itself on time (what a sim-time lockstep robot waits for)."""

from __future__ import annotations

import sys
from pathlib import Path

from fluency_logger.recorder_progress import RecorderProgress

sys.path.insert(0, str(Path(__file__).parent))
import logger_messages as lm

MS = 1_000_000
JS, CLOCK = 0, 1  # channel ids


def joint_state(stamp_ns: int) -> bytes:
    return lm.joint_state(stamp_ns, [0.0] * 7, [0.0] * 7)


def following_joint_states(period_ns: int = 50 * MS) -> RecorderProgress:
    progress = RecorderProgress(period_ns, "/joint_states")
    progress.subscribed("/clock", CLOCK)
    progress.subscribed("/joint_states", JS)
    return progress


def test_a_late_recorder_reports_the_stamp_it_wrote_not_its_clock() -> None:
    progress = following_joint_states()
    assert progress.due(1000 * MS) is None  # nothing of the progress topic written yet
    progress.wrote(CLOCK, lm.clock(2000 * MS))  # other topics do not move the progress
    assert progress.due(2000 * MS) is None
    # the executor is 1 s behind: the joint state of 1.0 s is written when the node clock says 2.0 s
    progress.wrote(JS, joint_state(1000 * MS))
    assert progress.due(2000 * MS) == 1000 * MS


def test_at_most_one_report_per_period_and_never_backwards() -> None:
    progress = following_joint_states(period_ns=50 * MS)
    reports = []
    for t_ms in [*range(1000, 1200), 1100]:  # 1 kHz joint states, then an old one (another publisher)
        progress.wrote(JS, joint_state(t_ms * MS))
        if (r := progress.due(0)) is not None:
            reports.append(r // MS)
    assert reports == [1000, 1050, 1100, 1150]


def test_unstamped_messages_are_ignored_and_an_empty_topic_means_the_receive_time() -> None:
    progress = following_joint_states()
    progress.wrote(JS, b"\x00\x01\x00\x00" + bytes(8))  # a zero stamp: never set
    assert progress.due(5 * MS) is None
    by_receive_time = RecorderProgress(50 * MS, "")
    by_receive_time.subscribed("/joint_states", JS)
    by_receive_time.wrote(JS, joint_state(1000 * MS))
    assert by_receive_time.due(2000 * MS) == 2000 * MS
    assert by_receive_time.due(2010 * MS) is None and by_receive_time.due(2050 * MS) == 2050 * MS
