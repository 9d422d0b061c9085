"""When the supervisor runs its next cycle: on its timer, or on every skeleton frame (``timing.trigger``).

``timer`` (the default, the paper's section 3.1): a cycle every T = 1 / ``timing.rate_hz``; the skeleton a
cycle uses is 0 to one camera period old.

``frame`` (issue 24): a cycle when a skeleton frame newer than the last cycle's arrives, so the cycle period
is the camera's frame period T_f = 1 / ``timing.frame_rate_hz`` and the skeleton's age only the tracker's
latency. Frames do not always come on time, so the frame trigger keeps a deadline: when no new frame has
arrived T = T_f + ``timing.frame_jitter_s`` after the last cycle, a cycle runs without one (on the newest
skeleton, grown by its age: ``zones.skeleton_age_allowance``). Two cycles are therefore never more than T
apart, whatever the frames do, and T is the period the zones are valid for (``SupervisorParams.lead_time_s``
= t_r + T). A frame missing for ``timing.skeleton_timeout_cycles`` frame periods makes that cycle a fault
(``TimingParams.skeleton_max_age_s``): the watchdog's fail-safe stop.

Pure: times are seconds on one clock (the node clock, or the in-process study's task time). ``FrameTrigger``
decides, at an instant, whether a cycle is due and why; the in-process loop asks it at every 1 kHz tick
(``tick_s``: a deadline between two ticks is met at the tick before it), the node wires it to the skeleton
callback and a deadline timer re-armed by every cycle.
"""

from __future__ import annotations

from dataclasses import dataclass

from ssm_common.node_params import ParameterError
from ssm_supervisor.params import TRIGGER_FRAME

DUE_FRAME = "frame"  # a new skeleton frame has arrived
DUE_DEADLINE = "deadline"  # no new frame within T of the last cycle: a cycle without one
TIME_EPS_S = 1e-9  # float rounding of stamps and tick times


@dataclass(frozen=True)
class FrameTrigger:
    """The frame trigger's decision (module docstring). ``max_gap_s``: T, the longest time between two
    cycles (``TimingParams.period_s`` with trigger ``frame``); ``tick_s``: the resolution of the instants
    the caller asks at (0: any instant, as a timer)."""

    max_gap_s: float
    tick_s: float = 0.0

    def __post_init__(self) -> None:
        if not (self.max_gap_s > 0.0 and self.max_gap_s != float("inf")):
            raise ValueError(f"max_gap_s must be > 0 and finite, got {self.max_gap_s}")
        if not (0.0 <= self.tick_s < self.max_gap_s):
            raise ValueError(f"tick_s must be in [0, max_gap_s), got {self.tick_s}")

    def deadline_s(self, last_cycle_s: float) -> float:
        """The latest instant of the next cycle: T after the last one."""
        return last_cycle_s + self.max_gap_s

    @staticmethod
    def new_frame(newest_frame_s: float | None, used_frame_s: float | None) -> bool:
        """Whether the newest frame arrived is newer than the last cycle's (a frame cycle is due)."""
        if newest_frame_s is None:
            return False
        return used_frame_s is None or newest_frame_s > used_frame_s + TIME_EPS_S

    def due(
        self, t_s: float, last_cycle_s: float | None, newest_frame_s: float | None, used_frame_s: float | None
    ) -> str | None:
        """Why a cycle is due at ``t_s`` (``DUE_FRAME``, ``DUE_DEADLINE``), or None.

        ``last_cycle_s``: t0 of the last cycle (None: none yet, the first is due now); ``newest_frame_s``: the
        stamp of the newest frame arrived by ``t_s`` (None: none yet); ``used_frame_s``: the stamp of the frame
        the last cycle used (None: none). A deadline is due at the last instant before it that the caller
        can ask at (``t_s + tick_s`` at or past it). Frames are compared by any key that grows with them (their
        stamps, or their indices)."""
        if last_cycle_s is None:
            return DUE_FRAME if newest_frame_s is not None else DUE_DEADLINE
        if self.new_frame(newest_frame_s, used_frame_s):
            return DUE_FRAME
        if t_s + self.tick_s >= self.deadline_s(last_cycle_s) - TIME_EPS_S:
            return DUE_DEADLINE
        return None


def frame_trigger(timing, sim_time: bool = False) -> FrameTrigger | None:
    """The node's frame trigger for ``timing`` (``params.TimingParams``; None: trigger ``timer``).
    ParameterError in sim time: a sim-time cell's lockstep waits for the cycles on the timer's grid."""
    if timing.trigger != TRIGGER_FRAME:
        return None
    if bool(sim_time):
        raise ParameterError(
            "timing.trigger: frame is for real-time cells (the sim-time lockstep is on a timer)"
        )
    return FrameTrigger(timing.period_s)
