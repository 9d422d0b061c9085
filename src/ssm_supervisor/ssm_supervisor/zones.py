"""Protective separation distance and safety-zone radii of the three approaches (paper section 2, Table I).

ISO/TS 15066 (paper section 2.1): S_p = S_h + S_r + S_s + xi, and the safety zone of robot capsule k is a
capsule of radius r_sz,k = r_v,k + S_p,k around the same segment (paper Fig. 1). Table I:

==========  =======================  ==============  ==============================================
approach    S_h                      S_r             S_s
==========  =======================  ==============  ==============================================
1 optimal   v_h (t_r + t_s)          v_s,k t_r       int_0^t_s v_delta,k(t) dt   (eq. 4)
2 linear    v_h (t_r + t_s)          v_r t_r         int_0^t_s v_s,k(t) dt
3 static    v_h (t_r + t_s,wc)       v_r t_r         v_r t_s,wc
==========  =======================  ==============  ==============================================

with v_s,k(t) = max(|a_dot_k(t)|, |b_dot_k(t)|) the larger end-point speed of capsule k (the end points
bound the speed of every point of the segment, which moves affinely between them), evaluated at t0 + t_r
(the start of the stop) for S_r, and v_delta,k(t) = max(|a_dot_k(t) . delta|, |b_dot_k(t) . delta|)
(eq. 4), delta the unit minimum-distance direction from robot capsule k to the human capsule. Time in the
integrals runs from the start of the stop (t0 + t_r).

Approach 1 and the direction delta: delta differs per human capsule, so Approach 1 has one S_s (hence one
r_sz) per (robot capsule k, human capsule j) pair, and each pair is checked against its own radius. delta is
the direction at the cycle time (the future direction is unknown); where the two axes touch (no direction),
the unprojected speed is used. The radius reported per robot capsule is the one toward the human capsule of
the smallest zone margin (chosen in ``cycle.py``); with nobody in view it is the direction-free bound with
the unprojected speed, the radius toward a human in the least favourable direction (then S_s of
Approaches 1 and 2 coincide).

Zones valid until the next decision (``zones.valid_until_next_cycle``, a choice of this project for safety,
on by default; false gives Table I exactly). Table I covers t_r + t_s from the check, but a cycle that says
"clear" is followed by the next check one period T = 1 / ``timing.rate_hz`` later, and only that cycle can
stop the robot. ISO 13855, S = K T_total + C, with T_total the time from the sensor's frame to the robot at
rest if this cycle says "clear" and the next says "stop": frame age + T + t_r + t_s'. Hence, with the lead
time L = T + t_r (``lead_time_s``):

- S_h = v_h (L + t_s') (the frame's age is added on the human side, ``human_allowance_m``);
- S_r = the robot's own motion from the check to the start of that stop: Approach 1 the integral of its
  end-point speed along the executor's reference over [t0, t0 + L] (``lead_motion_m``), Approaches 2 and 3
  v_r L;
- S_s = the stop the next cycle would plan: t_s' and its integral from the reference state at t0 + L
  (``cycle.py`` plans it), not from this cycle's state at t0 + t_r (the robot may be accelerating).

With L = t_r and t_s' = t_s (the paper's setting) these are Table I. Approach 3 with the defaults:
r_sz = 0.125 + 1.6 (0.10 + 0.40) + 2 (0.10) + 2 (0.40) = 1.925 m (paper: 1.745 m).

Integrals: Gauss-Legendre quadrature of the end-point speeds of the stop trajectory, from the robot model
(``capsule_points_and_velocities``), split at u = t / t_s = 1/3 with half of the ``quadrature_nodes`` on each
piece. Why the split: the stop of section 2.2.1 ends where it starts, so the robot moves on and comes back;
with ddq_i = 0 every joint velocity is dq_i (1 - u)^2 (1 + 2u - 15u^2), which changes sign at u = 1/3 exactly,
where the speed has a kink (|v| of a vector through zero). A rule across the kink converges slowly (8 plain
Gauss-Legendre nodes: errors up to 4.6 mm on Test A stops); split there, each piece is smooth when
ddq_i = 0 and nearly so otherwise. Measured on stops of the Test A task (t_s 0.1-0.4 s, 72 states) against a
4001-point trapezoid rule, 8 nodes: S_s error within [-0.07, +0.03] mm unprojected and [-0.28, +0.23] mm
projected (eq. 4 has further kinks where a . delta changes sign); the test suite checks 1 mm.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ssm_supervisor.approaches import APPROACH_NUMBERS
from ssm_supervisor.capsules import ARM_SPEED_CAPSULES

# speed_scaling (issue 14) sizes its zones as Approach 1 (speed_scaling.py checks with approach "optimal");
# pfl_scaling (issue 23) too, cut where the robot is slow enough (pfl_zones.py)


class ZoneError(ValueError):
    """Zones cannot be sized: unknown approach, missing stop kinematics, bad times or shapes."""


@dataclass(frozen=True)
class ZoneParams:
    """Parameters ``zones.*``: speeds [m/s], xi [m] and the quadrature of the S_s integrals."""

    v_h_m_s: float
    v_r_m_s: float
    xi_m: float
    quadrature_nodes: int
    v_h_arm_m_s: float  # approach speed of the arm capsules (human allowance, ``human_allowance_m``)
    arm_speed_allowance: bool  # arms and hands approach at v_h_arm_m_s (False: the paper's one v_h)
    skeleton_age_allowance: bool  # the human may have moved for the skeleton's age (``human_allowance_m``)
    valid_until_next_cycle: bool  # zones cover the time to the next decision (module docstring)


def capsule_speed_m_s(params: ZoneParams, capsule_names) -> np.ndarray:
    """Approach speed bound of each human capsule (m,): v_h,arm for arms and hands, v_h for the others; v_h
    for every capsule without ``arm_speed_allowance`` (the paper, section 2.1: one human speed)."""
    arm = np.array([name in ARM_SPEED_CAPSULES for name in capsule_names], dtype=bool)
    v_arm = max(params.v_h_arm_m_s, params.v_h_m_s) if params.arm_speed_allowance else params.v_h_m_s
    return np.where(arm, v_arm, params.v_h_m_s)


@functools.lru_cache(maxsize=64)
def _capsule_speeds(params: ZoneParams, capsule_names: tuple[str, ...]) -> np.ndarray:
    """``capsule_speed_m_s`` remembered (read-only): the check asks it for every candidate of a cycle."""
    speed = capsule_speed_m_s(params, capsule_names)
    speed.setflags(write=False)
    return speed


def human_allowance_m(
    params: ZoneParams, capsule_names, lead_time_s: float, stop_time_s: float, age_s
) -> np.ndarray:
    """Extra radius [m] of each human capsule in the check ``distance < r_sz + r_h + allowance``.

    Table I's S_h = v_h (t_r + t_s) assumes every body part approaches at v_h = 1.6 m/s. The arms do not:
    a swinging wrist of a walker reaches about 2.5 m/s (README), and ISO 13855 takes K = 2000 mm/s for hands
    and arms. For an arm or hand capsule the allowance is (v_h,arm - v_h)(L + t_s) (with
    ``arm_speed_allowance``; without it v_h,arm = v_h, the paper), L the lead time of the zones (t_r, or
    T + t_r when they hold until the next cycle); with ``skeleton_age_allowance`` every capsule also gets
    v (age), the distance it may have moved since the camera frame it was seen in (ISO 13855 counts
    the detection time in the overall stopping time). ``age_s`` is one age for all, or one per capsule
    (capsules held by the tracker are older). Both leave the zones of Table I as they are and act on the
    human side of the check.
    """
    speed = _capsule_speeds(params, tuple(capsule_names))
    allowance = (speed - params.v_h_m_s) * (lead_time_s + stop_time_s)
    if params.skeleton_age_allowance:
        age = np.broadcast_to(np.asarray(age_s, dtype=float), speed.shape)
        allowance = allowance + speed * np.where(np.isfinite(age), np.maximum(age, 0.0), 0.0)
    return allowance


class CapsuleKinematics(Protocol):
    """The part of the robot model the zones need (ssm_supervisor.robot_model.PandaModel)."""

    def capsule_points_and_velocities(self, q, dq) -> tuple[np.ndarray, np.ndarray]: ...

    # optional, faster: capsule_velocities_batch(Q (m, n), dQ (m, n)) -> (m, K, 2, 3)


@dataclass(frozen=True)
class StopKinematics:
    """Capsule end-point velocities [m/s] along a stop: at its start (4, 2, 3) and at the quadrature nodes.

    ``node_velocity_m_s`` (n, 4, 2, 3) at times ``node_times_s`` (n,) after the start, with weights
    ``weights_s`` (n,) summing to the stop time.
    """

    start_velocity_m_s: np.ndarray
    node_times_s: np.ndarray
    weights_s: np.ndarray
    node_velocity_m_s: np.ndarray


@dataclass(frozen=True)
class Zones:
    """Table I terms and radii. Pairwise arrays are (k, m) for k robot and m human capsules.

    ``s_s_free_m``, ``capsule_separation_m`` and ``capsule_radius_m`` (k,) are the direction-free values
    (unprojected speed); for Approaches 2 and 3 they equal every column of the pairwise arrays.
    """

    approach: int
    stop_time_s: float
    s_h_m: float
    s_r_m: np.ndarray
    s_s_m: np.ndarray
    s_s_free_m: np.ndarray
    separation_m: np.ndarray
    radius_m: np.ndarray
    capsule_separation_m: np.ndarray
    capsule_radius_m: np.ndarray


STOP_REVERSAL_U = 1.0 / 3.0  # joint velocities of a stop with ddq_i = 0 change sign at u = 1/3


@functools.lru_cache(maxsize=16)
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (numpy's leggauss costs ~0.2 ms: computed once per n)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def gauss_legendre(start_s: float, end_s: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (n,) in [start_s, end_s] and weights (n,) of the n-point Gauss-Legendre rule."""
    x, w = _legendre(int(n))
    half = 0.5 * (float(end_s) - float(start_s))
    return float(start_s) + half * (x + 1.0), half * w


def stop_quadrature(stop_time_s: float, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights on [0, t_s]: n/2 Gauss-Legendre nodes on [0, t_s/3] and n/2 on [t_s/3, t_s]."""
    if n_nodes < 2 or n_nodes % 2:
        raise ZoneError(f"quadrature_nodes must be even and >= 2, got {n_nodes}")
    split = STOP_REVERSAL_U * float(stop_time_s)
    t1, w1 = gauss_legendre(0.0, split, n_nodes // 2)
    t2, w2 = gauss_legendre(split, stop_time_s, n_nodes // 2)
    return np.concatenate((t1, t2)), np.concatenate((w1, w2))


def stop_kinematics(model: CapsuleKinematics, trajectory, n_nodes: int) -> StopKinematics:
    """End-point velocities along ``trajectory`` (a StopTrajectory: ``state(t)``, ``stop_time_s``, ``q_i``).

    Uses ``model.capsule_velocities_batch(Q, dQ) -> (m, 4, 2, 3)`` when the model has it (one call for the
    start and all nodes), else ``capsule_points_and_velocities`` per state.
    """
    return stop_and_lead_kinematics(model, trajectory, n_nodes, None)[0]


def stop_and_lead_kinematics(
    model: CapsuleKinematics, trajectory, n_nodes: int, lead: LeadStates | None
) -> tuple[StopKinematics, np.ndarray | None]:
    """``stop_kinematics`` and, with ``lead``, the lead motion of its states (``lead_motion_m``; else None),
    from one batch of velocities (each state's the same as alone: the model computes state by state)."""
    kin, speeds = stop_and_lead_speeds(model, trajectory, n_nodes, lead)
    return kin, None if lead is None else lead.weights_s @ speeds


def stop_and_lead_speeds(
    model: CapsuleKinematics, trajectory, n_nodes: int, lead: LeadStates | None
) -> tuple[StopKinematics, np.ndarray | None]:
    """``stop_kinematics`` and, with ``lead``, the end-point speed v_s,k at each lead state ((n_L, k); else
    None): one batch of velocities, as ``stop_and_lead_kinematics``."""
    times, weights = stop_quadrature(trajectory.stop_time_s, n_nodes)
    q, dq, _ = trajectory.state(times)
    Q = np.vstack((trajectory.q_i[None], q) + (() if lead is None else (lead.q,)))
    dQ = np.vstack((trajectory.dq_i[None], dq) + (() if lead is None else (lead.dq,)))
    vel = _velocities(model, Q, dQ)
    n = times.shape[0] + 1
    speeds = None if lead is None else endpoint_speed(vel[n:])
    return StopKinematics(vel[0], times, weights, vel[1:n]), speeds


def _velocities(model: CapsuleKinematics, Q: np.ndarray, dQ: np.ndarray) -> np.ndarray:
    """End-point velocities (m, K, 2, 3) of the states (Q, dQ) (m, n): the model's batch if it has one."""
    batch = getattr(model, "capsule_velocities_batch", None)
    if batch is not None:
        return np.asarray(batch(Q, dQ), dtype=float)
    return np.stack([model.capsule_points_and_velocities(Q[i], dQ[i])[1] for i in range(Q.shape[0])])


@dataclass(frozen=True)
class LeadStates:
    """The states (q, dq, each (n, n_q)) at the n Gauss-Legendre nodes of [t0, t0 + L] along the executor's
    reference and the rule's weights (n,) [s]: the lead motion is ``weights_s`` @ v_s,k at those states."""

    weights_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray


def lead_states(state_at, t0_s: float, lead_time_s: float, n_nodes: int) -> LeadStates:
    """The states of ``lead_motion_m`` along ``state_at(t) -> (q, dq, ddq)``."""
    times, weights = gauss_legendre(t0_s, t0_s + lead_time_s, n_nodes)
    states = [state_at(t) for t in times]
    q, dq = np.stack([x[0] for x in states]), np.stack([x[1] for x in states])
    return LeadStates(weights, np.atleast_2d(q), np.atleast_2d(dq))


def lead_motion_m(model: CapsuleKinematics, state_at, t0_s: float, lead_time_s: float, n_nodes: int):
    """Distance [m] each robot capsule's end points may move over [t0, t0 + L] (k,): the integral of
    v_s,k(t) = max(|a_dot_k|, |b_dot_k|) along ``state_at(t) -> (q, dq, ddq)`` (the executor's reference),
    n-point Gauss-Legendre (the reference is a smooth quintic spline)."""
    lead = lead_states(state_at, t0_s, lead_time_s, n_nodes)
    return lead.weights_s @ endpoint_speed(_velocities(model, lead.q, lead.dq))


def endpoint_speed(velocity_m_s: np.ndarray) -> np.ndarray:
    """v_s,k = max(|a_dot_k|, |b_dot_k|): (..., k, 2, 3) -> (..., k)."""
    return np.sqrt((velocity_m_s * velocity_m_s).sum(axis=-1)).max(axis=-1)


def projected_speed(velocity_m_s: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Eq. (4), v_delta,k = max(|a_dot_k . delta_kj|, |b_dot_k . delta_kj|).

    Shapes: velocities (n, k, 2, 3), directions (k, m, 3) -> (n, k, m).
    """
    return np.abs(np.einsum("nkei,kmi->nkem", velocity_m_s, directions)).max(axis=2)


def size_zones(
    approach: str,
    params: ZoneParams,
    robot_radius_m: np.ndarray,
    lead_time_s: float,
    stop_time_s: float,
    worst_case_stop_time_s: float,
    kinematics: StopKinematics | None,
    directions: np.ndarray | None = None,
    lead_motion_m: np.ndarray | None = None,
) -> Zones:
    """S_p and r_sz of Table I for ``approach`` ("optimal", "linear_search", "static").

    ``robot_radius_m`` r_v (k,); ``lead_time_s`` L, from the check to the start of the stop (t_r in Table I,
    T + t_r for zones valid until the next cycle); ``kinematics`` the stop's end-point velocities (needed by
    Approaches 1, 2); ``directions`` (k, m, 3) unit vectors robot -> human of the m human capsules
    (Approach 1; zero rows where the axes touch); ``lead_motion_m`` (k,) Approach 1's S_r, the distance each
    capsule moves over L (None: Table I's v_s,k t_r, the stop's start speed times L). Approach 3 uses none.
    """
    number = APPROACH_NUMBERS.get(approach)
    if number is None:
        raise ZoneError(f"unknown approach {approach!r}, expected one of {tuple(APPROACH_NUMBERS)}")
    r_v = np.asarray(robot_radius_m, dtype=float)
    k = r_v.shape[0]
    d = np.zeros((k, 0, 3)) if directions is None else np.asarray(directions, dtype=float)
    if d.ndim != 3 or d.shape[0] != k or d.shape[2] != 3:
        raise ZoneError(f"directions must have shape ({k}, m, 3), got {d.shape}")
    m = d.shape[1]
    t_r, t_s, t_wc = float(lead_time_s), float(stop_time_s), float(worst_case_stop_time_s)
    if not (np.isfinite([t_r, t_s, t_wc]).all() and t_r >= 0.0 and t_s > 0.0 and t_wc > 0.0):
        raise ZoneError(f"bad times: t_r = {t_r}, t_s = {t_s}, t_s,wc = {t_wc}")
    if number == 3:
        s_h = params.v_h_m_s * (t_r + t_wc)
        s_r = np.full(k, params.v_r_m_s * t_r)
        s_s_free = np.full(k, params.v_r_m_s * t_wc)
        s_s = np.repeat(s_s_free[:, None], m, axis=1)
        return _assemble(number, t_wc, params, r_v, s_h, s_r, s_s, s_s_free)
    if kinematics is None:
        raise ZoneError(f"approach {approach!r} needs the stop's end-point velocities")
    s_h = params.v_h_m_s * (t_r + t_s)
    s_s_free = kinematics.weights_s @ endpoint_speed(kinematics.node_velocity_m_s)  # (k,)
    if number == 2:
        s_r = np.full(k, params.v_r_m_s * t_r)
        s_s = np.repeat(s_s_free[:, None], m, axis=1)
    else:
        s_r = endpoint_speed(kinematics.start_velocity_m_s) * t_r if lead_motion_m is None else lead_motion_m
        proj = projected_speed(kinematics.node_velocity_m_s, d)  # (n, k, m)
        s_s = np.einsum("n,nkm->km", kinematics.weights_s, proj)
        touching = ~(np.abs(d).sum(axis=-1) > 0.0)  # no direction: unprojected speed (conservative)
        s_s = np.where(touching, s_s_free[:, None], s_s)
    return _assemble(number, t_s, params, r_v, s_h, s_r, s_s, s_s_free)


def _assemble(number, t_s, params, r_v, s_h, s_r, s_s, s_s_free) -> Zones:
    """S_p = S_h + S_r + S_s + xi and r_sz = r_v + S_p, pairwise and direction-free."""
    sep = s_h + s_r[:, None] + s_s + params.xi_m
    sep_free = s_h + s_r + s_s_free + params.xi_m
    return Zones(
        approach=number,
        stop_time_s=float(t_s),
        s_h_m=float(s_h),
        s_r_m=s_r,
        s_s_m=s_s,
        s_s_free_m=s_s_free,
        separation_m=sep,
        radius_m=r_v[:, None] + sep,
        capsule_separation_m=sep_free,
        capsule_radius_m=r_v + sep_free,
    )
