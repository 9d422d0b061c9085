"""Feasibility of a stop trajectory against the Table II limits times a safety factor (paper eq. 2).

Limits checked for every joint (``LIMIT_KINDS``): position, velocity, acceleration, jerk, torque (RNEA of
eq. 3 with the model's friction) and torque rate. Velocity, acceleration, jerk, torque and torque rate are
compared with the Table II limits times ``safety_factor`` (0.8, lab code ``toll``); the position range is not
scaled (it is a geometric range, see ``JointLimits.scaled``).

Each limit is expressed as a ratio value / limit (feasible when <= 1):
- position: |q - q_mid| / q_half, with q_mid, q_half the centre and half-width of [q_min, q_max];
- the others: |x| / (safety_factor x_max).

Modes:
- ``"sampled"`` (the paper and lab code): n intervals (n + 1 points, u = k / n, k = 0..n) along the stop;
  position, velocity, acceleration and jerk are the closed-form values at the points; the torque rate is
  the backward difference (tau_k - tau_{k-1}) / (t_s / n) between consecutive points, starting from the
  torque at the initial state (k = 0).
- ``"exact"``: position, velocity, acceleration and jerk use their true extrema over [0, t_s], found in closed
  form from the roots of the derivative polynomial (see ``kinematic_extrema``); torque and torque rate are
  still sampled (no closed form).

The module also provides the sampled kinematic constraints as polynomials in t_s (position, velocity) or
in 1 / t_s (acceleration, jerk), and ``KinematicConstraints.next_feasible``, the exact nearest kinematically
feasible t_s in a direction, used by the stop-time strategies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from ssm_supervisor.robot_model import JointLimits, RobotModel
from ssm_supervisor.stop_trajectory import (
    BASIS_A_DERIVS,
    BASIS_B_DERIVS,
    StopTrajectory,
    stop_basis,
    validate_state,
)

LIMIT_KINDS = ("position", "velocity", "acceleration", "jerk", "torque", "torque_rate")
KINEMATIC_KINDS = LIMIT_KINDS[:4]
FEASIBILITY_MODES = ("sampled", "exact")


@dataclass(frozen=True)
class FeasibilityReport:
    """Result of a feasibility check: ``ratios[kind, joint]`` = max over the stop of value / limit."""

    feasible: bool
    ratios: np.ndarray  # (6, n), rows in LIMIT_KINDS order
    binding_kind: str
    binding_joint: int  # 1..n
    ratio: float  # ratios.max()

    @property
    def binding(self) -> str:
        """The limit closest to (or furthest beyond) its bound, e.g. ``"acceleration joint 2"``."""
        return f"{self.binding_kind} joint {self.binding_joint}"

    @classmethod
    def from_ratios(cls, ratios: np.ndarray) -> FeasibilityReport:
        """Report of a (6, n) ratio array."""
        flat = int(np.argmax(ratios))
        k, j = divmod(flat, ratios.shape[1])
        r = float(ratios[k, j])
        return cls(bool(r <= 1.0), ratios, LIMIT_KINDS[k], j + 1, r)


# ---------------------------------------------------------------------------------------------------------
# Basis of the four kinematic kinds, stacked: row d = derivative d (0 position .. 3 jerk)
# ---------------------------------------------------------------------------------------------------------
def _pad(c: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros(n)
    out[: len(c)] = c
    return out


def _deflate(coeffs: np.ndarray, times: int) -> np.ndarray:
    """coeffs / (1 - u)^times, which must divide exactly (the stop ends at rest, see stop_trajectory)."""
    if times == 0:
        return coeffs
    quot, rem = P.polydiv(coeffs, P.polypow([1.0, -1.0], times))
    if not np.allclose(rem, 0.0, atol=1e-9):
        raise ArithmeticError("basis polynomial does not vanish at u = 1")
    return quot


_POLY_A = np.array([_pad(c, 6) for c in BASIS_A_DERIVS])  # (4, 6), A^(d) in power basis
_POLY_B = np.array([_pad(c, 6) for c in BASIS_B_DERIVS])
# The derivative of kind d is kind d + 1. At u = 1 the stop is at rest, so A', B' have a double root and
# A'', B'' a simple root there; dividing them out leaves quadratics (or lower) whose roots in (0, 1) are the
# interior extrema of kind d. Rows: kind d; columns: coefficients of degree 0..2.
_DEFLATION = (2, 1, 0, 0)
_EXT_A = np.array([_pad(_deflate(P.polyder(BASIS_A_DERIVS[d]), m), 3) for d, m in enumerate(_DEFLATION)])
_EXT_B = np.array([_pad(_deflate(P.polyder(BASIS_B_DERIVS[d]), m), 3) for d, m in enumerate(_DEFLATION)])


def _time_scales(T):
    """Scales of dq_i, ddq_i in kind d: q^(d) = dq_i T^(1-d) A^(d) + ddq_i T^(2-d) B^(d) (+ q_i if d = 0)."""
    T = np.asarray(T, dtype=float)
    inv = 1.0 / T
    return np.stack([T, np.ones_like(T), inv, inv * inv]), np.stack([T * T, T, np.ones_like(T), inv])


def quadratic_roots(c0, c1, c2) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of c0 + c1 z + c2 z^2 = 0, elementwise; NaN or +-inf where a root does not exist.

    Stable form: q = -(c1 + sign(c1) sqrt(disc)) / 2, roots q / c2 and c0 / q; with c2 = 0 the first is
    +-inf or NaN and the second is the root of the linear equation.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = c1 * c1 - 4.0 * c2 * c0
        q = -0.5 * (c1 + np.copysign(np.sqrt(np.maximum(disc, 0.0)), c1))
        r1 = q / c2
        r2 = c0 / q
        real = disc >= 0.0
        return np.where(real, r1, np.nan), np.where(real, r2, np.nan)


def _horner(coeffs: np.ndarray, u: np.ndarray) -> np.ndarray:
    """sum_k coeffs[k] u^k with coeffs[k] broadcastable against u."""
    out = coeffs[-1] * np.ones_like(u)
    for k in range(coeffs.shape[0] - 2, -1, -1):
        out = out * u + coeffs[k]
    return out


def exact_kinematic_extrema(q_i, dq_i, ddq_i, T, limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """Ratios over the whole stop [0, T] and where they occur: arrays (4, ..., n) of ratio and u in [0, 1].

    Kinds: position (|q - q_mid| / q_half), velocity, acceleration, jerk (|x| / limit). The extremum of kind
    d lies at u = 0, u = 1 or a root in (0, 1) of the deflated derivative (a quadratic, closed form).
    ``T`` is a scalar or an array of shape (m, 1) for m stop times at once (results (4, m, n)).
    """
    sa, sb = _time_scales(T)  # (4,) or (4, m, 1)
    if np.ndim(T) == 0:
        sa, sb = sa[:, None], sb[:, None]
    alpha, beta = dq_i * sa, ddq_i * sb  # (4, n) or (4, m, n)
    shp = (4,) + (1,) * (alpha.ndim - 1)
    c = [alpha * _EXT_A[:, k].reshape(shp) + beta * _EXT_B[:, k].reshape(shp) for k in range(3)]
    r1, r2 = quadratic_roots(c[0], c[1], c[2])
    zeros = np.zeros_like(alpha)
    cand = np.stack([zeros, zeros + 1.0, r1, r2])  # (4 candidates, 4 kinds, ..., n)
    cand = np.where((cand >= 0.0) & (cand <= 1.0), cand, 0.0)  # no root in [0, 1]: use u = 0
    cshape = (6, 1, 4) + (1,) * (alpha.ndim - 1)
    val = alpha * _horner(_POLY_A.T.reshape(cshape), cand) + beta * _horner(_POLY_B.T.reshape(cshape), cand)
    mid = 0.5 * (limits.q_max + limits.q_min)
    half = 0.5 * (limits.q_max - limits.q_min)
    offset = np.zeros((4, limits.nq))
    offset[0] = mid - q_i
    bound = np.stack([half, limits.dq_max, limits.ddq_max, limits.dddq_max])
    bshape = (4,) + (1,) * (alpha.ndim - 2) + (limits.nq,)
    ratio = np.abs(val - offset.reshape(bshape)) / bound.reshape(bshape)
    arg = ratio.argmax(axis=0)
    return np.take_along_axis(ratio, arg[None], 0)[0], np.take_along_axis(cand, arg[None], 0)[0]


# ---------------------------------------------------------------------------------------------------------
# Sampled kinematic constraints as quadratics in T
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class KinematicConstraints:
    """The kinematic limits at given sample points as N inequalities g(T) = e0 + e1 T + e2 T^2 >= 0.

    With u fixed, position and velocity are polynomials in T (q_i - q_mid + dq_i A T + ddq_i B T^2, and
    dq_i A' + ddq_i B' T), acceleration and jerk polynomials in s = 1 / T (ddq_i B'' + dq_i A'' s, and
    ddq_i B''' s + dq_i A''' s^2), see stop_trajectory. |p| <= L gives two inequalities, L - p >= 0 and
    L + p >= 0; those in s are multiplied by T^2 > 0. ``coeffs`` has shape (3, N): rows e0, e1, e2.
    """

    coeffs: np.ndarray

    @classmethod
    def build(cls, q_i, dq_i, ddq_i, u: np.ndarray, limits: JointLimits) -> KinematicConstraints:
        """Constraints at normalised times ``u`` (shape (m,)) for the stop from (q_i, dq_i, ddq_i)."""
        (a0, b0), (a1, b1), (a2, b2), (a3, b3) = (stop_basis(u, k) for k in range(4))
        mid = 0.5 * (limits.q_max + limits.q_min)
        half = 0.5 * (limits.q_max - limits.q_min)
        ones = np.ones((len(u), 1))
        zero = np.zeros((len(u), limits.nq))
        # p = c0 + c1 z + c2 z^2 for position, velocity (z = T) and acceleration, jerk (z = s)
        c0 = np.stack([ones * (q_i - mid), np.outer(a1, dq_i), np.outer(b2, ddq_i), zero])
        c1 = np.stack([np.outer(a0, dq_i), np.outer(b1, ddq_i), np.outer(a2, dq_i), np.outer(b3, ddq_i)])
        c2 = np.stack([np.outer(b0, ddq_i), zero, zero, np.outer(a3, dq_i)])
        L = np.stack([half, limits.dq_max, limits.ddq_max, limits.dddq_max])[:, None, :] * ones
        c0, c1, c2, L = (x.reshape(4, -1) for x in (c0, c1, c2, L))
        # in T: L -+ p;  in s, times T^2: -+c2 -+ c1 T + (L -+ c0) T^2
        e0 = np.concatenate([L[:2] - c0[:2], L[:2] + c0[:2], -c2[2:], c2[2:]]).ravel()
        e1 = np.concatenate([-c1[:2], c1[:2], -c1[2:], c1[2:]]).ravel()
        e2 = np.concatenate([-c2[:2], c2[:2], L[2:] - c0[2:], L[2:] + c0[2:]]).ravel()
        return cls(np.stack([e0, e1, e2]))

    def merged(self, other: KinematicConstraints) -> KinematicConstraints:
        """Both constraint sets."""
        return KinematicConstraints(np.concatenate([self.coeffs, other.coeffs], axis=1))

    def satisfied(self, T: float) -> bool:
        """True when every inequality holds at T."""
        e0, e1, e2 = self.coeffs
        return bool(np.all(e0 + T * (e1 + T * e2) >= 0.0))

    def next_feasible(self, T: float, direction: int, T_lo: float, T_hi: float, eps_s: float = 1e-9):
        """The nearest T' from T in ``direction`` (+1 later, -1 earlier) in [T_lo, T_hi] meeting every
        inequality, or None when there is none.

        Exact: a violated inequality (g(T) < 0) cannot hold again before its nearest root in the direction
        of travel, so jumping to the farthest of those roots over the violated inequalities skips no
        feasible point; repeat until nothing is violated (a handful of passes are typical).
        """
        e0, e1, e2 = self.coeffs
        T = min(max(T, T_lo), T_hi)
        for _ in range(100):
            viol = np.flatnonzero(e0 + T * (e1 + T * e2) < 0.0)
            if viol.size == 0:
                return T
            r = np.stack(quadratic_roots(e0[viol], e1[viol], e2[viol]))
            if direction > 0:
                nxt = np.where(r > T, r, np.inf).min(axis=0).max() + eps_s
                if not nxt <= T_hi:
                    return None
            else:
                nxt = np.where(r < T, r, -np.inf).max(axis=0).min() - eps_s
                if not nxt >= T_lo:
                    return None
            T = float(nxt)
        return None


class KinematicConstraintMap:
    """``KinematicConstraints.build`` at fixed sample points as an affine map of x = (q_i - q_mid, dq_i,
    ddq_i), precomputed once: coeffs = E0 + J x (the coefficients are affine in the state)."""

    def __init__(self, u: np.ndarray, limits: JointLimits):
        self.mid = 0.5 * (limits.q_max + limits.q_min)
        z = np.zeros(limits.nq)
        self.E0 = KinematicConstraints.build(self.mid, z, z, u, limits).coeffs
        cols = []
        for part in range(3):
            for j in range(limits.nq):
                x = [self.mid.copy(), z.copy(), z.copy()]
                x[part][j] += 1.0
                cols.append((KinematicConstraints.build(*x, u, limits).coeffs - self.E0).ravel())
        self.J = np.stack(cols, axis=1)  # (3 N, 3 n)

    def __call__(self, q_i, dq_i, ddq_i) -> KinematicConstraints:
        x = np.concatenate([q_i - self.mid, dq_i, ddq_i])
        return KinematicConstraints(self.E0 + (self.J @ x).reshape(self.E0.shape))


# ---------------------------------------------------------------------------------------------------------
# The checker
# ---------------------------------------------------------------------------------------------------------
class FeasibilityChecker:
    """Checks stops from a state against ``model.limits.scaled(safety_factor)`` (see module docstring)."""

    def __init__(
        self, model: RobotModel, safety_factor: float = 0.8, n_intervals: int = 10, mode: str = "sampled"
    ):
        if mode not in FEASIBILITY_MODES:
            raise ValueError(f"feasibility mode must be one of {FEASIBILITY_MODES}, got {mode!r}")
        if int(n_intervals) < 1:
            raise ValueError(f"n_intervals must be >= 1, got {n_intervals!r}")
        self.model = model
        self.safety_factor = float(safety_factor)
        self.n_intervals = int(n_intervals)
        self.mode = mode
        self.limits = model.limits.scaled(safety_factor)  # safety factor 0.8: lab code `toll`
        self.u = np.linspace(0.0, 1.0, self.n_intervals + 1)
        lim = self.limits
        self._A = np.stack([stop_basis(self.u, k)[0] for k in range(4)])[:, :, None]  # (4, n+1, 1)
        self._B = np.stack([stop_basis(self.u, k)[1] for k in range(4)])[:, :, None]
        self._mid = 0.5 * (lim.q_max + lim.q_min)
        self._bound = np.stack([0.5 * (lim.q_max - lim.q_min), lim.dq_max, lim.ddq_max, lim.dddq_max])[
            :, None, :
        ]
        self._dyn_bound = np.stack([lim.tau_max, lim.dtau_max])
        self._kin_map = KinematicConstraintMap(self.u, lim)

    # ----- public API ---------------------------------------------------------------------------------
    def check(self, q_i, dq_i, ddq_i, stop_time_s: float) -> FeasibilityReport:
        """Feasibility of the stop from (q_i, dq_i, ddq_i) lasting ``stop_time_s`` (validated input)."""
        q, dq, ddq = validate_state(q_i, dq_i, ddq_i, self.model.limits)
        T = float(stop_time_s)
        if not np.isfinite(T) or T <= 0.0:
            raise ValueError(f"stop time must be positive and finite, got {stop_time_s!r}")
        return FeasibilityReport.from_ratios(self.ratios(q, dq, ddq, T))

    def check_trajectory(self, trajectory: StopTrajectory) -> FeasibilityReport:
        """Feasibility of a planned stop trajectory."""
        return self.check(trajectory.q_i, trajectory.dq_i, trajectory.ddq_i, trajectory.stop_time_s)

    # ----- unchecked fast paths (float arrays of shape (n,) assumed) ------------------------------------
    def samples(self, q, dq, ddq, T: float) -> np.ndarray:
        """(4, n + 1, n_q): position, velocity, acceleration, jerk at the sample points of the stop of T s."""
        inv = 1.0 / T
        X = self._A * (dq * np.array([T, 1.0, inv, inv * inv])[:, None, None])
        X += self._B * (ddq * np.array([T * T, T, 1.0, inv])[:, None, None])
        X[0] += q
        return X

    def ratios(self, q, dq, ddq, T: float) -> np.ndarray:
        """All ratios (6, n_q) in LIMIT_KINDS order."""
        X = self.samples(q, dq, ddq, T)
        out = np.empty((6, self.limits.nq))
        out[:4] = self._kinematic_ratios(q, dq, ddq, T, X)
        out[4:] = self._dynamic_ratios(X, T)
        return out

    def kinematic_ratios(self, q, dq, ddq, T: float) -> np.ndarray:
        """Ratios (4, n_q) of position, velocity, acceleration, jerk in the configured mode."""
        return self._kinematic_ratios(q, dq, ddq, T, None)

    def dynamic_ratios(self, q, dq, ddq, T: float) -> np.ndarray:
        """Ratios (2, n_q) of torque and torque rate (always sampled)."""
        return self._dynamic_ratios(self.samples(q, dq, ddq, T), T)

    def _kinematic_ratios(self, q, dq, ddq, T, X) -> np.ndarray:
        if self.mode == "exact":
            return exact_kinematic_extrema(q, dq, ddq, T, self.limits)[0]
        if X is None:
            X = self.samples(q, dq, ddq, T)
        X[0] -= self._mid
        r = (np.abs(X) / self._bound).max(axis=1)
        X[0] += self._mid
        return r

    def _dynamic_ratios(self, X: np.ndarray, T: float) -> np.ndarray:
        tau = self.model.rnea_batch_unchecked(X[0], X[1], X[2])
        dtau = np.diff(tau, axis=0) * (self.n_intervals / T)  # backward difference (paper: incremental ratio)
        return np.stack([np.abs(tau).max(axis=0), np.abs(dtau).max(axis=0)]) / self._dyn_bound

    def kinematic_constraints(self, q, dq, ddq, u: np.ndarray | None = None) -> KinematicConstraints:
        """The kinematic constraints at ``u`` (default: the n + 1 sample points) as quadratics in T."""
        if u is None:
            return self._kin_map(q, dq, ddq)
        return KinematicConstraints.build(q, dq, ddq, np.asarray(u, dtype=float), self.limits)
