"""A robot arm's kinematics of the capsule end points and its inverse dynamics, from its description.

``RobotModel(description)`` builds one robot from its description folder (``robot_description``, format in
docs/robots.md): Pinocchio loads the URDF (example-robot-data's, or the folder's own file) and
``pinocchio.buildReducedModel`` locks every joint that is not in ``joint_names`` at its neutral position (the
Panda's two finger joints: closed), leaving the n arm joints. The locked bodies' inertials become part of the
body of the last joint. ``PandaModel`` is the name of the Panda's description (the paper's robot).

Inertials (``inertials=``, default the description's ``default_inertials``):
- ``"urdf"``: as loaded (for the Panda the franka_ros inertials. They equal Gaz et al. (RA-L 2019) for links
  1..7 except the centre of mass of link 1, whose z is -0.04762 m in the URDF and 0 in Gaz et al.; the URDF's
  body 7 also carries the 0.73 kg hand and the two 0.015 kg fingers, 1.4955 kg in all);
- the description's identified set (the Panda's ``"gaz"``, its default): its masses, centres of mass and
  inertias on links 1..n, plus the URDF's fixed bodies merged into the last joint (the Panda's hand and
  fingers), so that the payload stays the same.

Friction (``friction=``), added to the rigid-body torque of RNEA (paper eq. 3), where the description has it:
- ``"none"``: no friction (the authors' lab code);
- ``"viscous_coulomb"``: tau_f = F_v dq + f_c sign(dq) (paper eq. 3; the Panda's F_v, f_c are fitted to the
  Gaz sigmoid, see its description);
- ``"gaz"``: tau_f = phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3)) (Gaz et al. 2019).

Capsule end points are extra Pinocchio operational frames, so one forward-kinematics pass gives both their
positions and their linear velocities (frame velocity in LOCAL_WORLD_ALIGNED, i.e. J(q) dq). The joint
placements and velocities are read through numpy views of Pinocchio's own buffers (``_pinocchio_views``: one
copy per pass instead of two accessor calls per joint, the same values), where their layout allows it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ssm_supervisor.robot_description import (
    DEFAULT_ROBOT,
    DescriptionError,
    JointLimits,
    RobotDescription,
    load_description,
)

__all__ = [
    "FRICTION_MODELS",
    "JointLimits",
    "PandaModel",
    "RobotModel",
    "RobotModelError",
    "build_reduced_model",
    "load_limits",
]

FRICTION_MODELS = ("none", "viscous_coulomb", "gaz")


class RobotModelError(ValueError):
    """Bad input to the robot model: wrong array size, NaN or inf, unknown option."""


def load_limits(robot: str | Path | RobotDescription = DEFAULT_ROBOT) -> JointLimits:
    """The joint limits of a robot's description (the Panda's: Table II)."""
    return load_description(robot).limits


def _identified_inertia(identified: dict, k: int) -> pin.Inertia:
    """Identified spatial inertia of link k+1 in its joint frame (the Panda's: Gaz et al., modified DH)."""
    ixx, ixy, ixz, iyy, iyz, izz = identified["inertia"][k]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return pin.Inertia(float(identified["mass"][k]), np.asarray(identified["com"][k], dtype=float), inertia)


def _payload_of_joint(model: pin.Model, joint: int) -> pin.Inertia:
    """Sum of the inertials of the fixed bodies merged into ``joint`` (the Panda's hand and fingers)."""
    total = pin.Inertia.Zero()
    for frame in model.frames:
        if frame.parentJoint == joint and frame.inertia.mass > 0.0:
            total = total + frame.placement.act(frame.inertia)
    return total


def _full_model(description: RobotDescription) -> pin.Model:
    """The URDF's whole model (example-robot-data's or the folder's file)."""
    where = description.path
    file = description.urdf_file()
    if file is not None:
        try:
            return pin.buildModelFromUrdf(str(file))
        except (RuntimeError, ValueError) as exc:
            raise DescriptionError(f"{where}: urdf.file: cannot be loaded ({exc})") from exc
    import example_robot_data  # heavy import (meshes lookup), done once per model
    from example_robot_data.robots_loader import ROBOTS

    name = description.urdf["example_robot_data"]
    if name not in ROBOTS:
        raise DescriptionError(f"{where}: urdf.example_robot_data: no robot {name!r} in example-robot-data")
    try:
        return example_robot_data.load(name).model
    except (OSError, RuntimeError, ValueError) as exc:
        raise DescriptionError(
            f"{where}: urdf.example_robot_data: {name!r} cannot be loaded ({exc})"
        ) from exc


def build_reduced_model(
    inertials: str | None = None, description: str | Path | RobotDescription = DEFAULT_ROBOT
) -> pin.Model:
    """The robot's n-joint model (other joints locked at neutral) with the chosen inertials."""
    d = load_description(description)
    inertials = d.default_inertials if inertials is None else inertials
    if inertials not in d.inertial_models:
        raise RobotModelError(f"inertials must be one of {d.inertial_models} for {d.name}, got {inertials!r}")
    full = _full_model(d)
    missing = [n for n in d.joint_names if n not in full.names]
    if missing:
        raise DescriptionError(f"{d.path}: joint_names: the URDF has no joint {missing[0]!r}")
    locked = [full.getJointId(n) for n in full.names[1:] if n not in d.joint_names]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    if tuple(model.names[1:]) != d.joint_names or model.nq != d.nq:
        raise DescriptionError(
            f"{d.path}: joint_names: must list the URDF's joints in its order, {list(model.names[1:])}"
        )
    model.gravity.linear = np.array([0.0, 0.0, -d.gravity_m_s2])
    if inertials != "urdf":
        last = model.njoints - 1
        payload = _payload_of_joint(model, last)
        for k in range(d.nq):
            model.inertias[k + 1] = _identified_inertia(d.identified_inertials, k)
        model.inertias[last] = model.inertias[last] + payload
    return model


def _check_vector(name: str, x, n: int) -> np.ndarray:
    """x as a finite float array of shape (n,), else RobotModelError."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n,):
        raise RobotModelError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotModelError(f"{name} contains NaN or inf: {arr}")
    return arr


def _check_batch(name: str, x, n: int) -> np.ndarray:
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
    None when the buffers are not laid out so (then ``RobotModel`` reads joint by joint). One copy of each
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


class RobotModel:
    """Kinematics and dynamics of a robot arm from its description (see the module docstring for options).

    ``nq`` joints, ``capsule_count`` capsules (``capsule_names``, radii ``capsule_radius_m``), limits
    ``limits``. Not thread-safe: one Pinocchio Data per instance.
    """

    def __init__(
        self,
        description: str | Path | RobotDescription = DEFAULT_ROBOT,
        friction: str = "none",
        inertials: str | None = None,
    ):
        d = load_description(description)
        if friction not in FRICTION_MODELS:
            raise RobotModelError(f"friction must be one of {FRICTION_MODELS}, got {friction!r}")
        if friction != "none" and friction not in d.friction:
            offered = ("none", *d.friction)
            raise RobotModelError(f"friction {friction!r}: the {d.name} description offers {offered}")
        self.description = d
        self.name = d.name
        self.friction = friction
        self.inertials = d.default_inertials if inertials is None else inertials
        self.limits: JointLimits = d.limits
        self.joint_names: tuple[str, ...] = d.joint_names
        self.nq: int = d.nq
        self.model: pin.Model = build_reduced_model(self.inertials, d)
        self.capsule_names: tuple[str, ...] = d.capsule_names
        self.capsule_count: int = len(d.capsules)
        self.capsule_radius_m: np.ndarray = d.capsule_radius_m
        self.base_frame: str = d.base_frame
        self._capsule_frame_ids = self._add_capsule_frames(d)
        frames = [self.model.frames[int(f)] for f in self._capsule_frame_ids.ravel()]
        self._cap_joints = sorted({f.parentJoint for f in frames})  # joints carrying capsule end points
        self._cap_joint_index = np.array([self._cap_joints.index(f.parentJoint) for f in frames])
        self._cap_offsets = np.array([f.placement.translation for f in frames])  # in the joint frame [m]
        self._flange_id = self._frame_id(d.flange_frame, "flange_frame")
        self._frame_id(d.base_frame, "base_frame")
        self.data: pin.Data = self.model.createData()
        zero = np.zeros(self.nq)
        fr = d.friction
        self._fv = fr.get("viscous_coulomb", {}).get("F_v", zero)
        self._fc = fr.get("viscous_coulomb", {}).get("f_c", zero)
        self._phi1, self._phi2, self._phi3 = (
            fr.get("gaz", {}).get(k, zero) for k in ("phi1", "phi2", "phi3")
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
    def _frame_id(self, frame: str, field: str) -> int:
        """The id of a URDF frame the description names, else DescriptionError naming the field."""
        fid = self.model.getFrameId(frame)
        if fid >= self.model.nframes:
            raise DescriptionError(f"{self.description.path}: {field}: the URDF has no frame {frame!r}")
        return fid

    def _add_capsule_frames(self, d: RobotDescription) -> np.ndarray:
        """Adds frames ``capsule<k>_a`` / ``_b`` (k = 1..K); returns their ids, shape (K, 2)."""
        ids = np.zeros((len(d.capsules), 2), dtype=int)
        for k, cap in enumerate(d.capsules):
            for j, (end, spec) in enumerate((("a", cap.a), ("b", cap.b))):
                parent_id = self._frame_id(spec.frame, f"capsules[{k}].{end}.frame")
                parent = self.model.frames[parent_id]
                offset = pin.SE3(np.eye(3), np.asarray(spec.translation_m, dtype=float))
                frame = pin.Frame(
                    f"capsule{k + 1}_{end}", parent.parentJoint, parent_id, parent.placement * offset,
                    pin.FrameType.OP_FRAME,
                )  # fmt: skip
                ids[k, j] = self.model.addFrame(frame, False)
        return ids

    # ----- friction -----------------------------------------------------------------------------------
    def friction_torque(self, dq: np.ndarray) -> np.ndarray:
        """Friction torque [Nm] of the configured model at joint velocities ``dq`` (shape (n,) or (m, n))."""
        if self.friction == "none":
            return np.zeros_like(dq)
        if self.friction == "viscous_coulomb":
            return self._fv * dq + self._fc * np.sign(dq)
        return self._phi1 / (1.0 + np.exp(-self._phi2 * (dq + self._phi3))) - self._gaz_offset

    # ----- kinematics ---------------------------------------------------------------------------------
    def capsule_points(self, q) -> np.ndarray:
        """End points a_k, b_k of the K robot capsules in the base frame [m], shape (K, 2, 3)."""
        q = _check_vector("q", q, self.nq)
        pin.forwardKinematics(self.model, self.data, q)
        return self._end_points(False)[0]

    def capsule_points_and_velocities(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """End points [m] and their linear velocities [m/s] in the base frame, each (K, 2, 3).

        One forward-kinematics pass (positions and velocities); an end point fixed at offset r in the frame
        of joint j moves with R_j (v_j + w_j x r), (v_j, w_j) the joint's spatial velocity in its frame:
        the linear rows of the LOCAL_WORLD_ALIGNED frame Jacobian times dq.
        """
        q = _check_vector("q", q, self.nq)
        dq = _check_vector("dq", dq, self.nq)
        pin.forwardKinematics(self.model, self.data, q, dq)
        return self._end_points(True)

    def capsule_velocities_batch(self, Q, dQ) -> np.ndarray:
        """End-point velocities [m/s] for m states, (m, K, 2, 3) (used by the zones' S_s integrals)."""
        Q, dQ = _check_batch("Q", Q, self.nq), _check_batch("dQ", dQ, self.nq)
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
        """Homogeneous transform (4, 4) of the flange frame in the base frame [m]."""
        q = _check_vector("q", q, self.nq)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self._flange_id].homogeneous.copy()

    def frame_jacobian(self, q, frame: str) -> np.ndarray:
        """Jacobian (6, n) of ``frame`` in LOCAL_WORLD_ALIGNED (linear rows first)."""
        q = _check_vector("q", q, self.nq)
        fid = self.model.getFrameId(frame)
        if fid >= self.model.nframes:
            raise RobotModelError(f"unknown frame {frame!r}")
        return pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    # ----- dynamics -----------------------------------------------------------------------------------
    def rnea(self, q, dq, ddq) -> np.ndarray:
        """Joint torques [Nm] of eq. (3): M(q) ddq + C(q, dq) dq + g(q) + friction(dq)."""
        q, dq, ddq = (
            _check_vector("q", q, self.nq),
            _check_vector("dq", dq, self.nq),
            _check_vector("ddq", ddq, self.nq),
        )
        return self.rnea_unchecked(q, dq, ddq)

    def rnea_unchecked(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """As ``rnea`` without input checks (float arrays of shape (n,) assumed)."""
        tau = pin.rnea(self.model, self.data, q, dq, ddq).copy()
        if self.friction != "none":
            tau += self.friction_torque(dq)
        return tau

    def rnea_batch(self, Q, dQ, ddQ) -> np.ndarray:
        """Torques [Nm] for m states, inputs and output of shape (m, n)."""
        Q, dQ, ddQ = (
            _check_batch("Q", Q, self.nq),
            _check_batch("dQ", dQ, self.nq),
            _check_batch("ddQ", ddQ, self.nq),
        )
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
        q, dq, tau = (
            _check_vector("q", q, self.nq),
            _check_vector("dq", dq, self.nq),
            _check_vector("tau", tau, self.nq),
        )
        return pin.aba(self.model, self.data, q, dq, tau - self.friction_torque(dq)).copy()

    def gravity(self, q) -> np.ndarray:
        """Gravity torques g(q) [Nm]."""
        q = _check_vector("q", q, self.nq)
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    @property
    def moving_mass_kg(self) -> float:
        """M of ISO/TS 15066 A.4: the mass of every body the joints move (links 1..n with the tool), kg."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) (n, n) [kg m^2]."""
        q = _check_vector("q", q, self.nq)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T


class PandaModel(RobotModel):
    """The Franka Emika Panda (the paper's robot): ``RobotModel("panda")``."""

    def __init__(self, friction: str = "none", inertials: str | None = None):
        super().__init__("panda", friction, inertials)
