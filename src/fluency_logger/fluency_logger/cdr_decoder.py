"""A fast CDR decoder compiled from a ``ros2msg`` schema (the text stored in the bag).

Generic decoders walk the type tree for every message; here the tree is walked once, when the decoder is
built, and turned into straight-line Python: runs of consecutive fixed-size fields are read with a single
``struct.unpack_from`` whose format already contains the alignment padding (XCDR1 aligns a primitive to its
size, relative to the payload start, so the padding inside a run only depends on the run's start offset
modulo 8; the eight possible formats are precomputed). A decoded message is a flat ``dict`` whose keys are
dotted field paths (``"header.stamp.sec"``, ``"closest_point_robot.x"``); sequences and arrays of primitives
are tuples (``bytes`` for ``uint8``/``byte``), strings ``str``, and sequences of messages lists of such
dicts.

Supported: every primitive type, strings (bounded or not), fixed, bounded and unbounded arrays, nested
types; little-endian XCDR1 (encapsulation ``00 01``), which is what ROS 2 Jazzy publishes. Anything else
raises :class:`~ssm_common.cdr.CdrError` (the reader then uses ``mcap_ros2``).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass

from ssm_common.cdr import CdrError

_SEPARATOR = "=" * 80
_PRIMITIVES: dict[str, tuple[int, str]] = {  # name -> (size, struct code)
    "bool": (1, "?"),
    "byte": (1, "B"),
    "char": (1, "B"),
    "int8": (1, "b"),
    "uint8": (1, "B"),
    "int16": (2, "h"),
    "uint16": (2, "H"),
    "int32": (4, "i"),
    "uint32": (4, "I"),
    "int64": (8, "q"),
    "uint64": (8, "Q"),
    "float32": (4, "f"),
    "float64": (8, "d"),
}


@dataclass(frozen=True)
class _Field:
    type_name: str  # primitive, "string", or "pkg/Type"
    name: str
    array: str  # "" scalar, "seq" (unbounded or bounded sequence), "fixed"
    length: int = 0  # for fixed arrays


def _normalize(type_name: str, package: str) -> str:
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return f"{parts[0]}/{parts[2]}"
    if len(parts) == 1:
        return f"{package}/{type_name}"
    return type_name


def parse_schema(schema_name: str, text: str) -> tuple[str, dict[str, list[_Field]]]:
    """Split a ``ros2msg`` text into its types -> field lists; returns (root type, types)."""
    sections = text.split("\n" + _SEPARATOR + "\n")
    root = _normalize(schema_name, schema_name.split("/")[0])
    types: dict[str, list[_Field]] = {}
    for index, section in enumerate(sections):
        lines = section.split("\n")
        if index == 0:
            name = root
        else:
            if not lines or not lines[0].startswith("MSG: "):
                raise CdrError(f"schema section {index} of {schema_name} has no 'MSG:' line")
            name = _normalize(lines[0][5:].strip(), "")
            lines = lines[1:]
        package = name.split("/")[0]
        types[name] = [f for f in (_parse_line(line, package) for line in lines) if f is not None]
    return root, types


def _parse_line(line: str, package: str) -> _Field | None:
    line = line.split("#", 1)[0].strip()
    parts = line.split(None, 1)
    if len(parts) < 2 or "=" in parts[1]:
        return None  # blank or constant
    type_token, rest = parts
    name = rest.split()[0]
    array, length = "", 0
    if type_token.endswith("]"):
        type_token, bound = type_token[:-1].split("[", 1)
        if bound == "" or bound.startswith("<="):
            array = "seq"
        else:
            array, length = "fixed", int(bound)
    if type_token.startswith("string") or type_token.startswith("wstring"):
        if type_token.startswith("wstring"):
            raise CdrError("wstring fields are not supported by the compiled decoder")
        type_token = "string"
    elif type_token not in _PRIMITIVES:
        if type_token == "Header":
            type_token = "std_msgs/Header"
        type_token = _normalize(type_token, package)
    return _Field(type_token, name, array, length)


class _Builder:
    """Emits the straight-line code of one decoder function."""

    def __init__(self, types: dict[str, list[_Field]], constants: dict[str, object]):
        self.types = types
        self.constants = constants
        self.functions: list[str] = []
        self.element_functions: dict[str, str] = {}
        self.counter = 0

    def fresh(self, stem: str) -> str:
        self.counter += 1
        return f"{stem}{self.counter}"

    def run_tables(self, codes: list[tuple[int, str]]) -> str:
        """Name of a table of 8 (lead pad, Struct, consumed bytes) for a run starting at each phase."""
        table = []
        for phase in range(8):
            cur, fmt, lead = phase, "<", None
            for size, code in codes:
                pad = (-cur) % size
                if lead is None:
                    lead = pad
                else:
                    fmt += "x" * pad
                fmt += code
                cur += pad + size
            table.append((lead, struct.Struct(fmt), cur - phase - lead))
        name = self.fresh("RUN")
        self.constants[name] = tuple(table)
        return name

    def emit_type(self, type_name: str, prefix: str, lines: list[str], keys: list[tuple[str, str]], ind: str):
        if type_name not in self.types:
            raise CdrError(f"type {type_name} is not defined in the schema")
        run: list[tuple[int, str, str]] = []  # (size, code, key)

        def flush_run() -> None:
            if not run:
                return
            table = self.run_tables([(size, code) for size, code, _ in run])
            var = self.fresh("r")
            lines.append(f"{ind}lead, st, n = {table}[(pos - 4) & 7]")
            lines.append(f"{ind}{var} = st.unpack_from(data, pos + lead)")
            lines.append(f"{ind}pos += lead + n")
            for i, (_, _, key) in enumerate(run):
                keys.append((key, f"{var}[{i}]"))
            run.clear()

        for field in self.types[type_name]:
            key = prefix + field.name
            if field.type_name in _PRIMITIVES and field.array == "":
                size, code = _PRIMITIVES[field.type_name]
                run.append((size, code, key))
                continue
            if field.type_name in _PRIMITIVES and field.array == "fixed":
                size, code = _PRIMITIVES[field.type_name]
                table = self.run_tables([(size, code)] * field.length) if field.length else None
                flush_run()
                var = self.fresh("a")
                if table is None:
                    lines.append(f"{ind}{var} = ()")
                else:
                    lines.append(f"{ind}lead, st, n = {table}[(pos - 4) & 7]")
                    lines.append(f"{ind}{var} = st.unpack_from(data, pos + lead)")
                    lines.append(f"{ind}pos += lead + n")
                keys.append((key, var))
                continue
            flush_run()
            var = self.fresh("v")
            if field.type_name == "string" and field.array == "":
                lines.append(f"{ind}pos += (4 - pos) % 4")
                lines.append(f"{ind}n = U32(data, pos)[0]")
                lines.append(
                    f"{ind}{var} = data[pos + 4 : pos + 3 + n].decode('utf-8', 'replace') if n else ''"
                )
                lines.append(f"{ind}pos += 4 + n")
                keys.append((key, var))
            elif field.type_name == "string":
                count = self._count(field, lines, ind)
                lines.append(f"{ind}{var} = []")
                lines.append(f"{ind}for _ in range({count}):")
                lines.append(f"{ind}    pos += (4 - pos) % 4")
                lines.append(f"{ind}    n = U32(data, pos)[0]")
                text = "data[pos + 4 : pos + 3 + n].decode('utf-8', 'replace') if n else ''"
                lines.append(f"{ind}    {var}.append({text})")
                lines.append(f"{ind}    pos += 4 + n")
                keys.append((key, var))
            elif field.type_name in _PRIMITIVES:  # sequence of primitives
                size, code = _PRIMITIVES[field.type_name]
                count = self._count(field, lines, ind)
                lines.append(f"{ind}if {count}:")
                if size > 1:
                    lines.append(f"{ind}    pos += (4 - pos) % {size}")
                if code == "B":
                    lines.append(f"{ind}    {var} = bytes(data[pos : pos + {count}])")
                else:
                    lines.append(f"{ind}    {var} = struct.unpack_from('<%d{code}' % {count}, data, pos)")
                lines.append(f"{ind}    pos += {size} * {count}")
                lines.append(f"{ind}else:")
                lines.append(f"{ind}    {var} = {'bytes()' if code == 'B' else '()'}")
                keys.append((key, var))
            elif field.array == "":  # nested message, inlined
                self.emit_type(field.type_name, key + ".", lines, keys, ind)
            else:  # sequence or fixed array of messages: element decoder
                element = self.element_function(field.type_name)
                count = self._count(field, lines, ind)
                lines.append(f"{ind}{var} = []")
                lines.append(f"{ind}for _ in range({count}):")
                lines.append(f"{ind}    item, pos = {element}(data, pos)")
                lines.append(f"{ind}    {var}.append(item)")
                keys.append((key, var))
        flush_run()

    def _count(self, field: _Field, lines: list[str], ind: str) -> str:
        if field.array == "fixed":
            return str(field.length)
        var = self.fresh("c")
        lines.append(f"{ind}pos += (4 - pos) % 4")
        lines.append(f"{ind}{var} = U32(data, pos)[0]")
        lines.append(f"{ind}pos += 4")
        return var

    def element_function(self, type_name: str) -> str:
        if type_name in self.element_functions:
            return self.element_functions[type_name]
        name = self.fresh("elem_")
        self.element_functions[type_name] = name
        lines: list[str] = []
        keys: list[tuple[str, str]] = []
        self.emit_type(type_name, "", lines, keys, "    ")
        body = "\n".join(lines)
        result = "{" + ", ".join(f"{k!r}: {v}" for k, v in keys) + "}"
        self.functions.append(f"def {name}(data, pos):\n{body}\n    return {result}, pos\n")
        return name


def compile_decoder(schema_name: str, schema_text: str) -> Callable[[bytes], dict]:
    """Build ``decode(bytes) -> dict`` for one message type from its ``ros2msg`` schema text."""
    root, types = parse_schema(schema_name, schema_text)
    constants: dict[str, object] = {}
    builder = _Builder(types, constants)
    lines: list[str] = []
    keys: list[tuple[str, str]] = []
    builder.emit_type(root, "", lines, keys, "        ")
    result = "{" + ", ".join(f"{k!r}: {v}" for k, v in keys) + "}"
    main = (
        "def decode(data):\n"
        "    if len(data) < 4 or data[0] != 0 or data[1] != 1:\n"
        "        raise CdrError('not little-endian XCDR1')\n"
        "    pos = 4\n"
        "    try:\n" + "\n".join(lines) + "\n"
        "    except (struct.error, IndexError, UnicodeDecodeError) as err:\n"
        "        raise CdrError(f'message does not fit its schema: {err}') from None\n"
        "    if pos > len(data):\n"
        "        raise CdrError('message truncated')\n"
        f"    return {result}\n"
    )
    namespace: dict[str, object] = {
        "struct": struct,
        "U32": struct.Struct("<I").unpack_from,
        "CdrError": CdrError,
        **constants,
    }
    source = "\n".join(builder.functions) + "\n" + main
    exec(compile(source, f"<cdr decoder {schema_name}>", "exec"), namespace)
    return namespace["decode"]  # type: ignore[return-value]
