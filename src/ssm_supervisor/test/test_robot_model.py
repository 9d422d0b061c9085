"""Tests of ssm_supervisor.robot_model: limits, kinematics against the modified DH table, dynamics."""

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ssm_supervisor.robot_description import load_description
from ssm_supervisor.robot_model import (
    JointLimits,
    PandaModel,
    RobotModelError,
    build_reduced_model,
    load_limits,
)

JOINT_NAMES = load_description("panda").joint_names


def load_panda_data() -> dict:
    """The Panda's description file, as written."""
    return yaml.safe_load(load_description("panda").path.read_text())


# Modified (Craig) DH of the Panda, Franka docs (docs/parameters.md "Franka Emika Panda"): (a, d, alpha) per joint, then the flange.
MDH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
]
FLANGE_D = 0.107


def mdh(a, d, alpha, theta):
    """T = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_frames(q):
    """Frames 1..7 and the flange in the base, from the DH table."""
    T = np.eye(4)
    out = []
    for (a, d, alpha), th in zip(MDH, q, strict=True):
        T = T @ mdh(a, d, alpha, th)
        out.append(T.copy())
    out.append(T @ mdh(0.0, FLANGE_D, 0.0, 0.0))
    return out


@pytest.fixture(scope="module")
def model():
    return PandaModel()


def random_q(rng, limits, n):
    return rng.uniform(limits.q_min, limits.q_max, size=(n, 7))


def test_limits_table_ii():
    lim = load_limits()
    assert lim.tau_max.tolist() == [87.0] * 4 + [12.0] * 3
    assert lim.dddq_max[1] == 3750.0
    assert lim.q_max[3] == -0.0698
    s = lim.scaled(0.8)
    assert np.allclose(s.dq_max, 0.8 * lim.dq_max)
    assert np.allclose(s.dtau_max, 800.0)
    assert np.array_equal(s.q_min, lim.q_min) and np.array_equal(s.q_max, lim.q_max)
    assert isinstance(s, JointLimits)
    with pytest.raises(ValueError):
        lim.scaled(float("nan"))


def test_joint_names_are_the_urdf_arm_chain(model):
    """JOINT_NAMES are the URDF's revolute joints, a serial chain from the base in that order; the URDF's
    other joints (the fingers) are the ones the reduced model locks."""
    import example_robot_data

    full = example_robot_data.load("panda").model
    revolute = [
        full.names[j] for j in range(1, full.njoints) if full.joints[j].shortname().startswith("JointModelR")
    ]
    assert tuple(revolute) == JOINT_NAMES
    assert [full.parents[full.getJointId(name)] for name in JOINT_NAMES] == list(range(7))
    assert set(full.names[1:]) - set(JOINT_NAMES) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_names_and_sizes(model):
    assert model.joint_names == JOINT_NAMES  # panda.yaml agrees with the URDF's chain
    assert model.nq == 7 and model.model.nq == 7 and model.capsule_count == 4
    assert tuple(model.model.names[1:]) == JOINT_NAMES


def test_fk_matches_modified_dh(model):
    rng = np.random.default_rng(0)
    for q in random_q(rng, model.limits, 20):
        frames = dh_frames(q)
        pin.framesForwardKinematics(model.model, model.data, q)
        for i in range(7):
            oMf = model.data.oMf[model.model.getFrameId(f"panda_link{i + 1}")]
            assert np.allclose(oMf.homogeneous, frames[i], atol=1e-12)
        assert np.allclose(model.flange_pose(q), frames[7], atol=1e-12)


def test_capsule_points_definition(model):
    rng = np.random.default_rng(1)
    for q in random_q(rng, model.limits, 10):
        F = dh_frames(q)
        P = model.capsule_points(q)
        assert P.shape == (4, 2, 3)
        assert np.allclose(P[0, 0], 0.0) and np.allclose(P[0, 1], [0, 0, 0.333])
        assert np.allclose(P[1, 0], F[1][:3, 3]) and np.allclose(P[1, 1], F[3][:3, 3])
        assert np.allclose(P[2, 0], F[3][:3, 3] + F[3][:3, :3] @ [-0.0825, 0, 0])
        assert np.allclose(P[2, 1], F[4][:3, 3])
        assert np.allclose(P[3, 0], F[6][:3, 3])
        assert np.allclose(P[3, 1], F[7][:3, 3] + 0.2 * F[7][:3, 2])


def test_capsule_velocities_finite_differences(model):
    rng = np.random.default_rng(2)
    h = 1e-6
    for q in random_q(rng, model.limits, 10):
        dq = rng.uniform(-2, 2, 7)
        P, V = model.capsule_points_and_velocities(q, dq)
        assert np.allclose(P, model.capsule_points(q))
        fd = (model.capsule_points(q + h * dq) - model.capsule_points(q - h * dq)) / (2 * h)
        assert np.allclose(V, fd, atol=1e-7)


def test_frame_jacobian_consistent_with_velocity(model):
    q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.7, 0.5])
    dq = np.linspace(-1, 1, 7)
    _, V = model.capsule_points_and_velocities(q, dq)
    J = model.frame_jacobian(q, "capsule4_b")
    assert np.allclose(J[:3] @ dq, V[3, 1])


@pytest.mark.parametrize("inertials", ["urdf", "gaz"])
def test_rnea_matches_pinocchio_without_friction(inertials):
    m = PandaModel(friction="none", inertials=inertials)
    data = m.model.createData()
    rng = np.random.default_rng(3)
    for q in random_q(rng, m.limits, 10):
        dq, ddq = rng.uniform(-2, 2, 7), rng.uniform(-10, 10, 7)
        assert np.allclose(m.rnea(q, dq, ddq), pin.rnea(m.model, data, q, dq, ddq), atol=1e-12)
        assert np.allclose(m.gravity(q), m.rnea(q, np.zeros(7), np.zeros(7)), atol=1e-12)


@pytest.mark.parametrize("friction", ["none", "viscous_coulomb", "gaz"])
def test_forward_dynamics_inverts_rnea(friction):
    m = PandaModel(friction=friction)
    rng = np.random.default_rng(4)
    for q in random_q(rng, m.limits, 10):
        dq, ddq = rng.uniform(-2, 2, 7), rng.uniform(-10, 10, 7)
        tau = m.rnea(q, dq, ddq)
        assert np.allclose(m.forward_dynamics(q, dq, tau), ddq, atol=1e-8)
    Q = random_q(rng, m.limits, 5)
    dQ, ddQ = rng.uniform(-2, 2, (5, 7)), rng.uniform(-5, 5, (5, 7))
    batch = m.rnea_batch(Q, dQ, ddQ)
    assert np.allclose(batch, [m.rnea(*x) for x in zip(Q, dQ, ddQ, strict=True)], atol=1e-12)


def test_friction_models():
    dq = np.array([0.5, -0.5, 1.0, -1.0, 0.2, -0.2, 0.0])
    none, vc, gaz = (PandaModel(friction=f) for f in ("none", "viscous_coulomb", "gaz"))
    assert np.all(none.friction_torque(dq) == 0.0)
    fr = load_panda_data()["friction"]
    expected = np.asarray(fr["viscous_coulomb"]["F_v"]) * dq + np.asarray(
        fr["viscous_coulomb"]["f_c"]
    ) * np.sign(dq)
    assert np.allclose(vc.friction_torque(dq), expected)
    g = gaz.friction_torque(dq)
    assert g[6] == pytest.approx(0.0, abs=1e-15)  # zero at rest by construction
    assert np.all(np.sign(g[:6]) == np.sign(dq[:6]))  # dissipative: tau_f dq >= 0


def test_viscous_coulomb_values_are_the_fit_of_the_gaz_sigmoid():
    fr = load_panda_data()["friction"]
    p1, p2, p3 = (np.asarray(fr["gaz"][k]) for k in ("phi1", "phi2", "phi3"))
    dq_max = load_limits().dq_max
    for i in range(7):
        dq = np.linspace(-dq_max[i], dq_max[i], 2001)
        dq = dq[dq != 0.0]
        y = p1[i] / (1 + np.exp(-p2[i] * (dq + p3[i]))) - p1[i] / (1 + np.exp(-p2[i] * p3[i]))
        coef = np.linalg.lstsq(np.c_[dq, np.sign(dq)], y, rcond=None)[0]
        assert coef[0] == pytest.approx(fr["viscous_coulomb"]["F_v"][i], rel=1e-3)
        assert coef[1] == pytest.approx(fr["viscous_coulomb"]["f_c"][i], rel=1e-3)


def test_inertials_urdf_vs_gaz():
    urdf, gaz = build_reduced_model("urdf"), build_reduced_model("gaz")
    g = load_panda_data()["identified_inertials"]
    # links 2..6 identical, link 1 differs only in the COM z (URDF -0.04762 m, Gaz 0)
    for j in range(2, 7):
        assert np.allclose(urdf.inertias[j].matrix(), gaz.inertias[j].matrix())
    assert urdf.inertias[1].lever[2] == pytest.approx(-0.04762)
    assert gaz.inertias[1].lever[2] == 0.0
    assert urdf.inertias[1].mass == gaz.inertias[1].mass == pytest.approx(g["mass"][0])
    # body 7: Gaz link 7 (0.735522 kg) + hand 0.73 kg + fingers 2 x 0.015 kg, same in both modes
    assert urdf.inertias[7].mass == pytest.approx(0.735522 + 0.73 + 0.03)
    assert np.allclose(urdf.inertias[7].matrix(), gaz.inertias[7].matrix())


def test_bad_input_raises(model):
    with pytest.raises(RobotModelError):
        model.capsule_points(np.zeros(6))
    with pytest.raises(RobotModelError):
        model.rnea(np.full(7, np.nan), np.zeros(7), np.zeros(7))
    with pytest.raises(RobotModelError):
        model.capsule_points_and_velocities(np.zeros(7), np.array([np.inf] + [0.0] * 6))
    with pytest.raises(RobotModelError):
        model.rnea_batch(np.zeros((3, 7)), np.zeros((3, 7)), np.zeros((2, 7)))
    with pytest.raises(RobotModelError):
        PandaModel(friction="stribeck")
    with pytest.raises(RobotModelError):
        PandaModel(inertials="cad")


def test_capsule_velocities_batch(model):
    rng = np.random.default_rng(5)
    Q = random_q(rng, model.limits, 6)
    dQ = rng.uniform(-2, 2, (6, 7))
    batch = model.capsule_velocities_batch(Q, dQ)
    assert batch.shape == (6, 4, 2, 3)
    for i in range(6):
        assert np.allclose(batch[i], model.capsule_points_and_velocities(Q[i], dQ[i])[1], atol=1e-14)
    with pytest.raises(RobotModelError):
        model.capsule_velocities_batch(Q, dQ[:5])


def test_views_of_pinocchio_buffers_give_the_accessors_values_bit_for_bit(model):
    """The kinematics read Pinocchio's joint buffers through numpy views (``_pinocchio_views``): the same
    bits as the per-joint accessors, also for a pickled or copied model (its own Data)."""
    import copy
    import pickle

    accessors = PandaModel()
    accessors._joint_views()
    accessors._views = None  # the per-joint accessors (the fallback)
    assert model._joint_views() is not None
    rng = np.random.default_rng(7)
    for k in (1, 2, 9, 17):
        Q, dQ = random_q(rng, model.limits, k), rng.uniform(-2, 2, (k, 7))
        fast = model.capsule_velocities_batch(Q, dQ)
        assert fast.tobytes() == accessors.capsule_velocities_batch(Q, dQ).tobytes()
        for a, b in zip(
            model.capsule_points_and_velocities(Q[0], dQ[0]),
            accessors.capsule_points_and_velocities(Q[0], dQ[0]),
            strict=True,
        ):
            assert a.tobytes() == b.tobytes()
        assert model.capsule_points(Q[-1]).tobytes() == accessors.capsule_points(Q[-1]).tobytes()
    for other in (pickle.loads(pickle.dumps(model)), copy.deepcopy(model)):
        assert other.capsule_velocities_batch(Q, dQ).tobytes() == fast.tobytes()
