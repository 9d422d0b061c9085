"""What persists between supervisory cycles: the state machine (``advance``, pure) and ``Supervisor``.

``Supervisor.step(inputs)`` = ``cycle.supervise`` (or Approach 4's and 5's override search,
``speed_scaling.SpeedScaler``) + ``advance``. The node and the in-process study share it, so both run the
exact same logic (the node only converts messages). Apart from ``cycle`` so that the override search can
use the cycle's public steps without an import circle (issue 25).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ssm_supervisor.cycle import supervise
from ssm_supervisor.cycle_data import (
    DECISION_CLEAR,
    DECISION_FAULT,
    DECISION_STOP,
    STATE_NAMES,
    CycleInputs,
    CycleResult,
)
from ssm_supervisor.params import SupervisorParams
from ssm_supervisor.person_tracking import PeopleTracks
from ssm_supervisor.resume_gate import ResumeGate


@dataclass(frozen=True)
class SupervisorState:
    """State carried from cycle to cycle.

    ``engaged``: a stop is engaged, or the robot has not been cleared since start-up (the supervisor starts
    engaged: the robot moves only after the check has passed for the hold time); ``stop_sent``: a stop
    trajectory was published during the current engagement; ``stops_requested``: stop trajectories
    published since start (R-STOPS).
    """

    prev_stop_time_s: float
    gate: ResumeGate
    engaged: bool = True
    stop_sent: bool = False
    stops_requested: int = 0
    stop_zone_radius_m: tuple[float, ...] | None = None  # r_sz per robot capsule when the stop was engaged
    tracks: PeopleTracks = PeopleTracks()  # the person tracker (``person_tracking``)

    @classmethod
    def initial(cls, params: SupervisorParams) -> SupervisorState:
        """Start-up: engaged (not cleared), previous t_s = t_s,wc (IPOPT's first warm start)."""
        return cls(prev_stop_time_s=params.stop_time.t_s_wc_s, gate=ResumeGate(params.resume))


@dataclass(frozen=True)
class StepOutput:
    """One cycle as the node publishes it (SafetyStatus fields and whether to publish the stop)."""

    result: CycleResult
    state: SupervisorState  # after this cycle
    state_name: str  # "clear" | "stop" | "hold" | "fault" (SafetyStatus.state_name)
    state_code: int  # SafetyStatus.STATE_* (0 clear, 1 stop, 2 hold, 3 fault)
    stop_requested: bool  # publish result.stop_trajectory (start time result.stop_start_s) this cycle
    clear_to_resume: bool
    stops_requested: int
    held_for_s: float  # how long the check has passed without interruption
    hold_reason: str = ""  # why a passing check does not clear the robot yet ("" otherwise)
    speed_override: float = 1.0  # /ssm/speed_override (Approach 4; 1 = the nominal rate)


def advance(state: SupervisorState, result: CycleResult, dq_rad_s) -> StepOutput:
    """The state machine after one cycle (pure).

    - the check fails (stop or fault) while the robot is cleared: publish the stop, engage;
    - it fails while engaged: keep the engaged stop (no new one), reset the hold timer; but if no stop was
      sent in this engagement (start-up) and the robot is moving, publish one;
    - it passes while engaged: HOLD until it has passed for the hold time and the robot is at rest, then
      clear (resume);
    - it passes while cleared: CLEAR.
    """
    passed = result.decision == DECISION_CLEAR
    hold_reason = ""
    if (
        passed
        and state.engaged
        and state.stop_zone_radius_m is not None
        and state.gate.params.keep_stop_zones
    ):
        margin = _margin_with_zones(result, np.asarray(state.stop_zone_radius_m))
        if margin < 0.0:
            passed = False
            hold_reason = f"a person is still inside the zones of the stopped motion (margin {margin:.3f} m)"
    prev_ts = result.stop_result.stop_time_s if result.stop_result is not None else state.prev_stop_time_s
    gate, clear_now = state.gate.update(result.t0_s, passed, dq_rad_s)
    at_rest = _at_rest(dq_rad_s, state.gate.params.rest_speed_rad_s)
    can_stop = result.stop_trajectory is not None
    publish, engaged, stop_sent = False, state.engaged, state.stop_sent
    if not passed:
        if not state.engaged:  # the robot was cleared: stop it
            publish = can_stop
        else:  # already engaged: a new stop only if none was sent and the robot moves anyway
            publish = can_stop and not state.stop_sent and not at_rest
        engaged, stop_sent = True, state.stop_sent or publish
        name = "fault" if result.decision == DECISION_FAULT else "stop"
    elif engaged and not clear_now:
        name = "hold"
    else:
        engaged, stop_sent, name = False, False, "clear"
    stop_zone = state.stop_zone_radius_m if engaged else None
    if publish and result.decision == DECISION_STOP:  # a violation (not a fault): remember its zones
        stop_zone = tuple(float(x) for x in result.zone_radius_m)
    new_state = replace(
        state,
        prev_stop_time_s=float(prev_ts),
        gate=gate,
        engaged=engaged,
        stop_sent=stop_sent,
        stops_requested=state.stops_requested + int(publish),
        stop_zone_radius_m=stop_zone,
        tracks=result.tracks,
    )
    return StepOutput(
        result=result,
        state=new_state,
        state_name=name,
        state_code=STATE_NAMES.index(name),
        stop_requested=publish,
        clear_to_resume=name == "clear",
        stops_requested=new_state.stops_requested,
        held_for_s=gate.held_for_s(result.t0_s),
        hold_reason=hold_reason,
        speed_override=result.speed_override,
    )


def _margin_with_zones(result: CycleResult, zone_radius_m: np.ndarray) -> float:
    """Smallest pair margin when each robot capsule's zone is at least ``zone_radius_m`` (k,)."""
    if result.pair_zone_margin_m.size == 0:
        return float("inf")
    radius = result.pair_zone_radius_m
    bigger = np.maximum(radius, zone_radius_m[:, None])
    return float((result.pair_zone_margin_m + radius - bigger).min())


def _at_rest(dq_rad_s, threshold: float) -> bool:
    try:
        dq = np.asarray(dq_rad_s, dtype=float)
        return bool(np.isfinite(dq).all() and np.linalg.norm(dq) < threshold)
    except (TypeError, ValueError):
        return False


class Supervisor:
    """The supervisory controller without ROS: params, robot model, strategy and the persistent state.

    ``step(inputs)`` = ``supervise`` + ``advance``. Used by the node (which only converts messages) and by
    the in-process study.
    """

    def __init__(self, params: SupervisorParams, model=None, strategy=None):
        from ssm_supervisor.robot_description import load_description
        from ssm_supervisor.robot_model import RobotModel
        from ssm_supervisor.stop_time import make_strategy

        self.params = params
        self.model = (
            model if model is not None else RobotModel(params.robot, friction=params.stop_time.friction)
        )
        described = getattr(self.model, "description", None)  # test doubles may have none
        if described is not None and described.path != load_description(params.robot).path:
            raise ValueError(
                f"the model is the {described.name}'s, the parameters' robot is {params.robot!r}"
            )
        self.strategy = (
            strategy
            if strategy is not None
            else make_strategy(params.strategy_name, self.model, params.stop_time)
        )
        self.state = SupervisorState.initial(params)
        self.scaler = (
            None  # Approaches 4 and 5: the speed override's search and hysteresis (speed_scaling.py)
        )
        if params.speed_override:
            from ssm_supervisor.speed_scaling import SpeedScaler

            self.scaler = SpeedScaler(params)

    def step(self, inputs: CycleInputs, clock: Callable[[], float] = time.perf_counter) -> StepOutput:
        """Run one cycle at ``inputs.t0_s`` and advance the state."""
        state = self.state
        if self.scaler is not None:  # Approach 4: Approach 1's check on candidate overrides
            result = self.scaler.supervise(
                inputs, self.model, self.strategy, state.prev_stop_time_s, clock, state.tracks
            )
        else:
            result = supervise(
                inputs, self.params, self.model, self.strategy, state.prev_stop_time_s, clock, state.tracks
            )
        out = advance(self.state, result, inputs.dq_rad_s)
        self.state = out.state
        return out
