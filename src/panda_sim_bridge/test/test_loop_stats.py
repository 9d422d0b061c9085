"""The sim's loop statistics (``loop_stats.LoopStats``): the summary of recorded ticks."""

from __future__ import annotations

import pytest

from panda_sim_bridge.loop_stats import LoopStats


def test_summary_of_a_steady_loop_with_one_long_period() -> None:
    stats = LoopStats(capacity=5)
    for k, t_ns in enumerate((0, 1_000_000, 2_000_000, 3_000_000, 5_000_000, 6_000_000)):
        stats.record(t_ns, late_ns=10_000 * k, work_ns=100_000)
    assert stats.n == 5  # the sixth tick is past the capacity: not kept
    s = stats.summary()
    assert s["ticks"] == 5 and s["duration_s"] == pytest.approx(5e-3)
    assert s["period_ms_max"] == pytest.approx(2.0) and s["period_ms_min"] == pytest.approx(1.0)
    assert s["fraction_within_0p5ms"] == pytest.approx(0.75)
    assert s["wake_late_ms_max"] == pytest.approx(0.04) and s["work_ms_p99"] == pytest.approx(0.1)
    assert LoopStats().summary() == {"ticks": 0}
