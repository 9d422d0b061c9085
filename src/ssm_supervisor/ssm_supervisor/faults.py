"""Stable codes of the supervisor's faults: what a fault is, apart from how its text words it.

Every fault of a cycle (``cycle_data.CycleResult.reasons``, faults first) carries one ``FaultCode`` in
``CycleResult.fault_codes``, in the same order. The text says what happened with the numbers of the cycle
("joint state stale: 61.0 ms old (limit 60.0 ms)"); the code says which rule fired (``joint_state_stale``)
and does not change when the text is reworded, so the study and the safety suite count codes
(``ssm_bringup.cell_loop``), never reason text. The values are the keys of the study's
``fault_cycles_by_code``: renaming one is a change of the results' schema.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple


class FaultCode(StrEnum):
    """Why a cycle faulted (its value is the stable, JSON-friendly key)."""

    JOINT_STATE_MISSING = "joint_state_missing"  # no joint state received yet
    JOINT_STATE_MALFORMED = "joint_state_malformed"  # the node could not convert the message
    JOINT_STATE_INVALID = "joint_state_invalid"  # not finite, wrong shape or beyond Table II
    JOINT_STATE_STALE = "joint_state_stale"  # older than timing.joint_state_max_age_s
    JOINT_STATE_FUTURE = "joint_state_future"  # stamped after t0 (clock mismatch)
    SKELETON_MISSING = "skeleton_missing"  # no skeleton message received yet
    SKELETON_MALFORMED = "skeleton_malformed"  # over the input limits or not convertible
    SKELETON_STALE = "skeleton_stale"  # no skeleton for timing.skeleton_timeout_cycles cycles
    SKELETON_FUTURE = "skeleton_future"  # stamped after t0 (clock mismatch)
    SKELETON_UNKNOWN = "skeleton_unknown"  # a person whose body cannot be bounded (capsules, tracking)
    NO_ROBOT_STATE = "no_robot_state"  # neither a usable reference nor a valid joint state
    PREDICTION_INVALID = "prediction_invalid"  # the state at t0 + t_r is beyond Table II
    STRATEGY_ERROR = "strategy_error"  # the stop-time strategy raised
    STRATEGY_FALLBACK = "strategy_fallback"  # the strategy fell back to t_s,wc
    CYCLE_OVERRUN = "cycle_overrun"  # the cycle took longer than timing.cycle_budget_s
    SUPERVISOR_ERROR = "supervisor_error"  # an exception escaped the cycle
    UNCLASSIFIED = "unclassified"  # a fault text added without a code (should not happen)


class Fault(NamedTuple):
    """One fault of a cycle: its stable ``code`` and its ``text`` (the reason as SafetyStatus shows it)."""

    code: FaultCode
    text: str


def fault_code(fault: Fault | str) -> FaultCode:
    """The code of a fault; ``UNCLASSIFIED`` for a bare text (a fault added without its code)."""
    return fault.code if isinstance(fault, Fault) else FaultCode.UNCLASSIFIED


def fault_text(fault: Fault | str) -> str:
    """The text of a fault (a bare text as it is)."""
    return fault.text if isinstance(fault, Fault) else str(fault)
