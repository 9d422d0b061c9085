"""CasADi-symbolic inverse dynamics (RNEA) of a robot model (``robot_model``), with the friction of eq. (3).

The PyPI ``pin`` wheel has no CasADi bindings, so the recursive Newton-Euler algorithm is written here on the
model's own data (joint placements, revolute joint axes z_i, spatial inertias), in the spatial-vector form of
Featherstone, Rigid Body Dynamics Algorithms (2008), table 5.1, with 3-vector blocks:

forward pass, body i with parent p, joint placement (R_i, p_i) composed with Rot(z_i, q_i) (Rodrigues), z = z_i:
    w_i = R_i^T w_p + z dq_i,                          v_i = R_i^T (v_p + w_p x p_i)
    al_i = R_i^T al_p + z ddq_i + w_i x z dq_i,         a_i = R_i^T (a_p + al_p x p_i) + v_i x z dq_i
    (a_0 = -gravity: the gravity trick)
    h_i = (I_c w + m c x (v + w x c), m (v + w x c))   (momentum about the body origin)
    f_i = I_i (al_i, a_i) + (w_i x h_ang + v_i x h_lin, w_i x h_lin)
backward pass: tau_i = z . n_i, and the parent accumulates (R_i n_i + p_i x R_i f_i, R_i f_i).

``tests/test_casadi_dynamics.py`` checks it against ``pinocchio.rnea`` to 1e-9.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ssm_supervisor.robot_model import RobotModel, RobotModelError

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def _joint_axis(joint) -> np.ndarray:
    """The unit axis of a revolute joint in its own frame (RX, RY, RZ, or unaligned); else RobotModelError."""
    name = joint.shortname()
    if name in _AXES:
        return np.array(_AXES[name])
    if name == "JointModelRevoluteUnaligned":
        return np.asarray(joint.extract().axis, dtype=float)
    raise RobotModelError(f"casadi RNEA supports revolute joints only, got {name}")


def _rotation(axis: np.ndarray, c, s):
    """Rotation by the angle with cosine c and sine s about the unit ``axis`` (Rodrigues)."""
    K = ca.DM([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return ca.DM.eye(3) + s * K + (1 - c) * ca.mtimes(K, K)


def rnea_expression(model: RobotModel, q, dq, ddq):
    """Symbolic joint torques (n x 1) [Nm], rigid body plus the model's friction, for CasADi q, dq, ddq."""
    pm = model.model
    axes = [None] + [_joint_axis(pm.joints[i]) for i in range(1, pm.njoints)]
    n = pm.nv
    g = -np.asarray(pm.gravity.linear)
    w, v, al, a, R_list, p_list = {}, {}, {}, {}, {}, {}
    w[0], v[0], al[0], a[0] = ca.DM.zeros(3), ca.DM.zeros(3), ca.DM.zeros(3), ca.DM(g)
    fn, ff = {}, {}
    for i in range(1, n + 1):
        par = pm.parents[i]
        place = pm.jointPlacements[i]
        z = ca.DM(axes[i])
        R = ca.mtimes(ca.DM(place.rotation), _rotation(axes[i], ca.cos(q[i - 1]), ca.sin(q[i - 1])))
        p = ca.DM(place.translation)
        Rt = R.T
        w[i] = ca.mtimes(Rt, w[par]) + z * dq[i - 1]
        v[i] = ca.mtimes(Rt, v[par] + ca.cross(w[par], p))
        al[i] = ca.mtimes(Rt, al[par]) + z * ddq[i - 1] + ca.cross(w[i], z * dq[i - 1])
        a[i] = ca.mtimes(Rt, a[par] + ca.cross(al[par], p)) + ca.cross(v[i], z * dq[i - 1])
        inertia = pm.inertias[i]
        m, c, Ic = inertia.mass, ca.DM(inertia.lever), ca.DM(inertia.inertia)
        vc = v[i] + ca.cross(w[i], c)
        h_lin = m * vc
        h_ang = ca.mtimes(Ic, w[i]) + ca.cross(c, h_lin)
        ac = a[i] + ca.cross(al[i], c)
        ff[i] = m * ac + ca.cross(w[i], h_lin)
        fn[i] = ca.mtimes(Ic, al[i]) + ca.cross(c, m * ac) + ca.cross(w[i], h_ang) + ca.cross(v[i], h_lin)
        R_list[i], p_list[i] = R, p
    tau = [None] * n
    for i in range(n, 0, -1):
        tau[i - 1] = ca.dot(ca.DM(axes[i]), fn[i])
        par = pm.parents[i]
        if par > 0:
            Rf = ca.mtimes(R_list[i], ff[i])
            fn[par] = fn[par] + ca.mtimes(R_list[i], fn[i]) + ca.cross(p_list[i], Rf)
            ff[par] = ff[par] + Rf
    return ca.vertcat(*tau) + friction_expression(model, dq)


def friction_expression(model: RobotModel, dq):
    """Symbolic friction torque (n x 1) [Nm] of ``model.friction`` (see robot_model)."""
    if model.friction == "none":
        return ca.DM.zeros(model.nq)
    fp = model.friction_params
    if model.friction == "viscous_coulomb":
        return ca.DM(fp["F_v"]) * dq + ca.DM(fp["f_c"]) * ca.sign(dq)
    phi1, phi2, phi3 = (ca.DM(fp[k]) for k in ("phi1", "phi2", "phi3"))
    return phi1 / (1 + ca.exp(-phi2 * (dq + phi3))) - phi1 / (1 + ca.exp(-phi2 * phi3))


def rnea_function(model: RobotModel, name: str = "rnea") -> ca.Function:
    """CasADi Function (q, dq, ddq) -> tau, each n x 1, built on SX (fast to evaluate and differentiate)."""
    q, dq, ddq = (ca.SX.sym(s, model.nq) for s in ("q", "dq", "ddq"))
    return ca.Function(name, [q, dq, ddq], [rnea_expression(model, q, dq, ddq)], ["q", "dq", "ddq"], ["tau"])
