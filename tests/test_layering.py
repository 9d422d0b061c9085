"""The house's layering (issue 25): the packages depend downward only, and no module of src/ imports itself
through others (no import circle).

The graph is read from the source with ``ast``: every ``import`` and ``from ... import`` of every module of
the project's Python packages (tests and setup.py aside), wherever it stands in the module (an import inside
a function is still a dependency, and is how a circle hides from the interpreter). Relative imports are
resolved; ``from pkg import name`` points at the module ``pkg.name`` when there is one, else at ``pkg``.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INTERFACES = "ssm_interfaces"  # the messages (ament_cmake): every package may use them
# Each package of ours and the packages it may import: every layer only imports the layers below it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("ssm_common",),  # the shared ROS I/O layer: node parameters, node shell, ROS time, CDR, real time
    ("ssm_supervisor", "fluency_logger"),  # the safety function; the logger
    ("human_tracker", "panda_sim_bridge"),  # the node packages around the supervisor
    ("ssm_bringup",),  # the cell, the launcher, the study
)
PACKAGES = tuple(name for layer in LAYERS for name in layer)


def module_files() -> dict[str, Path]:
    """Every module of the project's Python packages: dotted name -> file (tests and setup.py aside)."""
    modules = {}
    for package in PACKAGES:
        base = ROOT / "src" / package
        for path in sorted((base / package).rglob("*.py")):
            parts = path.relative_to(base).with_suffix("").parts
            if "test" in parts or "tests" in parts:
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def imported_modules(name: str, path: Path, known: Iterable[str]) -> set[str]:
    """The modules of ``known`` (and the packages' ``__init__``) that module ``name`` imports anywhere."""
    known = set(known)
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = name.split(".")
                anchor = anchor[: len(anchor) - node.level + (1 if is_package else 0)]
                base = ".".join([*anchor, *([node.module] if node.module else [])])
            else:
                base = node.module or ""
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names
            ]
        else:
            continue
        for target in targets:
            while target and target not in known:  # "pkg.mod.Class" -> "pkg.mod"; a third-party name -> ""
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def import_graph() -> dict[str, set[str]]:
    modules = module_files()
    return {name: imported_modules(name, path, modules) for name, path in modules.items()}


def circles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """The import circles: the strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(start: str) -> None:  # iterative, so a long chain does not hit the recursion limit
        work = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, edges = work[-1]
            for nxt in edges:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph.get(nxt, ())))))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))

    for name in sorted(graph):
        if name not in index:
            visit(name)
    return sorted(found)


def package_of(module: str) -> str:
    return module.partition(".")[0]


def allowed_imports(package: str) -> set[str]:
    """The packages below ``package``'s layer, and the messages."""
    level = next(i for i, layer in enumerate(LAYERS) if package in layer)
    return {name for layer in LAYERS[:level] for name in layer} | {INTERFACES}


def package_imports() -> dict[str, dict[str, list[str]]]:
    """package -> {imported project package (or ssm_interfaces): the modules that import it}."""
    edges: dict[str, dict[str, list[str]]] = {package: {} for package in PACKAGES}
    for name, path in module_files().items():
        package = package_of(name)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            for target in {package_of(n) for n in names} & {*PACKAGES, INTERFACES} - {package}:
                edges[package].setdefault(target, []).append(path.relative_to(ROOT).as_posix())
    return edges


def declared_dependencies(package: str) -> set[str]:
    """The project packages (and ssm_interfaces) among the ``*depend`` entries of ``package``'s package.xml."""
    xml = (ROOT / "src" / package / "package.xml").read_text(encoding="utf-8")
    return set(re.findall(r"<(?:exec_|build_)?depend>([a-z_]+)</", xml)) & {*PACKAGES, INTERFACES}


def test_the_circle_finder_finds_a_circle_through_a_function_level_import(tmp_path: Path) -> None:
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from pkg.b import f\n")
    (package / "b.py").write_text("def f():\n    from . import c\n")
    (package / "c.py").write_text("import pkg.a\nimport numpy\n")
    known = {"pkg", "pkg.a", "pkg.b", "pkg.c"}
    graph = {name: imported_modules(name, package / f"{name[4:] or '__init__'}.py", known) for name in known}
    assert graph == {"pkg": set(), "pkg.a": {"pkg.b"}, "pkg.b": {"pkg.c"}, "pkg.c": {"pkg.a"}}
    assert circles(graph) == [["pkg.a", "pkg.b", "pkg.c"]]
    assert circles({"x": {"y"}, "y": set()}) == []


def test_the_graph_sees_the_modules_and_their_imports() -> None:
    graph = import_graph()
    assert "ssm_common.cdr_arrays" in graph and "ssm_supervisor.node" in graph and "ssm_bringup.cell" in graph
    assert {"ssm_common.cdr", "ssm_common.ros_time"} <= graph["ssm_common.cdr_arrays"]  # relative imports
    assert "ssm_common.node_main" in graph["ssm_supervisor.node"]
    assert not any(".test." in name or name.endswith("setup") for name in graph)


def test_no_import_circle_among_the_modules_of_src() -> None:
    found = circles(import_graph())
    assert not found, "import circles (each: modules that import each other): " + "; ".join(
        " <-> ".join(c) for c in found
    )


def test_packages_import_only_the_layers_below_them() -> None:
    wrong = [
        f"{package} imports {target} ({', '.join(sorted(set(files))[:3])})"
        for package, targets in package_imports().items()
        for target, files in sorted(targets.items())
        if target not in allowed_imports(package)
    ]
    assert not wrong, "; ".join(wrong)


def test_the_supervisor_depends_on_nothing_of_ours_but_ssm_common_and_the_messages() -> None:
    assert set(package_imports()["ssm_supervisor"]) <= {"ssm_common", INTERFACES}
    assert declared_dependencies("ssm_supervisor") == {"ssm_common", INTERFACES}
    assert set(package_imports()["ssm_common"]) == set() and declared_dependencies("ssm_common") == set()


def test_each_package_xml_declares_the_project_packages_it_imports_and_no_upper_one() -> None:
    imports = package_imports()
    for package in PACKAGES:
        declared = declared_dependencies(package)
        assert set(imports[package]) <= declared <= allowed_imports(package), package
