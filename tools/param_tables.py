"""The tables of docs/parameters.md, "Packaged parameter files", from the files themselves.

    tools/update_param_docs.sh      # regenerates that part of docs/parameters.md with this script

Every parameter of the packaged YAML files (one key per line, as the project writes them) and of the
simulated robot's node is listed with its value as written and the comment on its line; the file stays the
one home of each number. ``tests/test_docs.py`` checks that docs/parameters.md lists every one of them with
that value, so the page cannot drift from the files.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
YAML_FILES = (
    ("src/ssm_bringup/config/optimal.yaml", "the supervisor, Approach 1 (`linear_search.yaml` and `static.yaml` differ only in `approach`)"),
    ("src/ssm_bringup/config/cell.yaml", "the cell's other nodes, as the launcher and the launch file start them"),
    ("src/human_tracker/human_tracker/data/participants.yaml", "the synthetic participants"),
    ("src/human_tracker/human_tracker/data/body.yaml", "the walking body"),
    ("src/human_tracker/human_tracker/data/paths.yaml", "the floor plan and the paths of Tests A and B"),
    ("src/human_tracker/human_tracker/data/camera.yaml", "the RealSense-like camera"),
    ("src/human_tracker/human_tracker/data/calibration.yaml", "the ArUco calibration"),
    ("src/human_tracker/human_tracker/data/cameras.yaml", "the cell's cameras (poses, calibration views)"),
    ("src/human_tracker/human_tracker/data/fusion.yaml", "the fusion of the cameras' skeletons"),
    ("src/fluency_logger/fluency_logger/data/metrics.yaml", "the fluency metrics and the workspace"),
    ("src/human_tracker/human_tracker/data/tracker.yaml", "the tracker node's defaults (without a params file)"),
    ("src/fluency_logger/fluency_logger/data/recorder.yaml", "the recorder node's defaults (without a params file)"),
    ("src/fluency_logger/fluency_logger/data/replay.yaml", "the replay node's defaults (without a params file)"),
    ("src/ssm_bringup/ssm_bringup/data/study.yaml", "the batch study's design"),
)  # fmt: skip
_LINE = re.compile(
    r"^(?P<indent>\s*)(?P<dash>- )?(?P<key>[A-Za-z0-9_][\w./-]*):(?:\s+(?P<value>[^#]*?))?\s*(?:#\s?(?P<note>.*))?$"
)


def yaml_rows(path: Path) -> list[tuple[str, str, str]]:
    """(dotted name, value as written, note) of every leaf key of a one-key-per-line YAML file; the note is
    the comment on the key's line, else the comment block right above it, else its group's (marked so).
    The ``ros__parameters`` level of a ROS 2 params file is left out of the names."""
    stack: list[tuple[int, str, str]] = []  # (indent, key, note) of the enclosing groups
    rows: list[tuple[str, str, str]] = []
    block: list[str] = []
    for raw in path.read_text(encoding="utf-8").splitlines():
        if raw.lstrip().startswith("#"):
            block.append(raw.lstrip()[1:].strip())
            continue
        match = _LINE.match(raw)
        if match is None:  # a blank line (or a continuation) ends a comment block
            block = []
            continue
        indent = len(match["indent"]) + (2 if match["dash"] else 0)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        value = (match["value"] or "").strip()
        head = not (stack or rows)
        note = (match["note"] or "").strip() or ("" if head else _shorten(" ".join(block)))
        block = []
        if match["key"] == "ros__parameters":
            stack.append((indent, "", ""))
        elif value:
            group_note = next((n for _, _, n in reversed(stack) if n), "")
            name = ".".join([k for _, k, _ in stack if k] + [match["key"]])
            rows.append((name, value, note or (f"(group) {group_note}" if group_note else "")))
        else:
            stack.append((indent, match["key"], note))
    return rows


def _shorten(text: str, limit: int = 240) -> str:
    """``text`` cut at a word boundary to at most ``limit`` characters."""
    return text if len(text) <= limit else text[:limit].rsplit(" ", 1)[0] + " ..."


def sim_rows() -> list[tuple[str, str, str]]:
    """(name, default, meaning) of the simulated robot's node parameters (``panda_sim_bridge.node.PARAMETERS``)."""
    from panda_sim_bridge.node import PARAMETERS

    return [(name, _value_text(default), text) for name, default, text in PARAMETERS]


def _value_text(value) -> str:
    """A default as YAML would write it."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return value or '""'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    return repr(value)


def table(rows: list[tuple[str, str, str]]) -> str:
    """A markdown table of (name, value, note) rows."""
    cell = lambda s: s.replace("|", "\\|")  # noqa: E731
    lines = ["| parameter | value | source / meaning (the file's comment) |", "|---|---|---|"]
    lines += [f"| `{name}` | `{cell(value)}` | {cell(note)} |" for name, value, note in rows]
    return "\n".join(lines)


def main() -> int:
    """Print the tables, one section per file."""
    for rel, what in YAML_FILES:
        print(f"### `{rel}`: {what}\n\n{table(yaml_rows(ROOT / rel))}\n")
    print(
        f"### `sim` node (`src/panda_sim_bridge/panda_sim_bridge/node.py`, `PARAMETERS`)\n\n{table(sim_rows())}\n"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
