"""What a cell is made of: its four nodes, their executables, parameter files and parameters (pure data).

The launcher (``ssm-cell``, this environment) and the launch file (``launch/cell.launch.py``, ROS 2
installs) both build their processes from :func:`cell_nodes`, so they start the same executables with the
same parameter files. Parameter files: the approach file (``optimal.yaml``, ``linear_search.yaml``,
``static.yaml``: the supervisor's every parameter) and ``cell.yaml`` (the other nodes' settings for the
cell); the options of a run (approach, test, participant, rate, ...) are given on top as ``-p`` values. The
tracker, recorder and replay get their packaged defaults file first (``data/<node>.yaml``: a params file
must give every parameter, ``ssm_common.node_params``), then ``cell.yaml``'s settings on top.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ssm_supervisor.approaches import SPEED_OVERRIDE_APPROACHES

TESTS = {"A": ("test_A", "test_A"), "B": ("test_B", "test_B")}  # test -> (robot task, human path)
APPROACHES = ("optimal", "linear_search", "static", "speed_scaling", "pfl_scaling")  # 4, 5: issues 14, 23
SOLVERS = ("exact", "ipopt")
HUMANS = ("synthetic", "none", "recorded", "replay")
CELL_FILE = "cell.yaml"
SUPERVISOR_LOCKSTEP_TIMEOUT_SHARE = 0.5  # the supervisor's skeleton wait, in lockstep_timeout_s of the sim
STOP_ORDER = ("tracker", "replay", "supervisor", "sim", "recorder")  # recorder last: it sees everything


class CellOptionError(ValueError):
    """An option of a cell run that cannot work; the message names it."""


@dataclass(frozen=True)
class CellOptions:
    """One run of the cell. ``rate`` 1.0 is real time; other values (5.0, 0 = as fast as possible) run in
    sim time on the simulated robot's /clock."""

    approach: str = "optimal"
    solver: str = "exact"
    robot: str = "panda"  # the Panda, or a robot with a parameter layer in config/robots (``param_layers``)
    test: str = "A"
    participant: int = 7
    seed: int = 0
    rate: float = 1.0
    mode: str = "kinematic"
    # synthetic participant; none (nobody in view); recorded (the tracker plays a skeleton file); replay (the
    # skeleton topic of a recorded cell's bag, played by fluency_logger's replay node on the cell's clock)
    human: str = "synthetic"
    human_file: str = ""  # recorded: a skeleton recording (CSV, JSON or MCAP); replay: a bag
    bag_dir: Path = field(default_factory=lambda: Path("cell_bag"))
    extra: dict = field(default_factory=dict)  # {node name: {param: value}} extra overrides (tests)

    def __post_init__(self) -> None:
        if self.approach not in APPROACHES:
            raise CellOptionError(f"approach must be one of {APPROACHES}, got {self.approach!r}")
        if self.solver not in SOLVERS:
            raise CellOptionError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        from ssm_bringup.config import cell_robots

        robots = cell_robots()
        if self.robot not in robots:
            raise CellOptionError(f"robot must be one of {robots}, got {self.robot!r}")
        if self.test not in TESTS:
            raise CellOptionError(f"test must be one of {tuple(TESTS)}, got {self.test!r}")
        if self.participant < 0 or self.seed < 0:
            raise CellOptionError("participant and seed must be >= 0")
        if not self.rate >= 0.0:
            raise CellOptionError(f"rate must be >= 0 (0 = as fast as possible), got {self.rate!r}")
        if self.human not in HUMANS:
            raise CellOptionError(f"human must be one of {HUMANS}, got {self.human!r}")
        if self.human in ("recorded", "replay") and not self.human_file:
            raise CellOptionError(f"human '{self.human}' needs a file (a skeleton recording or a bag)")

    @property
    def sim_time(self) -> bool:
        return self.rate != 1.0


@dataclass(frozen=True)
class NodeSpec:
    """One node of the cell: ``ros2 run <package> <executable> --ros-args -r __node:=<name>
    --params-file <each of params_files> -p <name>:=<value> ...``."""

    name: str
    package: str
    executable: str
    params_files: tuple[str, ...]  # file names in ssm_bringup/config, or absolute paths
    parameters: dict  # -p overrides, in order

    def ros_args(self, config_dir: Path) -> list[str]:
        """The ``--ros-args`` part of the command line."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        for name in self.params_files:
            args += ["--params-file", str(config_dir / name)]
        for key, value in self.parameters.items():
            args += ["-p", f"{key}:={ros_value(value)}"]
        return args


def ros_value(value) -> str:
    """A parameter value as ROS 2 reads it on the command line (YAML: true/false, 1.0, [a, b])."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(ros_value(v) for v in value) + "]"
    return str(value)


def node_defaults(package: str, node: str) -> str:
    """The packaged parameter file of a node (``<package>/data/<node>.yaml``, absolute): every parameter."""
    from ssm_common.node_params import packaged_file

    return str(packaged_file(package, node))


def approach_file(options: CellOptions) -> str:
    """The supervisor's complete parameter file of the run (``config.robot_config_name``)."""
    from ssm_bringup.config import robot_config_name

    return f"{robot_config_name(options.approach, options.robot)}.yaml"


def supervisor_params_path(options: CellOptions) -> Path:
    """The approach file of the run (the supervisor's parameters)."""
    from ssm_bringup.config import config_path

    return config_path(approach_file(options))


def supervisor_period_s(options: CellOptions) -> float:
    """The supervisor's cycle period [s] in the approach file (timing.rate_hz, its one home)."""
    from ssm_supervisor.params import load_params

    return load_params(supervisor_params_path(options)).timing.period_s


def cell_settings(node: str) -> dict:
    """The parameters of ``node`` in cell.yaml."""
    import yaml

    from ssm_bringup.config import config_path

    return yaml.safe_load(config_path(CELL_FILE).read_text(encoding="utf-8"))[node]["ros__parameters"]


def cell_nodes(options: CellOptions) -> list[NodeSpec]:
    """The cell's nodes in start order (recorder first, so the bag has everything from the start)."""
    task, path = TESTS[options.test]
    sim_time = {"use_sim_time": True} if options.sim_time else {}
    recorder = {
        "output": str(options.bag_dir),
        "approach": options.approach,
        "participant": str(options.participant),
        "test": options.test,
        "seed": str(options.seed),
        **sim_time,
    }
    # the robot's watchdog (supervisor periods), t_s,wc and t_r: from the supervisor's file of this run
    sim = {"task": task, "mode": options.mode, "rate": float(options.rate),
           "supervisor_params_file": str(supervisor_params_path(options))}  # fmt: skip
    if (
        options.approach in SPEED_OVERRIDE_APPROACHES
    ):  # the robot follows /ssm/speed_override (and stops without it)
        sim["speed_override"] = True
    if options.sim_time:  # no step past a cycle's start before its status, nor far ahead of the skeletons
        sim.update(lockstep_period_s=supervisor_period_s(options), lockstep_skeletons=True,
                   lockstep_recorders=["recorder"])  # fmt: skip
    supervisor = {"solver": options.solver, **sim_time}
    if options.sim_time:  # the supervisor waits for the skeleton frame the robot waited for (same lag)
        sim_settings = cell_settings("sim")
        supervisor.update(
            lockstep_skeleton_lag_s=sim_settings["lockstep_skeleton_lag_s"],
            # it gives up on a frame sooner than the robot gives up on its status: with a silent tracker
            # the robot (which already left the skeletons out) must not leave the supervisor out too
            lockstep_timeout_s=sim_settings["lockstep_timeout_s"] * SUPERVISOR_LOCKSTEP_TIMEOUT_SHARE,
        )
    tracker = {"participant": options.participant, "path": path, "seed": options.seed, **sim_time}
    if options.human == "none":
        tracker["source"] = "none"
    elif options.human == "recorded":
        tracker.update(source="recorded_skeleton", file=options.human_file, loop=False)
    human = NodeSpec(
        "tracker", "human_tracker", "tracker", (node_defaults("human_tracker", "tracker"), CELL_FILE), tracker
    )
    if options.human == "replay":
        replay = {"bag": options.human_file, "topics": ["/human/skeletons"], "follow_clock": options.sim_time,
                  "restamp": "none" if options.sim_time else "all", **sim_time}  # fmt: skip
        human = NodeSpec(
            "replay",
            "fluency_logger",
            "replay",
            (node_defaults("fluency_logger", "replay"), CELL_FILE),
            replay,
        )
    nodes = [
        NodeSpec(
            "recorder",
            "fluency_logger",
            "recorder",
            (node_defaults("fluency_logger", "recorder"), CELL_FILE),
            recorder,
        ),
        NodeSpec("sim", "panda_sim_bridge", "sim", (CELL_FILE,), sim),
        NodeSpec("supervisor", "ssm_supervisor", "supervisor", (approach_file(options),), supervisor),
        human,
    ]
    return [
        NodeSpec(
            n.name, n.package, n.executable, n.params_files, {**n.parameters, **options.extra.get(n.name, {})}
        )
        for n in nodes
    ]
