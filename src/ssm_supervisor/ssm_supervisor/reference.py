"""The executor's reference window and the prediction of the robot state at t0 + t_r (DESIGN, "Timing model").

The executor publishes the next 0.25 s of the reference it follows (``/panda/reference``, samples every
5 ms with position, velocity and acceleration). Between two samples the state is interpolated by the
quintic Hermite polynomial that matches position, velocity and acceleration at both samples
(``ssm_supervisor.quintic``). The references of the cell are quintics themselves (nominal segments, stop
and resume trajectories), so inside one of their segments this interpolation is exact; across a segment
boundary its error is bounded by the sixth-order Hermite remainder, O(h^6 |q^(6)|) with h = 5 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_common.cdr_arrays import decode_trajectory
from ssm_supervisor.quintic import quintic_coefficients

TIME_TOLERANCE_S = 1e-9  # a time this close outside the window counts as its end point
_POWERS = np.arange(6)  # exponents of tau in the quintic's basis


class ReferenceWindowError(ValueError):
    """A malformed reference window, or a time outside it."""


@dataclass(frozen=True)
class ReferenceWindow:
    """Samples of the executor's reference: ``times_s`` (m,) absolute and strictly increasing, and
    ``q`` [rad], ``dq`` [rad/s], ``ddq`` [rad/s^2] of shape (m, n_joints), m >= 2."""

    times_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    def __post_init__(self):
        arrays = {}
        for name in ("times_s", "q", "dq", "ddq"):
            try:
                arr = np.array(getattr(self, name), dtype=float)
            except (TypeError, ValueError) as exc:
                raise ReferenceWindowError(f"reference {name} is not numeric: {exc}") from exc
            if not np.isfinite(arr).all():
                raise ReferenceWindowError(f"reference {name} contains NaN or inf")
            arr.setflags(write=False)
            arrays[name] = arr
            object.__setattr__(self, name, arr)
        t = arrays["times_s"]
        if t.ndim != 1 or t.shape[0] < 2:
            raise ReferenceWindowError(f"reference needs at least 2 sample times, got shape {t.shape}")
        if not np.all(np.diff(t) > 0.0):
            raise ReferenceWindowError("reference sample times must be strictly increasing")
        for name in ("q", "dq", "ddq"):
            if arrays[name].ndim != 2 or arrays[name].shape[0] != t.shape[0]:
                raise ReferenceWindowError(
                    f"reference {name} must have shape ({t.shape[0]}, n_joints), got {arrays[name].shape}"
                )
        if not (arrays["q"].shape == arrays["dq"].shape == arrays["ddq"].shape):
            raise ReferenceWindowError("reference q, dq, ddq shapes differ")

    @property
    def start_s(self) -> float:
        return float(self.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.times_s[-1])

    def covers(self, t_s: float) -> bool:
        """Whether ``t_s`` lies in the window (within TIME_TOLERANCE_S)."""
        return self.start_s - TIME_TOLERANCE_S <= float(t_s) <= self.end_s + TIME_TOLERANCE_S

    def state_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) at absolute time ``t_s``: quintic Hermite interpolation of the two samples around it.

        Raises ReferenceWindowError when ``t_s`` is outside [times_s[0], times_s[-1]].
        """
        t = float(t_s)
        if not np.isfinite(t) or not self.covers(t):
            raise ReferenceWindowError(
                f"time {t:.6f} s is outside the reference window [{self.start_s:.6f}, {self.end_s:.6f}] s"
            )
        t = min(max(t, self.start_s), self.end_s)
        i = min(max(int(np.searchsorted(self.times_s, t, side="right")) - 1, 0), self.times_s.shape[0] - 2)
        c = self._coefficients(i)
        tau = t - float(self.times_s[i])
        p = tau**_POWERS  # 1, tau, ..., tau^5
        basis = np.array(
            [
                p,
                [0.0, 1.0, 2.0 * p[1], 3.0 * p[2], 4.0 * p[3], 5.0 * p[4]],
                [0.0, 0.0, 2.0, 6.0 * p[1], 12.0 * p[2], 20.0 * p[3]],
            ]
        )
        q, dq, ddq = basis @ c  # (3, n_joints): position and its first two derivatives
        return q, dq, ddq

    def _coefficients(self, i: int) -> np.ndarray:
        """The quintic of samples i and i + 1 (``quintic_coefficients``), computed once per window: a cycle
        asks for several times in the same interval (t0 + t_r, the lead's nodes, t0 + lead)."""
        cache = self.__dict__.setdefault("_quintics", {})  # frozen dataclass: not a field, never compared
        c = cache.get(i)
        if c is None:
            h = float(self.times_s[i + 1] - self.times_s[i])
            c = cache[i] = quintic_coefficients(
                self.q[i], self.dq[i], self.ddq[i], self.q[i + 1], self.dq[i + 1], self.ddq[i + 1], h
            )
        return c


def window_from_cdr(data: bytes, joint_names) -> ReferenceWindow:
    """The window of a serialized /panda/reference (``ssm_common.cdr_arrays.decode_trajectory``): times =
    header stamp + time_from_start, in that order of floating-point additions (the same floats as the
    node's ``reference_window`` of the deserialized message). ``CdrError`` if the layout is not the fast one
    (the caller deserializes), ReferenceWindowError for other joints than ``joint_names``."""
    (sec, nanosec), names, d, q, dq, ddq = decode_trajectory(data)
    if names != list(joint_names):
        raise ReferenceWindowError(f"reference joint names {names} are not {list(joint_names)}")
    t0 = sec + nanosec * 1e-9
    return ReferenceWindow(t0 + d[:, 0].astype(float) + d[:, 1] * 1e-9, q, dq, ddq)
