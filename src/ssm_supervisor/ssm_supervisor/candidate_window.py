"""A candidate override's reference window (Approaches 4 and 5, ``speed_scaling``): the executor's path at a
candidate rate, sampled as the executor's own reference, and evaluated bit for bit as
``reference.ReferenceWindow.state_at`` does, cheaper (the quintic Hermite coefficients of the segments a check
reads, in one vectorised pass). Apart from ``speed_scaling``, whose search it serves, and from
``path_preview_msg``, which builds the path from the executor's message with the same coefficients.

The executor follows the task's path q_n(s) at the rate alpha (``time_scaling``); a candidate's reference is
q = q_n(s(t)), dq = q_n' alpha(t), ddq = q_n'' alpha(t)^2 + q_n' alpha_dot(t), sampled every 5 ms.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ssm_supervisor.reference import TIME_TOLERANCE_S, ReferenceWindow
from ssm_supervisor.time_scaling import AlphaTransition

REFERENCE_STEP_S = 0.005  # samples of a candidate's reference, as the executor's window (5 ms)


@dataclass(frozen=True)
class PathPreview:
    """What the executor plans (in-process: ``RobotSim.scaling_preview`` and the task): ``schedule`` its rate
    from at most t0 on, ``path(s) -> (q, dq/ds, d2q/ds2)`` each (m, n), the nominal path at nominal times s
    (row by row: a row does not depend on the others, which ``CandidateWindow.prefix`` relies on)."""

    schedule: AlphaTransition
    path: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def reference_samples(horizon_s: float) -> int:
    """Samples of a candidate's reference over [t0, t0 + horizon] (every 5 ms, both ends)."""
    return int(np.ceil(horizon_s / REFERENCE_STEP_S)) + 1


class SampleGrid:
    """The sample times t0 + 5 ms k of a cycle's candidate windows, as floats too, and the powers of their
    segment durations (``_segment_powers``): the same for every candidate of the cycle, those of a shorter
    window being the first ones (every step is elementwise), so computed once, for the longest window."""

    def __init__(self, t0_s: float):
        self.t0_s = t0_s
        self._n = 0

    def first(self, n: int) -> tuple[np.ndarray, list[float], tuple[np.ndarray, ...]]:
        """(times (n,), the times as floats, the powers of the n - 1 segment durations)."""
        if n > self._n:
            times = self.t0_s + REFERENCE_STEP_S * np.arange(n)
            listed = times.tolist()  # T: float(times[i+1] - times[i]), as ``CandidateWindow``
            T = [t1 - t0 for t0, t1 in zip(listed[:-1], listed[1:], strict=True)]
            self._times, self._listed, self._powers, self._n = times, listed, _segment_powers(T), n
        return self._times[:n], self._listed[:n], tuple(x[: n - 1] for x in self._powers)


def candidate_reference(
    preview: PathPreview,
    schedule: AlphaTransition,
    t0_s: float,
    horizon_s: float,
    grid: SampleGrid | None = None,
) -> ReferenceWindow:
    """The executor's reference at the rate ``schedule``: samples every 5 ms over [t0, t0 + horizon] of
    q = q_n(s), dq = q_n' alpha, ddq = q_n'' alpha^2 + q_n' alpha_dot (``grid``: the cycle's, from t0)."""
    grid = grid if grid is not None and grid.t0_s == t0_s else SampleGrid(t0_s)
    times, listed, powers = grid.first(reference_samples(horizon_s))
    s, a, ad = schedule.path_time_and_rate(times)
    q, q1, q2 = preview.path(s)
    a, ad = np.asarray(a)[:, None], np.asarray(ad)[:, None]
    return CandidateWindow.on_grid(times, listed, powers, q, q1 * a, q2 * a * a + q1 * ad)


_POWERS = np.arange(6)
_K1 = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
_K2 = np.array([2.0, 6.0, 12.0, 20.0])


class CandidateWindow(ReferenceWindow):
    """A candidate's reference window: ``state_at`` gives exactly (bit for bit) ``ReferenceWindow.state_at``,
    cheaper: the quintic Hermite coefficients of the segments it needs in one vectorised pass (the same
    floating-point operations as ``quintic.quintic_coefficients``, segment by segment), the segment found by
    bisection on a list. A candidate evaluates its window at 10 times (t0 + t_r, the state at t0 + L and 8
    lead-motion nodes), all at once (``prepare``)."""

    def __post_init__(self):
        super().__post_init__()
        times = self.times_s.tolist()
        T = [t1 - t0 for t0, t1 in zip(times[:-1], times[1:], strict=True)]  # float(times[i+1] - times[i])
        self._set_segments(times, _segment_powers(T))

    @classmethod
    def on_grid(cls, times, listed, powers, q, dq, ddq) -> CandidateWindow:
        """``CandidateWindow(times, q, dq, ddq)`` with the times as floats and the powers of the segment
        durations given (``SampleGrid.first``)."""
        window = object.__new__(cls)
        for name, value in (("times_s", times), ("q", q), ("dq", dq), ("ddq", ddq)):
            object.__setattr__(window, name, value)
        ReferenceWindow.__post_init__(window)  # the checks, read-only copies
        window._set_segments(listed, powers)
        return window

    def _set_segments(self, times: list[float], powers: tuple[np.ndarray, ...]) -> None:
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_powers", powers)

    def _coefficients_of(self, segments: list[int]) -> np.ndarray:
        """(m, 6, n): the coefficients of the ``segments``, those a pass over all segments gives them (every
        step is elementwise, segment by segment)."""
        i = np.array(segments)
        j, q, dq, ddq = i + 1, self.q, self.dq, self.ddq
        return _coefficients(tuple(p[i] for p in self._powers), q[i], dq[i], ddq[i], q[j], dq[j], ddq[j])

    def state_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = float(t_s)
        prepared = self.__dict__.get("_prepared")
        if prepared and t in prepared:
            return prepared.pop(t)
        if not (np.isfinite(t) and self.covers(t)):
            return super().state_at(t_s)  # raises ReferenceWindowError
        t, i = _segment(self._times, t)
        return _hermite_state(self._coefficients_of([i])[0], t - self._times[i])

    def prepare(self, times) -> None:
        """``state_at`` at ``times`` (those in the window) computed at once, each returned by the next call
        at that time: the same per-time steps, and one batched product ``basis @ c`` for all (numpy's matmul
        runs the same BLAS product per stacked pair: bit for bit the values of single calls)."""
        lo, hi = self._times[0] - TIME_TOLERANCE_S, self._times[-1] + TIME_TOLERANCE_S  # ``covers``
        keys = [t for t in (float(x) for x in times) if lo <= t <= hi]  # (not NaN or inf)
        if not keys:
            return
        segments = [_segment(self._times, t) for t in keys]
        basis = _hermite_bases([t - self._times[i] for t, i in segments])
        states = basis @ self._coefficients_of([i for _, i in segments])  # (m, 3, n)
        prepared = {t: (x[0], x[1], x[2]) for t, x in zip(keys, states, strict=True)}
        object.__setattr__(self, "_prepared", prepared)

    def prefix(self, n: int) -> CandidateWindow:
        """The window of the first ``n`` samples (2 <= n <= all), without computing anything again: its
        samples and segment coefficients are slices of these (what a window of n samples computes: every
        step is elementwise)."""
        window = object.__new__(CandidateWindow)
        for name in ("times_s", "q", "dq", "ddq"):
            object.__setattr__(window, name, getattr(self, name)[:n])
        window._set_segments(self._times[:n], tuple(p[: n - 1] for p in self._powers))
        return window


def _segment(times: list[float], t: float) -> tuple[float, int]:
    """t clamped to the window and the segment i it falls in, as ``ReferenceWindow.state_at`` finds them."""
    t = min(max(t, times[0]), times[-1])
    return t, min(max(bisect_right(times, t) - 1, 0), len(times) - 2)


def hermite_coefficients(T, q0, dq0, ddq0, q1, dq1, ddq1) -> np.ndarray:
    """``quintic.quintic_coefficients`` of segments of durations ``T`` (list) at once, (len(T), 6, n): the same
    floating-point operations, segment by segment (the powers of T as Python floats, as there)."""
    return _coefficients(_segment_powers(T), q0, dq0, ddq0, q1, dq1, ddq1)


def _segment_powers(T: list[float]) -> tuple[np.ndarray, ...]:
    """T, T^2, 2 T^3, 2 T^4, 2 T^5 (each (len(T), 1)) of ``quintic.quintic_coefficients``, as Python floats."""
    T1, T2 = np.array(T)[:, None], np.array([t**2 for t in T])[:, None]
    D3, D4, D5 = (np.array([2.0 * t**k for t in T])[:, None] for k in (3, 4, 5))
    return T1, T2, D3, D4, D5


def _coefficients(powers, q0, dq0, ddq0, q1, dq1, ddq1) -> np.ndarray:
    """``hermite_coefficients`` from the powers of the durations (``_segment_powers``)."""
    T1, T2, D3, D4, D5 = powers
    h = q1 - q0
    c = np.empty((h.shape[0], 6) + h.shape[1:])
    c[:, 0] = q0
    c[:, 1] = dq0
    c[:, 2] = 0.5 * ddq0
    c[:, 3] = (20.0 * h - (8.0 * dq1 + 12.0 * dq0) * T1 - (3.0 * ddq0 - ddq1) * T2) / D3
    c[:, 4] = (-30.0 * h + (14.0 * dq1 + 16.0 * dq0) * T1 + (3.0 * ddq0 - 2.0 * ddq1) * T2) / D4
    c[:, 5] = (12.0 * h - 6.0 * (dq1 + dq0) * T1 + (ddq1 - ddq0) * T2) / D5
    return c


def _hermite_basis(tau: float) -> np.ndarray:
    """(3, 6): the powers 1, tau, ..., tau^5 and their first two derivatives, as ``ReferenceWindow.state_at``."""
    p = tau**_POWERS  # 1, tau, ..., tau^5
    basis = np.zeros((3, 6))
    basis[0] = p
    basis[1, 1:] = _K1 * p[:5]
    basis[2, 2:] = _K2 * p[:4]
    return basis


def _hermite_bases(taus: list[float]) -> np.ndarray:
    """(m, 3, 6): ``_hermite_basis`` of each tau (bit for bit: the powers by the same expression, tau by tau,
    numpy's power differing from Python's float power in the last bit; the same products)."""
    p = np.array([tau**_POWERS for tau in taus])
    basis = np.zeros((len(taus), 3, 6))
    basis[:, 0] = p
    basis[:, 1, 1:] = _K1 * p[:, :5]
    basis[:, 2, 2:] = _K2 * p[:, :4]
    return basis


def _hermite_state(c: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, dq, ddq) of the segment polynomial ``c`` (6, n) at ``tau``, as ``ReferenceWindow.state_at``."""
    q, dq, ddq = _hermite_basis(tau) @ c
    return q, dq, ddq
