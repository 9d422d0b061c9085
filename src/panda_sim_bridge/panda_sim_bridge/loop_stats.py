"""The simulated robot's 1 ms loop, measured: the publication instants of /joint_states, how late each tick
woke and how long its work took, and what they say about the loop (rate, period percentiles, the share of
periods within 0.5 ms of 1 ms). Pure (numpy); the ``sim`` node records a row per tick and logs the summary
at exit."""

from __future__ import annotations

import numpy as np


class LoopStats:
    """Publication instants of /joint_states (monotonic ns) and what they say about the 1 ms loop."""

    def __init__(self, capacity: int = 20 * 60 * 1000):
        self.t_ns = np.zeros(capacity, dtype=np.int64)  # publication instant
        self.late_ns = np.zeros(capacity, dtype=np.int64)  # wake-up after the tick's deadline
        self.work_ns = np.zeros(capacity, dtype=np.int64)  # wake-up to publication (inputs, step, message)
        self.n = 0
        self.catch_up_ticks = 0

    def record(self, t_ns: int, late_ns: int, work_ns: int) -> None:
        if self.n < self.t_ns.shape[0]:
            self.t_ns[self.n] = t_ns
            self.late_ns[self.n] = late_ns
            self.work_ns[self.n] = work_ns
            self.n += 1

    def summary(self, start: int = 0, expected_period_s: float = 1e-3) -> dict:
        t = self.t_ns[start : self.n].astype(float) * 1e-9
        if t.shape[0] < 3:
            return {"ticks": int(t.shape[0])}
        periods = np.diff(t)
        within = np.abs(periods - expected_period_s) <= 0.5e-3
        return {
            "ticks": int(t.shape[0]),
            "duration_s": float(t[-1] - t[0]),
            "rate_hz": float(periods.shape[0] / (t[-1] - t[0])),
            "period_ms_mean": float(1e3 * periods.mean()),
            "period_ms_p50": float(1e3 * np.percentile(periods, 50)),
            "period_ms_p99": float(1e3 * np.percentile(periods, 99)),
            "period_ms_max": float(1e3 * periods.max()),
            "period_ms_min": float(1e3 * periods.min()),
            "fraction_within_0p5ms": float(within.mean()),
            "catch_up_ticks": int(self.catch_up_ticks),
            "wake_late_ms_p99": float(1e-6 * np.percentile(self.late_ns[start : self.n], 99)),
            "wake_late_ms_max": float(1e-6 * self.late_ns[start : self.n].max()),
            "work_ms_p99": float(1e-6 * np.percentile(self.work_ns[start : self.n], 99)),
            "work_ms_max": float(1e-6 * self.work_ns[start : self.n].max()),
        }
