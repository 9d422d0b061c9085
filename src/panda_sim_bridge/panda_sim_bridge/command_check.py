"""libfranka-like checks of the joint position commands sent at 1 kHz.

Franka's controller derives velocity, acceleration and jerk of a joint position command from successive
commanded positions (backward finite differences at dt = 1 ms) and rejects a command that leaves Table II
(docs/parameters.md "Franka Emika Panda": Franka's "control parameters" page, libfranka ``rate_limiting.h``) with a motion-generator
error. Here, for commanded positions q_k:

    v_k = (q_k - q_{k-1}) / dt,   a_k = (v_k - v_{k-1}) / dt,   j_k = (a_k - a_{k-1}) / dt

and each must satisfy, per joint, q_min <= q_k <= q_max, |v_k| <= dq_max, |a_k| <= ddq_max, |j_k| <= dddq_max
(the raw limits, not the 0.8 safety factor the supervisor plans with). Before the first command the robot is
at rest at its initial position (the history is that position repeated), so a first command away from it is
a position jump. Error names follow libfranka's ``franka::Errors``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_supervisor.robot_model import JointLimits

# kind -> (libfranka error name, unit)
ERROR_NAMES = {
    "non_finite": ("joint_motion_generator_position_limits_violation", ""),
    "position": ("joint_motion_generator_position_limits_violation", "rad"),
    "velocity": ("joint_motion_generator_velocity_limits_violation", "rad/s"),
    "acceleration": ("joint_motion_generator_velocity_discontinuity", "rad/s^2"),
    "jerk": ("joint_motion_generator_acceleration_discontinuity", "rad/s^3"),
}


@dataclass(frozen=True)
class Violation:
    """The first command of a block that breaks a limit: which tick, which limit, which joint (1..7)."""

    index: int  # row of the checked block
    kind: str  # "position", "velocity", "acceleration", "jerk", "non_finite"
    joint: int
    value: float
    limit: float

    @property
    def error_name(self) -> str:
        return ERROR_NAMES[self.kind][0]

    @property
    def reason(self) -> str:
        """e.g. 'joint_motion_generator_velocity_limits_violation: velocity joint 3 = 5.012 rad/s, limit
        2.175 rad/s (...)'."""
        if self.kind == "non_finite":
            return f"{self.error_name}: non-finite position command on joint {self.joint}"
        unit = ERROR_NAMES[self.kind][1]
        return (
            f"{self.error_name}: {self.kind} joint {self.joint} = {self.value:.4g} {unit}, "
            f"limit {self.limit:.4g} {unit} (finite differences of the commanded positions at 1 kHz)"
        )


class CommandMonitor:
    """Checks blocks of successive position commands against Table II (module docstring)."""

    def __init__(self, limits: JointLimits, dt_s: float, q_initial: np.ndarray):
        self.limits, self.dt_s = limits, float(dt_s)
        self._history = np.tile(np.asarray(q_initial, dtype=float), (3, 1))  # q_{k-3}, q_{k-2}, q_{k-1}
        self._bounds = (
            ("velocity", limits.dq_max),
            ("acceleration", limits.ddq_max),
            ("jerk", limits.dddq_max),
        )

    def accept(self, q_sent: np.ndarray) -> None:
        """Commands (m, n) that were actually sent, in order: they become the history of the next check."""
        m = q_sent.shape[0]
        if m >= 3:
            self._history = q_sent[-3:].copy()
        elif m > 0:
            self._history = np.vstack([self._history[m:], q_sent])

    def check(self, q_cmd: np.ndarray) -> Violation | None:
        """The first violation in the commands (m, n) that would follow the history, or None."""
        x = np.vstack([self._history, q_cmd])
        bad_rows = []
        if not np.all(np.isfinite(q_cmd)):
            i, j = np.argwhere(~np.isfinite(q_cmd))[0]
            return Violation(int(i), "non_finite", int(j) + 1, float("nan"), float("nan"))
        lim = self.limits
        out = (q_cmd < lim.q_min) | (q_cmd > lim.q_max)
        if out.any():
            bad_rows.append(("position", out))
        d = x
        for kind, bound in self._bounds:
            d = np.diff(d, axis=0) / self.dt_s
            values = d[-q_cmd.shape[0] :]
            over = np.abs(values) > bound
            if over.any():
                bad_rows.append((kind, over))
        if not bad_rows:
            return None
        first = min(int(np.argwhere(mask.any(axis=1))[0][0]) for _, mask in bad_rows)
        for kind, mask in bad_rows:  # at the first bad tick, report in the order position .. jerk
            if mask[first].any():
                joint = int(np.argwhere(mask[first])[0][0])
                return self._violation(first, kind, joint, x)
        raise AssertionError("unreachable")

    def _violation(self, i: int, kind: str, joint: int, x: np.ndarray) -> Violation:
        lim = self.limits
        q = x[3 + i, joint]
        if kind == "position":
            limit = lim.q_min[joint] if q < lim.q_min[joint] else lim.q_max[joint]
            return Violation(i, kind, joint + 1, float(q), float(limit))
        order = {"velocity": 1, "acceleration": 2, "jerk": 3}[kind]
        window = x[3 + i - order : 4 + i, joint]
        value = np.diff(window, n=order)[0] / self.dt_s**order
        bound = {"velocity": lim.dq_max, "acceleration": lim.ddq_max, "jerk": lim.dddq_max}[kind][joint]
        return Violation(i, kind, joint + 1, float(value), float(bound))
