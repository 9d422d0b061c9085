"""Time series of one run as plain numpy arrays: what the bag reader returns and the metrics consume.

The same dataclasses are filled from a recorded bag (``bag_reader.read_bag``) and by the in-process study
(``ssm_bringup``), so every metric is computed by the same code in both cases. Times are seconds on the cell's
clock (header stamps; ``t_log_s`` is the recorder's receive time). Every field has SI units in its name or
docstring. Arrays of one trace share their first dimension.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _empty(*shape: int, dtype=np.float64) -> np.ndarray:
    return np.zeros((0, *shape), dtype=dtype)


@dataclass
class JointTrace:
    """Robot joint states (``sensor_msgs/JointState``, 1 kHz): t [s], position [rad], velocity [rad/s]."""

    t_s: np.ndarray
    position: np.ndarray  # (n, nq) [rad]
    velocity: np.ndarray  # (n, nq) [rad/s]
    effort: np.ndarray = field(default_factory=lambda: _empty(0))  # (n, nq) [Nm] or (n, 0)
    names: tuple[str, ...] = ()
    t_log_s: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class SafetyTrace:
    """Supervisor status (``ssm_interfaces/SafetyStatus``, 20 Hz), one row per supervisory cycle."""

    t_s: np.ndarray  # cycle time t0 [s]
    state: np.ndarray  # uint8: 0 clear, 1 stop, 2 hold, 3 fault
    stop_requested: np.ndarray  # bool: a stop trajectory was published this cycle
    stop_time_s: np.ndarray  # t_s of the candidate stop [s]
    zone_radius_m: np.ndarray  # (n, capsules) r_sz [m]
    min_clearance_m: np.ndarray  # min over pairs of distance - r_v - r_h [m] (inf/NaN: nobody)
    min_zone_margin_m: np.ndarray = field(default_factory=lambda: _empty())  # [m], negative = zone violated
    min_distance_m: np.ndarray = field(default_factory=lambda: _empty())  # segment distance [m]
    separation_m: np.ndarray = field(default_factory=lambda: _empty(0))  # (n, capsules) S_p [m]
    reaction_time_s: np.ndarray = field(default_factory=lambda: _empty())  # t_r [s]
    reaction_budget_exceeded: np.ndarray = field(default_factory=lambda: _empty(dtype=bool))
    stops_requested: np.ndarray = field(default_factory=lambda: _empty(dtype=np.int64))  # counter
    people: np.ndarray = field(default_factory=lambda: _empty(dtype=np.int64))
    solve_time_ms: np.ndarray = field(default_factory=lambda: _empty())
    cycle_time_ms: np.ndarray = field(default_factory=lambda: _empty())
    # Approach 5 (issue 23), of the closest pair: v_perm of its body region [m/s] (0: no contact while moving)
    # and the robot capsule's end-point speed [m/s] (NaN: not computed); empty for older bags
    closest_permissible_speed_m_s: np.ndarray = field(default_factory=lambda: _empty())
    closest_robot_speed_m_s: np.ndarray = field(default_factory=lambda: _empty())
    capsule_names: tuple[str, ...] = ()
    approach: str = ""
    t_log_s: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class TaskTrace:
    """Task executor status (``ssm_interfaces/TaskStatus``, 50 Hz)."""

    t_s: np.ndarray
    state: np.ndarray  # uint8: 0 running, 1 stopping, 2 stopped, 3 resuming, 4 done, 5 error
    elapsed_s: np.ndarray  # time since the task started [s]
    done: np.ndarray  # bool
    stops: np.ndarray  # int64 counter: stop trajectories engaged (supervisor + watchdog)
    late_stops: np.ndarray  # int64 counter: stops that arrived after their start time
    watchdog_stops: np.ndarray = field(default_factory=lambda: _empty(dtype=np.int64))
    progress: np.ndarray = field(default_factory=lambda: _empty())  # 0..1
    nominal_time_s: np.ndarray = field(default_factory=lambda: _empty())
    task_name: str = ""
    t_log_s: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class StopTrace:
    """Stop trajectories published by the supervisor (``trajectory_msgs/JointTrajectory``)."""

    t_s: np.ndarray  # when the message was sent/received [s]
    start_s: np.ndarray  # header.stamp: start time t0 + t_r of the stop [s]
    duration_s: np.ndarray  # time_from_start of the last point = t_s of the stop [s]

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class HumanTrace:
    """Tracked skeletons (``ssm_interfaces/Skeletons``, camera rate), in the robot base frame [m].

    ``keypoints`` is (n, people, K, 3) and ``confidence`` (n, people, K); slots of absent people hold NaN
    positions and zero confidence, ``person_id`` is -1 there. ``position_uncertainty_m`` (n, people, K): the
    per-keypoint bound of the messages [m], NaN where a message gave none; None when no message of the bag
    carried one (older bags: the supervisor uses its global Z_d).
    """

    t_s: np.ndarray
    keypoints: np.ndarray
    confidence: np.ndarray
    person_id: np.ndarray  # (n, people) int64
    keypoint_names: tuple[str, ...] = ()
    t_log_s: np.ndarray | None = None
    position_uncertainty_m: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class ClearanceTrace:
    """Human-robot clearance over time (gap between the closest capsules [m]; negative = overlap)."""

    t_s: np.ndarray
    clearance_m: np.ndarray

    def __len__(self) -> int:
        return int(self.t_s.shape[0])


@dataclass
class RunArrays:
    """Everything of one run; any trace may be None when its topic was not recorded."""

    joints: JointTrace | None = None
    safety: SafetyTrace | None = None
    task: TaskTrace | None = None
    stops: StopTrace | None = None
    human: HumanTrace | None = None
    run_metadata: dict[str, str] = field(default_factory=dict)
    topics: dict[str, tuple[str, int]] = field(default_factory=dict)  # name -> (type, message count)
    source: str = ""
    truncated: bool = False
    undecodable: dict[str, int] = field(default_factory=dict)  # topic -> messages skipped (do not decode)
