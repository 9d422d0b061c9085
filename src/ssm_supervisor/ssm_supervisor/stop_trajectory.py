"""The stop trajectory of paper section 2.2.1 and its closed form in normalised time.

A quintic per joint from the state (q_i, dq_i, ddq_i) at t0 + t_r to (q_i, 0, 0) at t0 + t_r + t_s: the robot
comes to rest where the stop started (q_f = q_i, confirmed by the authors' lab code).

With the end state equal to the start position, the quintic of ``ssm_supervisor.quintic`` reduces, with
u = t / t_s in [0, 1], to

    q(u) = q_i + dq_i t_s A(u) + ddq_i t_s^2 B(u),
    A(u) = u (1 - u)^3 (1 + 3 u),        B(u) = u^2 (1 - u)^3 / 2,

and the k-th time derivative is q^(k) = (dq_i t_s A^(k)(u) + ddq_i t_s^2 B^(k)(u)) / t_s^k. The basis
polynomials A, B do not depend on the state, so the trajectory for any t_s costs two outer products; the
feasibility check and the stop-time strategies use this form (``stop_basis``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from ssm_supervisor.quintic import Quintic


class InvalidStateError(ValueError):
    """A joint state that cannot be planned from: wrong size, NaN or inf, or outside the Table II limits."""


# Power-basis coefficients (lowest degree first) of A(u) = u (1-u)^3 (1+3u) and B(u) = u^2 (1-u)^3 / 2.
_ONE_MINUS_U_CUBED = P.polypow([1.0, -1.0], 3)
BASIS_A = P.polymul(P.polymul([0.0, 1.0], _ONE_MINUS_U_CUBED), [1.0, 3.0])
BASIS_B = 0.5 * P.polymul([0.0, 0.0, 1.0], _ONE_MINUS_U_CUBED)
# Derivatives 0..3 with respect to u.
BASIS_A_DERIVS = tuple(P.polyder(BASIS_A, k) if k else BASIS_A for k in range(4))
BASIS_B_DERIVS = tuple(P.polyder(BASIS_B, k) if k else BASIS_B for k in range(4))


def stop_basis(u: np.ndarray, derivative: int) -> tuple[np.ndarray, np.ndarray]:
    """A^(k)(u), B^(k)(u) (derivatives with respect to the normalised time u), each of the shape of u."""
    u = np.asarray(u, dtype=float)
    return P.polyval(u, BASIS_A_DERIVS[derivative]), P.polyval(u, BASIS_B_DERIVS[derivative])


def validate_state(q_i, dq_i, ddq_i, limits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The state as float arrays of shape (n,) (n = the limits' joints); InvalidStateError when it is not a state the robot can be in.

    Checked: shapes, finiteness, q within [q_min, q_max], |dq| <= dq_max and |ddq| <= ddq_max of Table II
    (unscaled: a state beyond them means the robot has already faulted; a state beyond the safety-scaled
    limits is valid, but no stop from it is feasible).
    """
    out, n = [], limits.q_min.shape[0]
    for name, x in (("q_i", q_i), ("dq_i", dq_i), ("ddq_i", ddq_i)):
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidStateError(f"{name} is not numeric: {exc}") from exc
        if arr.shape != (n,):
            raise InvalidStateError(f"{name} must have shape ({n},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InvalidStateError(f"{name} contains NaN or inf: {arr}")
        out.append(arr)
    q, dq, ddq = out
    bad = np.flatnonzero((q < limits.q_min) | (q > limits.q_max))
    if bad.size:
        j = int(bad[0])
        raise InvalidStateError(
            f"joint {j + 1} position {q[j]:.4f} rad outside [{limits.q_min[j]}, {limits.q_max[j]}]"
        )
    bad = np.flatnonzero(np.abs(dq) > limits.dq_max)
    if bad.size:
        j = int(bad[0])
        raise InvalidStateError(f"joint {j + 1} velocity {dq[j]:.4f} rad/s beyond +-{limits.dq_max[j]}")
    bad = np.flatnonzero(np.abs(ddq) > limits.ddq_max)
    if bad.size:
        j = int(bad[0])
        raise InvalidStateError(
            f"joint {j + 1} acceleration {ddq[j]:.4f} rad/s^2 beyond +-{limits.ddq_max[j]}"
        )
    return q, dq, ddq


def sample_stop(
    q_i: np.ndarray, dq_i: np.ndarray, ddq_i: np.ndarray, stop_time_s: float, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration, jerk of the stop at normalised times ``u``, each (len(u), n)."""
    T = float(stop_time_s)
    a = [stop_basis(u, k) for k in range(4)]
    q = q_i + np.outer(a[0][0], dq_i * T) + np.outer(a[0][1], ddq_i * T * T)
    dq = np.outer(a[1][0], dq_i) + np.outer(a[1][1], ddq_i * T)
    ddq = np.outer(a[2][0], dq_i / T) + np.outer(a[2][1], ddq_i)
    dddq = np.outer(a[3][0], dq_i / (T * T)) + np.outer(a[3][1], ddq_i / T)
    return q, dq, ddq, dddq


@dataclass(frozen=True)
class StopTrajectory:
    """Paper 2.2.1: quintic (q_i, dq_i, ddq_i) -> (q_i, 0, 0) in ``stop_time_s`` seconds.

    Units: rad, rad/s, rad/s^2; time relative to the start of the stop (t0 + t_r).
    """

    q_i: np.ndarray
    dq_i: np.ndarray
    ddq_i: np.ndarray
    stop_time_s: float
    quintic: Quintic

    @classmethod
    def plan(cls, q_i, dq_i, ddq_i, stop_time_s: float) -> StopTrajectory:
        """The stop from (q_i, dq_i, ddq_i) lasting ``stop_time_s`` (> 0) seconds."""
        T = float(stop_time_s)
        if not np.isfinite(T) or T <= 0.0:
            raise InvalidStateError(f"stop time must be positive and finite, got {stop_time_s!r}")
        q, dq, ddq = (np.array(x, dtype=float) for x in (q_i, dq_i, ddq_i))
        for x in (q, dq, ddq):
            x.setflags(write=False)
        z = np.zeros_like(q)
        return cls(q, dq, ddq, T, Quintic.between((q, dq, ddq), (q, z, z), T))

    def state(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) at ``t_s`` (scalar or (m,)), clamped to [0, stop_time_s]."""
        return self.quintic.state(t_s)

    def jerk(self, t_s) -> np.ndarray:
        """Jerk [rad/s^3] at ``t_s`` (clamped to [0, stop_time_s])."""
        return self.quintic.jerk(t_s)

    def sample_times(self, step_s: float) -> np.ndarray:
        """Times 0, step, 2 step, ... and stop_time_s (the last point always at rest)."""
        n = int(np.ceil(self.stop_time_s / step_s - 1e-9))
        return np.minimum(np.arange(n + 1) * step_s, self.stop_time_s)
