"""Where the cell's parameter files are: ``share/ssm_bringup/config`` of an install, else the source tree.

On a ROS 2 install (colcon) the files are found through the ament index; in the project's venv (editable
install) ``tools/link_packages.py`` links the same folder into the venv's share/, and the source tree is the
fallback when neither exists (e.g. running from a plain checkout). The supervisor's files are layers
(``supervisor_common.yaml``, ``approaches/<approach>.yaml``) and the complete ``<approach>.yaml`` generated
from them (``param_layers``, ``ssm-params``).
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = "ssm_bringup"


class ConfigError(FileNotFoundError):
    """A parameter file of ssm_bringup that does not exist."""


def config_dir() -> Path:
    """The folder of ssm_bringup's parameter files."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            share = Path(get_package_share_directory(PACKAGE)) / "config"
            if share.is_dir():
                return share
        except (PackageNotFoundError, OSError, ValueError):  # not indexed, or AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    return Path(__file__).resolve().parent.parent / "config"


def cell_robots() -> tuple[str, ...]:
    """The robots the cell, the study and the suites run: the Panda (the common layer's) and every robot
    with a layer in config/robots (``param_layers``)."""
    from ssm_bringup.param_layers import robot_names

    return ("panda", *robot_names(config_dir()))


def robot_config_name(approach: str, robot: str = "panda") -> str:
    """The complete parameter file's name of ``approach`` on ``robot``: ``<approach>`` for the Panda (the
    common layer's robot), ``<robot>/<approach>`` for a robot with a layer in ``config/robots``."""
    return approach if robot == "panda" else f"{robot}/{approach}"


def config_path(name: str) -> Path:
    """Path of the parameter file ``name`` (e.g. "optimal.yaml", or an approach name: "optimal", whose
    complete file ``<approach>.yaml`` is generated from its layers, ``param_layers``)."""
    filename = name if name.endswith(".yaml") else f"{name}.yaml"
    path = config_dir() / filename
    if not path.is_file():
        known = sorted(p.name for p in config_dir().glob("*.yaml"))
        raise ConfigError(f"no parameter file {filename!r} in {config_dir()} (have: {', '.join(known)})")
    return path
