"""The 10 s run the fluency_logger tests write into bags (test_logger_cli_plots, test_logger_undecodable)."""

from __future__ import annotations

from collections.abc import Callable

import logger_messages as lm

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def write_ten_second_run(
    bag,
    js: int,
    st: int,
    ts: int,
    *,
    stop_ms: int | None = None,
    each: Callable[[int, int], None] | None = None,
) -> None:
    """10 s run on the topics ``js`` (JointState, 500 Hz), ``st`` (SafetyStatus, 20 Hz) and ``ts``
    (TaskStatus, 50 Hz): moves at 0.5 rad/s except [4, 6) s, task done at 10 s. ``stop_ms``: the status of
    that millisecond requests a stop, and the task counts one stop from 4 s. ``each(i, stamp)`` writes more
    at every 2 ms step i [ms], after these topics."""
    for i in range(0, 10_001, 2):
        stamp = T0 + i * MS
        t = i * 1e-3
        speed = 0.0 if 4.0 <= t < 6.0 or t >= 10.0 else 0.5
        bag.write(js, lm.joint_state(stamp, [0] * 7, [speed] + [0] * 6), stamp)
        if i % 50 == 0:
            bag.write(st, lm.safety_status(stamp, min_clearance_m=0.3, stop_requested=i == stop_ms), stamp)
        if i % 20 == 0:
            done = t >= 10.0
            stops = int(stop_ms is not None and t >= 4.0)
            bag.write(ts, lm.task_status(stamp, elapsed_s=t, stops=stops, done=done, state=4 * done), stamp)
        if each is not None:
            each(i, stamp)
