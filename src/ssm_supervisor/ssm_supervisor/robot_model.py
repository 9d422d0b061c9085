"""The Franka Emika Panda: Table II limits, kinematics of the capsule end points, and inverse dynamics.

One description of the robot for the whole project. Pinocchio loads the example-robot-data URDF
(``example_robot_data.load('panda')``), and ``pinocchio.buildReducedModel`` locks the two finger joints at
their neutral (closed) position, leaving the 7 arm joints panda_joint1..7. The finger and hand inertials are
then part of the body of joint 7.

Inertials (``inertials=``):
- ``"urdf"``: as loaded (franka_ros inertials). They equal Gaz et al. (RA-L 2019) for links 1..7 except the
  centre of mass of link 1, whose z is -0.04762 m in the URDF and 0 in Gaz et al.; the URDF's body 7
  also carries the 0.73 kg hand and the two 0.015 kg fingers (1.4955 kg in all).
- ``"gaz"`` (default): Gaz et al. masses, centres of mass and inertias for links 1..7 (data/panda.yaml), plus
  the URDF's hand and finger inertials on body 7, so that the payload stays the same.

Friction (``friction=``), added to the rigid-body torque of RNEA (paper eq. 3):
- ``"none"``: no friction (the authors' lab code);
- ``"viscous_coulomb"``: tau_f = F_v dq + f_c sign(dq) (paper eq. 3; F_v, f_c fitted to the Gaz sigmoid,
  see data/panda.yaml);
- ``"gaz"``: tau_f = phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3)) (Gaz et al. 2019).

Capsule end points are extra Pinocchio operational frames, so one forward-kinematics pass gives both their
positions and their linear velocities (frame velocity in LOCAL_WORLD_ALIGNED, i.e. J(q) dq). The joint
placements and velocities are read through numpy views of Pinocchio's own buffers (``_pinocchio_views``: one
copy per pass instead of two accessor calls per joint, the same values), where their layout allows it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

DATA_FILE = Path(__file__).parent / "data" / "panda.yaml"

JOINT_NAMES: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
FRICTION_MODELS = ("none", "viscous_coulomb", "gaz")
INERTIAL_MODELS = ("urdf", "gaz")


class RobotModelError(ValueError):
    """Bad input to the robot model: wrong array size, NaN or inf, unknown option."""


def load_panda_data() -> dict:
    """The parsed contents of data/panda.yaml."""
    with DATA_FILE.open() as f:
        return yaml.safe_load(f)


@dataclass(frozen=True)
class JointLimits:
    """Joint limits of paper Table II, arrays of shape (7,).

    Units: q [rad], dq [rad/s], ddq [rad/s^2], dddq [rad/s^3], tau [Nm], dtau [Nm/s].
    """

    q_min: np.ndarray
    q_max: np.ndarray
    dq_max: np.ndarray
    ddq_max: np.ndarray
    dddq_max: np.ndarray
    tau_max: np.ndarray
    dtau_max: np.ndarray

    def scaled(self, factor: float) -> JointLimits:
        """Derivative and torque limits times ``factor``; position limits kept as they are.

        The lab code's safety factor (0.8) scales velocity, acceleration, jerk, torque and torque rate; the
        position range is a geometric limit of the joint, and the stop of section 2.2.1 ends where it starts.
        """
        f = float(factor)
        if not np.isfinite(f) or f <= 0.0:
            raise RobotModelError(f"limit scale factor must be positive and finite, got {factor!r}")
        return JointLimits(
            q_min=self.q_min.copy(),
            q_max=self.q_max.copy(),
            dq_max=self.dq_max * f,
            ddq_max=self.ddq_max * f,
            dddq_max=self.dddq_max * f,
            tau_max=self.tau_max * f,
            dtau_max=self.dtau_max * f,
        )


def load_limits() -> JointLimits:
    """Table II limits from data/panda.yaml."""
    raw = load_panda_data()["limits"]
    values = {}
    for field in fields(JointLimits):
        arr = np.asarray(raw[field.name], dtype=float)
        arr.setflags(write=False)
        values[field.name] = arr
    return JointLimits(**values)


def _gaz_inertia(gaz: dict, k: int) -> pin.Inertia:
    """Gaz et al. spatial inertia of link k+1 in its (modified-DH = URDF) frame."""
    ixx, ixy, ixz, iyy, iyz, izz = gaz["inertia"][k]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return pin.Inertia(float(gaz["mass"][k]), np.asarray(gaz["com"][k], dtype=float), inertia)


def _payload_of_joint7(model: pin.Model) -> pin.Inertia:
    """Sum of the inertials of the fixed bodies merged into joint 7 (hand, fingers), in the joint-7 frame."""
    total = pin.Inertia.Zero()
    for frame in model.frames:
        if frame.parentJoint == 7 and frame.inertia.mass > 0.0:
            total = total + frame.placement.act(frame.inertia)
    return total


def build_reduced_model(inertials: str = "gaz") -> pin.Model:
    """The 7-joint Panda model (fingers locked) with the chosen inertials."""
    import example_robot_data  # heavy import (meshes lookup), done once per model

    if inertials not in INERTIAL_MODELS:
        raise RobotModelError(f"inertials must be one of {INERTIAL_MODELS}, got {inertials!r}")
    full = example_robot_data.load("panda").model
    locked = [full.getJointId(n) for n in full.names[1:] if n not in JOINT_NAMES]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    model.gravity.linear = np.array([0.0, 0.0, -float(load_panda_data()["gravity_m_s2"])])
    if inertials == "gaz":
        gaz = load_panda_data()["gaz_inertials"]
        payload = _payload_of_joint7(model)
        for k in range(7):
            model.inertias[k + 1] = _gaz_inertia(gaz, k)
        model.inertias[7] = model.inertias[7] + payload
    return model


def _check_vector(name: str, x, n: int = 7) -> np.ndarray:
    """x as a finite float array of shape (n,), else RobotModelError."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n,):
        raise RobotModelError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotModelError(f"{name} contains NaN or inf: {arr}")
    return arr


def _check_batch(name: str, x, n: int = 7) -> np.ndarray:
    """x as a finite float array of shape (m, n), else RobotModelError."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != n:
        raise RobotModelError(f"{name} must have shape (m, {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotModelError(f"{name} contains NaN or inf")
    return arr


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def _pinocchio_views(data: pin.Data) -> tuple[np.ndarray, np.ndarray] | None:
    """Read-only views of all joint placements ``data.oMi`` (N, 12: the rotation column by column, then the
    translation) and spatial velocities ``data.v`` (N, 6: linear, angular) in Pinocchio's own buffers, or
    None when the buffers are not laid out so (then ``PandaModel`` reads joint by joint). One copy of each
    after a forward-kinematics pass replaces 2 J accessor calls (Python objects, ~1.5 us each)."""
    n = len(data.oMi)
    rot = [data.oMi[j].rotation for j in range(n)]
    trans = [data.oMi[j].translation for j in range(n)]
    vel = [data.v[j].vector for j in range(n)]
    base, step = _address(rot[0]), _address(rot[min(1, n - 1)]) - _address(rot[0])
    v_base, v_step = _address(vel[0]), _address(vel[min(1, n - 1)]) - _address(vel[0])
    laid_out = n > 1 and step >= 96 and v_step >= 48
    for j in range(n):
        laid_out = laid_out and (rot[j].strides, trans[j].strides, vel[j].strides) == ((8, 24), (8,), (8,))
        laid_out = laid_out and _address(rot[j]) == base + j * step
        laid_out = laid_out and _address(trans[j]) == base + j * step + 72
        laid_out = laid_out and _address(vel[j]) == v_base + j * v_step
    if not laid_out:
        return None
    strided = np.lib.stride_tricks.as_strided
    placements = strided(rot[0], shape=(n, 12), strides=(step, 8), writeable=False)
    velocities = strided(vel[0], shape=(n, 6), strides=(v_step, 8), writeable=False)
    return placements, velocities


def _homogeneous(T: np.ndarray) -> np.ndarray:
    """Homogeneous transforms (..., 4, 4) of placements (..., 12) as ``_pinocchio_views`` lays them out:
    the values of Pinocchio's ``SE3.homogeneous`` (bit for bit: copies, and exact 0 and 1)."""
    H = np.zeros(T.shape[:-1] + (4, 4))
    H[..., :3, :3] = T[..., :9].reshape(T.shape[:-1] + (3, 3)).swapaxes(-1, -2)
    H[..., :3, 3] = T[..., 9:]
    H[..., 3, 3] = 1.0
    return H


class PandaModel:
    """Kinematics and dynamics of the 7-joint Panda (see the module docstring for the options).

    Not thread-safe: one Pinocchio Data per instance.
    """

    nq: int = 7
    capsule_count: int = 4

    def __init__(self, friction: str = "none", inertials: str = "gaz"):
        if friction not in FRICTION_MODELS:
            raise RobotModelError(f"friction must be one of {FRICTION_MODELS}, got {friction!r}")
        raw = load_panda_data()
        self.friction = friction
        self.inertials = inertials
        self.limits: JointLimits = load_limits()
        self.joint_names: tuple[str, ...] = tuple(raw["joint_names"])
        self.model: pin.Model = build_reduced_model(inertials)
        self.capsule_names: tuple[str, ...] = tuple(c["name"] for c in raw["capsules"])
        self._capsule_frame_ids = self._add_capsule_frames(raw["capsules"])
        frames = [self.model.frames[int(f)] for f in self._capsule_frame_ids.ravel()]
        self._cap_joints = sorted({f.parentJoint for f in frames})  # joints carrying capsule end points
        self._cap_joint_index = np.array([self._cap_joints.index(f.parentJoint) for f in frames])
        self._cap_offsets = np.array([f.placement.translation for f in frames])  # in the joint frame [m]
        self._flange_id = self.model.getFrameId(raw["flange_frame"])
        self.data: pin.Data = self.model.createData()
        fr = raw["friction"]
        self._fv = np.asarray(fr["viscous_coulomb"]["F_v"], dtype=float)
        self._fc = np.asarray(fr["viscous_coulomb"]["f_c"], dtype=float)
        self._phi1, self._phi2, self._phi3 = (
            np.asarray(fr["gaz"][k], dtype=float) for k in ("phi1", "phi2", "phi3")
        )
        self._gaz_offset = self._phi1 / (1.0 + np.exp(-self._phi2 * self._phi3))
        self.friction_params: dict[str, np.ndarray] = {
            "F_v": self._fv,
            "f_c": self._fc,
            "phi1": self._phi1,
            "phi2": self._phi2,
            "phi3": self._phi3,
        }

    # ----- construction -------------------------------------------------------------------------------
    def _add_capsule_frames(self, capsules: list[dict]) -> np.ndarray:
        """Adds frames ``capsule<k>_a`` / ``_b`` (k = 1..4); returns their ids, shape (4, 2)."""
        ids = np.zeros((len(capsules), 2), dtype=int)
        for k, cap in enumerate(capsules):
            for j, end in enumerate(("a", "b")):
                spec = cap[end]
                parent = self.model.frames[self.model.getFrameId(spec["frame"])]
                offset = pin.SE3(np.eye(3), np.asarray(spec["translation"], dtype=float))
                frame = pin.Frame(
                    f"capsule{k + 1}_{end}",
                    parent.parentJoint,
                    self.model.getFrameId(spec["frame"]),
                    parent.placement * offset,
                    pin.FrameType.OP_FRAME,
                )
                ids[k, j] = self.model.addFrame(frame, False)
        return ids

    # ----- friction -----------------------------------------------------------------------------------
    def friction_torque(self, dq: np.ndarray) -> np.ndarray:
        """Friction torque [Nm] of the configured model at joint velocities ``dq`` (shape (7,) or (m, 7))."""
        if self.friction == "none":
            return np.zeros_like(dq)
        if self.friction == "viscous_coulomb":
            return self._fv * dq + self._fc * np.sign(dq)
        return self._phi1 / (1.0 + np.exp(-self._phi2 * (dq + self._phi3))) - self._gaz_offset

    # ----- kinematics ---------------------------------------------------------------------------------
    def capsule_points(self, q) -> np.ndarray:
        """End points a_k, b_k of the four robot capsules in panda_link0 [m], shape (4, 2, 3)."""
        q = _check_vector("q", q)
        pin.forwardKinematics(self.model, self.data, q)
        return self._end_points(False)[0]

    def capsule_points_and_velocities(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """End points [m] and their linear velocities [m/s] in panda_link0, each (4, 2, 3).

        One forward-kinematics pass (positions and velocities); an end point fixed at offset r in the frame
        of joint j moves with R_j (v_j + w_j x r), (v_j, w_j) the joint's spatial velocity in its frame:
        the linear rows of the LOCAL_WORLD_ALIGNED frame Jacobian times dq.
        """
        q = _check_vector("q", q)
        dq = _check_vector("dq", dq)
        pin.forwardKinematics(self.model, self.data, q, dq)
        return self._end_points(True)

    def capsule_velocities_batch(self, Q, dQ) -> np.ndarray:
        """End-point velocities [m/s] for m states, (m, 4, 2, 3) (used by the zones' S_s integrals)."""
        Q, dQ = _check_batch("Q", Q), _check_batch("dQ", dQ)
        if Q.shape != dQ.shape:
            raise RobotModelError(f"batch shapes differ: {Q.shape}, {dQ.shape}")
        views = self._joint_views()
        if views is None:
            H, V = [], []
            for i in range(Q.shape[0]):
                pin.forwardKinematics(self.model, self.data, Q[i], dQ[i])
                h, v = self._joint_states(True)
                H.append(h)
                V.append(v)
            return self._end_points_from(np.array(H), np.array(V))[1]
        placements, velocities = views
        T = np.empty((Q.shape[0],) + placements.shape)
        V = np.empty((Q.shape[0],) + velocities.shape)
        for i in range(Q.shape[0]):
            pin.forwardKinematics(self.model, self.data, Q[i], dQ[i])
            T[i] = placements  # copies: Pinocchio reuses its buffers
            V[i] = velocities
        joints = self._cap_joints
        return self._end_points_from(_homogeneous(T[:, joints]), V[:, joints], with_points=False)[1]

    def _joint_states(self, with_velocity: bool):
        """Placements (J, 4, 4) and spatial velocities (J, 6) of the joints carrying capsule end points."""
        data, joints, views = self.data, self._cap_joints, self._joint_views()
        if views is not None:  # the same values, copied from the views (``_joint_views``)
            return _homogeneous(views[0][joints]), (views[1][joints] if with_velocity else None)
        H = np.array([data.oMi[j].homogeneous for j in joints])  # copies: Pinocchio reuses its buffers
        return H, (np.array([data.v[j].vector for j in joints]) if with_velocity else None)

    def _joint_views(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``_pinocchio_views`` of ``self.data``, made once per Data buffer (again after a copy or a new
        Data: the key is the buffer's address)."""
        key = _address(self.data.oMi[0].rotation)
        if self.__dict__.get("_views_key") != key:
            self._views, self._views_key = _pinocchio_views(self.data), key
        return self._views

    def __getstate__(self) -> dict:
        """The state without the views of ``_joint_views`` (a copy reads its own Data)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_views", "_views_key")}

    def _end_points(self, with_velocity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Positions (and velocities) of the capsule end points from the current forward kinematics."""
        H, V = self._joint_states(with_velocity)
        return self._end_points_from(H, V)

    def _end_points_from(self, H: np.ndarray, V: np.ndarray | None, with_points: bool = True):
        """End points p = R_j r + p_j and velocities R_j (v_j + w_j x r) from joint data (..., J, ...);
        without ``with_points`` the points are None (the velocities do not need them)."""
        idx, r = self._cap_joint_index, self._cap_offsets
        H = H[..., idx, :, :]
        R = H[..., :3, :3]
        shape = H.shape[:-3] + self._capsule_frame_ids.shape + (3,)
        points = ((R @ r[:, :, None])[..., 0] + H[..., :3, 3]).reshape(shape) if with_points else None
        if V is None:
            return points, None
        V = V[..., idx, :]  # linear, angular in the joint frame
        w = V[..., 3:]
        local = V[..., :3] + np.stack(  # v + w x r (written out: np.cross is slow on small arrays)
            [w[..., 1] * r[:, 2] - w[..., 2] * r[:, 1], w[..., 2] * r[:, 0] - w[..., 0] * r[:, 2],
             w[..., 0] * r[:, 1] - w[..., 1] * r[:, 0]], axis=-1)  # fmt: skip
        return points, (R @ local[..., None])[..., 0].reshape(shape)

    def flange_pose(self, q) -> np.ndarray:
        """Homogeneous transform (4, 4) of panda_link8 (flange) in panda_link0 [m]."""
        q = _check_vector("q", q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self._flange_id].homogeneous.copy()

    def frame_jacobian(self, q, frame: str) -> np.ndarray:
        """Jacobian (6, 7) of ``frame`` in LOCAL_WORLD_ALIGNED (linear rows first)."""
        q = _check_vector("q", q)
        fid = self.model.getFrameId(frame)
        if fid >= self.model.nframes:
            raise RobotModelError(f"unknown frame {frame!r}")
        return pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    # ----- dynamics -----------------------------------------------------------------------------------
    def rnea(self, q, dq, ddq) -> np.ndarray:
        """Joint torques [Nm] of eq. (3): M(q) ddq + C(q, dq) dq + g(q) + friction(dq)."""
        q, dq, ddq = _check_vector("q", q), _check_vector("dq", dq), _check_vector("ddq", ddq)
        return self.rnea_unchecked(q, dq, ddq)

    def rnea_unchecked(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """As ``rnea`` without input checks (float arrays of shape (7,) assumed)."""
        tau = pin.rnea(self.model, self.data, q, dq, ddq).copy()
        if self.friction != "none":
            tau += self.friction_torque(dq)
        return tau

    def rnea_batch(self, Q, dQ, ddQ) -> np.ndarray:
        """Torques [Nm] for m states, inputs and output of shape (m, 7)."""
        Q, dQ, ddQ = _check_batch("Q", Q), _check_batch("dQ", dQ), _check_batch("ddQ", ddQ)
        if not (Q.shape == dQ.shape == ddQ.shape):
            raise RobotModelError(f"batch shapes differ: {Q.shape}, {dQ.shape}, {ddQ.shape}")
        return self.rnea_batch_unchecked(Q, dQ, ddQ)

    def rnea_batch_unchecked(self, Q: np.ndarray, dQ: np.ndarray, ddQ: np.ndarray) -> np.ndarray:
        """As ``rnea_batch`` without input checks."""
        model, data = self.model, self.data
        tau = np.empty_like(Q)
        for i in range(Q.shape[0]):
            tau[i] = pin.rnea(model, data, Q[i], dQ[i], ddQ[i])
        if self.friction != "none":
            tau += self.friction_torque(dQ)
        return tau

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """Joint accelerations [rad/s^2] from torques [Nm] (ABA on tau - friction(dq))."""
        q, dq, tau = _check_vector("q", q), _check_vector("dq", dq), _check_vector("tau", tau)
        return pin.aba(self.model, self.data, q, dq, tau - self.friction_torque(dq)).copy()

    def gravity(self, q) -> np.ndarray:
        """Gravity torques g(q) [Nm]."""
        q = _check_vector("q", q)
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    @property
    def moving_mass_kg(self) -> float:
        """M of ISO/TS 15066 A.4: the mass of every body the joints move (links 1..7 with the hand), kg."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) (7, 7) [kg m^2]."""
        q = _check_vector("q", q)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T
