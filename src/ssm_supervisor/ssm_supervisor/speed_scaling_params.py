"""Parameters ``speed_scaling.*`` of Approach 4 (``speed_scaling.py``), apart so that ``params`` can import them."""

from __future__ import annotations

from dataclasses import dataclass

from ssm_supervisor.time_scaling import ScalingLimits


@dataclass(frozen=True)
class SpeedScalingParams:
    """Parameters ``speed_scaling.*`` (``ssm_bringup/config/speed_scaling.yaml``, with their sources)."""

    alpha_min: float  # lowest override searched (0: at rest on the path)
    alpha_max: float  # highest override (1: the nominal rate)
    rate_max_1_s: float  # |d alpha/dt| of the executor (panda_sim_bridge.scaled.DEFAULT_LIMITS)
    accel_max_1_s2: float  # |d2 alpha/dt2| of the executor
    raise_step: float  # the override rises by at most this per cycle
    raise_hold_time_s: float  # ... and only after the higher override passed for this long
    bisection_steps: int  # bisection steps below the last override

    @property
    def limits(self) -> ScalingLimits:
        return ScalingLimits(self.rate_max_1_s, self.accel_max_1_s2)


def validate_speed_scaling(sp: SpeedScalingParams, require) -> None:
    """Range checks (``require(ok, name, rule, value)`` raises ParameterError naming the parameter)."""
    n = "speed_scaling."
    require(0.0 <= sp.alpha_min <= 1.0, n + "alpha_min", "in [0, 1]", sp.alpha_min)
    require(
        sp.alpha_min < sp.alpha_max <= 1.0,
        n + "alpha_max",
        f"in (speed_scaling.alpha_min = {sp.alpha_min}, 1]",
        sp.alpha_max,
    )
    for name in ("rate_max_1_s", "accel_max_1_s2"):
        value = getattr(sp, name)
        require(0.0 < value < float("inf"), n + name, "> 0 and finite", value)
    require(0.0 < sp.raise_step <= 1.0, n + "raise_step", "in (0, 1]", sp.raise_step)
    require(0.0 <= sp.raise_hold_time_s < float("inf"), n + "raise_hold_time_s", ">= 0", sp.raise_hold_time_s)
    require(1 <= sp.bisection_steps <= 16, n + "bisection_steps", "in [1, 16]", sp.bisection_steps)
