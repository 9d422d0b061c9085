"""Every parameter of the ``sim`` node, typed and validated (pure: no rclpy, testable).

The project's one pattern (``ssm_common.node_params``, as the supervisor, tracker and logger): the
dataclass carries each parameter's type and help text (``param``) but no default; the values live in one
place, the ``sim`` section of ssm_bringup's ``config/cell.yaml`` (the file the cell gives the node), each
with its source in a comment. Started without a parameter file the node takes that section
(``packaged_values``); a parameter file given must then hold every parameter (``from_ros_parameters``:
ParameterError naming a missing, unknown or invalid one; the node exits with status 2). The node declares
them through ``ssm_supervisor.params_node``.

Numbers that are the supervisor's are not repeated here (``SupervisorTiming``): the watchdog is
``watchdog_timeout_cycles`` supervisor periods (timing.rate_hz), the fail-safe stops take the supervisor's
t_s,wc (stop_time.t_s_wc_s) and a speed override takes effect t_r (timing.reaction_time_s) after its status
stamp, all read from the supervisor's parameter file (``supervisor_params_file``, "" = the packaged
``optimal.yaml``); so is the path-time horizon of the scaling preview (``SupervisorTiming.preview_horizon_s``).

Doubles accept integers (``-p rate:=5``), unlike the other nodes' strict types.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ssm_common.node_params import ParameterError, file_values, from_values, param, parameter_specs
from ssm_supervisor.params import bringup_config_file, load_params, packaged_params_file
from ssm_supervisor.robot_model import FRICTION_MODELS

NODE_NAME = "sim"
PACKAGED_FILE = "cell.yaml"  # its section "sim" holds every parameter's value (and source)
ARM_MODES = ("kinematic", "dynamic")
EXECUTORS = ("events", "single")


@dataclass(frozen=True)
class SimParams:
    """All parameters of the ``sim`` node (help texts: ``sim --help``, docs/parameters.md)."""

    task: str = param("packaged task name (test_A, test_B) or path of a task YAML file")
    mode: str = param("arm model: kinematic (ideal tracking) or dynamic (Pinocchio forward dynamics)")
    rate: float = param(
        "speed: 1.0 = real time; other values (5.0, ..., 0 = as fast as possible) publish /clock"
    )
    sim_time: bool = param("publish /clock also at rate 1.0 (sim-time run at real-time speed)")
    sim_start_time_s: float = param("value of /clock at task time 0 in sim-time runs [s]")
    joint_state_rate_hz: float = param("publication rate of /joint_states [Hz] (simulation always at 1 kHz)")
    reference_period_s: float = param("period of /panda/reference [s]")
    status_period_s: float = param("period of /panda/task_status [s]")
    supervisor_params_file: str = param(
        "the supervisor's parameter file: its timing.rate_hz (watchdog), stop_time.t_s_wc_s (t_s,wc of the"
        " executor's own stops) and timing.reaction_time_s (override delay t_r) are used; '' = the packaged"
        " optimal.yaml"
    )
    watchdog_timeout_cycles: int = param(
        "stop by itself after this many supervisor periods without /ssm/status; 0 = off"
    )
    missing_stop_timeout_s: float = param(
        "stop when /ssm/status says not clear this long without a stop [s]; 0 = off"
    )
    wait_for_clear: bool = param("start the task only after a /ssm/status with clear_to_resume")
    speed_override: bool = param(
        "follow the speed override (Approach 4, issue 14): SafetyStatus.speed_override, the value of"
        " /ssm/speed_override in the stamped status of its cycle, takes effect t_r after its stamp t0;"
        " none for 0.1 s while moving -> stop; publishes the executor's plan on /panda/scaling_preview"
    )
    plant_friction: str = param("dynamic mode: friction of the simulated robot (none, viscous_coulomb, gaz)")
    controller_friction: str = param("dynamic mode: friction the tracking controller compensates")
    publisher_history_s: float = param(
        "reliable publishers keep this much of each topic (its rate x this, at least 10 samples) for a"
        " subscriber that stalls, e.g. the recorder on a loaded machine [s]"
    )
    clock_period_s: float = param(
        "sim time: publish /clock every this much sim time [s], a multiple of 1 ms (the other nodes' timer"
        " periods should be multiples of it)"
    )
    lockstep_period_s: float = param(
        "sim time: the supervisor's period: the robot does not step past the start of a cycle before that"
        " cycle's /ssm/status came [s]; 0 = off"
    )
    lockstep_skeletons: bool = param("sim time: the lockstep also waits for the tracker's /human/skeletons")
    lockstep_skeleton_lag_s: float = param(
        "sim time, lockstep_skeletons: the newest skeleton frame may lag the robot by at most this [s]"
    )
    lockstep_timeout_s: float = param(
        "sim time: longest wall-clock wait for the supervisor, the skeletons or a recorder in lockstep, after"
        " which it is left out until it publishes again [s]"
    )
    lockstep_start_timeout_s: float = param(
        "sim time, lockstep: hold the clock at sim_start_time_s until the supervisor's first status came (and"
        " with lockstep_skeletons a skeleton publisher is up), at most this long [s]"
    )
    lockstep_recorders: tuple[str, ...] = param(
        "sim time, lockstep: recorders (fluency_logger recorder node names) the lockstep waits for: the clock"
        " is held at the start until each subscribes to every topic that has a publisher (not /rosout,"
        " /parameter_events), and the robot does not step past t until each reported on /<name>/progress that"
        " it recorded up to t - lockstep_recorder_lag_s; [''] = none"
    )
    lockstep_recorder_lag_s: float = param(
        "sim time, lockstep_recorders: a recorder may lag the robot by at most this [s]"
    )
    lockstep_start_settle_s: float = param(
        "sim time, lockstep: once the cell is up, hold the clock this long (wall) more, for the nodes to"
        " match each other's topics (DDS discovery) [s]"
    )
    clock_subscriber_timeout_s: float = param(
        "sim time: wait up to this long for a /clock subscriber before starting [s]"
    )
    exit_on_done: bool = param("exit with code 0 once the task is done and the arm is at rest")
    max_duration_s: float = param("exit with code 0 after this much task time [s]; 0 = never")
    loop_stats_file: str = param("write the loop's timing statistics (JSON) to this file at exit")
    executor: str = param("ROS executor for the subscriptions: events (EventsExecutor) or single")
    realtime_priority: int = param(
        "real time: SCHED_FIFO priority of the 1 kHz thread (as libfranka); 0 = normal"
    )

    @property
    def uses_sim_time(self) -> bool:
        """/clock published: asked for, or any speed but real time."""
        return self.sim_time or self.rate != 1.0

    def validate(self) -> None:
        validate(self)


def parameter_kinds() -> dict[str, str]:
    """Name -> ROS type (double, integer, bool, string, string_array) of every parameter, in order."""
    return {s.name: s.kind for s in parameter_specs(SimParams)}


def parameter_help() -> dict[str, str]:
    """Name -> help text of every parameter, in order."""
    return {s.name: s.help for s in parameter_specs(SimParams)}


def _lenient(name: str, kind: str | None, value: Any) -> Any:
    """A double also takes an integer (``-p rate:=5``); a string array must be a list."""
    if kind == "double" and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind == "string_array" and not isinstance(value, (list, tuple)):
        raise ParameterError(f"{name}: expected {kind}, got {type(value).__name__} {value!r}")
    return value


def from_ros_parameters(values: Mapping[str, Any]) -> SimParams:
    """SimParams from a flat {name: value} mapping (``node_params.from_values``, doubles lenient);
    ParameterError naming a missing, unknown or invalid one (ROS standard ones such as use_sim_time are
    ignored)."""
    kinds = parameter_kinds()
    return from_values(SimParams, {name: _lenient(name, kinds.get(name), v) for name, v in values.items()})


def _require(ok: bool, name: str, rule: str, value: Any) -> None:
    if not ok:
        raise ParameterError(f"{name} must be {rule}, got {value!r}")


def validate(p: SimParams) -> None:
    """Range checks; ParameterError naming the first offending parameter."""
    _require(bool(p.task), "task", "a task name or file", p.task)
    _require(p.mode in ARM_MODES, "mode", f"one of {ARM_MODES}", p.mode)
    _require(
        math.isfinite(p.rate) and p.rate >= 0.0, "rate", ">= 0 and finite (0 = as fast as possible)", p.rate
    )
    for name in ("plant_friction", "controller_friction"):
        _require(getattr(p, name) in FRICTION_MODELS, name, f"one of {FRICTION_MODELS}", getattr(p, name))
    _require(p.executor in EXECUTORS, "executor", f"one of {EXECUTORS}", p.executor)
    _require(
        0 < p.joint_state_rate_hz <= 1000.0, "joint_state_rate_hz", "in (0, 1000]", p.joint_state_rate_hz
    )
    for name in ("reference_period_s", "status_period_s", "clock_period_s"):
        value = getattr(p, name)
        _require(value >= 1e-3 and math.isfinite(value), name, ">= 0.001 (one tick) and finite", value)
    for name in (
        "sim_start_time_s",
        "missing_stop_timeout_s",
        "lockstep_period_s",
        "lockstep_skeleton_lag_s",
        "lockstep_timeout_s",
        "lockstep_start_timeout_s",
        "lockstep_recorder_lag_s",
        "lockstep_start_settle_s",
        "publisher_history_s",
        "clock_subscriber_timeout_s",
        "max_duration_s",
    ):
        value = getattr(p, name)
        _require(value >= 0.0 and math.isfinite(value), name, ">= 0 and finite", value)
    _require(
        p.watchdog_timeout_cycles >= 0, "watchdog_timeout_cycles", ">= 0 (0 = off)", p.watchdog_timeout_cycles
    )
    _require(
        0 <= p.realtime_priority <= 99, "realtime_priority", "in [0, 99] (0 = normal)", p.realtime_priority
    )


def packaged_file() -> Path:
    """ssm_bringup's ``config/cell.yaml``, whose ``sim`` section is the packaged value of every parameter."""
    return bringup_config_file(PACKAGED_FILE)


def packaged_values() -> dict[str, Any]:
    """The packaged {name: value} of every parameter (the ``sim`` section of ``packaged_file``)."""
    return file_values(packaged_file(), NODE_NAME)


def load_sim_params(path: str | Path | None = None) -> SimParams:
    """SimParams from a parameter file's ``sim`` section (None: the packaged one); ParameterError naming
    the file and the parameter."""
    path = Path(path) if path is not None else packaged_file()
    values = file_values(path, NODE_NAME)
    try:
        return from_ros_parameters(values)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from exc


@dataclass(frozen=True)
class SupervisorTiming:
    """The supervisor's numbers the robot uses (``supervisor_timing``): its period, t_s,wc and t_r [s], and
    the robot description it supervises (the simulated arm is that robot: one home)."""

    period_s: float
    stop_time_wc_s: float
    reaction_time_s: float
    robot: str

    @property
    def preview_horizon_s(self) -> float:
        """Path time the scaling preview covers (Approach 4): the supervisor's largest ask, from its period
        and t_r (``ssm_supervisor.path_preview_msg.preview_horizon_s``)."""
        from ssm_supervisor.path_preview_msg import preview_horizon_s

        return preview_horizon_s(self.period_s, self.reaction_time_s)


def supervisor_timing(p: SimParams) -> SupervisorTiming:
    """The supervisor's period, t_s,wc, t_r and robot from its parameter file (``supervisor_params_file``, "" = the
    packaged optimal.yaml); ParameterError naming the file and the parameter."""
    path = p.supervisor_params_file or packaged_params_file()
    sup = load_params(path)
    return SupervisorTiming(
        sup.timing.period_s, sup.stop_time.t_s_wc_s, sup.timing.reaction_time_s, sup.robot
    )


def watchdog_timeout_s(p: SimParams, timing: SupervisorTiming) -> float | None:
    """The executor's watchdog: ``watchdog_timeout_cycles`` supervisor periods (None: off)."""
    return p.watchdog_timeout_cycles * timing.period_s if p.watchdog_timeout_cycles > 0 else None


def off_if_zero(value_s: float) -> float | None:
    """A timeout [s] where 0 means off (None)."""
    return None if value_s <= 0.0 else float(value_s)


def recorders(p: SimParams) -> tuple[str, ...]:
    """The lockstep's recorders (empty names dropped; none without sim time)."""
    return tuple(n for n in p.lockstep_recorders if n) if p.uses_sim_time else ()
