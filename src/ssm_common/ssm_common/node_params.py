"""The project's one parameter pattern, for every node: supervisor, sim, tracker, recorder, replay.

- a frozen dataclass per node holds every parameter, typed (``float``, ``int``, ``bool``, ``str``,
  ``tuple[str, ...]``, ``tuple[float, ...]``: the ROS types double, integer, bool, string, string_array,
  double_array), each field with its help text (``param("...")``), and a ``validate()`` that raises
  ``ParameterError`` naming the parameter. Types are strict, as in ROS 2: a double is written 1.0, not 1
  (and 1.0e+6, not 1e6: YAML 1.1); ``typed_value`` holds the rules, ``check_names`` refuses missing and
  unknown names;
- the dataclass has no defaults: the values live in one place only, the node's packaged parameter file
  (ROS 2 params-file format, read by ``file_values``), each value with its source in a comment (listed in
  docs/parameters.md);
- the node declares every parameter as a typed ROS parameter (its description: the help text) and reads
  them (``declare_values``; ``declare_parameters`` for a flat dataclass). Without ``--params-file`` on its
  command line the packaged file's values are used, ``-p name:=value`` on top, and set on the node so
  ``ros2 param get`` shows them; with ``--params-file`` the files (and ``-p``) must give every parameter. A
  missing, wrongly typed or invalid parameter raises ``ParameterError`` with a one-line message naming it,
  which the node's ``main`` prints before it exits with status 2;
- ``help_lines`` gives the ``--help`` table: name, type, default, meaning.

Users: ``fluency_logger.logger_params`` (recorder, replay, its ``data/<node>.yaml``),
``human_tracker.tracker_params`` (``data/tracker.yaml``), ``panda_sim_bridge.sim_params`` (the ``sim``
section of ssm_bringup's ``cell.yaml``; its doubles also take integers) and ``ssm_supervisor.params``
(nested groups, dotted names ``zones.v_h_m_s``, the files of ssm_bringup's ``config``;
``ssm_supervisor.params_node`` declares them). This is the lowest package (``ssm_common``), so every node can
import it. The pure part (specs, typing, files) needs no rclpy; ``declare_values`` imports it when called.
"""

from __future__ import annotations

import dataclasses
import sys
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

# Parameters every ROS 2 node has; in a params file they are not the node's own.
ROS_STANDARD_PARAMETERS = ("use_sim_time", "start_type_description_service")
_KINDS = {float: "double", int: "integer", bool: "bool", str: "string"}


class ParameterError(ValueError):
    """An invalid, missing, unknown or wrongly typed parameter; the one-line message names it."""


def param(help: str, *, any_scalar: bool = False) -> Any:
    """A dataclass field with its help text. ``any_scalar``: a string parameter that also takes a number or
    a bool (run metadata given as ``-p participant:=4``), stored as its text."""
    return dataclasses.field(metadata={"help": help, "any_scalar": any_scalar})


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: ``name`` (dotted for nested groups), ROS type ``kind`` (double, integer, bool, string,
    double_array, integer_array, string_array), ``help`` text, and whether it takes any scalar."""

    name: str
    kind: str
    help: str = ""
    any_scalar: bool = False


def kind_of(hint) -> str:
    """The ROS type of a field's type hint (``float`` -> double, ``tuple[str, ...]`` -> string_array)."""
    if hint in _KINDS:
        return _KINDS[hint]
    if typing.get_origin(hint) in (tuple, list):
        args = [a for a in typing.get_args(hint) if a is not Ellipsis]
        if len(set(args)) == 1 and args[0] in _KINDS and args[0] is not bool:
            return _KINDS[args[0]] + "_array"
    raise TypeError(f"no ROS parameter type for {hint!r}")


def parameter_specs(cls: type) -> tuple[ParameterSpec, ...]:
    """Every parameter of the dataclass ``cls``, in field order."""
    hints = typing.get_type_hints(cls)
    return tuple(
        ParameterSpec(
            f.name, kind_of(hints[f.name]), f.metadata.get("help", ""), f.metadata.get("any_scalar", False)
        )
        for f in dataclasses.fields(cls)
    )


def _scalar(name: str, kind: str, value: Any) -> Any:
    py = {"double": float, "integer": int, "bool": bool, "string": str}[kind]
    if py is float and isinstance(value, float):
        return float(value)
    if py is int and isinstance(value, int) and not isinstance(value, bool):
        return int(value)
    if py in (bool, str) and isinstance(value, py):
        return value
    hint = " (write e.g. 0.0 or 1.0e+6: ROS 2 parameters are typed)" if py is float else ""
    raise ParameterError(f"{name}: expected {kind}{hint}, got {type(value).__name__} {value!r}")


def typed_value(spec: ParameterSpec, value: Any) -> Any:
    """``value`` checked against the parameter's type; arrays become tuples."""
    if spec.any_scalar and isinstance(value, (bool, int, float, str)):
        return str(value).lower() if isinstance(value, bool) else str(value)
    if not spec.kind.endswith("_array"):
        return _scalar(spec.name, spec.kind, value)
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise ParameterError(
            f"{spec.name}: expected a list ({spec.kind}), got {type(value).__name__} {value!r}"
        )
    base = spec.kind.removesuffix("_array")
    return tuple(_scalar(f"{spec.name}[{i}]", base, v) for i, v in enumerate(value))


def check_names(specs: Sequence[ParameterSpec], values: Mapping[str, Any], prefix: str = "") -> None:
    """Every parameter of ``specs`` given, no other (ROS standard ones ignored); ParameterError naming
    them."""
    known = {s.name for s in specs}
    unknown = sorted(k for k in values if k not in known and k not in ROS_STANDARD_PARAMETERS)
    if unknown:
        raise ParameterError(f"{prefix}unknown parameter(s): {', '.join(unknown)}")
    missing = [s.name for s in specs if s.name not in values]
    if missing:
        raise ParameterError(f"{prefix}missing parameter(s): {', '.join(missing)}")


def from_values(cls: type, values: Mapping[str, Any], where: str = "", check: bool = True):
    """The dataclass ``cls`` from {name: value}: every parameter required, unknown names refused (ROS
    standard ones ignored), types strict, then (``check``) ``validate()``; ParameterError naming the
    parameter."""
    prefix = f"{where}: " if where else ""
    specs = parameter_specs(cls)
    check_names(specs, values, prefix)
    try:
        params = cls(**{s.name: typed_value(s, values[s.name]) for s in specs})
        validate = getattr(params, "validate", None)
        if check and validate is not None:
            validate()
    except ParameterError as exc:
        raise ParameterError(f"{prefix}{exc}") from exc
    return params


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


def file_values(path: str | Path, node_name: str) -> dict[str, Any]:
    """{name: value} of ``node_name`` in a ROS 2 parameter file (``/**`` first, then the node's section,
    as ROS 2 merges them); ParameterError naming the file."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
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
    return flat


def packaged_file(package: str, node_name: str) -> Path:
    """The packaged parameter file of a node: ``<package>/data/<node_name>.yaml``."""
    return Path(str(resources.files(package).joinpath(f"data/{node_name}.yaml")))


def load(cls: type, path: str | Path, node_name: str, check: bool = True):
    """The dataclass ``cls`` from a parameter file (every parameter required; ``check``: validated)."""
    return from_values(cls, file_values(path, node_name), where=str(path), check=check)


def params_files_given(argv: Sequence[str]) -> bool:
    """Whether a command line passes ``--params-file`` in a ``--ros-args`` section."""
    in_ros_args = False
    for arg in argv:
        if arg == "--ros-args":
            in_ros_args = True
        elif arg == "--":
            in_ros_args = False
        elif in_ros_args and arg == "--params-file":
            return True
    return False


def wants_help(argv: Sequence[str]) -> bool:
    """Whether ``-h``/``--help`` stands among the node's own arguments (before ``--ros-args``)."""
    own = argv[1 : list(argv).index("--ros-args")] if "--ros-args" in argv else argv[1:]
    return "-h" in own or "--help" in own


def help_lines(cls: type, defaults) -> list[str]:
    """The ``--help`` table: name, type, default (of the packaged file), meaning."""
    out = []
    for s in parameter_specs(cls):
        value = getattr(defaults, s.name)
        shown = "[" + ", ".join(repr(v) for v in value) + "]" if isinstance(value, tuple) else repr(value)
        out.append(f"  {s.name:24s} {s.kind:12s} {shown:16s} {s.help}")
    return out


def declare_values(
    node,
    specs: Sequence[ParameterSpec],
    packaged: Callable[[], Mapping[str, Any]] | None = None,
    lenient_doubles: bool = False,
) -> dict[str, Any]:
    """Declare every parameter of ``specs`` on the rclpy ``node``, typed, its help text as description, no
    default; {name: value} of those set (``-p``, params files), completed from ``packaged()`` when it is
    given (no params file on the command line), the packaged values in use set on the node. Dynamically
    typed: ``any_scalar`` ones and, with ``lenient_doubles``, doubles (``-p rate:=5``; the caller converts).
    A value of the wrong type: ParameterError naming the parameter, not rclpy's exception."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.parameter import Parameter

    values: dict[str, Any] = {}
    for spec in specs:
        dynamic = spec.any_scalar or (lenient_doubles and spec.kind == "double")
        descriptor = ParameterDescriptor(description=spec.help, dynamic_typing=dynamic)
        ros_type = None if dynamic else getattr(Parameter.Type, spec.kind.upper())
        try:
            value = node.declare_parameter(spec.name, ros_type, descriptor)
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            reason = _one_line(str(exc).rsplit(":", 1)[0])  # rclpy appends ": <name>"
            raise ParameterError(f"{spec.name}: expected {spec.kind} ({reason})") from None
        if value.type_ != Parameter.Type.NOT_SET:
            values[spec.name] = list(value.value) if spec.kind.endswith("_array") else value.value
    if packaged is not None:
        kinds = {s.name: s.kind for s in specs}
        filled = {name: v for name, v in packaged().items() if name in kinds and name not in values}
        values.update(filled)
        _show(node, kinds, filled)
    return values


def _show(node, kinds: Mapping[str, str], values: Mapping[str, Any]) -> None:
    """Set the packaged ``values`` on the node (typed as declared), visible to ``ros2 param get``; an empty
    array has no type in rclpy and stays unset. A packaged value of the wrong type: ParameterError."""
    from rclpy.parameter import Parameter

    for name, value in values.items():
        kind = kinds[name]
        if kind == "double" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, (list, tuple)):
            if not value:
                continue
            value = list(value)
        result = node.set_parameters([Parameter(name, value=value)])[0]
        if not result.successful:
            raise ParameterError(f"{name}: packaged value {value!r} is not a {kind} ({result.reason})")


def declare_parameters(
    node, cls: type, defaults_path: str | Path, node_name: str, argv: Sequence[str] | None = None
):
    """The dataclass ``cls`` from its parameters declared on the rclpy ``node`` (``declare_values``):
    defaults from ``defaults_path`` unless ``argv`` (default ``sys.argv``) passes a params file, which must
    then give every parameter. ParameterError naming a bad parameter."""
    given = params_files_given(sys.argv if argv is None else argv)
    specs = parameter_specs(cls)
    values = declare_values(node, specs, None if given else lambda: file_values(defaults_path, node_name))
    missing = [s.name for s in specs if s.name not in values]
    if given and missing:
        raise ParameterError(
            f"missing parameter(s): {', '.join(missing)} (a params file must give every parameter; "
            f"the packaged one: {defaults_path})"
        )
    return from_values(cls, values)


def _one_line(text: str) -> str:
    return " ".join(text.split())
