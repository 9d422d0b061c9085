"""Make the venv look like a ROS 2 install prefix for the project's editable Python packages.

``pip install -e`` of an ament_python package puts its console scripts in ``$VENV/lib/<pkg>/<exe>``
(the ``install_scripts`` of setup.cfg, which is where ``ros2 run`` looks), but installs no data files.
This script adds what a colcon install would have: the ament index marker, ``share/<pkg>/package.xml``
and the ``config``/``launch`` folders (as links to the source tree, so edits take effect), and puts
every executable on PATH as a link in ``$VENV/bin``. Idempotent.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = (
    "ssm_common",
    "ssm_supervisor",
    "human_tracker",
    "panda_sim_bridge",
    "fluency_logger",
    "ssm_bringup",
)
SHARED_FOLDERS = ("config", "launch")


def link(target: Path, link_path: Path) -> None:
    """Create or refresh the symbolic link ``link_path`` -> ``target``."""
    if link_path.is_symlink() or link_path.exists():
        if link_path.is_symlink() and link_path.resolve() == target.resolve():
            return
        link_path.unlink()
    link_path.symlink_to(target)


def main() -> int:
    prefix = Path(sys.prefix)
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True, exist_ok=True)
    (index / "ssm_interfaces").touch()
    executables = 0
    for name in PACKAGES:
        source = ROOT / "src" / name
        (index / name).touch()
        share = prefix / "share" / name
        share.mkdir(parents=True, exist_ok=True)
        link(source / "package.xml", share / "package.xml")
        for folder in SHARED_FOLDERS:
            if (source / folder).is_dir():
                link(source / folder, share / folder)
        for exe in sorted((prefix / "lib" / name).glob("*")):
            link(exe, prefix / "bin" / exe.name)
            executables += 1
    print(f"link_packages: {len(PACKAGES)} packages indexed, {executables} executables on PATH")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
