"""What one supervisory cycle takes and gives (``cycle.supervise``): ``CycleInputs``, ``CycleResult`` and its
``ClosestPair``, the decisions, the fault result of an exception that escaped the cycle (``crash_result``) and
an empty Skeletons message (``no_people``). Apart from ``cycle`` so that the nodes, the batch loop and the
override search read the cycle's data without its steps (issue 25: modules under 600 lines).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ssm_supervisor.capsules import HumanCapsules, empty_human_capsules
from ssm_supervisor.faults import FaultCode
from ssm_supervisor.keypoints import NUM_KEYPOINTS
from ssm_supervisor.params import SupervisorParams
from ssm_supervisor.person_tracking import PeopleTracks
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.stop_trajectory import StopTrajectory
from ssm_supervisor.zones import Zones

DECISION_CLEAR = "clear"
DECISION_STOP = "stop"
DECISION_FAULT = "fault"
STATE_NAMES = ("clear", "stop", "hold", "fault")  # SafetyStatus.STATE_* order


class CycleInputError(ValueError):
    """An unsafe input of the cycle (stale, missing or malformed); the message is the fault reason."""


@dataclass(frozen=True)
class CycleInputs:
    """What the supervisor knows at cycle time ``t0_s`` (seconds on the node clock; sim time works).

    - ``q_rad`` (n,), ``dq_rad_s`` (n,): the latest joint state, stamped ``joint_state_stamp_s``
      (None: never received); ``joint_state_error`` non-empty when the node could not convert it;
    - ``keypoints_m`` (n, 18, 3) in the robot base frame, ``confidence`` (n, 18), ``person_ids`` (n,):
      the latest Skeletons message (n may be 0: nobody in view), stamped ``skeleton_stamp_s`` (None: never
      received); ``skeleton_error`` non-empty when the node could not convert it (malformed message);
    - ``reference``: the executor's latest reference window (None: none received or malformed).
    """

    t0_s: float
    q_rad: np.ndarray
    dq_rad_s: np.ndarray
    joint_state_stamp_s: float | None
    keypoints_m: np.ndarray
    confidence: np.ndarray
    person_ids: np.ndarray | Sequence[int]
    skeleton_stamp_s: float | None
    reference: ReferenceWindow | None = None
    skeleton_error: str = ""
    joint_state_error: str = ""
    path_preview: object | None = None  # Approach 4: the executor's planned rate and path (speed_scaling.py)
    # Approach 4: no path_preview because it is missing, stale or invalid (not because the task is not
    # running): the robot may be running at the last override, so a passing check holds it (speed_scaling.py)
    path_preview_missing: bool = False
    # per-keypoint position bounds (n, 18) [m] of the skeletons (Skeleton.position_uncertainty_m; None: none,
    # older trackers and bags): capsules grow by them, NaN/negative = missing keypoint (capsules.body_parts)
    position_uncertainty_m: np.ndarray | None = None


@dataclass(frozen=True)
class ClosestPair:
    """The robot-human capsule pair of the smallest zone margin (SafetyStatus closest_*)."""

    robot_capsule: str
    human_capsule: str
    person_id: int
    distance_m: float  # between the axes
    clearance_m: float  # distance - r_v - r_h (gap between the capsule surfaces)
    zone_margin_m: float  # distance - r_sz - r_h (negative: zone violated)
    zone_radius_m: float  # r_sz of this pair
    point_robot_m: np.ndarray  # (3,)
    point_human_m: np.ndarray  # (3,)
    body_region: str = ""  # Approach 5: the governing body region of the human capsule ("" otherwise)
    permissible_speed_m_s: float = 0.0  # Approach 5: v_perm of that region (0: no contact while moving)
    robot_speed_m_s: float = float(
        "nan"
    )  # Approach 5: the robot capsule's end-point speed at the joint state [m/s]


@dataclass(frozen=True)
class CycleResult:
    """Everything one cycle decided and measured. Times in seconds, lengths in metres.

    Per robot capsule (k = 4, order ``capsule_names``): ``zone_radius_m`` r_sz and ``separation_m`` S_p
    toward that capsule's closest human capsule (smallest zone margin), or the direction-free values
    when nobody is in view. Per pair (k, m): ``pair_distance_m``, ``pair_zone_radius_m``,
    ``pair_zone_margin_m``. Minima are +inf when there is no pair.
    """

    decision: str  # DECISION_CLEAR | DECISION_STOP | DECISION_FAULT
    reasons: tuple[str, ...]  # faults first, then the violation, then notes
    t0_s: float
    stop_start_s: float  # t0 + t_r: start time of the stop trajectory
    stop_time_s: float  # t_s of the candidate stop (t_s,wc on a fault)
    stop_trajectory: StopTrajectory | None  # None only when no robot state was usable
    stop_result: object | None  # StopTimeResult of the strategy (None when it did not run)
    approach: str
    solver: str  # "exact" / "ipopt" for Approach 1, "" otherwise
    feasible: bool  # the stop trajectory meets every limit (as reported by the strategy)
    fallback: bool  # the strategy fell back to t_s,wc
    binding_limit: str
    prediction: str  # "reference" | "measured" | "none"
    predicted_state: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # (q, dq, ddq) at t0 + t_r
    capsule_names: tuple[str, ...]
    robot_segments_m: (
        np.ndarray
    )  # (K, 2, 3), K robot capsules, at the measured configuration (NaN when unknown)
    robot_radius_m: np.ndarray  # (K,) r_v (the robot description's)
    zone_radius_m: np.ndarray  # (K,)
    separation_m: np.ndarray  # (K,)
    zones: Zones | None
    humans: HumanCapsules
    pair_distance_m: np.ndarray  # (K, m)
    pair_zone_radius_m: np.ndarray  # (K, m)
    pair_zone_margin_m: np.ndarray  # (K, m)
    closest: ClosestPair | None
    min_distance_m: float
    min_clearance_m: float
    min_zone_margin_m: float
    violations: int  # pairs with distance < r_sz + r_h
    people: int  # skeletons with enough valid capsules
    skeleton_age_s: float  # t0 - skeleton stamp (NaN: none)
    joint_state_age_s: float  # t0 - joint state stamp (NaN: none)
    solve_time_s: float
    cycle_time_s: float
    tracks: PeopleTracks = PeopleTracks()  # the person tracker's state after this cycle
    zone_stop_time_s: float = float("nan")  # t_s' the zones were sized with (the next cycle's stop)
    speed_override: float = 1.0  # alpha commanded from t0 + t_r (Approach 4, speed_scaling.py; else 1)
    fault_codes: tuple[FaultCode, ...] = ()  # one per fault, in the order of the faults in ``reasons``

    @property
    def fault_code(self) -> FaultCode | None:
        """The code of the first fault (None: no fault), what the study counts (``faults`` docstring)."""
        return self.fault_codes[0] if self.fault_codes else None

    @property
    def reason(self) -> str:
        """All reasons in one line (SafetyStatus.reason)."""
        return "; ".join(self.reasons)

    @property
    def dropped(self):
        """Human capsules left out this cycle, with the reason of each."""
        return self.humans.dropped


def crash_result(inputs, params: SupervisorParams, model, exc: Exception, elapsed: float) -> CycleResult:
    """A fault result for an exception that escaped the cycle.

    No stop trajectory: a stop planned from an unverified state could be discontinuous; the executor stops
    by itself on a FAULT status without a stop trajectory.
    """
    t_r, t_wc = params.timing.reaction_time_s, params.stop_time.t_s_wc_s
    try:
        t0 = float(inputs.t0_s)
    except Exception:
        t0 = float("nan")
    k = model.capsule_count
    nan_k = np.full(k, np.nan)
    empty = np.zeros((k, 0))
    names = tuple(model.capsule_names)
    return CycleResult(
        decision=DECISION_FAULT,
        reasons=(f"supervisor error ({type(exc).__name__}: {exc}): stop with t_s,wc",),
        fault_codes=(FaultCode.SUPERVISOR_ERROR,),
        t0_s=t0,
        stop_start_s=t0 + t_r,
        stop_time_s=t_wc,
        stop_trajectory=None,
        stop_result=None,
        approach=params.approach,
        solver=params.solver if params.approach == "optimal" else "",
        feasible=False,
        fallback=True,
        binding_limit="",
        prediction="none",
        predicted_state=None,
        capsule_names=names,
        robot_segments_m=np.full((k, 2, 3), np.nan),
        robot_radius_m=np.asarray(model.capsule_radius_m, dtype=float),
        zone_radius_m=nan_k,
        separation_m=nan_k.copy(),
        zones=None,
        humans=empty_human_capsules(),
        pair_distance_m=empty,
        pair_zone_radius_m=empty,
        pair_zone_margin_m=empty,
        closest=None,
        min_distance_m=float("inf"),
        min_clearance_m=float("inf"),
        min_zone_margin_m=float("inf"),
        violations=0,
        people=0,
        skeleton_age_s=float("nan"),
        joint_state_age_s=float("nan"),
        solve_time_s=0.0,
        cycle_time_s=elapsed,
    )


def no_people() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(keypoints (0, 18, 3), confidence (0, 18), person_ids (0,)): an empty Skeletons message."""
    return np.zeros((0, NUM_KEYPOINTS, 3)), np.zeros((0, NUM_KEYPOINTS)), np.zeros(0, dtype=np.int64)
