"""Table I of the paper for each approach, on hand-computed cases, and the accuracy of the S_s quadrature."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import PAPER_TEST_A_WAYPOINTS, SEGMENT_TIME_S, FakeCapsuleModel, load

from ssm_supervisor.quintic import Quintic
from ssm_supervisor.robot_description import load_description
from ssm_supervisor.stop_trajectory import StopTrajectory
from ssm_supervisor.zones import (
    StopKinematics,
    ZoneError,
    endpoint_speed,
    lead_motion_m,
    lead_states,
    projected_speed,
    size_zones,
    stop_and_lead_kinematics,
    stop_kinematics,
    stop_quadrature,
)

T_R, T_S, T_WC = 0.05, 0.2, 0.4


@pytest.fixture(scope="module")
def params():
    return load()


def constant_kinematics(t_s: float = T_S) -> StopKinematics:
    """Every capsule: end a moves at (1, 0, 0) m/s, end b at (0, 2, 0) m/s, during the whole stop."""
    v = np.zeros((4, 2, 3))
    v[:, 0] = [1.0, 0.0, 0.0]
    v[:, 1] = [0.0, 2.0, 0.0]
    times, weights = stop_quadrature(t_s, 8)
    return StopKinematics(v, times, weights, np.repeat(v[None], 8, axis=0))


def directions() -> np.ndarray:
    """Three human capsules in the directions x, y and (0.6, 0.8, 0), and one touching (no direction)."""
    d = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])
    return np.repeat(d[None], 4, axis=0)


def zones(params, approach, **kw):
    r_v = load_description(params.robot).capsule_radius_m
    args = dict(kinematics=constant_kinematics(), directions=directions())
    args.update(kw)
    return size_zones(approach, params.zones, r_v, T_R, T_S, T_WC, args["kinematics"], args["directions"])


def test_approach_3_static_radius_is_1_745(params):
    """docs/parameters.md "Supervisory controller": r_v + v_h (t_r + t_s,wc) + v_r t_r + v_r t_s,wc + xi = 1.745 m (paper: 1.75 m)."""
    p = params
    z = size_zones(
        "static",
        p.zones,
        load_description(p.robot).capsule_radius_m,
        p.timing.reaction_time_s,
        0.123,  # t_s of the strategy is irrelevant to Approach 3
        p.stop_time.t_s_wc_s,
        None,
        directions(),
    )
    assert z.capsule_radius_m == pytest.approx([1.745] * 4, abs=1e-12)
    assert z.radius_m == pytest.approx(np.full((4, 4), 1.745), abs=1e-12)
    assert z.s_h_m == pytest.approx(0.72) and z.s_r_m == pytest.approx([0.1] * 4)
    assert z.s_s_m == pytest.approx(np.full((4, 4), 0.8)) and z.stop_time_s == 0.4


def test_approach_1_projected_per_pair(params):
    z = zones(params, "optimal")
    s_h = 1.6 * (T_R + T_S)  # 0.40
    s_r = 2.0 * T_R  # v_s,k = max(|a_dot|, |b_dot|) = 2 m/s at t0 + t_r
    s_s = np.array([1.0, 2.0, 1.6, 2.0]) * T_S  # eq. 4 per direction; touching -> unprojected 2 m/s
    assert z.approach == 1 and z.s_h_m == pytest.approx(s_h)
    assert z.s_r_m == pytest.approx([s_r] * 4)
    np.testing.assert_allclose(z.s_s_m, np.tile(s_s, (4, 1)), atol=1e-12)
    np.testing.assert_allclose(z.separation_m, s_h + s_r + np.tile(s_s, (4, 1)), atol=1e-12)
    np.testing.assert_allclose(z.radius_m, 0.125 + z.separation_m, atol=1e-12)
    # direction-free bound: the unprojected speed (worst direction)
    np.testing.assert_allclose(z.capsule_radius_m, 0.125 + s_h + s_r + 2.0 * T_S, atol=1e-12)
    assert z.radius_m[0, 0] == pytest.approx(0.825)


def test_approach_1_s_r_uses_speed_at_stop_start(params):
    kin = constant_kinematics()
    start = np.zeros((4, 2, 3))
    start[2, 1] = [0.0, 0.0, -0.5]  # only the forearm's end b moves at t0 + t_r
    z = zones(params, "optimal", kinematics=replace(kin, start_velocity_m_s=start))
    assert z.s_r_m == pytest.approx([0.0, 0.0, 0.5 * T_R, 0.0])


def test_approach_2_unprojected(params):
    z = zones(params, "linear_search")
    s_p = 1.6 * (T_R + T_S) + 2.0 * T_R + 2.0 * T_S  # S_r = v_r t_r; S_s = max end-point speed x t_s
    assert z.approach == 2
    np.testing.assert_allclose(z.separation_m, np.full((4, 4), s_p), atol=1e-12)
    np.testing.assert_allclose(z.capsule_radius_m, 0.125 + s_p, atol=1e-12)
    assert z.capsule_radius_m[0] == pytest.approx(1.025)


def test_xi_and_radii_added(params):
    p = replace(params.zones, xi_m=0.1)
    r_v = np.array([0.1, 0.2, 0.3, 0.4])
    z = size_zones("linear_search", p, r_v, T_R, T_S, T_WC, constant_kinematics(), directions())
    np.testing.assert_allclose(z.capsule_radius_m, r_v + 0.9 + 0.1, atol=1e-12)


def test_no_humans_gives_direction_free_radius(params):
    z = zones(params, "optimal", directions=np.zeros((4, 0, 3)))
    assert z.radius_m.shape == (4, 0)
    np.testing.assert_allclose(z.capsule_radius_m, 0.125 + 0.4 + 0.1 + 0.4, atol=1e-12)


def test_robot_at_rest(params):
    kin = constant_kinematics()
    rest = StopKinematics(np.zeros((4, 2, 3)), kin.node_times_s, kin.weights_s, np.zeros((8, 4, 2, 3)))
    z = zones(params, "optimal", kinematics=rest)
    np.testing.assert_allclose(z.radius_m, 0.125 + 1.6 * (T_R + T_S), atol=1e-12)


def test_errors(params):
    with pytest.raises(ZoneError, match="unknown approach"):
        zones(params, "fast")
    with pytest.raises(ZoneError, match="end-point velocities"):
        zones(params, "optimal", kinematics=None)
    with pytest.raises(ZoneError, match="directions"):
        zones(params, "optimal", directions=np.zeros((3, 2, 3)))
    r_v = load_description(params.robot).capsule_radius_m
    with pytest.raises(ZoneError, match="bad times"):
        size_zones("static", params.zones, r_v, T_R, float("nan"), T_WC, None)
    with pytest.raises(ZoneError, match="even"):
        stop_quadrature(0.2, 7)


def test_projected_speed_eq4():
    v = np.zeros((1, 1, 2, 3))
    v[0, 0, 0] = [3.0, 0.0, 4.0]
    v[0, 0, 1] = [0.0, -1.0, 0.0]
    d = np.array([[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]])
    np.testing.assert_allclose(projected_speed(v, d), [[[4.0, 1.0]]])
    np.testing.assert_allclose(endpoint_speed(v), [[5.0]])


def test_quadrature_weights():
    t, w = stop_quadrature(0.3, 8)
    assert w.sum() == pytest.approx(0.3) and np.all((t > 0) & (t < 0.3))
    assert (t < 0.1).sum() == 4
    # exact for polynomials of degree <= 7 on each piece
    assert w @ t**7 == pytest.approx(0.3**8 / 8)


def test_stop_kinematics_with_fake_model():
    model = FakeCapsuleModel()
    q_i = np.zeros(7)
    dq_i = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    traj = StopTrajectory.plan(q_i, dq_i, np.zeros(7), 0.3)
    kin = stop_kinematics(model, traj, 8)
    assert kin.node_velocity_m_s.shape == (8, 4, 2, 3)
    np.testing.assert_allclose(kin.start_velocity_m_s[3, 1], [2.0, 0.0, 0.0])  # (1 + k) dq[:3], k = 3
    # int_0^t_s |dq(t)| dt = |dq_i| t_s int_0^1 |A'(u)| du = |dq_i| t_s 2 A(1/3), A(1/3) = 16/81
    s_s = kin.weights_s @ endpoint_speed(kin.node_velocity_m_s)
    expected = np.array([1, 2, 3, 4]) * 0.5 * 0.3 * 2 * 16 / 81
    np.testing.assert_allclose(s_s, expected, rtol=1e-12)


def test_quadrature_accuracy_on_test_a_stops():
    """8 split Gauss-Legendre nodes vs a 2001-point trapezoid rule: S_s within 1 mm on real stops."""
    from ssm_supervisor.robot_model import PandaModel

    model = PandaModel()
    rng = np.random.default_rng(0)
    d = rng.normal(size=(4, 3, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    W = PAPER_TEST_A_WAYPOINTS
    for seg, t_nom, t_s in ((0, 1.25, 0.4), (1, 0.4, 0.2), (2, 2.0, 0.3)):
        state = Quintic.rest_to_rest(W[seg], W[seg + 1], SEGMENT_TIME_S).state(t_nom)
        traj = StopTrajectory.plan(*state, t_s)
        kin = stop_kinematics(model, traj, 8)
        t = np.linspace(0.0, t_s, 2001)
        q, dq, _ = traj.state(t)
        V = np.stack([model.capsule_points_and_velocities(q[i], dq[i])[1] for i in range(t.shape[0])])
        ref_free = np.trapezoid(endpoint_speed(V), t, axis=0)
        ref_proj = np.trapezoid(projected_speed(V, d), t, axis=0)
        free = kin.weights_s @ endpoint_speed(kin.node_velocity_m_s)
        proj = np.einsum("n,nkm->km", kin.weights_s, projected_speed(kin.node_velocity_m_s, d))
        assert np.abs(free - ref_free).max() < 1e-3
        assert np.abs(proj - ref_proj).max() < 1e-3
        assert ref_free.max() > 0.02  # the stops do move (the test is not vacuous)


def test_stop_and_lead_kinematics_in_one_batch_are_those_computed_apart():
    """The cycle computes the lead motion's velocities with the stop's, in one batch: bit for bit
    ``stop_kinematics`` and ``lead_motion_m`` apart."""
    from ssm_supervisor.reference import ReferenceWindow
    from ssm_supervisor.robot_model import PandaModel

    model, W = PandaModel(), PAPER_TEST_A_WAYPOINTS
    seg = Quintic.rest_to_rest(W[0], W[1], SEGMENT_TIME_S)
    times = 0.9 + 0.005 * np.arange(30)
    ref = ReferenceWindow(times, *seg.state(times))
    traj = StopTrajectory.plan(*ref.state_at(0.95), 0.25)
    kin, motion = stop_and_lead_kinematics(model, traj, 8, lead_states(ref.state_at, 0.9, 0.1, 8))
    alone = stop_kinematics(model, traj, 8)
    for name in ("start_velocity_m_s", "node_times_s", "weights_s", "node_velocity_m_s"):
        assert getattr(kin, name).tobytes() == getattr(alone, name).tobytes()
    assert motion.tobytes() == lead_motion_m(model, ref.state_at, 0.9, 0.1, 8).tobytes()
    assert motion.max() > 0.0 and stop_and_lead_kinematics(model, traj, 8, None)[1] is None
