"""The launch file starts the same executables with the same parameter files as the launcher.

``launch`` and ``launch_ros`` are not installable here, so the test loads the launch file with small
stand-ins for them that record the Node actions, and compares those with ``cell_nodes``.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest

from ssm_bringup.cell import CellOptions, cell_nodes

LAUNCH_FILE = Path(__file__).resolve().parent.parent / "launch" / "cell.launch.py"


class _Recorder:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


@pytest.fixture
def launch_module(monkeypatch):
    """The launch file imported with stand-ins for launch, launch.actions, launch.substitutions, launch_ros."""
    fake = {
        "launch": types.SimpleNamespace(LaunchDescription=lambda actions: list(actions)),
        "launch.actions": types.SimpleNamespace(DeclareLaunchArgument=_Recorder, OpaqueFunction=_Recorder),
        "launch.substitutions": types.SimpleNamespace(LaunchConfiguration=_Config),
        "launch_ros": types.SimpleNamespace(),
        "launch_ros.actions": types.SimpleNamespace(Node=_Recorder),
    }
    for name, module in fake.items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location("cell_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _Config:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context[self.name]


@pytest.mark.parametrize("approach, test", [("optimal", "A"), ("linear_search", "B"), ("static", "A")])
def test_launch_file_matches_the_launcher(launch_module, approach, test) -> None:
    actions = launch_module.generate_launch_description()
    declared = {a.kwargs.get("name", a.args[0] if a.args else None): a.kwargs["default_value"]
                for a in actions if "default_value" in a.kwargs}  # fmt: skip
    context = {**declared, "approach": approach, "test": test, "participant": "3", "rate": "5.0"}
    opaque = next(a for a in actions if "function" in a.kwargs)
    nodes = opaque.kwargs["function"](context)
    options = CellOptions(approach=approach, test=test, participant=3, rate=5.0, bag_dir=Path("cell_bag"))
    expected = cell_nodes(options)
    assert [(n.kwargs["package"], n.kwargs["executable"], n.kwargs["name"]) for n in nodes] == [
        (s.package, s.executable, s.name) for s in expected
    ]
    for node, spec in zip(nodes, expected, strict=True):
        files = [Path(p).name for p in node.kwargs["parameters"][:-1]]
        assert files == [Path(f).name for f in spec.params_files]
        assert node.kwargs["parameters"][-1] == spec.parameters
    supervisor = next(s for s in expected if s.name == "supervisor")
    assert supervisor.params_files == (f"{approach}.yaml",)
