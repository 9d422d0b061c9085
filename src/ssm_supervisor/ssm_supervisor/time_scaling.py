"""Path-time scaling with a speed override alpha (issue 14): the one law the executor and the supervisor share.

The task's path q_n(s) is followed at the path-time rate alpha = ds/dt in [0, 1] (alpha = 1: the nominal
trajectory). With ' = d/ds of the path and dots = d/dt:

    dq = q' alpha,   ddq = q'' alpha^2 + q' alpha_dot,
    dddq = q''' alpha^3 + 3 q'' alpha alpha_dot + q' alpha_ddot

A new target alpha_1 commanded at t_c starts an ``AlphaTransition``: the quintic in time from the current
(alpha, alpha_dot, alpha_ddot) at t_c to (alpha_1, 0, 0) over a duration D (``quintic.quintic_coefficients``),
so alpha, alpha_dot and alpha_ddot are continuous (the joint acceleration is, and the jerk is bounded). D is
the smallest of D_0 1.25^k (k = 0, 1, ...) for which the transition keeps |alpha_dot| <= ``rate_max_1_s``,
|alpha_ddot| <= ``accel_max_1_s2`` and 0 <= alpha <= 1 at its exact extrema (roots of the derivative
polynomials), with D_0 = max(15 |h| / (8 rate_max), sqrt(10 |h| / (sqrt(3) accel_max)), ``MIN_DURATION_S``),
h = alpha_1 - alpha: the peak rate and acceleration of a rest-to-rest quintic (``panda_sim_bridge.tasks``).
If no D up to ``MAX_DURATION_S`` does (a transition still under way that cannot be redirected within the
bounds), the current transition goes on unchanged: always within the bounds, as it was planned so. The
supervisor predicts the executor with this same function, so a candidate override is checked on exactly
the motion the executor will command.

The path time is the exact integral of the polynomial: s(t) = s_c + sum_k p_k (t - t_c)^(k + 1) / (k + 1)
while the transition runs, then s(t_c + D) + alpha_1 (t - t_c - D).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

MIN_DURATION_S = 0.01  # shortest transition: 10 executor periods of 1 ms (numerical floor, no limit binds)
MAX_DURATION_S = 10.0  # longest transition tried before the current one is kept (as retiming.plan_resume)
GROWTH = 1.25  # duration sequence D_0 1.25^k (as retiming.plan_resume)
TOLERANCE = 1e-9  # on the bounds (floating point)
# The quick rejection of ``within_limits``: samples (ends included), and how far beyond a bound (relative) a
# sample must be to reject (far above rounding).
SCREEN_POINTS = 17
_ONE_TO_FIVE, _ONE_TO_SIX = np.arange(1, 6), np.arange(1, 7)
SCREEN_MARGIN = 1e-6


@dataclass(frozen=True)
class ScalingLimits:
    """Bounds of the override's own motion: |d alpha / dt| [1/s] and |d2 alpha / dt2| [1/s^2]."""

    rate_max_1_s: float
    accel_max_1_s2: float

    def __post_init__(self):
        for name in ("rate_max_1_s", "accel_max_1_s2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0 and finite, got {value!r}")


@dataclass(frozen=True)
class AlphaTransition:
    """alpha(t) from ``t_start_s``: the polynomial ``coeffs`` (6,) in (t - t_start) for ``duration_s``, then
    the constant ``target``; ``s_start_s`` the path (nominal) time at ``t_start_s``. ``previous``: the schedule
    before ``t_start_s`` (one level, for a preview taken before a pending command starts; None: the start
    state holds before the start)."""

    t_start_s: float
    s_start_s: float
    coeffs: np.ndarray
    duration_s: float
    target: float
    previous: AlphaTransition | None = None

    @classmethod
    def constant(cls, t_start_s: float, s_start_s: float, alpha: float) -> AlphaTransition:
        """alpha held at ``alpha`` from ``t_start_s`` (no transition)."""
        c = np.zeros(6)
        c[0] = float(alpha)
        return cls(float(t_start_s), float(s_start_s), c, 0.0, float(alpha))

    @property
    def t_end_s(self) -> float:
        return self.t_start_s + self.duration_s

    @functools.cached_property
    def _horner(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Descending coefficients of alpha, alpha_dot, alpha_ddot and of the integral (s - s_start) / tau."""
        c = np.asarray(self.coeffs, dtype=float)
        return (
            c[::-1],
            (c[1:] * np.arange(1, 6))[::-1],
            (c[2:] * np.array([2.0, 6.0, 12.0, 20.0]))[::-1],
            (self.coeffs / np.arange(1, 7))[::-1],
        )

    @functools.cached_property
    def _horner_floats(self) -> tuple[list[float], ...]:
        """``_horner`` as lists of Python floats (``state_at``, ``path_time_at``)."""
        return tuple(p.tolist() for p in self._horner)

    def state_at(self, t_s: float) -> tuple[float, float, float]:
        """``state`` at one time, in Python floats: the same floating-point operations (bit for bit), without
        numpy's cost on 0-d arrays (``retarget`` reads the schedule at one time)."""
        t = float(t_s)
        if self.previous is not None and t < self.t_start_s:
            return self.previous.state_at(t)
        if t >= self.t_end_s:
            return float(self.target), 0.0, 0.0
        tau = min(max(t - self.t_start_s, 0.0), self.duration_s)
        p0, p1, p2, _ = self._horner_floats
        return _horner(p0, tau), _horner(p1, tau), _horner(p2, tau)

    def path_time_at(self, t_s: float) -> float:
        """``path_time`` at one time, in Python floats (as ``state_at``: bit for bit)."""
        t = float(t_s)
        if t < self.t_start_s:
            if self.previous is not None:
                return self.previous.path_time_at(t)
            return self.s_start_s + float(self.coeffs[0]) * (t - self.t_start_s)
        tau = min(max(t - self.t_start_s, 0.0), self.duration_s)
        s = self.s_start_s + tau * _horner(self._horner_floats[3], tau)
        return s + self.target * max(t - self.t_end_s, 0.0)

    @functools.cached_property
    def _horner_rows(self) -> np.ndarray:
        """(6, 3, 1): the descending coefficients (``_horner``'s) of (s - s_start) / tau, alpha and alpha_dot
        (led by a zero), by Horner step."""
        c, rows = np.asarray(self.coeffs, dtype=float), np.zeros((3, 6))
        rows[0], rows[1], rows[2, 1:] = (
            (self.coeffs / _ONE_TO_SIX)[::-1],
            c[::-1],
            (c[1:] * _ONE_TO_FIVE)[::-1],
        )
        return rows.T[:, :, None].copy()

    def path_time_and_rate(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(``path_time``, alpha, alpha_dot) at the times ``t_s`` (an array): the values of ``path_time`` and
        ``state`` (bit for bit: the same operations, the three Horner evaluations stacked in one, a leading
        zero coefficient leaving Horner's 0 as it is)."""
        t = np.asarray(t_s, dtype=float)
        tau = np.clip(t - self.t_start_s, 0.0, self.duration_s)
        y = np.zeros((3,) + tau.shape)
        for column in self._horner_rows:
            y = y * tau + column
        s = self.s_start_s + tau * y[0]
        s = s + self.target * np.maximum(t - self.t_end_s, 0.0)
        after = t >= self.t_end_s
        a, ad = np.where(after, self.target, y[1]), np.where(after, 0.0, y[2])
        before = t < self.t_start_s
        if not np.any(before):
            return s, a, ad
        if self.previous is None:  # before the start: the start rate (``path_time``), the start state
            return np.where(before, self.s_start_s + self.coeffs[0] * (t - self.t_start_s), s), a, ad
        ps, pa, pad = self.previous.path_time_and_rate(t)
        return np.where(before, ps, s), np.where(before, pa, a), np.where(before, pad, ad)

    def state(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, d alpha/dt, d2 alpha/dt2) at times ``t_s`` (array or scalar; before the start: the start)."""
        tau = np.clip(np.asarray(t_s, dtype=float) - self.t_start_s, 0.0, self.duration_s)
        after = np.asarray(t_s, dtype=float) >= self.t_end_s
        p0, p1, p2, _ = self._horner
        a, ad, add = _polyval(p0, tau), _polyval(p1, tau), _polyval(p2, tau)
        a, ad, add = np.where(after, self.target, a), np.where(after, 0.0, ad), np.where(after, 0.0, add)
        if self.previous is not None:
            before = np.asarray(t_s, dtype=float) < self.t_start_s
            if np.any(before):
                pa, pad, padd = self.previous.state(t_s)
                a, ad, add = np.where(before, pa, a), np.where(before, pad, ad), np.where(before, padd, add)
        return a, ad, add

    def path_time(self, t_s) -> np.ndarray:
        """s(t): the exact integral of alpha from ``t_start_s`` (module docstring)."""
        t = np.asarray(t_s, dtype=float)
        tau = np.clip(t - self.t_start_s, 0.0, self.duration_s)
        s = self.s_start_s + tau * _polyval(self._horner[3], tau)  # coefficients of tau^1 .. tau^6
        s = s + self.target * np.maximum(t - self.t_end_s, 0.0)
        if np.any(t < self.t_start_s):  # before the start: the previous schedule, else the start rate
            early = self.s_start_s + self.coeffs[0] * (t - self.t_start_s)
            s = np.where(t < self.t_start_s, self.previous.path_time(t) if self.previous else early, s)
        return s

    def time_to_reach(self, s_target: float) -> float:
        """The first time at which s reaches ``s_target`` (inf if never; s is non-decreasing, alpha >= 0)."""
        if self.path_time(self.t_start_s) >= s_target:
            return self.t_start_s
        s_end = float(self.path_time(self.t_end_s))
        if s_end < s_target:
            return math.inf if self.target <= 0.0 else self.t_end_s + (s_target - s_end) / self.target
        lo, hi = self.t_start_s, self.t_end_s
        for _ in range(60):  # bisection to below 1e-15 s of a <= 10 s transition
            mid = 0.5 * (lo + hi)
            if self.path_time(mid) < s_target:
                lo = mid
            else:
                hi = mid
        return hi


def _polyval(p: np.ndarray, x) -> np.ndarray:
    """``np.polyval(p, x)`` for a float array ``p`` and float ``x`` (array or 0-d): the same Horner steps from
    zeros, without its argument handling (identical values)."""
    y = np.zeros_like(x)
    for pv in p:
        y = y * x + pv
    return y


def _horner(p: list[float], x: float) -> float:
    """``_polyval`` of one float: the same Horner steps from 0.0."""
    y = 0.0
    for pv in p:
        y = y * x + pv
    return y


def _roots(p: np.ndarray) -> np.ndarray:
    """``np.roots(p)`` (descending coefficients), the same companion matrix and LAPACK call without its
    generic overhead (identical values, in the same order)."""
    nz = np.flatnonzero(p)
    if nz.size == 0:
        return np.zeros(0)
    trailing = p.size - int(nz[-1]) - 1
    p = p[int(nz[0]) : int(nz[-1]) + 1]
    if p.size > 1:
        A = np.diag(np.ones(p.size - 2), -1)
        A[0, :] = -p[1:] / p[0]
        roots = np.linalg.eigvals(A)
    else:
        roots = np.zeros(0)
    return np.concatenate((roots, np.zeros(trailing, roots.dtype))) if trailing else roots


def _extreme_points(c: np.ndarray, duration_s: float) -> np.ndarray:
    """[0, D] and the real roots of p' inside (0, D) (imaginary part below 1e-9), in ``np.roots`` order."""
    roots = _roots((c[1:] * np.arange(1, c.size))[::-1])
    real, imag = roots.real, np.abs(roots.imag)
    inside = real[(imag < 1e-9) & (real > 0.0) & (real < duration_s)]
    return np.concatenate(((0.0, duration_s), inside))


def _extreme_abs(coeffs: np.ndarray, duration_s: float) -> float:
    """max |p(tau)| over [0, D] of the polynomial ``coeffs`` (ascending), at the ends or a root of p'."""
    c = np.asarray(coeffs, dtype=float)
    nz = np.flatnonzero(c)
    if nz.size == 0:
        return 0.0
    c = c[: int(nz[-1]) + 1]  # np.trim_zeros(c, "b")
    points = _extreme_points(c, duration_s) if c.size > 2 else np.array([0.0, duration_s])
    return float(np.max(np.abs(np.polyval(c[::-1], points))))


def _range(coeffs: np.ndarray, duration_s: float) -> tuple[float, float]:
    """(min, max) of alpha over [0, D]."""
    c = np.asarray(coeffs, dtype=float)
    points = _extreme_points(c, duration_s) if np.any(c[1:]) else np.array([0.0, duration_s])
    values = np.polyval(c[::-1], points)
    return float(values.min()), float(values.max())


def _clearly_outside(c: np.ndarray, duration_s: float, limits: ScalingLimits) -> bool:
    """Whether a sample of alpha, alpha_dot or alpha_ddot at ``SCREEN_POINTS`` times in [0, D] is beyond its
    bound by more than ``SCREEN_MARGIN`` (relative; absolute for alpha): then so is the exact extremum, which
    ``within_limits`` evaluates to within rounding (ends, or a simple root of the derivative: the value's error
    is second order in the root's), and ``within_limits`` is False either way. Cheap (no roots): most
    durations the growth loop of ``retarget`` tries fail by far."""
    d = float(duration_s)
    scaled = np.asarray(c, dtype=float) * d ** np.arange(6)  # p(u D) = sum_k (c_k D^k) u^k
    values = _SCREEN_BASIS @ scaled  # (3, n): alpha, D alpha_dot, D^2 alpha_ddot at u = k / (n - 1)
    m = SCREEN_MARGIN
    return bool(
        values[0].min() < -TOLERANCE - m
        or values[0].max() > 1.0 + TOLERANCE + m
        or np.abs(values[1]).max() > limits.rate_max_1_s * d * (1.0 + TOLERANCE + m)
        or np.abs(values[2]).max() > limits.accel_max_1_s2 * d * d * (1.0 + TOLERANCE + m)
    )


def _screen_basis(n: int) -> np.ndarray:
    """(3, n, 6): u^k, k u^(k-1), k (k-1) u^(k-2) at n equally spaced u in [0, 1]."""
    u = np.linspace(0.0, 1.0, n)[:, None]
    k = np.arange(6)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        p0 = u**k
        p1 = np.where(k >= 1, k * u ** np.maximum(k - 1, 0), 0.0)
        p2 = np.where(k >= 2, k * (k - 1) * u ** np.maximum(k - 2, 0), 0.0)
    return np.stack((p0, p1, p2))


_SCREEN_BASIS = _screen_basis(SCREEN_POINTS)


def within_limits(coeffs: np.ndarray, duration_s: float, limits: ScalingLimits) -> bool:
    """The transition keeps 0 <= alpha <= 1, |alpha_dot| <= rate_max, |alpha_ddot| <= accel_max (exact).

    A transition clearly beyond a bound at a sample is rejected first (``_clearly_outside``, same answer), and
    the answers of the last ``WITHIN_LIMITS_CACHE`` transitions are remembered (a pure function of the
    coefficients' bits, D and the bounds: at a steady override the same transitions are tried every cycle)."""
    c = np.ascontiguousarray(coeffs, dtype=float)
    return _within_limits_cached(c.tobytes(), float(duration_s), limits.rate_max_1_s, limits.accel_max_1_s2)


WITHIN_LIMITS_CACHE = 256


@functools.lru_cache(maxsize=WITHIN_LIMITS_CACHE)
def _within_limits_cached(c_bytes: bytes, duration_s: float, rate_max: float, accel_max: float) -> bool:
    return _within_limits(np.frombuffer(c_bytes), duration_s, ScalingLimits(rate_max, accel_max))


def _within_limits(c: np.ndarray, duration_s: float, limits: ScalingLimits) -> bool:
    if _clearly_outside(c, duration_s, limits):
        return False
    lo, hi = _range(c, duration_s)
    rate = _extreme_abs(c[1:] * np.arange(1, 6), duration_s)
    accel = _extreme_abs(c[2:] * np.array([2.0, 6.0, 12.0, 20.0]), duration_s)
    return bool(
        lo >= -TOLERANCE
        and hi <= 1.0 + TOLERANCE
        and rate <= limits.rate_max_1_s * (1.0 + TOLERANCE)
        and accel <= limits.accel_max_1_s2 * (1.0 + TOLERANCE)
    )


def first_duration_s(h: float, limits: ScalingLimits) -> float:
    """D_0 = max(15 |h| / (8 rate_max), sqrt(10 |h| / (sqrt(3) accel_max)), MIN_DURATION_S)."""
    h = abs(float(h))
    return max(
        15.0 * h / (8.0 * limits.rate_max_1_s),
        math.sqrt(10.0 * h / (math.sqrt(3.0) * limits.accel_max_1_s2)),
        MIN_DURATION_S,
    )


def retarget(current: AlphaTransition, t_s: float, target: float, limits: ScalingLimits) -> AlphaTransition:
    """The schedule after commanding ``target`` (clipped to [0, 1]) at ``t_s`` (module docstring)."""
    target = min(max(float(target), 0.0), 1.0)
    a, ad, add = current.state_at(t_s)
    s = current.path_time_at(t_s)
    if abs(target - a) < TOLERANCE and abs(ad) < TOLERANCE and abs(add) < TOLERANCE:
        return replace(AlphaTransition.constant(t_s, s, target), previous=replace(current, previous=None))
    if t_s < current.t_end_s and abs(current.target - target) < TOLERANCE:
        return current  # the same target while under way: the planned transition goes on
    duration = first_duration_s(target - a, limits)
    while duration <= MAX_DURATION_S:
        c = _rate_quintic(a, ad, add, target, duration)
        if within_limits(c, duration, limits):
            return AlphaTransition(float(t_s), s, c, duration, target, replace(current, previous=None))
        duration *= GROWTH
    return current


def _rate_quintic(a: float, ad: float, add: float, target: float, duration_s: float) -> np.ndarray:
    """``quintic_coefficients(a, ad, add, target, 0.0, 0.0, duration_s)`` of floats: the same operations on
    Python floats (bit for bit), without numpy's cost on 0-d arrays."""
    T, dq0, ddq0, dq1, ddq1 = float(duration_s), ad, add, 0.0, 0.0
    h = target - a
    c3 = (20.0 * h - (8.0 * dq1 + 12.0 * dq0) * T - (3.0 * ddq0 - ddq1) * T**2) / (2.0 * T**3)
    c4 = (-30.0 * h + (14.0 * dq1 + 16.0 * dq0) * T + (3.0 * ddq0 - 2.0 * ddq1) * T**2) / (2.0 * T**4)
    c5 = (12.0 * h - 6.0 * (dq1 + dq0) * T + (ddq1 - ddq0) * T**2) / (2.0 * T**5)
    return np.array([a, dq0, 0.5 * ddq0, c3, c4, c5])


def clamp_override(value) -> tuple[float, str]:
    """A commanded override as a valid alpha and why it was changed ("" if it was valid): NaN or not a
    number -> 0 (stop), outside [0, 1] -> the nearer bound (issue 14, "Bad input")."""
    try:
        alpha = float(value)
    except (TypeError, ValueError):
        return 0.0, f"speed override {value!r} is not a number: clamped to 0 (stop)"
    if math.isnan(alpha):
        return 0.0, "speed override NaN: clamped to 0 (stop)"
    if alpha < 0.0 or alpha > 1.0:
        clipped = min(max(alpha, 0.0), 1.0)
        return clipped, f"speed override {alpha!r} outside [0, 1]: clamped to {clipped:g}"
    return alpha, ""
