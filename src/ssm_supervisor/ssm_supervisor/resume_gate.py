"""Hysteresis for resuming after a stop (docs/design.md "Timing model": resume after a hold time of passed checks).

The robot is cleared to resume only when the separation check has passed in every cycle for at least
``hold_time_s`` and the robot is at rest (Euclidean norm of the measured joint velocities below
``rest_speed_rad_s``). Any failing cycle (violation or fault) resets the timer. The gate is an immutable
value: ``update`` returns the next gate and whether the robot is clear.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class ResumeParams:
    """Parameters ``resume.*``: hold time [s], rest threshold [rad/s] (norm of dq), and whether a stopped robot
    resumes only once the person is also outside the zones it had when the stop was engaged
    (``keep_stop_zones``: spatial hysteresis, see ``supervisor.advance``)."""

    hold_time_s: float
    rest_speed_rad_s: float
    keep_stop_zones: bool


@dataclass(frozen=True)
class ResumeGate:
    """``passing_since_s``: time of the first cycle of the current run of passing checks (None: failing)."""

    params: ResumeParams
    passing_since_s: float | None = None

    def held_for_s(self, t0_s: float) -> float:
        """How long the check has passed without interruption at cycle time ``t0_s`` (0 when not passing)."""
        return 0.0 if self.passing_since_s is None else max(0.0, float(t0_s) - self.passing_since_s)

    def update(self, t0_s: float, check_passed: bool, dq_rad_s) -> tuple[ResumeGate, bool]:
        """Next gate and whether the robot is clear to resume at cycle time ``t0_s``.

        ``dq_rad_s`` the measured joint velocities; NaN or inf velocities count as not at rest.
        """
        if not check_passed:
            return replace(self, passing_since_s=None), False
        gate = self if self.passing_since_s is not None else replace(self, passing_since_s=float(t0_s))
        dq = np.asarray(dq_rad_s, dtype=float)
        at_rest = bool(np.isfinite(dq).all() and np.linalg.norm(dq) < self.params.rest_speed_rad_s)
        held = gate.held_for_s(t0_s) >= self.params.hold_time_s - 1e-9
        return gate, held and at_rest
