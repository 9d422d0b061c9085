"""ROS 2 message definitions for MCAP schemas, built from the installed ``.msg`` files.

An MCAP file of the ``ros2`` profile stores, per message type, a ``ros2msg`` schema: the full text of the
type's ``.msg`` file followed by the text of every type it depends on, each dependency introduced by a line
of 80 ``=`` and a ``MSG: pkg/Type`` line. This is the layout rosbag2's MCAP storage plugin writes
(``rosbag2_storage_mcap`` message-definition cache: depth-first, dependencies of one file in sorted order,
each type once) and the one ``mcap_ros2`` and Foxglove parse.

The ``.msg`` files are looked up as ``<prefix>/share/<pkg>/msg/<Type>.msg`` for every prefix of
``AMENT_PREFIX_PATH`` and then ``sys.prefix`` (the venv), exactly where ``ament_index`` puts them. The type
description hash (``RIHS01_...``, rosbag2 metadata version >= 7) is read from the ``<Type>.json`` file that
``rosidl_generator_type_description`` installs next to the ``.msg``; it is ``""`` when that file is missing.

No rclpy here: this module only reads text files.
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

SEPARATOR = "=" * 80
"""Line between the definitions of a type and of each of its dependencies (rosbag2, mcap_ros2)."""

PRIMITIVE_TYPES = frozenset(
    (
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    )
)

# A field or constant line of a .msg file: its type is the first word ("pkg/Type[] name", "Type name").
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_TYPE_NAME = re.compile(r"^([a-zA-Z][a-zA-Z0-9_]*)/(?:msg/)?([a-zA-Z][a-zA-Z0-9_]*)$")

STAMP_NONE = ""
STAMP_HEADER = "header"  # first field is std_msgs/Header: stamp = its first two 32-bit fields
STAMP_TIME = "time"  # first field is builtin_interfaces/Time (e.g. rosgraph_msgs/Clock)


class MessageDefinitionError(LookupError):
    """A message type name is malformed, or its ``.msg`` file (or one of a dependency) is not installed."""


@dataclass(frozen=True)
class MessageDefinition:
    """Everything a bag needs to know about one message type.

    ``type_name`` is the ROS 2 form ``pkg/msg/Type`` (the schema name rosbag2 writes); ``text`` the full
    ``ros2msg`` definition; ``type_hash`` the RIHS01 type description hash or ``""``; ``stamp_kind`` tells
    where a publish stamp can be read in the serialized message (``STAMP_HEADER``, ``STAMP_TIME`` or
    ``STAMP_NONE``).
    """

    type_name: str
    text: str
    type_hash: str
    stamp_kind: str


def split_type_name(type_name: str) -> tuple[str, str]:
    """``"pkg/msg/Type"`` or ``"pkg/Type"`` -> ``("pkg", "Type")``; MessageDefinitionError otherwise."""
    match = _TYPE_NAME.match(type_name.strip())
    if match is None:
        raise MessageDefinitionError(f"not a ROS 2 message type name: {type_name!r}")
    return match.group(1), match.group(2)


def ros2_type_name(type_name: str) -> str:
    """Canonical ``pkg/msg/Type`` spelling of a message type name."""
    package, name = split_type_name(type_name)
    return f"{package}/msg/{name}"


def share_directories() -> list[Path]:
    """``<prefix>/share`` folders to search, in order: ``AMENT_PREFIX_PATH`` entries, then ``sys.prefix``."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    folders: list[Path] = []
    for prefix in prefixes:
        share = Path(prefix) / "share"
        if share not in folders:
            folders.append(share)
    return folders


def find_interface_file(type_name: str, suffix: str = ".msg") -> Path:
    """Path of ``share/<pkg>/msg/<Type><suffix>`` in the first prefix that has it."""
    package, name = split_type_name(type_name)
    for share in share_directories():
        path = share / package / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    raise MessageDefinitionError(
        f"no {name}{suffix} for {type_name!r} under share/{package}/msg/ in any of "
        f"{[str(s) for s in share_directories()]} (is the interface package installed?)"
    )


def _dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text as ``pkg/Type``, sorted (rosbag2 uses a std::set)."""
    found: set[str] = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


@functools.cache
def _msg_text(type_name: str) -> str:
    return find_interface_file(type_name).read_text(encoding="utf-8")


def full_definition_text(type_name: str) -> str:
    """The ``ros2msg`` schema text of a type: its .msg, then each dependency (depth first, once each)."""
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise MessageDefinitionError(f"dependency depth exceeded resolving {type_name!r}")
        package, _ = split_type_name(name)
        text = _msg_text(name)
        result = text
        for dep in _dependencies(text, package):
            key = "/".join(split_type_name(dep))
            if key in seen:
                continue
            seen.add(key)
            result += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return result

    return append(type_name, 50)


def type_description_hash(type_name: str) -> str:
    """RIHS01 hash of the type from its installed ``.json`` type description, or ``""`` if not installed."""
    try:
        path = find_interface_file(type_name, ".json")
        data = json.loads(path.read_text(encoding="utf-8"))
    except (MessageDefinitionError, OSError, ValueError):
        return ""
    wanted = ros2_type_name(type_name)
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == wanted:
            return str(entry.get("hash_string", ""))
    return ""


def first_field_type(text: str, package: str) -> str:
    """Type (``pkg/Type``) of the first field of a .msg text (comments, blanks and constants skipped)."""
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        parts = line.split(None, 1)
        if len(parts) < 2 or "=" in parts[1]:
            continue  # blank, or a constant such as "uint8 STATE_CLEAR = 0"
        field_type = parts[0].split("[", 1)[0]
        if field_type in PRIMITIVE_TYPES:
            return field_type
        return field_type if "/" in field_type else f"{package}/{field_type}"
    return ""


def stamp_kind(type_name: str) -> str:
    """Where a stamp sits at the start of the serialized message: header, bare Time, or nowhere."""
    package, _ = split_type_name(type_name)
    first = first_field_type(_msg_text(type_name), package)
    if first in ("std_msgs/Header", "Header"):
        return STAMP_HEADER
    if first == "builtin_interfaces/Time":
        return STAMP_TIME
    return STAMP_NONE


@functools.cache
def load_definition(type_name: str) -> MessageDefinition:
    """The full definition, hash and stamp location of a type (cached); raises MessageDefinitionError."""
    canonical = ros2_type_name(type_name)
    return MessageDefinition(
        type_name=canonical,
        text=full_definition_text(canonical),
        type_hash=type_description_hash(canonical),
        stamp_kind=stamp_kind(canonical),
    )
