"""Stop trajectories as the executor runs them (paper sec. 2.2.1): a quintic from the commanded state
(q_i, dq_i, ddq_i) to (q_i, 0, 0) in t_s, so the robot comes to rest where the stop started, on its path.

The supervisor's stop message fixes the start time (t0 + t_r) and t_s. The executor plans the quintic from its
own commanded state at that instant (``ssm_supervisor.stop_trajectory.StopTrajectory.plan``), so the command
stays continuous in position, velocity and acceleration even if the supervisor's predicted start state
differs slightly (the difference is reported).
Before it is used, the quintic is checked against Table II at the 1 kHz samples (position, velocity,
acceleration, jerk: what the arm's libfranka-like monitor checks); if it fails - a late stop that starts from
another state than planned, a watchdog stop at high speed - t_s is raised to t_s,wc and then by 10 % steps
until it passes (``FeasibleStop.adjusted``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_supervisor.quintic import Quintic
from ssm_supervisor.robot_model import JointLimits
from ssm_supervisor.stop_trajectory import StopTrajectory

STOP_TIME_WC_S = 0.40  # worst-case stop time t_s,wc, paper Table V (Approach 3), docs/parameters.md
SAMPLE_S = 0.001  # 1 kHz command rate


class StopRequestError(ValueError):
    """A stop request that cannot be used as given (non-finite or non-positive time, wrong sizes)."""


@dataclass(frozen=True)
class StopRequest:
    """A stop as the supervisor sends it: start time [s] on the executor's clock and stop time t_s [s].

    ``q_i, dq_i, ddq_i`` are the supervisor's predicted start state (optional, (n,) each); the executor
    starts from its own commanded state and reports the difference.
    """

    start_time_s: float
    stop_time_s: float
    q_i: np.ndarray | None = None
    dq_i: np.ndarray | None = None
    ddq_i: np.ndarray | None = None
    source: str = "supervisor"  # "supervisor", "watchdog", "missing_stop", "malformed"

    def __post_init__(self) -> None:
        if not np.isfinite(self.start_time_s):
            raise StopRequestError(f"stop start time must be finite, got {self.start_time_s!r}")
        if not (np.isfinite(self.stop_time_s) and self.stop_time_s > 0.0):
            raise StopRequestError(f"stop time t_s must be positive and finite, got {self.stop_time_s!r}")
        for name in ("q_i", "dq_i", "ddq_i"):
            value = getattr(self, name)
            if value is not None and (np.ndim(value) != 1 or not np.all(np.isfinite(value))):
                raise StopRequestError(f"{name} must be one finite number per joint, got {value!r}")

    @classmethod
    def from_trajectory(cls, trajectory, start_time_s: float, source: str = "supervisor") -> StopRequest:
        """From a ``StopTrajectory`` (q_i, dq_i, ddq_i, stop_time_s) or a ``Quintic`` (coeffs, duration_s)."""
        if isinstance(trajectory, StopRequest):
            return trajectory
        if hasattr(trajectory, "stop_time_s"):
            return cls(
                float(start_time_s),
                float(trajectory.stop_time_s),
                np.asarray(trajectory.q_i, dtype=float),
                np.asarray(trajectory.dq_i, dtype=float),
                np.asarray(trajectory.ddq_i, dtype=float),
                source,
            )
        if hasattr(trajectory, "coeffs") and hasattr(trajectory, "duration_s"):
            c = np.asarray(trajectory.coeffs, dtype=float)
            return cls(float(start_time_s), float(trajectory.duration_s), c[0], c[1], 2.0 * c[2], source)
        raise StopRequestError(f"cannot read a stop from {type(trajectory).__name__}")


def stop_quintic(q_i: np.ndarray, dq_i: np.ndarray, ddq_i: np.ndarray, stop_time_s: float) -> Quintic:
    """The stop of sec. 2.2.1 from (q_i, dq_i, ddq_i) to (q_i, 0, 0) in ``stop_time_s``."""
    return StopTrajectory.plan(q_i, dq_i, ddq_i, stop_time_s).quintic


def first_violation(quintic: Quintic, limits: JointLimits) -> str:
    """'' if the quintic sampled at 1 ms stays within Table II (q, dq, ddq, dddq), else which limit fails."""
    n = max(int(np.ceil(quintic.duration_s / SAMPLE_S)), 2)
    t = np.linspace(0.0, quintic.duration_s, n + 1)
    q, dq, ddq = quintic.state(t)
    if np.any(q < limits.q_min) or np.any(q > limits.q_max):
        return "position"
    for name, value, limit in (
        ("velocity", dq, limits.dq_max),
        ("acceleration", ddq, limits.ddq_max),
        ("jerk", quintic.jerk(t), limits.dddq_max),
    ):
        bad = np.abs(value) > limit
        if bad.any():
            return f"{name} joint {int(np.argwhere(bad)[0][1]) + 1}"
    return ""


@dataclass(frozen=True)
class FeasibleStop:
    """A stop quintic that passed the Table II check, with the t_s actually used."""

    quintic: Quintic
    stop_time_s: float
    adjusted: bool  # t_s differs from the requested one
    reason: str  # why it was adjusted ("" when not)


def plan_feasible_stop(
    q_i: np.ndarray,
    dq_i: np.ndarray,
    ddq_i: np.ndarray,
    stop_time_s: float,
    limits: JointLimits,
    stop_time_wc_s: float = STOP_TIME_WC_S,
    max_stop_time_s: float = 2.0,
) -> FeasibleStop:
    """The requested stop if it meets Table II, else t_s,wc, else t_s,wc x 1.1^k up to ``max_stop_time_s``."""
    candidates = [float(stop_time_s)]
    if stop_time_wc_s > stop_time_s:
        candidates.append(float(stop_time_wc_s))
    t = max(candidates)
    while t * 1.1 <= max_stop_time_s:
        t *= 1.1
        candidates.append(t)
    reason = ""
    quintic = None
    for t_s in candidates:
        quintic = stop_quintic(q_i, dq_i, ddq_i, t_s)
        failed = first_violation(quintic, limits)
        if not failed:
            return FeasibleStop(quintic, t_s, t_s != candidates[0], reason)
        reason = reason or f"requested t_s = {candidates[0]:.3f} s violates {failed}"
    return FeasibleStop(quintic, candidates[-1], True, reason + "; no feasible t_s found, longest used")
