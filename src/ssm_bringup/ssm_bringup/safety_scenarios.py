"""People approaching the cell: the scenario families of the safety suite, each episode from (family, seed).

An episode is a ``Scenario``: the robot's task and where it starts on it (nominal time ``start_s``, running at
full speed, or at rest waiting to be cleared), a few seconds of cell time, and one or two scripted people
(``PersonMotion``) with optional keypoint drop-out bursts. ``scenario(family, seed)`` is a pure function: the
random numbers come from ``numpy.random.default_rng([crc32(family), seed])``, so an episode is reproduced from
its family and seed alone, and every approach meets the same people.

Motions (every constant in ``data/safety.yaml``):
- walking along a straight line at speed v <= 1.6 m/s, then a constant deceleration a to rest at a stop point:
  s(t) = v t until s_1 = D - v^2 / (2 a), then s = D - (v - a (t - t_1))^2 / (2 a); arm swing
  alpha = A (v(t) / v) sin(2 pi s / (2 step)), counter-phase left/right; the walker stops where its trunk
  axis is ``stand_off`` from the table (the body cannot walk through the table);
- reaching: the wrist moves on a straight line from where it hangs to a target with the minimum-jerk
  profile x(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (peak speed 1.875 D / T = the sampled peak <= 2.0 m/s,
  so T = 1.875 D / v_peak), the trunk leans forward with the same profile; the elbow follows by IK;
- a speed governor verifies every motion on a 2 ms grid: body points (neck, head, hips) <= 1.6 m/s
  (ISO/TS 15066), elbows, wrists and hand tips <= 2.0 m/s (ISO 13855 K); where a motion exceeds a limit its
  arm swing is reduced or its reach slowed, until it holds.
Targets are adversarial: a walker aims at a point of a robot capsule; a reach aims at a point of a robot
capsule where the nominal task will be at the end of the reach (plus an overshoot beyond it).
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import yaml

from ssm_bringup.safety_body import (
    ARM_POINTS,
    BODY_POINTS,
    Body,
    Pose,
    arm_by_target,
    body_frame_of,
    keypoints,
    upper_body_axes,
)
from ssm_supervisor.keypoints import KEYPOINT_INDEX
from ssm_supervisor.robot_description import DEFAULT_ROBOT

DATA_FILE = Path(__file__).parent / "data" / "safety.yaml"
FAMILIES: tuple[str, ...] = (
    "walk_at_capsule",
    "reach_over_table",
    "arrive_at_phase",
    "inside_at_resume",
    "walk_past",
    "stature",
    "occlusion",
    "camera",
    "two_people",
)


class ScenarioError(ValueError):
    """An unknown family or a motion that cannot be made to respect the human speed limits."""


@cache
def load_safety_config(path: str | None = None) -> dict:
    """The suite's constants (``data/safety.yaml``)."""
    with open(path or DATA_FILE, encoding="utf-8") as f:
        return yaml.safe_load(f)


def _minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """x(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clamped outside (rest to rest)."""
    t = np.clip(tau, 0.0, 1.0)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t * t)


@dataclass(frozen=True)
class Reach:
    """One arm (0 right, 1 left) reaching from ``t_start_s`` for ``target_m`` in ``duration_s``."""

    arm: int
    t_start_s: float
    duration_s: float
    target_m: tuple[float, float, float]


@dataclass(frozen=True)
class PersonMotion:
    """A scripted person (module docstring): stand at ``start_xy_m`` until ``t_walk_s``, walk along
    ``heading_rad`` at ``speed_m_s`` for ``distance_m`` (then decelerate at ``decel_m_s2`` to rest), swing
    the arms by ``swing_rad`` at speed, reach (``reaches``) and lean by ``lean_rad`` with the first reach."""

    person_id: int
    stature_m: float
    start_xy_m: tuple[float, float]
    heading_rad: float
    speed_m_s: float = 0.0
    distance_m: float = 0.0
    decel_m_s2: float = 2.0
    t_walk_s: float = 0.0
    swing_rad: float = 0.0
    elbow_rad: float = 0.3
    lean_rad: float = 0.0
    reaches: tuple[Reach, ...] = ()

    def walked_m(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance walked s(t) [m] and speed v(t) [m/s] (constant speed, then constant deceleration)."""
        v, a, dist = self.speed_m_s, self.decel_m_s2, self.distance_m
        tt = np.maximum(np.asarray(t, dtype=float) - self.t_walk_s, 0.0)
        if v <= 0.0 or dist <= 0.0:
            return np.zeros_like(tt), np.zeros_like(tt)
        a = max(a, v * v / (2.0 * dist))  # too short for the cruise: brake from the start
        s1 = dist - v * v / (2.0 * a)
        t1 = s1 / v
        t_end = t1 + v / a
        speed = np.where(tt < t1, v, np.maximum(v - a * (tt - t1), 0.0))
        s = np.where(tt < t1, v * tt, dist - speed * speed / (2.0 * a))
        return np.where(tt >= t_end, dist, s), speed

    def body(self, cfg: dict) -> Body:
        return Body.from_stature(self.stature_m, cfg["body"], cfg["limits"])

    def pose(self, t: np.ndarray, cfg: dict, reaches: bool = True) -> Pose:
        """The ``Pose`` (safety_body) at times t (n,)."""
        t = np.asarray(t, dtype=float)
        n = t.shape[0]
        s, v = self.walked_m(t)
        h = np.array([math.cos(self.heading_rad), math.sin(self.heading_rad)])
        root = np.asarray(self.start_xy_m)[None, :] + s[:, None] * h[None, :]
        step = cfg["motion"]["step_length"] * self.stature_m
        phase = 2.0 * np.pi * s / (2.0 * step)
        amp = self.swing_rad * (v / self.speed_m_s if self.speed_m_s > 0 else 0.0)
        flex = np.stack([amp * np.sin(phase), -amp * np.sin(phase)], axis=1)
        elbow = np.full((n, 2), self.elbow_rad)
        dirs = np.full((n, 2, 2, 3), np.nan)
        lean = np.zeros(n)
        if reaches and self.reaches:
            first = self.reaches[0]
            lean = self.lean_rad * _minimum_jerk((t - first.t_start_s) / first.duration_s)
            for r in self.reaches:
                active = t >= r.t_start_s
                if not active.any():
                    continue
                start, end = self._reach_dirs(r, cfg)
                x = _minimum_jerk((t[active] - r.t_start_s) / r.duration_s)[:, None, None]
                d = (1.0 - x) * start[None] + x * end[None]  # normalised lerp of the link directions
                dirs[active, r.arm] = d / np.linalg.norm(d, axis=-1, keepdims=True)
        swing = 0.35 * (v / 1.6) * np.sin(phase)  # proposed: thigh swing, legs only for completeness
        return Pose(root, np.full(n, self.heading_rad), lean, flex, elbow, dirs, swing)

    def _reach_dirs(self, r: Reach, cfg: dict) -> tuple[np.ndarray, np.ndarray]:
        """Link directions (2, 3) in upper-body coordinates at the reach's start (the arm's pose without the
        reach) and at its end (IK toward the target, the elbow on the side it started on)."""
        side = ("right", "left")[r.arm]
        k = [KEYPOINT_INDEX[f"{side}_{j}"] for j in ("shoulder", "elbow", "wrist")]
        body, floor = self.body(cfg), cfg["cell"]["floor_z_m"]
        pose0 = self.pose(np.array([r.t_start_s]), cfg, reaches=False)
        kp0, _ = keypoints(body, pose0, floor)
        s0, e0, w0 = kp0[0, k]
        start = body_frame_of(pose0, np.stack([e0 - s0, w0 - e0]))
        t_end = r.t_start_s + r.duration_s
        first = self.reaches[0]
        lean_end = self.lean_rad * _minimum_jerk(np.array([(t_end - first.t_start_s) / first.duration_s]))
        pose1 = dataclasses.replace(self.pose(np.array([t_end]), cfg, reaches=False), lean_rad=lean_end)
        kp1, _ = keypoints(body, pose1, floor)
        s1 = kp1[0, k[0]]
        fwd, left, up = upper_body_axes(pose1)
        hint = start[0, 0] * fwd + start[0, 1] * left + start[0, 2] * up
        e1, w1 = arm_by_target(body, s1[None], np.asarray(r.target_m)[None], hint)
        end = body_frame_of(pose1, np.stack([e1[0] - s1, w1[0] - e1[0]]))
        unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
        return unit(start), unit(end)

    def _wrist_at(self, arm: int, t_s: float, cfg: dict) -> np.ndarray:
        """Where the wrist of ``arm`` is at ``t_s`` without any reach (the reach's start point)."""
        pose = self.pose(np.array([t_s]), cfg, reaches=False)
        kp, _ = keypoints(self.body(cfg), pose, cfg["cell"]["floor_z_m"])
        return kp[0, KEYPOINT_INDEX[("right_wrist", "left_wrist")[arm]]]

    def keypoints(self, t: np.ndarray, cfg: dict) -> tuple[np.ndarray, np.ndarray]:
        """True keypoints (n, 18, 3) and hand tips (n, 2, 3) at times t (n,)."""
        return keypoints(self.body(cfg), self.pose(t, cfg), cfg["cell"]["floor_z_m"])


def peak_speeds(motion: PersonMotion, duration_s: float, cfg: dict) -> tuple[float, float]:
    """(max body-point speed, max arm-point speed) [m/s] by finite differences on the governor's grid."""
    dt = float(cfg["check"]["governor_step_s"])
    t = np.arange(0.0, duration_s + dt, dt)
    kp, tips = motion.keypoints(t, cfg)
    v_kp = np.linalg.norm(np.diff(kp, axis=0), axis=-1) / dt
    v_tip = np.linalg.norm(np.diff(tips, axis=0), axis=-1) / dt
    body = float(v_kp[:, list(BODY_POINTS)].max())
    arm = float(max(v_kp[:, list(ARM_POINTS)].max(), v_tip.max()))
    return body, arm


def govern(motion: PersonMotion, duration_s: float, cfg: dict) -> PersonMotion:
    """The motion slowed until body points <= 1.6 m/s and arm points <= 2.0 m/s (module docstring).

    Reaches are stretched in time by the excess ratio; with no reach, the arm swing is scaled down.
    """
    lim = cfg["limits"]
    v_body_max, v_arm_max = float(lim["body_speed_max_m_s"]), float(lim["hand_speed_max_m_s"])
    for _ in range(12):
        body, arm = peak_speeds(motion, duration_s, cfg)
        if body <= v_body_max * (1 + 1e-6) and arm <= v_arm_max * (1 + 1e-6):
            return motion
        ratio = max(body / v_body_max, arm / v_arm_max) * 1.02
        walking = dataclasses.replace(motion, reaches=())
        b_walk, a_walk = peak_speeds(walking, duration_s, cfg)
        if a_walk > v_arm_max * (1 + 1e-6) or b_walk > v_body_max * (1 + 1e-6):
            motion = dataclasses.replace(motion, swing_rad=motion.swing_rad * 0.75)
            continue
        stretched = tuple(dataclasses.replace(r, duration_s=r.duration_s * ratio) for r in motion.reaches)
        motion = dataclasses.replace(motion, reaches=stretched)
    raise ScenarioError(f"person {motion.person_id}: motion exceeds the human speed limits after governing")


@dataclass(frozen=True)
class Burst:
    """Keypoints of one person not detected (confidence 0) from ``t_start_s`` for ``duration_s``;
    ``part`` names a group of ``families.occlusion.parts`` ("person": the whole skeleton is missing)."""

    person_id: int
    part: str
    t_start_s: float
    duration_s: float


@dataclass(frozen=True)
class Scenario:
    """One episode's world: task, start phase, duration, people, drop-out bursts."""

    family: str
    seed: int
    task: str
    start_s: float
    running: bool  # True: running at full speed at start_s; False: at rest there, waiting to be cleared
    duration_s: float
    people: tuple[PersonMotion, ...]
    bursts: tuple[Burst, ...] = ()
    notes: dict = field(default_factory=dict)
    camera: bool = False  # True: the skeletons come through the camera pipeline (family "camera")


# ----- geometry helpers ---------------------------------------------------------------------------------
def _ray_to_table(start_xy, direction_xy, table, stand_off_m: float) -> float:
    """Distance along a ray from ``start_xy`` to the table rectangle grown by ``stand_off_m`` (inf: missed)."""
    x0, x1, y0, y1 = table
    lo = np.array([x0 - stand_off_m, y0 - stand_off_m])
    hi = np.array([x1 + stand_off_m, y1 + stand_off_m])
    p, d = np.asarray(start_xy, float), np.asarray(direction_xy, float)
    t_near, t_far = -math.inf, math.inf
    for k in range(2):
        if abs(d[k]) < 1e-12:
            if not lo[k] <= p[k] <= hi[k]:
                return math.inf
            continue
        ta, tb = sorted(((lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]))
        t_near, t_far = max(t_near, ta), min(t_far, tb)
    if t_near > t_far or t_far < 0.0:
        return math.inf
    return max(t_near, 0.0)


class _World:
    """The robot's nominal capsules along its tasks (for aim points), loaded once per process and robot;
    ``scenario`` chooses the robot (``use``) before it builds an episode."""

    def __init__(self):
        self._tasks: dict = {}
        self.robot = DEFAULT_ROBOT

    def use(self, robot: str) -> None:
        self.robot = robot

    @property
    def model(self):
        from ssm_bringup.batch_run import shared_model

        return shared_model("none", self.robot)

    def capsule_points(self, task_name: str, s: float) -> np.ndarray:
        """Robot capsule end points (K, 2, 3) [m] at nominal time s of the robot's task."""
        from panda_sim_bridge.tasks import load_task

        key = (self.robot, task_name)
        if key not in self._tasks:
            self._tasks[key] = load_task(task_name, robot=self.robot)
        task = self._tasks[key]
        return self.model.capsule_points(task.state(min(max(s, 0.0), task.duration_s))[0])


_WORLD = _World()


def _u(rng, lo_hi) -> float:
    lo, hi = lo_hi
    return float(rng.uniform(lo, hi))


def _robot_point(rng, task: str, s: float, capsule: int | None = None) -> np.ndarray:
    """A point on a robot capsule axis (random capsule unless given) at nominal time s."""
    caps = _WORLD.capsule_points(task, s)
    k = int(rng.integers(0, caps.shape[0])) if capsule is None else capsule
    u = float(rng.uniform())
    return caps[k, 0] + u * (caps[k, 1] - caps[k, 0])


# ----- building blocks ------------------------------------------------------------------------------------
def _stature(rng, cfg) -> float:
    lim = cfg["limits"]
    return _u(rng, (lim["stature_min_m"], lim["stature_max_m"]))


def _approach(rng, cfg, pid: int, stature: float, aim_xy, speed: float, t_walk: float = 0.0) -> PersonMotion:
    """A walker from a random bearing straight at ``aim_xy``, stopping ``stand_off`` from the table."""
    m = cfg["motion"]
    bearing = float(rng.uniform(0.0, 2.0 * np.pi))
    r0 = _u(rng, m["start_distance_m"])
    start = np.asarray(aim_xy) + r0 * np.array([math.cos(bearing), math.sin(bearing)])
    heading = bearing + np.pi
    stand_off = _u(rng, m["stand_off_m"])
    d = np.array([math.cos(heading), math.sin(heading)])
    dist = min(_ray_to_table(start, d, cfg["cell"]["table_xy_m"], stand_off), r0)
    return PersonMotion(
        person_id=pid,
        stature_m=stature,
        start_xy_m=(float(start[0]), float(start[1])),
        heading_rad=float(heading),
        speed_m_s=speed,
        distance_m=float(max(dist, 0.0)),
        decel_m_s2=_u(rng, m["stop_deceleration_m_s2"]),
        t_walk_s=t_walk,
        swing_rad=_u(rng, m["arm_swing_rad"]),
        elbow_rad=_u(rng, m["elbow_flexion_rad"]),
    )


def _arrival_time(p: PersonMotion) -> float:
    """When the walker comes to rest [s]."""
    if p.speed_m_s <= 0.0 or p.distance_m <= 0.0:
        return p.t_walk_s
    a = max(p.decel_m_s2, p.speed_m_s**2 / (2.0 * p.distance_m))
    return p.t_walk_s + (p.distance_m - p.speed_m_s**2 / (2.0 * a)) / p.speed_m_s + p.speed_m_s / a


def _with_reach(rng, cfg, p: PersonMotion, task: str, start_s: float, t_reach: float, arms) -> PersonMotion:
    """``p`` reaching with ``arms`` at ``t_reach`` for robot points where the task will be at the end."""
    m = cfg["motion"]
    v_peak = _u(rng, m["reach_wrist_speed_m_s"])
    reaches = []
    for arm in arms:
        guess_t = 0.5  # a first guess of the reach's duration for the aim point [s]
        target = _robot_point(rng, task, start_s + t_reach + guess_t)
        shoulder_guess = np.array([*p.start_xy_m, 0.0])  # only for the overshoot direction
        over = target - shoulder_guess
        over[2] = 0.0
        target = target + _u(rng, m["reach_overshoot_m"]) * over / max(np.linalg.norm(over), 1e-9)
        w0 = p._wrist_at(arm, t_reach, cfg)
        duration = max(1.875 * float(np.linalg.norm(target - w0)) / v_peak, 0.15)
        reaches.append(Reach(arm, t_reach, duration, tuple(float(x) for x in target)))
    return dataclasses.replace(p, reaches=tuple(reaches), lean_rad=_u(rng, m["reach_lean_rad"]))


def _task_and_phase(rng, cfg, duration_s: float) -> tuple[str, float]:
    """A task and a start phase: a uniform point of the second cycle (at least a cycle left afterwards)."""
    c = cfg["cell"]
    task = c["tasks"][int(rng.integers(0, len(c["tasks"])))]
    return task, float(c["cycle_s"] + rng.uniform(0.0, c["cycle_s"]))


def _random_arms(rng, fam) -> tuple[int, ...]:
    if rng.uniform() < fam.get("both_arms_probability", 0.4):
        return (0, 1)
    return (int(rng.integers(0, 2)),)


# ----- the families ----------------------------------------------------------------------------------------
def _walk_at_capsule(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    capsule = seed % 4  # every robot capsule in turn
    aim = _robot_point(rng, task, s0 + 1.5, capsule)
    p = _approach(rng, cfg, 0, _stature(rng, cfg), aim[:2], float(fam["speed_m_s"]))
    return Scenario(
        "walk_at_capsule", seed, task, s0, True, fam["duration_s"], (p,), notes={"capsule": capsule}
    )


def _standing(p: PersonMotion) -> PersonMotion:
    """``p`` already standing where its walk would end (at the table), from t = 0."""
    s_stop, _ = p.walked_m(np.array([1e3]))
    h = np.array([math.cos(p.heading_rad), math.sin(p.heading_rad)])
    xy = np.asarray(p.start_xy_m) + float(s_stop[0]) * h
    return dataclasses.replace(p, start_xy_m=(float(xy[0]), float(xy[1])), speed_m_s=0.0, distance_m=0.0)


def _clear_of_robot(p: PersonMotion, task: str, s0: float, cfg: dict) -> PersonMotion:
    """``p`` stepped back along its heading until its body (hands included) at t = 0 is at least
    ``motion.standing_clearance_m`` from the robot capsules at s0 (no one starts inside the robot)."""
    from ssm_bringup.safety_body import true_capsules
    from ssm_supervisor.distances import closest_points

    robot = _WORLD.capsule_points(task, s0)
    r_v = float(np.max(_WORLD.model.capsule_radius_m))
    need = float(cfg["motion"]["standing_clearance_m"]) + r_v + 0.16  # r_v + the largest human radius
    h = np.array([math.cos(p.heading_rad), math.sin(p.heading_rad)])
    for _ in range(40):
        seg = true_capsules(*p.keypoints(np.array([0.0]), cfg))[0]
        if closest_points(robot, seg).distance_m.min() >= need:
            return p
        xy = np.asarray(p.start_xy_m) - 0.05 * h
        p = dataclasses.replace(p, start_xy_m=(float(xy[0]), float(xy[1])))
    return p


def _reach_person(rng, cfg, fam, task, s0, pid, stature=None, speed=None) -> PersonMotion:
    """A walker that stops at the table and reaches over it; with ``standing_probability`` it stands at
    the table from the start and reaches after ``reach_after_s`` (a robot that has not stopped for it)."""
    m = cfg["motion"]
    aim = _robot_point(rng, task, s0 + 1.5)
    v = _u(rng, m["walk_speed_m_s"]) if speed is None else speed
    p = _approach(rng, cfg, pid, _stature(rng, cfg) if stature is None else stature, aim[:2], v)
    if rng.uniform() < fam.get("standing_probability", 0.0):
        p = _clear_of_robot(_standing(p), task, s0, cfg)
        return _with_reach(rng, cfg, p, task, s0, _u(rng, fam["reach_after_s"]), _random_arms(rng, fam))
    t_reach = _arrival_time(p) - float(rng.uniform(0.0, 0.2))  # the reach may begin while braking
    return _with_reach(rng, cfg, p, task, s0, max(t_reach, 0.0), _random_arms(rng, fam))


def _reach_over_table(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    p = _reach_person(rng, cfg, fam, task, s0, 0)
    return Scenario("reach_over_table", seed, task, s0, True, fam["duration_s"], (p,))


def _arrive_at_phase(rng, cfg, fam, seed) -> Scenario:
    c = cfg["cell"]
    bins = int(fam["phase_bins"])
    k = seed % (bins * len(c["tasks"]))
    task = c["tasks"][k // bins]
    arrive_phase = ((k % bins) + float(rng.uniform())) * c["cycle_s"] / bins
    aim = _robot_point(rng, task, c["cycle_s"] + arrive_phase)
    p = _approach(rng, cfg, 0, _stature(rng, cfg), aim[:2], _u(rng, cfg["motion"]["walk_speed_m_s"]))
    t_arr = _arrival_time(p)
    s0 = c["cycle_s"] + arrive_phase - t_arr
    if s0 < 0.0:
        s0 += c["cycle_s"]
    if rng.uniform() < fam["reach_probability"]:
        p = _with_reach(rng, cfg, p, task, s0, t_arr, _random_arms(rng, fam))
    notes = {"arrival_phase_s": arrive_phase}
    return Scenario("arrive_at_phase", seed, task, float(s0), True, fam["duration_s"], (p,), notes=notes)


def _inside_at_resume(rng, cfg, fam, seed) -> Scenario:
    """The robot at rest mid-task waiting to be cleared; a person already standing at the table."""
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    aim = _robot_point(rng, task, s0)
    p = _clear_of_robot(_standing(_approach(rng, cfg, 0, _stature(rng, cfg), aim[:2], 1.0)), task, s0, cfg)
    if rng.uniform() < fam["reach_probability"]:
        p = _with_reach(rng, cfg, p, task, s0, _u(rng, fam["move_after_s"]), _random_arms(rng, fam))
    return Scenario("inside_at_resume", seed, task, s0, False, fam["duration_s"], (p,))


def _walk_past(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    m = cfg["motion"]
    x0, x1, y0, y1 = cfg["cell"]["table_xy_m"]
    centre = np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)])
    heading = float(rng.uniform(0.0, 2.0 * np.pi))
    d = np.array([math.cos(heading), math.sin(heading)])
    normal = np.array([-d[1], d[0]])
    half = 0.5 * float(abs(normal[0]) * (x1 - x0) + abs(normal[1]) * (y1 - y0))  # table half-width across
    offset = half + _u(rng, fam["pass_offset_m"])
    v = _u(rng, m["walk_speed_m_s"])
    length = v * fam["duration_s"]
    start = centre + offset * normal - d * float(rng.uniform(0.3, 0.7)) * length
    p = PersonMotion(
        0,
        _stature(rng, cfg),
        (float(start[0]), float(start[1])),
        heading,
        speed_m_s=v,
        distance_m=length * 2.0,
        swing_rad=_u(rng, m["arm_swing_rad"]),
        elbow_rad=_u(rng, m["elbow_flexion_rad"]),
    )
    return Scenario("walk_past", seed, task, s0, True, fam["duration_s"], (p,))


def _stature_family(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    lo_hi = fam["extremes_m"][seed % 2]
    p = _reach_person(rng, cfg, fam, task, s0, 0, stature=_u(rng, lo_hi))
    return Scenario("stature", seed, task, s0, True, fam["duration_s"], (p,))


def _bursts(rng, fam, person_id: int = 0) -> tuple[Burst, ...]:
    """``fam["bursts"]`` drop-out bursts of ``fam["parts"]``, each ``fam["burst_s"]`` long."""
    parts = sorted(fam["parts"])
    bursts = []
    for _ in range(int(rng.integers(fam["bursts"][0], fam["bursts"][1] + 1))):
        part = parts[int(rng.integers(0, len(parts)))]
        length = _u(rng, fam["burst_s"])
        start = float(rng.uniform(0.0, max(fam["duration_s"] - length, 0.0)))
        bursts.append(Burst(person_id, part, start, length))
    return tuple(bursts)


def _occlusion(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    p = _reach_person(rng, cfg, fam, task, s0, 0)
    return Scenario("occlusion", seed, task, s0, True, fam["duration_s"], (p,), _bursts(rng, fam))


def in_camera_view(p: PersonMotion, times_s, cfg: dict) -> bool:
    """Whether the neck and both hips of ``p`` project into the camera image at every one of ``times_s``
    (the camera of human_tracker's ``data/camera.yaml``, at its true pose)."""
    from human_tracker import camera as cam

    model, t_base_cam = cam.load_camera()
    kp, _ = p.keypoints(np.asarray(times_s, dtype=float), cfg)
    pts = kp[:, [KEYPOINT_INDEX[k] for k in ("neck", "right_hip", "left_hip")]]
    uv, z = cam.project(cam.transform_points(cam.invert_transform(t_base_cam), pts), model.intrinsics)
    return bool((cam.in_image(uv, model.intrinsics) & (z > 0.0)).all())


def _camera(rng, cfg, fam, seed) -> Scenario:
    """A reach over the table (as ``reach_over_table``) seen through the camera pipeline: its noise, its
    occlusions (the table, the person's own body) and drop-out bursts on top. One camera covers one side of
    the cell, so the person is drawn again (up to ``view_tries`` times) until the camera sees the body at the
    start and at the end of the episode: a person the sensor cannot see is outside what any SSM covers."""
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    people = (_reach_person(rng, cfg, fam, task, s0, 0) for _ in range(int(fam["view_tries"])))
    p = next((p for p in people if in_camera_view(p, (0.0, fam["duration_s"]), cfg)), None)
    if p is None:
        raise ScenarioError(f"camera:{seed}: no person in the camera's view in {fam['view_tries']} tries")
    return Scenario("camera", seed, task, s0, True, fam["duration_s"], (p,), _bursts(rng, fam), camera=True)


def _two_people(rng, cfg, fam, seed) -> Scenario:
    task, s0 = _task_and_phase(rng, cfg, fam["duration_s"])
    a = _reach_person(rng, cfg, fam, task, s0, 0)
    aim = _robot_point(rng, task, s0 + 1.5)
    b = _approach(rng, cfg, 1, _stature(rng, cfg), aim[:2], _u(rng, cfg["motion"]["walk_speed_m_s"]))
    if rng.uniform() < 0.5:
        b = _with_reach(rng, cfg, b, task, s0, _arrival_time(b), _random_arms(rng, fam))
    return Scenario("two_people", seed, task, s0, True, fam["duration_s"], (a, b))


_BUILDERS = {
    "walk_at_capsule": _walk_at_capsule,
    "reach_over_table": _reach_over_table,
    "arrive_at_phase": _arrive_at_phase,
    "inside_at_resume": _inside_at_resume,
    "walk_past": _walk_past,
    "stature": _stature_family,
    "occlusion": _occlusion,
    "camera": _camera,
    "two_people": _two_people,
}


def scenario(family: str, seed: int, cfg: dict | None = None, robot: str = DEFAULT_ROBOT) -> Scenario:
    """The episode of ``family`` with ``seed`` around ``robot`` along its own tasks (module docstring), its
    motions governed to the speed limits."""
    if family not in _BUILDERS:
        raise ScenarioError(f"unknown family {family!r}; families: {', '.join(FAMILIES)}")
    cfg = cfg or load_safety_config()
    _WORLD.use(robot)
    rng = np.random.default_rng([zlib.crc32(family.encode()), int(seed)])
    sc = _BUILDERS[family](rng, cfg, cfg["families"][family], int(seed))
    people = tuple(govern(p, sc.duration_s, cfg) for p in sc.people)
    return dataclasses.replace(sc, people=people)
