"""How well a description's capsules enclose the robot: its URDF's collision meshes against the capsules.

For a robot capsule with end points a, b and radius r, a point p is inside when

    d(p) = min over u in [0, 1] of |p - (a + u (b - a))| <= r.

``enclosure`` puts the URDF's collision geometry (the vertices of every mesh; boxes by their 8 corners) and
the capsules at configurations q sampled uniformly inside the joint limits, and reports per link the largest
excess max_p (min_k d_k(p) - r_k) [m]: <= 0 means every vertex of that link is inside some capsule at every
sampled configuration. ``fit_radius`` is the smallest radius of one capsule that encloses the links it is
meant to cover (the vertices fixed to the capsule's own frames). docs/robots.md, "Choosing the capsules",
shows how to use both. Pinocchio loads the geometry (example-robot-data's meshes, or the URDF's own).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ssm_supervisor.robot_model import RobotModel


@dataclass(frozen=True)
class Enclosure:
    """Largest excess [m] of each collision body beyond the capsules (<= 0: enclosed), over ``samples`` q."""

    excess_m: dict[str, float]
    samples: int

    @property
    def worst(self) -> tuple[str, float]:
        name = max(self.excess_m, key=self.excess_m.get)
        return name, self.excess_m[name]


def segment_distance_m(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] of points (m, 3) to the segment a-b (3,)."""
    ab = b - a
    denom = float(ab @ ab)
    u = np.zeros(len(points)) if denom == 0.0 else np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(points - (a + u[:, None] * ab), axis=1)


def _geometry_vertices(geometry) -> np.ndarray | None:
    """Vertices (m, 3) of a collision geometry in its own frame (a mesh's, a box's corners), or None."""
    if hasattr(geometry, "vertices"):
        return np.asarray(geometry.vertices(), dtype=float)
    if hasattr(geometry, "halfSide"):
        h = np.asarray(geometry.halfSide, dtype=float)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    return None


def _collision(model: RobotModel) -> tuple[pin.Model, pin.GeometryModel]:
    """The URDF's full model and its collision geometry."""
    d = model.description
    file = d.urdf_file()
    if file is None:
        import example_robot_data

        robot = example_robot_data.load(d.urdf["example_robot_data"])
        return robot.model, robot.collision_model
    full = pin.buildModelFromUrdf(str(file))
    return full, pin.buildGeomFromUrdf(full, str(file), pin.COLLISION, [str(file.parent)])


def _full_configuration(full: pin.Model, model: RobotModel, q: np.ndarray) -> np.ndarray:
    """The full model's q with the arm joints at ``q`` and every locked joint at neutral."""
    out = pin.neutral(full)
    for name, value in zip(model.joint_names, q, strict=True):
        out[full.joints[full.getJointId(name)].idx_q] = value
    return out


def enclosure(model: RobotModel, samples: int = 200, seed: int = 0, include=None) -> Enclosure:
    """Per collision body, the largest excess beyond the capsules at ``samples`` random q (module docstring).

    ``include``: names of the collision bodies to check (default: all with vertices).
    """
    full, geom = _collision(model)
    data = full.createData()
    lim = model.limits
    rng = np.random.default_rng(seed)
    bodies = [
        (g.name, g.parentJoint, g.placement, v)
        for g in geom.geometryObjects
        if (v := _geometry_vertices(g.geometry)) is not None and (include is None or g.name in include)
    ]
    excess = {name: -np.inf for name, *_ in bodies}
    r = model.capsule_radius_m
    for _ in range(int(samples)):
        q = rng.uniform(lim.q_min, lim.q_max)
        pin.forwardKinematics(full, data, _full_configuration(full, model, q))
        caps = model.capsule_points(q)
        for name, joint, placement, v in bodies:
            world = data.oMi[joint] * placement
            p = v @ world.rotation.T + world.translation
            d = np.min([segment_distance_m(p, c[0], c[1]) - r[k] for k, c in enumerate(caps)], axis=0)
            excess[name] = max(excess[name], float(d.max()))
    return Enclosure(excess, int(samples))


def fit_radius(model: RobotModel, capsule: str, bodies: tuple[str, ...], q=None) -> float:
    """Smallest r_v [m] of capsule ``capsule`` that encloses the collision ``bodies`` at configuration q
    (default: zero, clipped to the limits); exact at every q when the bodies move with the capsule's ends."""
    full, geom = _collision(model)
    data = full.createData()
    lim = model.limits
    q = np.clip(np.zeros(model.nq), lim.q_min, lim.q_max) if q is None else np.asarray(q, dtype=float)
    pin.forwardKinematics(full, data, _full_configuration(full, model, q))
    k = model.capsule_names.index(capsule)
    a, b = model.capsule_points(q)[k]
    worst = 0.0
    for g in geom.geometryObjects:
        v = _geometry_vertices(g.geometry)
        if g.name in bodies and v is not None:
            world = data.oMi[g.parentJoint] * g.placement
            worst = max(
                worst, float(segment_distance_m(v @ world.rotation.T + world.translation, a, b).max())
            )
    return worst
