"""Nominal tasks: piecewise quintic point-to-point motions in joint space (paper sec. 3.3, Tables III, IV).

A task visits its waypoints in order, optionally returns to the first one, and repeats that ``cycles`` times.
Every segment is a rest-to-rest quintic (``ssm_supervisor.quintic.Quintic.rest_to_rest``): with u = t / T and
h = q_b - q_a, q(t) = q_a + h (10 u^3 - 15 u^4 + 6 u^5), so velocity and acceleration are zero at every
waypoint. The nominal time ``s`` runs from 0 to ``duration_s`` (30 s for the paper's tasks).

Peak values of one segment (used by the loader's limit check): |dq| = 15 |h| / (8 T) at u = 1/2,
|ddq| = 10 |h| / (sqrt(3) T^2) at u = 1/2 -+ sqrt(3)/6, |dddq| = 60 |h| / T^3 at u = 0 and 1.

A robot's tasks live in its description folder, ``ssm_supervisor/data/robots/<robot>/tasks/<name>.yaml``
(format documented in the Panda's ``tasks/test_A.yaml``; docs/robots.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ssm_supervisor.quintic import Quintic
from ssm_supervisor.robot_description import (
    DEFAULT_ROBOT,
    DescriptionError,
    JointLimits,
    RobotDescription,
    load_description,
)


class TaskError(ValueError):
    """A task file or task definition that cannot be used (missing, malformed, outside the joint limits)."""


@dataclass(frozen=True)
class Task:
    """A nominal joint-space task: rest-to-rest quintic segments, evaluated at nominal time ``s`` [s]."""

    name: str
    waypoints: np.ndarray  # (m, n) [rad], as given in the file
    knots_s: np.ndarray  # (K + 1,) nominal start time of each segment, then the end time [s]
    segments: tuple[Quintic, ...]  # K rest-to-rest quintics
    cycles: int
    return_to_start: bool

    @property
    def duration_s(self) -> float:
        """Nominal duration of the whole task [s] (30 s for Tests A and B)."""
        return float(self.knots_s[-1])

    @property
    def q_start(self) -> np.ndarray:
        return self.segments[0].coeffs[0].copy()

    @property
    def q_end(self) -> np.ndarray:
        return self.state(self.duration_s)[0]

    @property
    def path_points(self) -> np.ndarray:
        """Joint positions at every knot (K + 1, n): the waypoints in the order the task visits them."""
        return np.vstack([seg.coeffs[0] for seg in self.segments] + [self.state(self.duration_s)[0][None]])

    def state(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq/ds, d2q/ds2) at nominal time ``s`` (clamped to [0, duration_s]); at rate 1 these are
        the commanded position [rad], velocity [rad/s] and acceleration [rad/s^2]."""
        q, dq, ddq = self.evaluate(np.array([float(s)]), order=2)
        return q[0], dq[0], ddq[0]

    def evaluate(self, s: np.ndarray, order: int = 3) -> tuple[np.ndarray, ...]:
        """q(s) and its first ``order`` (0..3) derivatives with respect to s, each (m, n), at times s (m,).

        Outside [0, duration_s] the task rests at its first or last point (derivatives zero).
        """
        return _evaluate(self._tables, np.asarray(s, dtype=float), int(order))

    @property
    def _tables(self) -> _Tables:
        tables = self.__dict__.get("_tables_cache")
        if tables is None:
            tables = _Tables.build(self)
            object.__setattr__(self, "_tables_cache", tables)
        return tables


@dataclass(frozen=True)
class _Tables:
    """Precomputed Horner tables of the task: coefficients of q, q', q'', q''' per segment."""

    knots_s: np.ndarray  # (K + 1,)
    c0: np.ndarray  # (K, 6, n) coefficients of q, highest degree last
    c1: np.ndarray  # (K, 5, n) of q'
    c2: np.ndarray  # (K, 4, n) of q''
    c3: np.ndarray  # (K, 3, n) of q'''
    q_first: np.ndarray
    q_last: np.ndarray

    @classmethod
    def build(cls, task: Task) -> _Tables:
        c0 = np.stack([seg.coeffs for seg in task.segments])
        c1 = c0[:, 1:] * np.arange(1, 6)[None, :, None]
        c2 = c1[:, 1:] * np.arange(1, 5)[None, :, None]
        c3 = c2[:, 1:] * np.arange(1, 4)[None, :, None]
        last = task.segments[-1]
        q_last = _horner(last.coeffs, last.duration_s)
        return cls(task.knots_s, c0, c1, c2, c3, c0[0, 0].copy(), q_last)


def _horner(coeffs: np.ndarray, t: float) -> np.ndarray:
    out = coeffs[-1].copy()
    for k in range(coeffs.shape[0] - 2, -1, -1):
        out = out * t + coeffs[k]
    return out


def _evaluate(tb: _Tables, s: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
    """Vectorised Horner evaluation of the piecewise quintic and its derivatives at nominal times s."""
    n_seg = tb.c0.shape[0]
    idx = np.searchsorted(tb.knots_s, s, side="right") - 1
    np.clip(idx, 0, n_seg - 1, out=idx)
    t = s - tb.knots_s[idx]
    t = t[:, None]
    out = []
    for table in (tb.c0, tb.c1, tb.c2, tb.c3)[: order + 1]:
        c = table[idx]  # (m, deg + 1, n)
        acc = c[:, -1].copy()
        for k in range(c.shape[1] - 2, -1, -1):
            acc *= t
            acc += c[:, k]
        out.append(acc)
    before = s <= tb.knots_s[0]
    after = s >= tb.knots_s[-1]
    if before.any() or after.any():
        out[0][before] = tb.q_first
        out[0][after] = tb.q_last
        for d in out[1:]:
            d[before | after] = 0.0
    return tuple(out)


def build_task(
    name: str,
    waypoints,
    segment_time_s,
    cycles: int = 1,
    return_to_start: bool = True,
    limits: JointLimits | None = None,
) -> Task:
    """A validated Task from waypoints (m, n) [rad] and segment time(s) [s] (see the module docstring);
    ``limits`` default to the Panda's (Table II)."""
    limits = limits or load_description(DEFAULT_ROBOT).limits
    n = limits.nq
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != n or wp.shape[0] < 2:
        raise TaskError(
            f"task {name!r}: waypoints must be at least 2 rows of {n} joint positions, got {wp.shape}"
        )
    if not np.all(np.isfinite(wp)):
        raise TaskError(f"task {name!r}: waypoints contain NaN or inf")
    if int(cycles) != cycles or cycles < 1:
        raise TaskError(f"task {name!r}: cycles must be an integer >= 1, got {cycles!r}")
    sequence = [*wp, wp[0]] if return_to_start else list(wp)
    per_cycle = len(sequence) - 1
    times = np.atleast_1d(np.asarray(segment_time_s, dtype=float))
    if times.size == 1:
        times = np.full(per_cycle, float(times[0]))
    if times.shape != (per_cycle,) or not np.all(np.isfinite(times)) or np.any(times <= 0.0):
        raise TaskError(
            f"task {name!r}: segment_time_s must be one positive number or {per_cycle} of them, "
            f"got {segment_time_s!r}"
        )
    _check_positions(name, wp, limits)
    segments = []
    for _ in range(int(cycles)):
        for k in range(per_cycle):
            a, b = sequence[k], sequence[k + 1]
            _check_segment_peaks(name, k, b - a, float(times[k]), limits)
            segments.append(Quintic.rest_to_rest(a, b, float(times[k])))
    knots = np.concatenate([[0.0], np.cumsum(np.tile(times, int(cycles)))])
    return Task(name, wp, knots, tuple(segments), int(cycles), bool(return_to_start))


def _check_positions(name: str, wp: np.ndarray, limits: JointLimits) -> None:
    low = wp < limits.q_min
    high = wp > limits.q_max
    if low.any() or high.any():
        i, j = np.argwhere(low | high)[0]
        raise TaskError(
            f"task {name!r}: waypoint {i + 1} joint {j + 1} = {wp[i, j]:.4f} rad is outside "
            f"[{limits.q_min[j]:.4f}, {limits.q_max[j]:.4f}] (the robot's limits)"
        )


def _check_segment_peaks(name: str, k: int, h: np.ndarray, T: float, limits: JointLimits) -> None:
    """Peak |dq|, |ddq|, |dddq| of a rest-to-rest quintic (module docstring) against Table II."""
    ah = np.abs(h)
    peaks = (
        ("velocity", 15.0 * ah / (8.0 * T), limits.dq_max, "rad/s"),
        ("acceleration", 10.0 * ah / (math.sqrt(3.0) * T**2), limits.ddq_max, "rad/s^2"),
        ("jerk", 60.0 * ah / T**3, limits.dddq_max, "rad/s^3"),
    )
    for what, peak, limit, unit in peaks:
        j = int(np.argmax(peak / limit))
        if peak[j] > limit[j]:
            raise TaskError(
                f"task {name!r}: segment {k + 1} peak {what} of joint {j + 1} is {peak[j]:.3f} {unit} "
                f"> {limit[j]:.3f} {unit} (the robot's limits); lengthen segment_time_s"
            )


def available_tasks(robot: str | Path | RobotDescription = DEFAULT_ROBOT) -> tuple[str, ...]:
    """Names of the tasks in the robot's description folder."""
    return tuple(sorted(p.stem for p in load_description(robot).tasks_dir.glob("*.yaml")))


def task_path(name_or_path: str | Path, robot: str | Path | RobotDescription = DEFAULT_ROBOT) -> Path:
    """The file of a task: a name in the robot's ``tasks`` folder, or a file path."""
    path = Path(name_or_path)
    if not path.suffix:
        try:
            d = load_description(robot)
        except DescriptionError as exc:
            raise TaskError(str(exc)) from exc
        path = d.tasks_dir / f"{name_or_path}.yaml"
        if not path.is_file():
            known = ", ".join(available_tasks(d)) or "none"
            raise TaskError(f"unknown task {name_or_path!r} for robot {d.name}; its tasks: {known}")
    if not path.is_file():
        raise TaskError(f"task file not found: {path}")
    return path


def load_task(
    name_or_path: str | Path,
    limits: JointLimits | None = None,
    robot: str | Path | RobotDescription = DEFAULT_ROBOT,
) -> Task:
    """A task of ``robot`` by name (``"test_A"``, ``"test_B"``) or from a YAML file path, checked against the
    robot's limits (or ``limits``)."""
    path = task_path(name_or_path, robot)
    try:
        d = load_description(robot)
    except DescriptionError as exc:
        raise TaskError(str(exc)) from exc
    limits = limits or d.limits
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise TaskError(f"task file {path} is not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise TaskError(f"task file {path} must hold a mapping")
    missing = [key for key in ("waypoints", "segment_time_s") if key not in raw]
    if missing:
        raise TaskError(f"task file {path} lacks {', '.join(missing)}")
    names = tuple(raw.get("joint_names", d.joint_names))
    if names != d.joint_names:
        raise TaskError(
            f"task file {path}: joint_names must be {d.name}'s {list(d.joint_names)}, got {list(names)}"
        )
    try:
        return build_task(
            str(raw.get("name", path.stem)),
            raw["waypoints"],
            raw["segment_time_s"],
            cycles=raw.get("cycles", 1),
            return_to_start=bool(raw.get("return_to_start", True)),
            limits=limits,
        )
    except (TypeError, ValueError) as exc:  # TaskError included: the message then names the file
        raise TaskError(f"task file {path}: {exc}") from exc
