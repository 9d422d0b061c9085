"""The documentation stays true and self-contained: docs/parameters.md lists every packaged parameter with
its value, links resolve, and no file points outside the repository."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".txt", ".cfg", ".toml", ".xml", ".msg", ".sh", ""}
SOURCE_FOLDERS = ("src", "tests", "tools", "bench", "examples", "docs", "docker", "requirements", ".ci")
# Paths of the project's old design notes, which lived outside the repository (spelled in pieces, so that
# this file does not match itself).
OUTSIDE = re.compile(
    "|".join([r"\.\./" + "shared", "shared" + r"/(reference|paper|notes)", "DESIGN" + r"\.md"])
)
OLD_TABLE = re.compile(r"(?<!docs/)\bparameters" + r"\.md")  # outside docs/, the page is docs/parameters.md


def param_tables():
    """tools/param_tables.py as a module (tools/ is not a package)."""
    spec = importlib.util.spec_from_file_location("param_tables", ROOT / "tools" / "param_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_parameters_page_lists_every_packaged_parameter_with_its_value() -> None:
    tables = param_tables()
    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    rows = [(rel, row) for rel, _ in tables.YAML_FILES for row in tables.yaml_rows(ROOT / rel)]
    rows += [("sim node", row) for row in tables.sim_rows()]
    assert len(rows) > 250
    missing = [
        f"{where}: {name} = {value}"
        for where, (name, value, _) in rows
        if f"| `{name}` | `{value.replace('|', chr(92) + '|')}` |" not in page
    ]
    assert not missing, "docs/parameters.md is out of date (python tools/param_tables.py): " + "; ".join(
        missing
    )


def test_every_relative_link_of_the_docs_resolves() -> None:
    for page in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: broken link {target}"


def test_no_file_refers_to_a_path_outside_the_repository() -> None:
    files = [ROOT / "README.md", ROOT / "Makefile", ROOT / "conftest.py", ROOT / "pyproject.toml"]
    for folder in SOURCE_FOLDERS:
        files += [p for p in (ROOT / folder).rglob("*") if p.is_file() and p.suffix in TEXT_SUFFIXES]
    offenders = []
    for path in files:
        if path == Path(__file__).resolve() or any(
            part in ("build", "install", "log", "__pycache__") for part in path.relative_to(ROOT).parts
        ):
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        in_docs = path.parent == ROOT / "docs"  # links between the pages of docs/ are relative
        offenders += [
            f"{path.relative_to(ROOT)}:{n}"
            for n, line in enumerate(text.splitlines(), 1)
            if OUTSIDE.search(line) or (not in_docs and OLD_TABLE.search(line))
        ]
    assert not offenders, f"references outside the repository (use docs/): {offenders}"
