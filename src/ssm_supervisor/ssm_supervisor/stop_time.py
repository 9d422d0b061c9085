"""Stop-time strategies: the t_s of the stop trajectory (paper section 2.2); one interface, four of them.

- ``optimal_ipopt``: Approach 1 as in the paper and the authors' lab code, problem (1)-(2) solved online by
  IPOPT through CasADi (the reference formulation).
- ``optimal_exact``: the same problem (same constraint set) solved exactly and fast (see ``OptimalExact``).
- ``linear_search``: Approach 2, the first feasible t_s of an ascending set, else t_s,wc.
- ``static``: Approach 3, t_s = t_s,wc.

Problem (1)-(2): min over t_s in [t_s,min, t_s,max] of J(t_s) = w0 t_s + w1 |t_s - t_s,prev| subject to every
Table II limit (times the safety factor) along the stop trajectory of ``stop_trajectory`` (checked by
``feasibility.FeasibilityChecker`` at n intervals, or with exact kinematic extrema).

Every strategy validates its input (``InvalidStateError`` for NaN, inf, wrong sizes, states outside the Table
II limits) and returns a ``StopTimeResult``; when no feasible t_s is found, or the solver fails, the result
is t_s,wc with ``fallback=True`` and the reason, and ``feasible`` says whether that worst-case stop meets the
limits.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ssm_supervisor.feasibility import (
    FeasibilityChecker,
    FeasibilityReport,
    KinematicConstraints,
    exact_kinematic_extrema,
)
from ssm_supervisor.robot_model import FRICTION_MODELS, JointLimits, RobotModel
from ssm_supervisor.stop_trajectory import InvalidStateError, StopTrajectory, validate_state

__all__ = [
    "STRATEGY_NAMES",
    "InvalidStateError",
    "StopTimeParams",
    "StopTimeResult",
    "StopTimeStrategy",
    "make_strategy",
]

STRATEGY_NAMES = ("optimal_exact", "optimal_ipopt", "linear_search", "static")

# Smoothing of |t_s - t_s,prev| in optimal_ipopt: sqrt(x^2 + eps^2), at most eps [s] above |x|.
SMOOTH_ABS_EPS_S = 1e-4
# Scan step of optimal_exact over the torque and torque-rate limits (kinematic limits are solved exactly).
DYNAMIC_SCAN_STEP_S = 0.002


@dataclass(frozen=True)
class StopTimeParams:
    """Parameters of the stop-time strategies (defaults: docs/parameters.md)."""

    t_s_min_s: float = 0.01  # lower bound of t_s: lab code lbx = 0.01
    t_s_max_s: float = 0.40  # upper bound of t_s: lab code ubx (2024 revision)
    t_s_wc_s: float = 0.40  # worst-case stop time t_s,wc: paper Table V (Approach 3)
    w0: float = 1e6  # cost weight of t_s: lab code p1
    w1: float = 1e5  # cost weight of |t_s - t_s,prev|: lab code p2
    ipopt_max_iter: int = 7  # lab code (2023)
    linear_set_s: tuple[float, ...] = (
        0.05,
        0.10,
        0.15,
        0.20,
        0.25,
        0.30,
        0.35,
        0.40,
    )  # docs/parameters.md (inferred)
    n_intervals: int = 10  # constraint samples along the stop: lab code n = 10 (11 points)
    safety_factor: float = 0.8  # on every Table II limit: lab code toll = 0.8
    friction: str = "none"  # torque model: none (lab code), viscous_coulomb (paper eq. 3), gaz (Gaz et al.)
    feasibility_mode: str = "sampled"  # sampled (paper) or exact (polynomial extrema of the kinematic terms)
    tolerance_s: float = 1e-4  # optimal_exact resolution on t_s (issue 3)
    # Proposed: when no t_s <= t_s_max_s is feasible (at the peak speeds of the paper's tasks the shortest
    # feasible stop is up to 0.51 s, README), plan the smallest feasible t_s up to this bound rather than an
    # infeasible t_s,wc stop that the robot would reject; the zones are then sized with that t_s.
    t_s_extend_max_s: float = 1.0
    # Proposed (safety): a stop planned from a state already beyond the scaled limits (mid-stop, mid-resume)
    # is held to max(limit, its own initial value) for the terms t_s cannot change (``initial_relaxation``);
    # False: the paper's check, under which no t_s is feasible from such a state (a t_s,wc fault stop).
    exempt_initial_state: bool = True
    # Proposed (safety): a fault stop (unsafe sensing, overrun) from a valid robot state is the strategy's
    # feasible stop, the one the zones were sized with; False: t_s,wc (the paper's worst case), which from
    # the tasks' peak speeds is infeasible and moves the robot farther than the zones assumed.
    plan_fault_stops: bool = True

    def validate(self) -> None:
        """ValueError when the parameters are inconsistent."""
        ok = 0.0 < self.t_s_min_s <= self.t_s_max_s <= self.t_s_wc_s and math.isfinite(self.t_s_wc_s)
        if not ok:
            raise ValueError(f"need 0 < t_s_min_s <= t_s_max_s <= t_s_wc_s, got {self}")
        if not (self.w0 > 0.0 and self.w1 >= 0.0):
            raise ValueError(f"need w0 > 0 and w1 >= 0, got w0={self.w0}, w1={self.w1}")
        ts = tuple(self.linear_set_s)
        if not ts or any(b <= a for a, b in zip(ts, ts[1:], strict=False)) or ts[0] <= 0.0:
            raise ValueError(f"linear_set_s must be positive and strictly ascending, got {ts}")
        if self.friction not in FRICTION_MODELS:
            raise ValueError(f"friction must be one of {FRICTION_MODELS}, got {self.friction!r}")
        if not (math.isfinite(self.t_s_extend_max_s) and self.t_s_extend_max_s >= self.t_s_max_s):
            raise ValueError(f"need t_s_extend_max_s >= t_s_max_s, got {self.t_s_extend_max_s}")
        if self.tolerance_s <= 0.0 or self.n_intervals < 1 or self.ipopt_max_iter < 1:
            raise ValueError("need tolerance_s > 0, n_intervals >= 1, ipopt_max_iter >= 1")


RELAXATION_MARGIN = 1e-9  # relative: the initial sample itself passes despite rounding


def initial_relaxation(checker: FeasibilityChecker, q, dq, ddq) -> np.ndarray | None:
    """Divisors (6, n) of the ratios for a stop from a state beyond the scaled limits, or None if within.

    A stop from (q_i, dq_i, ddq_i) starts with exactly that state, whatever t_s: when |dq_i|, |ddq_i| or the
    torque tau(q_i, dq_i, ddq_i) already exceed safety_factor x Table II (during a stop or a resume ramp),
    the paper's check (eq. 2) has no feasible t_s. Instead each such term is held to max(1, r_0) times its
    scaled limit, r_0 its ratio at the initial state: the stop may not exceed where it starts (never more
    than the unscaled Table II, which ``validate_state`` enforces on the state), and returns within the
    scaled limits as it decelerates. Jerk and torque rate keep the scaled limits (a longer stop meets them).
    """
    r0 = np.ones((6, checker.limits.nq))
    r0[1] = np.abs(dq) / checker.limits.dq_max
    r0[2] = np.abs(ddq) / checker.limits.ddq_max
    r0[4] = (
        np.abs(checker.model.rnea_batch_unchecked(q[None], dq[None], ddq[None])[0]) / checker.limits.tau_max
    )
    if r0.max() <= 1.0:
        return None
    return np.maximum(r0 * (1.0 + RELAXATION_MARGIN), 1.0)


def relaxed_limits(limits: JointLimits, relax: np.ndarray) -> JointLimits:
    """``limits`` with velocity, acceleration and torque limits times the rows of ``relax`` (6, n)."""
    return JointLimits(
        q_min=limits.q_min,
        q_max=limits.q_max,
        dq_max=limits.dq_max * relax[1],
        ddq_max=limits.ddq_max * relax[2],
        dddq_max=limits.dddq_max,
        tau_max=limits.tau_max * relax[4],
        dtau_max=limits.dtau_max,
    )


@dataclass(frozen=True)
class StopTimeResult:
    """Outcome of a strategy: t_s [s], its stop trajectory, whether that stop meets every limit, the solve
    time [s], whether t_s is the t_s,wc fallback, why, and the limit binding at t_s ("torque joint 2")."""

    stop_time_s: float
    trajectory: StopTrajectory
    feasible: bool
    solve_time_s: float
    fallback: bool
    reason: str
    binding: str


class StopTimeStrategy(Protocol):
    """A way of choosing t_s from the state at t0 + t_r and the previous t_s."""

    name: str

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s: float) -> StopTimeResult: ...


class _StrategyBase:
    """Input validation, the feasibility checker, and result assembly shared by the strategies."""

    name = "base"

    def __init__(self, model: RobotModel, params: StopTimeParams):
        params.validate()
        if params.friction != model.friction:
            raise ValueError(
                f"params.friction={params.friction!r} but the model uses friction={model.friction!r}: "
                "build the RobotModel with the same friction model"
            )
        self.model = model
        self.params = params
        self.checker = FeasibilityChecker(
            model, params.safety_factor, params.n_intervals, params.feasibility_mode
        )
        self._relax: np.ndarray | None = None  # (6, 1..n) divisors of the ratios in the current solve

    def _inputs(self, q_i, dq_i, ddq_i, prev_stop_time_s):
        """Validated state and clipped t_s,prev; sets the relaxation of this solve (``initial_relaxation``)."""
        q, dq, ddq = validate_state(q_i, dq_i, ddq_i, self.model.limits)
        self._relax = None
        if self.params.exempt_initial_state:
            self._relax = initial_relaxation(self.checker, q, dq, ddq)
        try:
            prev = float(prev_stop_time_s)
        except (TypeError, ValueError) as exc:
            raise InvalidStateError(f"previous stop time is not a number: {prev_stop_time_s!r}") from exc
        if not math.isfinite(prev):
            raise InvalidStateError(f"previous stop time must be finite, got {prev}")
        p = self.params
        return q, dq, ddq, min(max(prev, p.t_s_min_s), p.t_s_max_s)

    def _ratios(self, q, dq, ddq, T: float) -> np.ndarray:
        """(6, n) ratios of the stop of T s against the limits of this solve (relaxed, see ``_inputs``)."""
        r = self.checker.ratios(q, dq, ddq, T)
        return r if self._relax is None else r / self._relax

    def _limits(self) -> JointLimits:
        """The scaled limits of this solve (relaxed where the initial state is beyond them)."""
        return (
            self.checker.limits if self._relax is None else relaxed_limits(self.checker.limits, self._relax)
        )

    def _kinematic_constraints(self, q, dq, ddq, u=None) -> KinematicConstraints:
        """Sampled kinematic constraints (at ``u``, default the checker's samples) under ``_limits()``."""
        if self._relax is None:
            return self.checker.kinematic_constraints(q, dq, ddq, u)
        u = self.checker.u if u is None else np.asarray(u, dtype=float)
        return KinematicConstraints.build(q, dq, ddq, u, self._limits())

    def _result(self, q, dq, ddq, T, ratios, start, fallback=False, reason="") -> StopTimeResult:
        if ratios is None:
            ratios = self._ratios(q, dq, ddq, T)
        report = FeasibilityReport.from_ratios(ratios)
        return StopTimeResult(
            stop_time_s=float(T),
            trajectory=StopTrajectory.plan(q, dq, ddq, T),
            feasible=report.feasible,
            solve_time_s=time.perf_counter() - start,
            fallback=fallback,
            reason=reason or ("optimum" if report.feasible else "infeasible"),
            binding=report.binding,
        )

    def _beyond_bounds(self, q, dq, ddq, start, times_s, reason: str) -> StopTimeResult:
        """No t_s within the bounds is feasible: the first feasible of ``times_s`` (ascending, above
        t_s_max_s, up to t_s_extend_max_s), else the t_s,wc fallback. Not a fallback: a feasible stop exists,
        only longer than the paper's bound; the reason says so."""
        for T in times_s:
            r = self._ratios(q, dq, ddq, T)
            if r.max() <= 1.0:
                return self._result(
                    q, dq, ddq, T, r, start, reason=f"{reason}: smallest feasible beyond t_s,max is {T:.4f} s"
                )
        return self._fallback(q, dq, ddq, start, f"{reason} (nor up to {self.params.t_s_extend_max_s} s)")

    def _fallback(self, q, dq, ddq, start, reason: str) -> StopTimeResult:
        return self._result(
            q, dq, ddq, self.params.t_s_wc_s, None, start, True, f"fallback to t_s,wc: {reason}"
        )


class StaticStrategy(_StrategyBase):
    """Approach 3 (paper 2.2.3): t_s = t_s,wc always (its feasibility is reported, never changes t_s)."""

    name = "static"

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s: float) -> StopTimeResult:
        start = time.perf_counter()
        q, dq, ddq, _ = self._inputs(q_i, dq_i, ddq_i, prev_stop_time_s)
        return self._result(q, dq, ddq, self.params.t_s_wc_s, None, start, reason="static t_s,wc")


class LinearSearchStrategy(_StrategyBase):
    """Approach 2 (paper 2.2.2): the first feasible t_s of the ascending ``linear_set_s``, else t_s,wc."""

    name = "linear_search"

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s: float) -> StopTimeResult:
        start = time.perf_counter()
        q, dq, ddq, _ = self._inputs(q_i, dq_i, ddq_i, prev_stop_time_s)
        last = None
        ts = self.params.linear_set_s
        for T in ts:
            r = self._ratios(q, dq, ddq, T)
            if r.max() <= 1.0:
                return self._result(q, dq, ddq, T, r, start, reason="first feasible of the set")
            last = FeasibilityReport.from_ratios(r)
        step = ts[-1] - ts[-2] if len(ts) > 1 else ts[-1]  # the set's own spacing, continued
        beyond = np.arange(1, int(math.floor((self.params.t_s_extend_max_s - ts[-1]) / step + 1e-9)) + 1)
        return self._beyond_bounds(
            q, dq, ddq, start, ts[-1] + step * beyond, f"no feasible t_s in the set ({last.binding} at {T} s)"
        )


class OptimalExact(_StrategyBase):
    """Problem (1)-(2) solved exactly, with the same constraint set as ``optimal_ipopt``.

    Why this is the optimum. With p = t_s,prev clipped to [t_s,min, t_s,max],
    J(t) = (w0 - w1) t + w1 p for t < p and J(t) = (w0 + w1) t - w1 p for t >= p.
    - w1 <= w0: J is non-decreasing on [t_s,min, t_s,max], so the minimum of J over the (closed) feasible
      set F is attained at min F, the smallest feasible t_s (w1 < w0 is the default: 1e5 < 1e6, and then the
      |t_s - t_s,prev| term never moves the optimum).
    - w1 > w0: J decreases (slope -(w1 - w0)) up to p and increases (slope w0 + w1) after it. If p is feasible
      it is the optimum; otherwise the optimum is the better (by J) of max(F ∩ [t_s,min, p]) and
      min(F ∩ [p, t_s,max]): t_s "sticks" at t_s,prev, ratcheting the zones.
    F need not be an interval (longer stops overshoot further toward the position limits, the velocity can
    grow first when the stop starts accelerating, torque terms change shape), so nothing assumes monotonicity.

    How min F (or max F below p) is found, to ``tolerance_s``:
    1. Kinematic limits (position, velocity, acceleration, jerk) at the samples are quadratics in t_s or in
       1 / t_s (``feasibility.KinematicConstraints``): the nearest kinematically feasible t_s in the search
       direction is found exactly by jumping over the roots of the violated inequalities (no resolution
       involved). In "exact" mode the true extrema are enforced by adding the extremum instants as extra
       constraint points (cutting planes) until the exact check passes.
    2. The full check (torque by RNEA and torque rate included) is run at that t_s. If a torque term fails,
       the search steps on (``_dynamic_step``: at least ``DYNAMIC_SCAN_STEP_S`` = 2 ms; longer steps from a
       secant or a 1/t_s model of the ratio when it is far above 1) and repeats 1-2; once a feasible t_s
       follows a torque-infeasible one, the bracket is narrowed to ``tolerance_s`` (1e-4 s) on the full
       check (``_bracket``). The resolution assumption: the max ratio crosses 1 at most once between two
       consecutive scan points (no torque-feasible island is skipped). Torque and torque rate are smooth in
       t_s (inertial parts ~ 1/t_s and 1/t_s^2), and the unit tests compare the result with a brute-force
       scan at 1e-4 s.
    The returned t_s always passes the full check (it is verified, never extrapolated).
    """

    name = "optimal_exact"

    def __init__(
        self, model: RobotModel, params: StopTimeParams, dynamic_step_s: float = DYNAMIC_SCAN_STEP_S
    ):
        super().__init__(model, params)
        self.dynamic_step_s = float(dynamic_step_s)

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s: float) -> StopTimeResult:
        start = time.perf_counter()
        q, dq, ddq, prev = self._inputs(q_i, dq_i, ddq_i, prev_stop_time_s)
        p = self.params
        kc = self._kinematic_constraints(q, dq, ddq)
        if p.w1 <= p.w0:
            found = self._search(q, dq, ddq, kc, p.t_s_min_s, +1, p.t_s_min_s, p.t_s_max_s)
            if found is None:
                return self._extend(q, dq, ddq, kc, start)
            return self._result(q, dq, ddq, found[0], found[1], start, reason="smallest feasible t_s")
        r_prev = self._ratios(q, dq, ddq, prev)
        if r_prev.max() <= 1.0:
            return self._result(q, dq, ddq, prev, r_prev, start, reason="t_s,prev feasible (w1 > w0)")
        above = self._search(q, dq, ddq, kc, prev, +1, prev, p.t_s_max_s)
        below = self._search(q, dq, ddq, kc, prev, -1, p.t_s_min_s, prev)
        options = [x for x in (above, below) if x is not None]
        if not options:
            return self._extend(q, dq, ddq, kc, start)
        best = min(options, key=lambda x: p.w0 * x[0] + p.w1 * abs(x[0] - prev))
        return self._result(
            q, dq, ddq, best[0], best[1], start, reason="nearest feasible to t_s,prev (w1 > w0)"
        )

    def _extend(self, q, dq, ddq, kc: KinematicConstraints, start) -> StopTimeResult:
        """Nothing feasible in [t_s,min, t_s,max]: the smallest feasible t_s up to t_s_extend_max_s (same
        exact search), else the t_s,wc fallback."""
        p = self.params
        reason = f"no feasible t_s in [{p.t_s_min_s}, {p.t_s_max_s}] s"
        found = None
        if p.t_s_extend_max_s > p.t_s_max_s:
            found = self._search(q, dq, ddq, kc, p.t_s_max_s, +1, p.t_s_max_s, p.t_s_extend_max_s)
        if found is None:
            return self._fallback(q, dq, ddq, start, f"{reason} (nor up to {p.t_s_extend_max_s} s)")
        return self._result(
            q, dq, ddq, found[0], found[1], start,
            reason=f"{reason}: smallest feasible beyond t_s,max is {found[0]:.4f} s",
        )  # fmt: skip

    def _search(
        self, q, dq, ddq, kc: KinematicConstraints, T: float, direction: int, T_lo: float, T_hi: float
    ):
        """(t_s, ratios) of the nearest feasible t_s from T in ``direction`` within [T_lo, T_hi], or None."""
        exact = self.checker.mode == "exact"
        fails: list[tuple[float, float]] = []  # (t_s, max ratio) of the scan points failing a torque term
        cuts = 0
        for _ in range(400):
            Tk = kc.next_feasible(T, direction, T_lo, T_hi)
            if Tk is None:
                return None
            r = self._ratios(q, dq, ddq, Tk)
            if r.max() <= 1.0:
                if not fails:
                    return Tk, r
                jumped = abs(Tk - T) > 1e-7  # Tk is an exact kinematic boundary beyond the scan point T
                if jumped and abs(T - fails[-1][0]) <= self.dynamic_step_s * (1.0 + 1e-9):
                    return Tk, r
                return self._bracket(q, dq, ddq, fails[-1], (Tk, float(r.max()), r))
            if r[:4].max() > 1.0:  # kinematic: exact-mode extremum between samples, or rounding at a root
                if exact and cuts < 30:
                    cuts += 1
                    kc = kc.merged(self._cut(q, dq, ddq, Tk, r))
                    T = Tk
                else:
                    T = Tk + direction * 0.25 * self.params.tolerance_s
                continue
            fails.append((Tk, float(r.max())))
            T = Tk + direction * self._dynamic_step(fails, r, direction)
            if not (T_lo <= T <= T_hi):  # the last scan step ends at the interval end
                T = T_hi if direction > 0 else T_lo
                if abs(T - Tk) < 1e-12:
                    return None
        return None

    def _dynamic_step(self, fails: list[tuple[float, float]], r: np.ndarray, direction: int) -> float:
        """Scan step after a torque-term failure: at least ``dynamic_step_s``; forward, the secant of the max
        ratio through the last two failures when it decreases, else the distance at which the violated ratios
        would reach 1 if torque fell as 1/t_s and torque rate as 1/t_s^2 (their inertial parts)."""
        h = self.dynamic_step_s
        if direction < 0:
            return h
        (T2, f2) = fails[-1]
        if len(fails) >= 2 and fails[-2][1] > f2:
            T1, f1 = fails[-2]
            return max(h, (f2 - 1.0) * (T2 - T1) / (f1 - f2))
        grow = max(float(r[4].max()), math.sqrt(max(float(r[5].max()), 0.0)), 1.0)
        return max(h, T2 * (grow - 1.0))

    def _bracket(self, q, dq, ddq, bad: tuple, good: tuple):
        """Narrow the bracket bad = (t, f), good = (t, f, ratios) (f = max ratio, > 1 and <= 1) to
        ``tolerance_s`` on the full check, with probes at +-tol/2 around the linear interpolation of f = 1
        and a bisection step whenever that does not halve the bracket. Returns (t_s, ratios) of its end."""
        tol = self.params.tolerance_s
        (tb, fb), (tg, fg, rg) = bad, good
        for _ in range(100):
            width = abs(tg - tb)
            if width <= tol:
                break
            sgn = 1.0 if tg > tb else -1.0
            tp = tb + (fb - 1.0) / max(fb - fg, 1e-12) * (tg - tb)
            probes = [tp - sgn * 0.5 * tol, tp + sgn * 0.5 * tol]
            for t in probes:
                if not (min(tb, tg) < t < max(tb, tg)):
                    continue
                r = self._ratios(q, dq, ddq, t)
                f = float(r.max())
                if f <= 1.0:
                    tg, fg, rg = t, f, r
                    break
                tb, fb = t, f
            if abs(tg - tb) > 0.5 * width:  # the interpolation did not help: bisect
                t = 0.5 * (tb + tg)
                r = self._ratios(q, dq, ddq, t)
                f = float(r.max())
                if f <= 1.0:
                    tg, fg, rg = t, f, r
                else:
                    tb, fb = t, f
        return tg, rg

    def _cut(self, q, dq, ddq, T, ratios) -> KinematicConstraints:
        """Constraints at the instants of the violated exact kinematic extrema (cutting planes)."""
        _, u_star = exact_kinematic_extrema(q, dq, ddq, T, self._limits())
        u = np.unique(np.round(u_star[ratios[:4] > 1.0], 12))
        return self._kinematic_constraints(q, dq, ddq, u)


class OptimalIpopt(_StrategyBase):
    """Problem (1)-(2) in CasADi + IPOPT, as the authors' lab code (the reference formulation).

    Decision variables x = (t_s, e): the non-smooth |t_s - t_s,prev| is replaced exactly by a slack e with
    e >= t_s - t_s,prev and e >= t_s,prev - t_s, cost w0 t_s + w1 e (at the optimum e = |t_s - t_s,prev|).
    Parameters (q_i, dq_i, ddq_i, t_s,prev). Constraints at the n + 1 samples u_k = k / n: position, velocity,
    acceleration, jerk in closed form (``stop_trajectory``, coefficients symbolic in t_s), torque from the
    CasADi RNEA (``casadi_dynamics``) mapped over the samples, torque rate as the backward difference: the
    same constraint set as ``feasibility.FeasibilityChecker`` in sampled mode. Built once; each solve warm
    starts from t_s,prev, with max_iter 7 (lab code) and print_level 0. A solve that does not converge, or
    whose t_s fails the numeric feasibility check, falls back to t_s,wc and says why.
    """

    name = "optimal_ipopt"

    def __init__(
        self,
        model: RobotModel,
        params: StopTimeParams,
        ipopt_options: dict | None = None,
        abs_model: str = "smooth",
    ):
        super().__init__(model, params)
        if abs_model not in ("smooth", "slack"):
            raise ValueError(f"abs_model must be 'smooth' or 'slack', got {abs_model!r}")
        self.abs_model = abs_model
        self._extra_options = dict(ipopt_options or {})
        self._solver, self._lbg, self._ubg = self._build()
        # (lam_x, lam_g) of the previous solve if it converged, for the dual warm start (a cold start after a
        # failure: stale multipliers of an older state made more solves fail, measured in the benchmark)
        self._multipliers = None

    def _build(self):
        import casadi as ca

        from ssm_supervisor.casadi_dynamics import rnea_function

        p, n, lim = self.params, self.params.n_intervals, self.checker.limits
        t, e = ca.SX.sym("t"), ca.SX.sym("e")
        q0, v0, a0 = (ca.SX.sym(s, self.model.nq) for s in ("q0", "v0", "a0"))
        t_prev = ca.SX.sym("t_prev")
        u = np.linspace(0.0, 1.0, n + 1)
        A = [ca.DM(self.checker._A[k, :, 0]).T for k in range(4)]  # rows (1, n+1)
        B = [ca.DM(self.checker._B[k, :, 0]).T for k in range(4)]
        ones = ca.DM.ones(1, n + 1)
        Q = ca.mtimes(q0, ones) + ca.mtimes(v0 * t, A[0]) + ca.mtimes(a0 * t**2, B[0])  # (n_q, n+1)
        dQ = ca.mtimes(v0, A[1]) + ca.mtimes(a0 * t, B[1])
        ddQ = ca.mtimes(v0 / t, A[2]) + ca.mtimes(a0, B[2])
        dddQ = ca.mtimes(v0 / t**2, A[3]) + ca.mtimes(a0 / t, B[3])
        tau = rnea_function(self.model).map(len(u))(Q, dQ, ddQ)
        dtau = (tau[:, 1:] - tau[:, :-1]) * (n / t)
        # every constraint as a ratio value / limit in [-1, 1] (position: (q - q_mid) / q_half): well scaled
        mid, half = 0.5 * (lim.q_max + lim.q_min), 0.5 * (lim.q_max - lim.q_min)
        rows = [
            (Q - ca.mtimes(ca.DM(mid), ones), half),
            (dQ, lim.dq_max),
            (ddQ, lim.ddq_max),
            (dddQ, lim.dddq_max),
            (tau, lim.tau_max),
            (dtau, lim.dtau_max),
        ]
        g = ca.vertcat(*(ca.vec(ca.mtimes(ca.diag(ca.DM(1.0 / bound)), X)) for X, bound in rows))
        ng = g.shape[0]
        lbg, ubg = -np.ones(ng), np.ones(ng)
        if self.abs_model == "slack":
            g = ca.vertcat(g, e - (t - t_prev), e - (t_prev - t))
            x, f = ca.vertcat(t, e), p.w0 * t + p.w1 * e
            lbg, ubg = np.concatenate([lbg, [0.0, 0.0]]), np.concatenate([ubg, [np.inf, np.inf]])
        else:
            x, f = t, p.w0 * t + p.w1 * ca.sqrt((t - t_prev) ** 2 + SMOOTH_ABS_EPS_S**2)
        nlp = {"x": x, "p": ca.vertcat(q0, v0, a0, t_prev), "f": f, "g": g}
        opts = {
            "ipopt.max_iter": int(p.ipopt_max_iter),  # lab code: 7
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
            "ipopt.bound_relax_factor": 0.0,  # keep the returned t_s inside the limits (no relaxed bounds)
            "ipopt.honor_original_bounds": "yes",
            # warm start from the previous solution, primal (t_s,prev, lab code) and dual (its multipliers):
            "ipopt.warm_start_init_point": "yes",
            "ipopt.warm_start_bound_push": 1e-5,
            "ipopt.warm_start_mult_bound_push": 1e-5,
            "ipopt.mu_init": 1e-4,
            "ipopt.mu_strategy": "adaptive",
            # a quasi-Newton Hessian: fewer iterations here than the exact one (measured, README)
            "ipopt.hessian_approximation": "limited-memory",
            "error_on_fail": False,
        }
        opts.update(self._extra_options)
        return ca.nlpsol("stop_time", "ipopt", nlp, opts), lbg, ubg

    def solve(self, q_i, dq_i, ddq_i, prev_stop_time_s: float) -> StopTimeResult:
        start = time.perf_counter()
        q, dq, ddq, prev = self._inputs(q_i, dq_i, ddq_i, prev_stop_time_s)
        p = self.params
        nx = 2 if self.abs_model == "slack" else 1
        args = {
            "x0": [prev, 0.0][:nx],  # warm start: the previous t_s (lab code)
            "p": np.concatenate([q, dq, ddq, [prev]]),
            "lbx": [p.t_s_min_s, 0.0][:nx],
            "ubx": [p.t_s_max_s, np.inf][:nx],
            "lbg": self._lbg,
            "ubg": self._ubg,
        }
        if self._multipliers is not None:
            args["lam_x0"], args["lam_g0"] = self._multipliers
        try:
            sol = self._solver(**args)
            stats = self._solver.stats()
        except RuntimeError as exc:  # CasADi raises on evaluation errors
            self._multipliers = None
            return self._fallback(q, dq, ddq, start, f"ipopt error: {exc}")
        status = str(stats.get("return_status", "unknown"))
        self._multipliers = (sol["lam_x"], sol["lam_g"]) if stats.get("success", False) else None
        T = float(sol["x"][0])
        if not stats.get("success", False):
            return self._fallback(q, dq, ddq, start, f"ipopt: {status}")
        if not (math.isfinite(T) and p.t_s_min_s <= T <= p.t_s_max_s):
            return self._fallback(q, dq, ddq, start, f"ipopt returned t_s={T} outside the bounds")
        r = self._ratios(q, dq, ddq, T)
        if r.max() > 1.0:
            rep = FeasibilityReport.from_ratios(r)
            return self._fallback(
                q,
                dq,
                ddq,
                start,
                f"ipopt ({status}) t_s={T:.5f} fails the numeric check ({rep.binding} {rep.ratio:.4f})",
            )
        return self._result(q, dq, ddq, T, r, start, reason=f"ipopt: {status}")


_STRATEGIES = {
    "optimal_exact": OptimalExact,
    "optimal_ipopt": OptimalIpopt,
    "linear_search": LinearSearchStrategy,
    "static": StaticStrategy,
}


def make_strategy(name: str, model: RobotModel, params: StopTimeParams) -> StopTimeStrategy:
    """The strategy called ``name`` (one of STRATEGY_NAMES) on ``model`` with ``params``."""
    try:
        cls = _STRATEGIES[name]
    except KeyError:
        raise ValueError(f"unknown stop-time strategy {name!r}; expected one of {STRATEGY_NAMES}") from None
    return cls(model, params)
