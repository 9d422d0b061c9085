"""Every parameter of the supervisor, typed and validated; loaded from a ROS 2 parameter file.

The values live in one place only: the parameter layers of ``ssm_bringup/config`` (``supervisor_common.yaml``,
what every approach shares, and ``approaches/<approach>.yaml``, each approach's own keys), from which the
complete files ``<approach>.yaml`` that a node takes are generated (``ssm-params``, ``ssm_bringup.param_layers``),
in ROS 2 params-file format (``supervisor: ros__parameters: ...``, nested by the dotted names below), each
value with its source in a comment. The dataclasses here carry no defaults, so nothing can silently differ from the files; the one
exception, ``StopTimeParams`` (owned by ``stop_time.py``), is checked against the files by the tests.

The project's one parameter pattern (``ssm_common.node_params``, whose ``ParameterError``, typing rules,
``flatten`` and params-file reader this module uses and re-exports), for nested groups: flat (ROS) names are
``<group>.<field>`` ("zones.v_h_m_s", "stop_time.t_s_wc_s") plus the top-level "approach", "solver" and
"robot" (the robot description, ``robot_description``: a packaged name or a folder).
``parameter_specs()`` lists them with their ROS types, so the node can declare typed parameters
(``params_node``); ``from_ros_parameters`` builds and validates the dataclasses from such a flat mapping.
Types are strict, as in ROS 2: a double must be written 0.0, not 0, and 1.0e+6, not 1e6 (YAML 1.1); an
array must not be empty.

Started without a parameter file (``ros2 run ssm_supervisor supervisor``), the node takes the packaged
``optimal.yaml`` (``packaged_params_file``: ``share/ssm_bringup/config`` through the ament index, else the
source tree), so the file stays the one home of every number; given parameter files must be complete.
The simulated robot (``panda_sim_bridge.sim_params``) follows the same pattern with ``cell.yaml`` and
derives its watchdog, t_s,wc and t_r from the supervisor's file.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ssm_common.node_params import ROS_STANDARD_PARAMETERS as ROS_STANDARD_PARAMETERS
from ssm_common.node_params import (
    ParameterError,
    ParameterSpec,
    check_names,
    file_values,
    kind_of,
    params_files_given,
    typed_value,
)
from ssm_common.node_params import flatten as flatten
from ssm_supervisor.approaches import APPROACH_NUMBERS, SPEED_OVERRIDE_APPROACHES
from ssm_supervisor.body_regions import BodyRegionError, ContactParams, validate_contact
from ssm_supervisor.capsules import CapsuleParams
from ssm_supervisor.feasibility import FEASIBILITY_MODES
from ssm_supervisor.person_tracking import TrackingParams
from ssm_supervisor.resume_gate import ResumeParams
from ssm_supervisor.robot_description import DescriptionError, load_description
from ssm_supervisor.robot_model import FRICTION_MODELS
from ssm_supervisor.speed_scaling_params import SpeedScalingParams, validate_speed_scaling
from ssm_supervisor.stop_time import StopTimeParams
from ssm_supervisor.zones import ZoneParams

NODE_NAME = "supervisor"
BRINGUP_PACKAGE = "ssm_bringup"  # owner of the packaged parameter files (config/)
PACKAGED_FILE = "optimal.yaml"  # the supervisor's parameters when no parameter file is given
APPROACHES: tuple[str, ...] = tuple(APPROACH_NUMBERS)  # "optimal", "linear_search", "static"
SOLVERS: tuple[str, ...] = ("exact", "ipopt")
TRIGGER_TIMER, TRIGGER_FRAME = "timer", "frame"  # timing.trigger (``cycle_trigger``)
TRIGGERS: tuple[str, ...] = (TRIGGER_TIMER, TRIGGER_FRAME)


@dataclass(frozen=True)
class TimingParams:
    """Parameters ``timing.*`` (DESIGN, "Timing model")."""

    reaction_time_s: float  # t_r: the stop starts at t0 + t_r
    rate_hz: float  # supervisory cycle rate
    cycle_budget_s: float  # a cycle longer than this is a fault (the stop must be out before t0 + t_r)
    skeleton_timeout_cycles: int  # no skeleton for this many cycles -> fault
    joint_state_max_age_s: float  # older joint states -> fault
    reference_max_age_s: float  # older reference windows are not used for the prediction
    trigger: str  # "timer": a cycle every 1 / rate_hz (the paper); "frame": a cycle on every skeleton frame
    frame_rate_hz: float  # trigger "frame": the camera's frame rate (human_tracker data/camera.yaml fps)
    frame_jitter_s: float  # trigger "frame": how late a frame may come before a cycle runs without it

    @property
    def frame_period_s(self) -> float:
        """The camera's frame period T_f = 1 / ``frame_rate_hz`` (trigger ``frame``)."""
        return 1.0 / self.frame_rate_hz

    @property
    def period_s(self) -> float:
        """T, the longest time between two cycles: 1 / ``rate_hz`` (timer), or T_f + ``frame_jitter_s``
        (frame: a frame later than that gets a cycle without it, ``cycle_trigger``)."""
        if self.trigger == TRIGGER_FRAME:
            return self.frame_period_s + self.frame_jitter_s
        return 1.0 / self.rate_hz

    @property
    def skeleton_max_age_s(self) -> float:
        """The skeleton watchdog: ``skeleton_timeout_cycles`` cycles (timer) or frame periods (frame)."""
        if self.trigger == TRIGGER_FRAME:
            return self.skeleton_timeout_cycles * self.frame_period_s
        return self.skeleton_timeout_cycles / self.rate_hz


@dataclass(frozen=True)
class SupervisorParams:
    """All supervisor parameters."""

    approach: str  # "optimal" (1), "linear_search" (2), "static" (3), "speed_scaling" (4), "pfl_scaling" (5)
    solver: str  # Approach 1: "exact" or "ipopt"
    robot: str  # the robot description: a packaged name ("panda", "ur10") or a description folder
    timing: TimingParams
    zones: ZoneParams
    capsules: CapsuleParams
    resume: ResumeParams
    stop_time: StopTimeParams
    tracking: TrackingParams
    speed_scaling: SpeedScalingParams  # Approaches 4 and 5 (speed_scaling.py); supervisor_common.yaml
    contact: ContactParams  # Approach 5 (body_regions.py, pfl_zones.py); supervisor_common.yaml

    @property
    def approach_number(self) -> int:
        return APPROACH_NUMBERS[self.approach]

    @property
    def lead_time_s(self) -> float:
        """L, from a check to the start of the stop it covers: t_r (Table I), or one period T more when the
        zones hold until the next cycle (``zones.valid_until_next_cycle``, ``zones`` docstring)."""
        period = self.timing.period_s if self.zones.valid_until_next_cycle else 0.0
        return self.timing.reaction_time_s + period

    @property
    def speed_override(self) -> bool:
        """The approach commands a speed override (Approaches 4 and 5, ``speed_scaling.SpeedScaler``)."""
        return self.approach in SPEED_OVERRIDE_APPROACHES

    @property
    def strategy_name(self) -> str:
        """Name for ``stop_time.make_strategy``: optimal_exact, optimal_ipopt, linear_search or static."""
        if self.speed_override:  # Approaches 4 and 5 check with Approach 1's exact solver
            return "optimal_exact"
        return f"optimal_{self.solver}" if self.approach == "optimal" else self.approach

    def to_ros_parameters(self) -> dict[str, Any]:
        """Flat {dotted name: value} with ROS parameter value types (tuples become lists)."""
        out: dict[str, Any] = {"approach": self.approach, "solver": self.solver, "robot": self.robot}
        for group, _ in GROUPS:
            obj = getattr(self, group)
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name)
                out[f"{group}.{f.name}"] = list(value) if isinstance(value, tuple) else value
        return out


TOP_LEVEL = ("approach", "solver", "robot")  # the parameters outside the groups
GROUPS: tuple[tuple[str, type], ...] = (
    ("timing", TimingParams),
    ("zones", ZoneParams),
    ("capsules", CapsuleParams),
    ("resume", ResumeParams),
    ("stop_time", StopTimeParams),
    ("tracking", TrackingParams),
    ("speed_scaling", SpeedScalingParams),
    ("contact", ContactParams),
)


def parameter_specs() -> tuple[ParameterSpec, ...]:
    """Every flat parameter with its ROS type, in file order."""
    specs = [ParameterSpec(name, "string") for name in TOP_LEVEL]
    for group, cls in GROUPS:
        hints = typing.get_type_hints(cls)
        specs += [ParameterSpec(f"{group}.{f.name}", kind_of(hints[f.name])) for f in dataclasses.fields(cls)]
    return tuple(specs)


def _typed(spec: ParameterSpec, value: Any) -> Any:
    """``value`` checked against the parameter's ROS type (``node_params.typed_value``); no empty arrays."""
    typed = typed_value(spec, value)
    if typed == ():
        raise ParameterError(f"{spec.name}: must not be empty")
    return typed


def from_ros_parameters(values: Mapping[str, Any]) -> SupervisorParams:
    """SupervisorParams from a flat {dotted name: value} mapping; ParameterError on any problem.

    Every parameter is required; unknown names are errors (ROS standard parameters such as use_sim_time
    are ignored).
    """
    specs = parameter_specs()
    check_names(specs, values)
    typed = {s.name: _typed(s, values[s.name]) for s in specs}
    groups = {}
    for group, cls in GROUPS:
        kwargs = {f.name: typed[f"{group}.{f.name}"] for f in dataclasses.fields(cls)}
        try:
            groups[group] = cls(**kwargs)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{group}: {exc}") from exc
    params = SupervisorParams(**{name: typed[name] for name in TOP_LEVEL}, **groups)
    validate(params)
    return params


# The safety choices of issues 10 and 13 switched off: the paper's check (zones of Table I over t_r, one
# human speed v_h for every part, no allowance for the skeleton's age, six capsules, each frame on its own,
# t_s,wc fault stops, no stop from beyond the scaled limits). The study's "paper" human model; the body-size
# limits have no paper setting (they only accept more adult bodies).
PAPER_CHECK: dict[str, Any] = {
    "zones.valid_until_next_cycle": False,
    "zones.arm_speed_allowance": False,
    "zones.skeleton_age_allowance": False,
    "capsules.hands": False,
    "tracking.enabled": False,
    "stop_time.plan_fault_stops": False,
    "stop_time.exempt_initial_state": False,
}


def with_values(params: SupervisorParams, values: Mapping[str, Any]) -> SupervisorParams:
    """``params`` with some flat parameters replaced (validated; ParameterError naming a bad one)."""
    flat = params.to_ros_parameters()
    flat.update(values)
    return from_ros_parameters(flat)


def bringup_config_file(name: str) -> Path:
    """Path of the packaged parameter file ``name`` of ssm_bringup (``share/ssm_bringup/config`` of an
    install, found through the ament index, else the source tree; as ``ssm_bringup.config``, which this
    package cannot import: ssm_bringup depends on it). ParameterError if it does not exist."""
    candidates = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            candidates.append(Path(get_package_share_directory(BRINGUP_PACKAGE)) / "config" / name)
        except (PackageNotFoundError, OSError, ValueError):  # not indexed, or AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    candidates.append(Path(__file__).resolve().parents[2] / BRINGUP_PACKAGE / "config" / name)
    for path in candidates:
        if path.is_file():
            return path
    raise ParameterError(f"packaged parameter file {name} of {BRINGUP_PACKAGE} not found (looked in "
                         f"{', '.join(str(p.parent) for p in candidates)})")  # fmt: skip


def packaged_params_file() -> Path:
    """The supervisor's parameter file when none is given: ssm_bringup's ``optimal.yaml``."""
    return bringup_config_file(PACKAGED_FILE)


def parameter_notes(path: str | Path, node_name: str = NODE_NAME) -> dict[str, str]:
    """{dotted name: the comment on its line} of the section ``node_name`` of a parameter file written one
    key per line, as the packaged files are (each value's source: the help text of the ROS parameters)."""
    notes: dict[str, str] = {}
    stack: list[tuple[int, str]] = []  # (indent, key) of the enclosing mappings
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        body, _, note = line.partition(" #")
        key, colon, value = body.strip().partition(":")
        if not colon or line.lstrip().startswith("#") or " " in key:
            continue
        indent = len(line) - len(line.lstrip())
        while stack and stack[-1][0] >= indent:
            stack.pop()
        if value.strip() and stack and stack[0][1] in (node_name, f"/{node_name}"):
            name = ".".join([k for _, k in stack[1:] if k != "ros__parameters"] + [key])
            notes[name] = note.strip()
        else:
            stack.append((indent, key))
    return notes


# The shared helpers under this module's older names (the node, the sim, the tests use them).
params_file_given = params_files_given  # whether a command line passes --params-file among its ROS args
read_params_section = file_values  # the flat {dotted name: value} of a node's section of a params file


def load_params(path: str | Path, node_name: str = NODE_NAME) -> SupervisorParams:
    """SupervisorParams from a ROS 2 parameter file (section ``<node_name>: ros__parameters:``, see
    ``read_params_section``). Raises ParameterError naming the file and the parameter.
    """
    flat = read_params_section(path, node_name)
    try:
        return from_ros_parameters(flat)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from exc


# ----- validation ---------------------------------------------------------------------------------------


def _require(ok: bool, name: str, rule: str, value: Any) -> None:
    if not ok:
        raise ParameterError(f"{name} must be {rule}, got {value!r}")


def validate(p: SupervisorParams) -> None:
    """Range and consistency checks; ParameterError naming the first offending parameter."""
    _require(p.approach in APPROACHES, "approach", f"one of {APPROACHES}", p.approach)
    _require(p.solver in SOLVERS, "solver", f"one of {SOLVERS}", p.solver)
    try:
        load_description(p.robot)
    except DescriptionError as exc:
        raise ParameterError(f"robot: {exc}") from exc
    _validate_timing(p.timing)
    z = p.zones
    for name in ("v_h_m_s", "v_r_m_s"):
        _require(getattr(z, name) > 0.0, f"zones.{name}", "> 0", getattr(z, name))
    _require(z.xi_m >= 0.0, "zones.xi_m", ">= 0", z.xi_m)
    _require(z.v_h_arm_m_s >= z.v_h_m_s, "zones.v_h_arm_m_s", ">= zones.v_h_m_s", z.v_h_arm_m_s)
    _require(
        2 <= z.quadrature_nodes <= 64 and z.quadrature_nodes % 2 == 0,
        "zones.quadrature_nodes",
        "even, in [2, 64]",
        z.quadrature_nodes,
    )
    _validate_capsules(p.capsules)
    r = p.resume
    _require(r.hold_time_s >= 0.0, "resume.hold_time_s", ">= 0", r.hold_time_s)
    _require(r.rest_speed_rad_s > 0.0, "resume.rest_speed_rad_s", "> 0", r.rest_speed_rad_s)
    _validate_stop_time(p.stop_time)
    _validate_tracking(p.tracking, p.zones)
    validate_speed_scaling(p.speed_scaling, _require)
    _require(
        not p.speed_override or p.solver == "exact",
        "solver",
        f"exact for approach {p.approach} (Approaches 4 and 5 use Approach 1's exact solver)",
        p.solver,
    )
    try:
        validate_contact(p.contact, _require)
    except BodyRegionError as exc:
        raise ParameterError(f"contact.limits_file: {exc}") from exc


def _validate_tracking(t: TrackingParams, z: ZoneParams) -> None:
    _require(
        t.hold_time_s >= 0.0 and t.hold_time_s != float("inf"),
        "tracking.hold_time_s",
        ">= 0 and finite",
        t.hold_time_s,
    )
    _require(t.association_noise_m >= 0.0, "tracking.association_noise_m", ">= 0", t.association_noise_m)
    _require(
        not t.enabled or z.skeleton_age_allowance,
        "tracking.enabled",
        "false when zones.skeleton_age_allowance is false (held parts grow by their age)",
        t.enabled,
    )


def _validate_timing(t: TimingParams) -> None:
    for name in (
        "reaction_time_s",
        "rate_hz",
        "cycle_budget_s",
        "joint_state_max_age_s",
        "reference_max_age_s",
    ):
        value = getattr(t, name)
        _require(value > 0.0 and value != float("inf"), f"timing.{name}", "> 0 and finite", value)
    _require(
        t.cycle_budget_s <= t.reaction_time_s,
        "timing.cycle_budget_s",
        f"<= timing.reaction_time_s ({t.reaction_time_s}): the stop must be out before t0 + t_r",
        t.cycle_budget_s,
    )
    _require(
        t.skeleton_timeout_cycles >= 1, "timing.skeleton_timeout_cycles", ">= 1", t.skeleton_timeout_cycles
    )
    _require(t.trigger in TRIGGERS, "timing.trigger", f"one of {TRIGGERS}", t.trigger)
    _require(0.0 < t.frame_rate_hz < float("inf"), "timing.frame_rate_hz", "> 0 and finite", t.frame_rate_hz)
    _require(
        0.0 <= t.frame_jitter_s < t.frame_period_s,
        "timing.frame_jitter_s",
        f">= 0 and < the frame period ({t.frame_period_s:.4f} s)",
        t.frame_jitter_s,
    )


def _validate_capsules(c: CapsuleParams) -> None:
    for f in dataclasses.fields(c):
        if f.name.endswith("_radius_m") or f.name.startswith("stature_"):
            value = getattr(c, f.name)
            _require(value > 0.0, f"capsules.{f.name}", "> 0", value)
    _require(
        c.stature_max_m >= c.stature_min_m,
        "capsules.stature_max_m",
        f">= capsules.stature_min_m ({c.stature_min_m})",
        c.stature_max_m,
    )
    _require(c.length_noise_m >= 0.0, "capsules.length_noise_m", ">= 0", c.length_noise_m)
    _require(0.0 <= c.min_confidence <= 1.0, "capsules.min_confidence", "in [0, 1]", c.min_confidence)
    _require(1 <= c.min_valid_capsules <= 6, "capsules.min_valid_capsules", "in [1, 6]", c.min_valid_capsules)


def _validate_stop_time(s: StopTimeParams) -> None:
    """Checks of the StopTimeParams fields this module knows; others are left to stop_time.py."""
    n = "stop_time."
    _require(s.t_s_min_s > 0.0, n + "t_s_min_s", "> 0", s.t_s_min_s)
    _require(
        s.t_s_max_s >= s.t_s_min_s, n + "t_s_max_s", f">= stop_time.t_s_min_s ({s.t_s_min_s})", s.t_s_max_s
    )
    _require(s.t_s_wc_s >= s.t_s_max_s, n + "t_s_wc_s", f">= stop_time.t_s_max_s ({s.t_s_max_s})", s.t_s_wc_s)
    _require(s.w0 > 0.0, n + "w0", "> 0", s.w0)
    _require(s.w1 >= 0.0, n + "w1", ">= 0", s.w1)
    _require(s.ipopt_max_iter >= 1, n + "ipopt_max_iter", ">= 1", s.ipopt_max_iter)
    _require(s.n_intervals >= 1, n + "n_intervals", ">= 1", s.n_intervals)
    _require(0.0 < s.safety_factor <= 1.0, n + "safety_factor", "in (0, 1]", s.safety_factor)
    _require(s.tolerance_s > 0.0, n + "tolerance_s", "> 0", s.tolerance_s)
    ts = s.linear_set_s
    ascending = all(a < b for a, b in zip(ts, ts[1:], strict=False))
    _require(ascending, n + "linear_set_s", "strictly ascending", ts)
    _require(
        ts[0] > 0.0 and ts[-1] <= s.t_s_wc_s, n + "linear_set_s", f"within (0, t_s_wc_s = {s.t_s_wc_s}]", ts
    )
    _require(s.friction in FRICTION_MODELS, n + "friction", f"one of {FRICTION_MODELS}", s.friction)
    _require(
        s.feasibility_mode in FEASIBILITY_MODES,
        n + "feasibility_mode",
        f"one of {FEASIBILITY_MODES}",
        s.feasibility_mode,
    )
    try:
        s.validate()  # stop_time.py's own consistency checks
    except ValueError as exc:
        raise ParameterError(f"stop_time: {exc}") from exc
