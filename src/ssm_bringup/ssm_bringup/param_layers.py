"""The supervisor's parameter files as layers: what all approaches share, and what each holds on its own.

``config/supervisor_common.yaml`` holds every value the approaches share, each with its source in a comment
(for the paper's robot, the Panda); ``config/robots/<robot>.yaml`` what differs for another robot (``robot``,
its t_s,wc, ...); ``config/approaches/<approach>.yaml`` only the approach's own keys (``approach``, and
anything it changes).
A complete parameter set is the layers merged in order, a later layer overriding an earlier one key by key
(as ROS 2 merges several ``--params-file``). Every key of every layer must be a supervisor parameter (a
typo is an error naming its file); the merge is then validated as one set (``ssm_supervisor.params``:
every parameter given, unknown ones refused).

``ros2 run ssm_supervisor supervisor --ros-args --params-file X.yaml`` takes one complete file: the packaged
``config/<approach>.yaml`` (the Panda) and ``config/<robot>/<approach>.yaml`` files are generated from the layers (``complete_text``; ``ssm-params --all``,
``make params``) and a test checks that each equals its layers' merge, so no number has a second home. The
text merge keeps every comment (the sources, and the parameters' help text, ``params.parameter_notes``):
the complete file is the first layer's body with each overridden line replaced by the later layer's line,
new top-level values first and new groups last, as the files are written (one key per line, at most
``<group>.<field>``). Its header: the last layer's title (its header above a lone ``#`` line) and the first
layer's notes (the common file's header below that line). Adding an approach is one small file in ``config/approaches``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ssm_common.node_params import ParameterError, file_values, flatten

NODE_NAME = "supervisor"
COMMON_FILE = "supervisor_common.yaml"
APPROACH_FOLDER = "approaches"
ROBOT_FOLDER = "robots"
_INDENT = 4  # of a top-level parameter: "supervisor:" / "  ros__parameters:" / "    key: value"
_KEY = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_][\w]*):(?P<rest>.*)$")


@dataclass
class _Entry:
    """One top-level parameter (``line``) or group (``line`` and its ``children`` lines by key)."""

    line: str
    comments: list[str] = field(default_factory=list)  # standalone comment lines right above it
    children: dict[str, str] = field(default_factory=dict)
    is_group: bool = False


@dataclass
class _Layer:
    path: Path
    header: list[str]  # the comment lines above the node's section
    entries: dict[str, _Entry]


def _parse(path: Path, node_name: str = NODE_NAME) -> _Layer:
    """A layer file: header comments, then ``<node>:`` / ``ros__parameters:`` / one key per line."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read parameter file: {exc}") from exc
    header: list[str] = []
    entries: dict[str, _Entry] = {}
    pending: list[str] = []
    group: _Entry | None = None
    state = "header"
    for number, line in enumerate(lines, start=1):
        where = f"{path}:{number}"
        if state == "header" and (line.startswith("#") or not line.strip()):
            header.append(line)
            continue
        if not line.strip():
            continue
        if line.lstrip().startswith("#"):
            pending.append(line)
            continue
        match = _KEY.match(line)
        if match is None:
            raise ParameterError(f"{where}: expected one 'key: value' per line, got {line.strip()!r}")
        indent, key, value = len(match["indent"]), match["key"], match["rest"].split(" #")[0].strip()
        if state == "header":
            if (indent, key, value) != (0, node_name, ""):
                raise ParameterError(f"{where}: expected '{node_name}:' (a ROS 2 parameter file section)")
            state = "node"
        elif state == "node":
            if (indent, key, value) != (2, "ros__parameters", ""):
                raise ParameterError(f"{where}: expected '  ros__parameters:' under '{node_name}:'")
            state = "body"
        elif indent == _INDENT:
            if key in entries:
                raise ParameterError(f"{where}: {key} given twice")
            entry = _Entry(line, pending, is_group=not value)
            entries[key], pending, group = entry, [], entry if not value else None
        elif indent == _INDENT + 2 and group is not None and value:
            if key in group.children:
                raise ParameterError(f"{where}: {key} given twice")
            group.children[key] = line
        else:
            raise ParameterError(f"{where}: {key} nested deeper than <group>.<field> or misindented")
    if state != "body":
        raise ParameterError(f"{path}: no section '{node_name}: ros__parameters:'")
    return _Layer(path, header, entries)


def _merge_entries(layers: Sequence[_Layer]) -> list[str]:
    """The body lines of the merged layers (see the module docstring for the order)."""
    base = layers[0]
    merged = {
        key: _Entry(e.line, list(e.comments), dict(e.children), e.is_group) for key, e in base.entries.items()
    }
    new_values: list[str] = []
    new_groups: list[str] = []
    for layer in layers[1:]:
        for key, entry in layer.entries.items():
            name = f"{layer.path}: {key}"
            if key not in merged:
                merged[key] = _Entry(entry.line, list(entry.comments), dict(entry.children), entry.is_group)
                (new_groups if entry.is_group else new_values).append(key)
            elif merged[key].is_group != entry.is_group:
                raise ParameterError(f"{name}: a group in one layer and a value in another")
            elif entry.is_group:
                merged[key].children.update(entry.children)
            else:
                merged[key].line = entry.line
                merged[key].comments = entry.comments or merged[key].comments
    order = new_values + [key for key in base.entries] + new_groups
    body: list[str] = []
    for key in dict.fromkeys(order):
        entry = merged[key]
        body += [*entry.comments, entry.line, *entry.children.values()]
    return body


def _paragraphs(header: list[str]) -> tuple[list[str], list[str]]:
    """A layer's header comments above and below its first lone '#' line (blank lines dropped)."""
    lines = [line for line in header if line.strip()]
    if "#" not in lines:
        return lines, []
    cut = lines.index("#")
    return lines[:cut], lines[cut + 1 :]


def _title_and_notes(layers: Sequence[_Layer]) -> tuple[list[str], list[str]]:
    """The complete file's header: the last layer's title (its header above the first lone '#' line) and
    the first layer's notes (its header below that line)."""
    return _paragraphs(layers[-1].header)[0], _paragraphs(layers[0].header)[1]


def layer_values(paths: Sequence[str | Path], node_name: str = NODE_NAME) -> dict[str, Any]:
    """{dotted name: value} of the layers merged in order (a later layer overrides); every key of every
    layer must be a supervisor parameter (ParameterError naming the file and the key)."""
    from ssm_supervisor.params import parameter_specs

    known = {spec.name for spec in parameter_specs()}
    merged: dict[str, Any] = {}
    for path in paths:
        values = file_values(path, node_name)
        unknown = sorted(set(values) - known)
        if unknown:
            raise ParameterError(f"{path}: unknown parameter(s): {', '.join(unknown)}")
        merged.update(values)
    return merged


def load_layers(paths: Sequence[str | Path], node_name: str = NODE_NAME):
    """SupervisorParams of the layers merged (``layer_values``), validated as one complete set;
    ParameterError naming the files and the parameter."""
    from ssm_supervisor.params import from_ros_parameters

    values = layer_values(paths, node_name)
    try:
        return from_ros_parameters(values)
    except ParameterError as exc:
        raise ParameterError(f"{' + '.join(str(p) for p in paths)}: {exc}") from exc


def complete_text(
    paths: Sequence[str | Path],
    node_name: str = NODE_NAME,
    generated_from: str = "",
    file_name: str = "X.yaml",
) -> str:
    """The complete parameter file of the layers, comments kept (checked: it reads back as
    ``layer_values``). ``generated_from``: how the layers are named in the file's notice; ``file_name``: the
    file's name in its usage line."""
    layers = [_parse(Path(p), node_name) for p in paths]
    values = layer_values(paths, node_name)
    title, notes = _title_and_notes(layers)
    names = generated_from or " + ".join(Path(p).name for p in paths)
    notice = [
        f"# GENERATED by ssm-params (`make params`) from {names},",
        "# the later overriding: edit those, not this file (a test checks that it equals their merge).",
        f"# ROS 2 parameter file: ros2 run ssm_supervisor supervisor --ros-args --params-file {file_name}",
    ]
    text = "\n".join(
        [*title, *notice, *notes, f"{node_name}:", "  ros__parameters:", *_merge_entries(layers)]
    )
    text += "\n"
    doc = yaml.safe_load(text)
    if flatten(doc[node_name]["ros__parameters"]) != values:  # the text merge must be the value merge
        raise ParameterError(f"{names}: the merged text does not read back as the merged values")
    return text


def approach_layers(config: Path, approach: str, robot: str | None = None) -> tuple[Path, ...]:
    """(common file, [robot file,] approach file) of ``approach`` (on ``robot``: None is the common file's)
    in the config folder ``config``."""
    path = config / APPROACH_FOLDER / f"{approach}.yaml"
    if not path.is_file():
        known = ", ".join(approach_names(config)) or "none"
        raise ParameterError(f"no approach file {path} (approaches: {known})")
    if robot is None:
        return config / COMMON_FILE, path
    robot_file = config / ROBOT_FOLDER / f"{robot}.yaml"
    if not robot_file.is_file():
        known = ", ".join(robot_names(config)) or "none"
        raise ParameterError(f"no robot parameter file {robot_file} (robots: {known})")
    return config / COMMON_FILE, robot_file, path


def robot_names(config: Path) -> tuple[str, ...]:
    """The robots with a parameter layer in ``config/robots`` (besides the common file's), sorted."""
    return tuple(sorted(p.stem for p in (config / ROBOT_FOLDER).glob("*.yaml")))


def complete_file(config: Path, approach: str, robot: str | None = None) -> Path:
    """Where the complete file of ``approach`` on ``robot`` is: ``<approach>.yaml``, ``<robot>/<approach>.yaml``."""
    return config / (f"{approach}.yaml" if robot is None else f"{robot}/{approach}.yaml")


def approach_names(config: Path) -> tuple[str, ...]:
    """The approaches that have a layer file in ``config/approaches``, sorted."""
    return tuple(sorted(p.stem for p in (config / APPROACH_FOLDER).glob("*.yaml")))


def approach_text(config: Path, approach: str, robot: str | None = None) -> str:
    """The complete file of ``approach`` (on ``robot``) as generated from its layers."""
    layers = approach_layers(config, approach, robot)
    return complete_text(
        layers,
        generated_from=" and ".join(str(p.relative_to(config)) for p in layers),
        file_name=str(complete_file(config, approach, robot).relative_to(config)),
    )


def complete_files(config: Path) -> list[tuple[str, str | None]]:
    """(approach, robot) of every complete file: each approach on the common file's robot and on each
    robot of ``config/robots``."""
    return [(a, r) for r in (None, *robot_names(config)) for a in approach_names(config)]


def stale_complete_files(config: Path) -> dict[str, str]:
    """{file name: reason} of the complete files in ``config`` that differ from their layers' merge."""
    stale = {}
    for approach, robot in complete_files(config):
        path = complete_file(config, approach, robot)
        name = str(path.relative_to(config))
        if not path.is_file():
            stale[name] = "missing"
        elif path.read_text(encoding="utf-8") != approach_text(config, approach, robot):
            stale[name] = "differs from its layers"
    return stale
