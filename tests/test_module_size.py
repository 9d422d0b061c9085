"""One concept per module (issue 25): a module of src/ past about 600 lines says at its top why it is one
module (its docstring, within its first 3000 characters, has the words "one module"), or is split."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIMIT_LINES = 600


def long_modules_without_a_reason() -> set[str]:
    found = set()
    for path in (ROOT / "src").rglob("*.py"):
        rel = path.relative_to(ROOT).as_posix()
        if "/test/" in rel:
            continue
        text = path.read_text(encoding="utf-8")
        if text.count("\n") > LIMIT_LINES and "one module" not in text[:3000].lower():
            found.add(rel)
    return found


def test_no_module_past_600_lines_without_a_reason_at_its_top() -> None:
    new = sorted(long_modules_without_a_reason())
    assert not new, (
        f"past {LIMIT_LINES} lines without saying why it is one module (split it, or say why): {new}"
    )
