"""Every parameter of the supervisor, typed and validated; loaded from a ROS 2 parameter file.

The values live in one place only: the parameter files of ``ssm_bringup/config`` (one per approach:
``optimal.yaml``, ``linear_search.yaml``, ``static.yaml``), in ROS 2 params-file format
(``supervisor: ros__parameters: ...``, nested by the dotted names below), each value with its source in a
comment. The dataclasses here carry no defaults, so nothing can silently differ from the files; the one
exception, ``StopTimeParams`` (owned by ``stop_time.py``), is checked against the files by the tests.

Flat (ROS) names are ``<group>.<field>`` ("zones.v_h_m_s", "stop_time.t_s_wc_s") plus the top-level
"approach" and "solver". ``parameter_specs()`` lists them with their ROS types, so the node can declare
typed parameters; ``from_ros_parameters`` builds and validates the dataclasses from such a flat mapping.
Types are strict, as in ROS 2: a double must be written 0.0, not 0, and 1.0e+6, not 1e6 (YAML 1.1).
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ssm_supervisor.capsules import CapsuleParams
from ssm_supervisor.feasibility import FEASIBILITY_MODES
from ssm_supervisor.person_tracking import TrackingParams
from ssm_supervisor.resume_gate import ResumeParams
from ssm_supervisor.robot_model import FRICTION_MODELS
from ssm_supervisor.speed_scaling_params import SpeedScalingParams, validate_speed_scaling
from ssm_supervisor.stop_time import StopTimeParams
from ssm_supervisor.zones import APPROACH_NUMBERS, ZoneParams

NODE_NAME = "supervisor"
APPROACHES: tuple[str, ...] = tuple(APPROACH_NUMBERS)  # "optimal", "linear_search", "static"
SOLVERS: tuple[str, ...] = ("exact", "ipopt")
# Parameters every ROS 2 node has; present in a params file, they are not the supervisor's.
ROS_STANDARD_PARAMETERS = ("use_sim_time", "start_type_description_service")


class ParameterError(ValueError):
    """An invalid, missing, unknown or wrongly typed parameter; the message names it."""


@dataclass(frozen=True)
class TimingParams:
    """Parameters ``timing.*`` (DESIGN, "Timing model")."""

    reaction_time_s: float  # t_r: the stop starts at t0 + t_r
    rate_hz: float  # supervisory cycle rate
    cycle_budget_s: float  # a cycle longer than this is a fault (the stop must be out before t0 + t_r)
    skeleton_timeout_cycles: int  # no skeleton for this many cycles -> fault
    joint_state_max_age_s: float  # older joint states -> fault
    reference_max_age_s: float  # older reference windows are not used for the prediction

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def skeleton_max_age_s(self) -> float:
        return self.skeleton_timeout_cycles / self.rate_hz


@dataclass(frozen=True)
class SupervisorParams:
    """All supervisor parameters."""

    approach: str  # "optimal" (Approach 1), "linear_search" (2), "static" (3), "speed_scaling" (4)
    solver: str  # Approach 1: "exact" or "ipopt"
    timing: TimingParams
    zones: ZoneParams
    capsules: CapsuleParams
    resume: ResumeParams
    stop_time: StopTimeParams
    tracking: TrackingParams
    speed_scaling: SpeedScalingParams  # Approach 4 (speed_scaling.py); the same in every file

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
    def strategy_name(self) -> str:
        """Name for ``stop_time.make_strategy``: optimal_exact, optimal_ipopt, linear_search or static."""
        if self.approach == "speed_scaling":  # Approach 4 checks with Approach 1's exact solver
            return "optimal_exact"
        return f"optimal_{self.solver}" if self.approach == "optimal" else self.approach

    def to_ros_parameters(self) -> dict[str, Any]:
        """Flat {dotted name: value} with ROS parameter value types (tuples become lists)."""
        out: dict[str, Any] = {"approach": self.approach, "solver": self.solver}
        for group, _ in GROUPS:
            obj = getattr(self, group)
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name)
                out[f"{group}.{f.name}"] = list(value) if isinstance(value, tuple) else value
        return out


GROUPS: tuple[tuple[str, type], ...] = (
    ("timing", TimingParams),
    ("zones", ZoneParams),
    ("capsules", CapsuleParams),
    ("resume", ResumeParams),
    ("stop_time", StopTimeParams),
    ("tracking", TrackingParams),
    ("speed_scaling", SpeedScalingParams),
)

_KINDS = {float: "double", int: "integer", bool: "bool", str: "string"}


@dataclass(frozen=True)
class ParameterSpec:
    """One flat parameter: dotted ``name`` and ROS type ``kind`` (double, integer, bool, string, double_array,
    integer_array, string_array)."""

    name: str
    kind: str


def _kind_of(hint) -> str:
    if hint in _KINDS:
        return _KINDS[hint]
    if typing.get_origin(hint) in (tuple, list):
        args = [a for a in typing.get_args(hint) if a is not Ellipsis]
        if len(set(args)) == 1 and args[0] in _KINDS and args[0] is not bool:
            return _KINDS[args[0]] + "_array"
    raise TypeError(f"no ROS parameter type for {hint!r}")


def parameter_specs() -> tuple[ParameterSpec, ...]:
    """Every flat parameter with its ROS type, in file order."""
    specs = [ParameterSpec("approach", "string"), ParameterSpec("solver", "string")]
    for group, cls in GROUPS:
        hints = typing.get_type_hints(cls)
        specs += [
            ParameterSpec(f"{group}.{f.name}", _kind_of(hints[f.name])) for f in dataclasses.fields(cls)
        ]
    return tuple(specs)


def _typed(name: str, kind: str, value: Any) -> Any:
    """``value`` checked against the ROS type ``kind``; arrays become tuples."""
    scalar = {"double": float, "integer": int, "bool": bool, "string": str}
    if kind in scalar:
        return _scalar(name, kind, scalar[kind], value)
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise ParameterError(f"{name}: expected a list ({kind}), got {type(value).__name__} {value!r}")
    base = kind.removesuffix("_array")
    items = tuple(_scalar(f"{name}[{i}]", base, scalar[base], v) for i, v in enumerate(value))
    if not items:
        raise ParameterError(f"{name}: must not be empty")
    return items


def _scalar(name: str, kind: str, py: type, value: Any) -> Any:
    if py is float and isinstance(value, float):
        return float(value)
    if py is int and isinstance(value, int) and not isinstance(value, bool):
        return int(value)
    if py in (bool, str) and isinstance(value, py):
        return value
    hint = " (write e.g. 0.0 or 1.0e+6: ROS 2 parameter files are typed)" if py is float else ""
    raise ParameterError(f"{name}: expected {kind}{hint}, got {type(value).__name__} {value!r}")


def from_ros_parameters(values: Mapping[str, Any]) -> SupervisorParams:
    """SupervisorParams from a flat {dotted name: value} mapping; ParameterError on any problem.

    Every parameter is required; unknown names are errors (ROS standard parameters such as use_sim_time
    are ignored).
    """
    specs = parameter_specs()
    known = {s.name for s in specs}
    unknown = sorted(k for k in values if k not in known and k not in ROS_STANDARD_PARAMETERS)
    if unknown:
        raise ParameterError(f"unknown parameter(s): {', '.join(unknown)}")
    missing = [s.name for s in specs if s.name not in values]
    if missing:
        raise ParameterError(f"missing parameter(s): {', '.join(missing)}")
    typed = {s.name: _typed(s.name, s.kind, values[s.name]) for s in specs}
    groups = {}
    for group, cls in GROUPS:
        kwargs = {f.name: typed[f"{group}.{f.name}"] for f in dataclasses.fields(cls)}
        try:
            groups[group] = cls(**kwargs)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{group}: {exc}") from exc
    params = SupervisorParams(approach=typed["approach"], solver=typed["solver"], **groups)
    validate(params)
    return params


# The safety choices of issue 13 switched off: the paper's check (zones of Table I over t_r, six capsules,
# each frame on its own, t_s,wc fault stops, no stop from beyond the scaled limits). The study's "paper"
# human model; the body-size limits have no paper setting (they only accept more adult bodies).
PAPER_CHECK: dict[str, Any] = {
    "zones.valid_until_next_cycle": False,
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


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested {a: {b: v}} as {"a.b": v}, as ROS 2 reads nested parameter files."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def load_params(path: str | Path, node_name: str = NODE_NAME) -> SupervisorParams:
    """SupervisorParams from a ROS 2 parameter file (section ``<node_name>: ros__parameters:``).

    A ``/**`` wildcard section is merged first, then the node's own section (``node_name`` or
    ``/node_name``), as ROS 2 does. Raises ParameterError naming the file and the parameter.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ParameterError(f"{path}: cannot read parameter file: {exc}") from exc
    if not isinstance(doc, Mapping):
        raise ParameterError(f"{path}: not a ROS 2 parameter file (expected '{node_name}: ros__parameters:')")
    flat: dict[str, Any] = {}
    found = False
    for section in ("/**", node_name, f"/{node_name}"):
        node = doc.get(section)
        if node is None:
            continue
        if not isinstance(node, Mapping) or not isinstance(node.get("ros__parameters"), Mapping):
            raise ParameterError(f"{path}: section '{section}' has no 'ros__parameters' mapping")
        flat.update(flatten(node["ros__parameters"]))
        found = found or section != "/**"
    if not found:
        raise ParameterError(f"{path}: no section for node '{node_name}'")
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
        p.approach != "speed_scaling" or p.solver == "exact",
        "solver",
        "exact for approach speed_scaling (Approach 4 uses Approach 1's exact solver)",
        p.solver,
    )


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


def _validate_capsules(c: CapsuleParams) -> None:
    _require(
        len(c.robot_radius_m) == 4,
        "capsules.robot_radius_m",
        "4 values (one per robot capsule)",
        c.robot_radius_m,
    )
    _require(all(r > 0.0 for r in c.robot_radius_m), "capsules.robot_radius_m", "all > 0", c.robot_radius_m)
    for f in dataclasses.fields(c):
        if f.name.endswith("_radius_m") and f.name != "robot_radius_m" or f.name.startswith("stature_"):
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
