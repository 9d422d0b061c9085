"""A robot description, as data: one folder per robot (issue 25; the format is in docs/robots.md).

``ssm_supervisor/data/robots/<name>/description.yaml`` holds what the supervisor, the simulated robot and the
study need to know about an arm, each number with its source in a comment:

- ``urdf``: ``{example_robot_data: <robot>}`` (a URDF of example-robot-data) or ``{file: <path>}`` (relative
  to the folder); joints of the URDF not in ``joint_names`` are locked at their neutral position;
- ``joint_names`` (n joints, the order of every joint vector), ``base_frame`` (the URDF frame at the cell's
  origin), ``flange_frame``;
- ``capsules``: the robot's sphere-swept lines, each ``{name, radius_m, a: {frame, translation}, b: ...}``;
  an end point is the frame's placement times the translation [m] (docs/robots.md, "Choosing the capsules");
- ``limits``: the analogue of the paper's Table II, n values each: q_min, q_max [rad], dq_max [rad/s],
  ddq_max [rad/s^2], dddq_max [rad/s^3], tau_max [Nm], dtau_max [Nm/s];
- optional: ``gravity_m_s2`` (default 9.81), ``friction`` (``viscous_coulomb: {F_v, f_c}``,
  ``gaz: {phi1, phi2, phi3}``), ``identified_inertials`` and ``default_inertials``;
- ``tasks/<name>.yaml``: the robot's tasks (``test_A``, ``test_B`` for the study).

This module only reads and validates the file (no Pinocchio): ``robot_model.RobotModel`` builds the
kinematics and dynamics and checks the frames against the URDF. Every error is a ``DescriptionError`` whose
one-line message names the file and the field.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import yaml

ROBOTS_DIR = Path(__file__).parent / "data" / "robots"
DESCRIPTION_FILE = "description.yaml"
DEFAULT_ROBOT = "panda"  # the paper's robot
DEFAULT_GRAVITY_M_S2 = 9.81  # standard gravity (the lab code's 9.81)


class DescriptionError(ValueError):
    """A robot description that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class JointLimits:
    """Joint limits (the paper's Table II for the Panda), arrays of shape (n,).

    Units: q [rad], dq [rad/s], ddq [rad/s^2], dddq [rad/s^3], tau [Nm], dtau [Nm/s].
    """

    q_min: np.ndarray
    q_max: np.ndarray
    dq_max: np.ndarray
    ddq_max: np.ndarray
    dddq_max: np.ndarray
    tau_max: np.ndarray
    dtau_max: np.ndarray

    @property
    def nq(self) -> int:
        """Number of joints."""
        return int(self.q_min.shape[0])

    def scaled(self, factor: float) -> JointLimits:
        """Derivative and torque limits times ``factor``; position limits kept as they are.

        The lab code's safety factor (0.8) scales velocity, acceleration, jerk, torque and torque rate; the
        position range is a geometric limit of the joint, and the stop of section 2.2.1 ends where it starts.
        """
        f = float(factor)
        if not np.isfinite(f) or f <= 0.0:
            raise ValueError(f"limit scale factor must be positive and finite, got {factor!r}")
        return JointLimits(
            q_min=self.q_min.copy(),
            q_max=self.q_max.copy(),
            dq_max=self.dq_max * f,
            ddq_max=self.ddq_max * f,
            dddq_max=self.dddq_max * f,
            tau_max=self.tau_max * f,
            dtau_max=self.dtau_max * f,
        )


@dataclass(frozen=True)
class CapsuleEnd:
    """One end point of a robot capsule: ``translation_m`` (3,) in the URDF frame ``frame``."""

    frame: str
    translation_m: np.ndarray


@dataclass(frozen=True)
class RobotCapsule:
    """A robot capsule: the segment between two end points, swept by a sphere of ``radius_m`` (r_v)."""

    name: str
    radius_m: float
    a: CapsuleEnd
    b: CapsuleEnd


@dataclass(frozen=True)
class RobotDescription:
    """A validated robot description (module docstring). ``folder`` is where its file and tasks are."""

    name: str
    folder: Path
    urdf: dict
    joint_names: tuple[str, ...]
    base_frame: str
    flange_frame: str
    capsules: tuple[RobotCapsule, ...]
    limits: JointLimits
    gravity_m_s2: float
    friction: dict
    identified_inertials: dict | None
    default_inertials: str

    @property
    def nq(self) -> int:
        return len(self.joint_names)

    @property
    def path(self) -> Path:
        return self.folder / DESCRIPTION_FILE

    @property
    def capsule_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.capsules)

    @property
    def capsule_radius_m(self) -> np.ndarray:
        """r_v of every capsule, (k,) [m]."""
        return np.array([c.radius_m for c in self.capsules])

    @property
    def inertial_models(self) -> tuple[str, ...]:
        """The inertials this description offers: the URDF's, and its identified set if it has one."""
        extra = (self.identified_inertials["name"],) if self.identified_inertials else ()
        return ("urdf",) + extra

    @property
    def tasks_dir(self) -> Path:
        return self.folder / "tasks"

    def urdf_file(self) -> Path | None:
        """The URDF file of ``urdf: {file: ...}`` (None for example-robot-data)."""
        return self.folder / self.urdf["file"] if "file" in self.urdf else None


def available_robots() -> tuple[str, ...]:
    """Names of the packaged descriptions."""
    return tuple(sorted(p.parent.name for p in ROBOTS_DIR.glob(f"*/{DESCRIPTION_FILE}")))


def description_path(name_or_path: str | Path) -> Path:
    """The description file of a packaged robot name, a folder or a file path."""
    text = str(name_or_path)
    if "/" not in text and not text.endswith(".yaml"):
        path = ROBOTS_DIR / text / DESCRIPTION_FILE
        if not path.is_file():
            raise DescriptionError(
                f"unknown robot {text!r}; packaged robots: {', '.join(available_robots())} "
                f"(a folder of your own: give its path, e.g. ./{text})"
            )
        return path
    path = Path(text)
    path = path / DESCRIPTION_FILE if path.is_dir() else path
    if not path.is_file():
        raise DescriptionError(f"robot description not found: {path}")
    return path


_CACHE: dict[Path, RobotDescription] = {}


def load_description(name_or_path: str | Path | RobotDescription = DEFAULT_ROBOT) -> RobotDescription:
    """The validated description of a packaged robot (``"panda"``, ``"ur10"``) or of a file or folder."""
    if isinstance(name_or_path, RobotDescription):
        return name_or_path
    path = description_path(name_or_path).resolve()
    if path not in _CACHE:
        _CACHE[path] = _parse(path)
    return _CACHE[path]


def _parse(path: Path) -> RobotDescription:
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise DescriptionError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise DescriptionError(f"{path}: must hold a mapping")
    where = _Where(path)
    names = tuple(where.strings(raw, "joint_names"))
    n = len(names)
    if n == 0 or len(set(names)) != n:
        raise DescriptionError(f"{path}: joint_names: need distinct names, got {list(names)}")
    urdf = where.urdf(raw)
    limits = where.limits(raw, n)
    capsules = tuple(where.capsule(c, k) for k, c in enumerate(where.list(raw, "capsules")))
    if not capsules:
        raise DescriptionError(f"{path}: capsules: at least one capsule")
    friction = where.friction(raw.get("friction") or {}, n)
    identified = where.identified(raw.get("identified_inertials"), n)
    default_inertials = str(raw.get("default_inertials", "urdf"))
    offered = ("urdf",) + ((identified["name"],) if identified else ())
    if default_inertials not in offered:
        raise DescriptionError(
            f"{path}: default_inertials: one of {list(offered)}, got {default_inertials!r}"
        )
    gravity = where.number(raw, "gravity_m_s2", DEFAULT_GRAVITY_M_S2)
    return RobotDescription(
        name=str(raw.get("name", path.parent.name)),
        folder=path.parent,
        urdf=urdf,
        joint_names=names,
        base_frame=where.string(raw, "base_frame"),
        flange_frame=where.string(raw, "flange_frame"),
        capsules=capsules,
        limits=limits,
        gravity_m_s2=gravity,
        friction=friction,
        identified_inertials=identified,
        default_inertials=default_inertials,
    )


@dataclass(frozen=True)
class _Where:
    """Field readers that name the file and the field in their errors."""

    path: Path

    def fail(self, field: str, want: str, got) -> DescriptionError:
        return DescriptionError(f"{self.path}: {field}: {want}, got {got!r}")

    def string(self, raw: dict, key: str) -> str:
        value = raw.get(key)
        if not isinstance(value, str) or not value:
            raise self.fail(key, "a name", value)
        return value

    def strings(self, raw: dict, key: str) -> list[str]:
        value = raw.get(key)
        if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
            raise self.fail(key, "a list of names", value)
        return value

    def list(self, raw: dict, key: str) -> list:
        value = raw.get(key)
        if not isinstance(value, list):
            raise self.fail(key, "a list", value)
        return value

    def number(self, raw: dict, key: str, default: float) -> float:
        value = raw.get(key, default)
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not np.isfinite(value)
            or value <= 0
        ):
            raise self.fail(key, "a positive number", value)
        return float(value)

    def vector(self, raw: dict, key: str, n: int, field: str) -> np.ndarray:
        value = raw.get(key) if isinstance(raw, dict) else None
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise self.fail(field, f"{n} numbers", value) from None
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise self.fail(field, f"{n} finite numbers (one per joint)", value)
        arr.setflags(write=False)
        return arr

    def urdf(self, raw: dict) -> dict:
        spec = raw.get("urdf")
        if not isinstance(spec, dict) or len(spec) != 1 or not ({"example_robot_data", "file"} & set(spec)):
            raise self.fail("urdf", "{example_robot_data: <robot>} or {file: <path>}", spec)
        key, value = next(iter(spec.items()))
        if not isinstance(value, str) or not value:
            raise self.fail(f"urdf.{key}", "a name", value)
        if key == "file" and not (self.path.parent / value).is_file():
            raise self.fail("urdf.file", "an existing URDF file", str(self.path.parent / value))
        return dict(spec)

    def limits(self, raw: dict, n: int) -> JointLimits:
        lim = raw.get("limits")
        if not isinstance(lim, dict):
            raise self.fail("limits", "a mapping", lim)
        values = {f.name: self.vector(lim, f.name, n, f"limits.{f.name}") for f in fields(JointLimits)}
        for key, arr in values.items():
            if key not in ("q_min", "q_max") and np.any(arr <= 0.0):
                raise self.fail(f"limits.{key}", "all > 0", arr.tolist())
        if np.any(values["q_max"] <= values["q_min"]):
            raise self.fail("limits.q_max", "above limits.q_min for every joint", values["q_max"].tolist())
        return JointLimits(**values)

    def capsule(self, raw, k: int) -> RobotCapsule:
        field = f"capsules[{k}]"
        if not isinstance(raw, dict):
            raise self.fail(field, "a mapping", raw)
        name = self.string(raw, "name") if "name" in raw else f"capsule{k + 1}"
        radius = raw.get("radius_m")
        if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not radius > 0.0:
            raise self.fail(f"{field}.radius_m", "a radius > 0 [m]", radius)
        ends = []
        for end in ("a", "b"):
            spec = raw.get(end)
            if not isinstance(spec, dict) or not isinstance(spec.get("frame"), str):
                raise self.fail(f"{field}.{end}", "{frame: <URDF frame>, translation: [x, y, z]}", spec)
            t = np.zeros(3)  # no translation: the frame's origin
            if "translation" in spec:
                t = self.vector(spec, "translation", 3, f"{field}.{end}.translation")
            ends.append(CapsuleEnd(spec["frame"], t))
        return RobotCapsule(name, float(radius), ends[0], ends[1])

    def friction(self, raw: dict, n: int) -> dict:
        if not isinstance(raw, dict):
            raise self.fail("friction", "a mapping", raw)
        keys = {"viscous_coulomb": ("F_v", "f_c"), "gaz": ("phi1", "phi2", "phi3")}
        out = {}
        for model, spec in raw.items():
            if model not in keys:
                raise self.fail("friction", f"models among {list(keys)}", model)
            out[model] = {k: self.vector(spec, k, n, f"friction.{model}.{k}") for k in keys[model]}
        return out

    def identified(self, raw, n: int) -> dict | None:
        if raw is None:
            return None
        if not isinstance(raw, dict) or not isinstance(raw.get("name"), str) or raw["name"] == "urdf":
            raise self.fail(
                "identified_inertials", "a mapping with a name (not 'urdf'), mass, com, inertia", raw
            )
        mass = self.vector(raw, "mass", n, "identified_inertials.mass")
        com = np.asarray(raw.get("com"), dtype=float)
        inertia = np.asarray(raw.get("inertia"), dtype=float)
        if com.shape != (n, 3) or inertia.shape != (n, 6) or np.any(mass <= 0.0):
            raise self.fail(
                "identified_inertials", f"mass > 0 (n), com (n, 3), inertia (n, 6) for n = {n}", None
            )
        return {"name": raw["name"], "mass": mass, "com": com, "inertia": inertia}
