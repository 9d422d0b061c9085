"""`colcon build` of ros2_ws/ gives what `ros2 run <pkg> <exe>` resolves, for every executable.

``ros2 run`` is not installable here (no ros2cli on PyPI); it looks up the package prefix in the ament
index and runs ``<prefix>/lib/<pkg>/<exe>``. This test builds the workspace into a temporary folder and
checks exactly that lookup with ament_index_python.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import distribution
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PYTHON_PACKAGES = (
    "ssm_common",
    "ssm_supervisor",
    "human_tracker",
    "panda_sim_bridge",
    "fluency_logger",
    "ssm_bringup",
)
ALL_PACKAGES = ("ssm_interfaces", *PYTHON_PACKAGES)
LIBRARIES = ("ssm_common",)  # no executable: the shared ROS I/O layer the nodes import


def console_scripts(package: str) -> list[str]:
    """Executables a package declares (its console-script entry points)."""
    return sorted(ep.name for ep in distribution(package).entry_points if ep.group == "console_scripts")


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("colcon")
    colcon = str(Path(sys.executable).parent / "colcon")
    result = subprocess.run(
        [colcon, "--log-base", str(base / "log"), "build", "--build-base", str(base / "build"),
         "--install-base", str(base / "install")],
        cwd=ROOT / "ros2_ws", capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return base / "install"


def test_every_executable_is_where_ros2_run_looks(colcon_install: Path) -> None:
    prefixes = os.pathsep.join(str(colcon_install / p) for p in ALL_PACKAGES)
    query = (
        "import json; from ament_index_python.packages import get_package_prefix as p; "
        f"print(json.dumps({{n: p(n) for n in {list(ALL_PACKAGES)!r}}}))"
    )
    out = subprocess.run(
        [sys.executable, "-c", query], env={**os.environ, "AMENT_PREFIX_PATH": prefixes},
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    found = json.loads(out.stdout.strip().splitlines()[-1])
    for package in ALL_PACKAGES:
        assert Path(found[package]) == colcon_install / package
        assert (colcon_install / package / "share/ament_index/resource_index/packages" / package).is_file()
    for package in PYTHON_PACKAGES:
        scripts = console_scripts(package)
        assert bool(scripts) != (package in LIBRARIES), f"{package}: executables {scripts}"
        for exe in scripts:
            path = Path(found[package]) / "lib" / package / exe
            assert path.is_file() and os.access(path, os.X_OK), f"ros2 run {package} {exe}: {path} missing"


def test_interface_package_installs_its_messages(colcon_install: Path) -> None:
    msg_dir = colcon_install / "ssm_interfaces/share/ssm_interfaces/msg"
    for name in ("Skeleton", "Skeletons", "SafetyStatus", "TaskStatus"):
        assert (msg_dir / f"{name}.msg").is_file()


def test_bringup_installs_launch_and_parameter_files(colcon_install: Path) -> None:
    share = colcon_install / "ssm_bringup/share/ssm_bringup"
    source = ROOT / "src/ssm_bringup"
    for folder in ("config", "launch"):
        expected = sorted(
            p.relative_to(source).as_posix() for p in (source / folder).rglob("*") if p.is_file()
        )
        assert expected, f"src/ssm_bringup/{folder} is empty"
        installed = sorted(
            p.relative_to(share).as_posix() for p in (share / folder).rglob("*") if p.is_file()
        )
        assert installed == expected
