"""Zones that allow a permitted contact (Approach 5, ``pfl_scaling``: SSM with power and force limiting).

Approach 1's zones with the lead time (``zones`` docstring) guarantee that the robot is at rest before the
human can reach it: the human's reach S_h = v_h (L + t_s') and the robot's sweep S_r + S_s cover the whole
time from the check to the end of the stop the next cycle would plan (L = T + t_r). Power and force
limiting (ISO/TS 15066 5.5.5, Annex A; ``body_regions``) allows a contact with body region j while the
robot's contact point moves at most v_perm,j. So a pair (robot capsule k, human capsule j) needs the zone
only until capsule k is slow enough for region j, and no longer:

    t_perm,kj = sup { t in [0, L + t_s'] : v_k(t) > (1 - margin) v_perm,j }   (0 when the set is empty)

with v_k(t) = max(|a_dot_k(t)|, |b_dot_k(t)|) the larger end-point speed of capsule k (the speed magnitude,
which bounds the speed of every point of the segment; not the projection on the human direction), t from
the check at t0 over the lead motion [0, L] (along the executor's reference, or the candidate's of
Approach 4's search) and then the stop. A contact before t0 + t_perm is excluded by the zone

    S_p,kj = v_j t_perm,kj + int_0^t_perm,kj v_k,delta(t) dt + xi

(v_j: v_h, and the arms' v_h,arm through the human allowance, as Approach 1; the integrand the unprojected
speed over the lead, as Approach 1's S_r, and eq. 4's projected speed over the stop, as its S_s); a contact
after t0 + t_perm is at a speed of at most v_perm,j (that is what t_perm means), so it is permitted. The
next cycle either stops (the stop integrated here) or passes its own check, so the guarantee carries on
from cycle to cycle as Approach 1's does.

A region with v_perm = 0 (the head) gets t_perm = L + t_s' and Approach 1's zone exactly, whatever the speeds; v_perm = 0 for
every region gives Approach 4 exactly (the same floats: the full pairs take Approach 1's values). A robot
slower than v_perm everywhere over the horizon needs no zone beyond xi.

Sampling. The speeds are known at the quadrature nodes x_i of the two integrals (Gauss-Legendre on the
lead, 4 + 4 nodes split at t_s' / 3 on the stop, ``zones``), whose cumulative weights c_i cut the horizon
into cells [c_(i-1), c_i], each holding its node (the separation theorem of Gauss quadrature). With i the
last node faster than (1 - margin) v_perm, t_perm is the next node x_(i+1) (the first one measured slow
enough; the horizon's end when i is the last), and the integral is the sum of the cells up to and including
that node's, which cover [0, c_(i+1)], beyond t_perm. After t_perm every node is at most (1 - margin)
v_perm; ``contact.speed_margin`` covers the speed between two such nodes: its default bounds the largest
ratio of the speed between two nodes to the larger of the two, measured on the study's stops and lead
motions (src/ssm_supervisor/README.md, "Approach 5"; ``test_pfl_zones``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_supervisor.zones import StopKinematics, Zones, endpoint_speed, gauss_legendre, projected_speed


@dataclass(frozen=True)
class PflZones(Zones):
    """Approach 1's ``Zones`` cut at t_perm per pair (module docstring). ``permitted_time_s`` (k, m) is
    t_perm,kj from the check [s]; ``permissible_speed_m_s`` (m,) v_perm,j; ``pair_s_h_m`` (k, m) v_h t_perm."""

    permitted_time_s: np.ndarray = None  # type: ignore[assignment]
    permissible_speed_m_s: np.ndarray = None  # type: ignore[assignment]
    pair_s_h_m: np.ndarray = None  # type: ignore[assignment]


@dataclass(frozen=True)
class HorizonSpeeds:
    """End-point speeds v_k (N, k) [m/s] at the nodes ``node_s`` (N,) [s] of the horizon [0, L + t_s'] (the
    lead's, then the stop's), the distance each node's cell adds (N, k, m) [m] (weight x speed; over the stop
    the projected speed of eq. 4) and the horizon's end ``end_s`` (L + t_s')."""

    speed_m_s: np.ndarray
    node_s: np.ndarray
    distance_m: np.ndarray
    end_s: float


def horizon_speeds(
    lead_time_s: float,
    stop_time_s: float,
    lead_weights_s: np.ndarray | None,
    lead_speed_m_s: np.ndarray,
    kinematics: StopKinematics,
    directions: np.ndarray,
) -> HorizonSpeeds:
    """The horizon of one check: the lead motion ``lead_speed_m_s`` ((n_L, k) at the Gauss-Legendre nodes of
    weights ``lead_weights_s``; or (k,) a constant speed over [0, L] when ``lead_weights_s`` is None) and the
    stop's ``kinematics`` (of ``stop_time_s``: the horizon ends at L + t_s', the float Approach 1 uses);
    ``directions`` (k, m, 3) robot -> human (zero rows where the axes touch: unprojected)."""
    lead = float(lead_time_s)
    if lead_weights_s is None:  # one cell, its node at its end (a constant speed)
        lead_speed = np.asarray(lead_speed_m_s, dtype=float)[None, :]
        lead_w, lead_nodes = np.array([lead]), np.array([lead])
    else:
        lead_speed, lead_w = np.asarray(lead_speed_m_s, dtype=float), np.asarray(lead_weights_s, dtype=float)
        lead_nodes = gauss_legendre(0.0, lead, lead_w.shape[0])[0]
    stop_speed = endpoint_speed(kinematics.node_velocity_m_s)  # (n, k)
    d = np.asarray(directions, dtype=float)
    proj = projected_speed(kinematics.node_velocity_m_s, d)  # (n, k, m)
    touching = ~(np.abs(d).sum(axis=-1) > 0.0)
    proj = np.where(touching[None], stop_speed[:, :, None], proj)
    m = d.shape[1]
    distance = np.concatenate(
        (
            np.repeat((lead_w[:, None] * lead_speed)[:, :, None], m, axis=2),
            kinematics.weights_s[:, None, None] * proj,
        )
    )
    nodes = np.concatenate((lead_nodes, lead + np.asarray(kinematics.node_times_s, dtype=float)))
    return HorizonSpeeds(np.concatenate((lead_speed, stop_speed)), nodes, distance, lead + float(stop_time_s))


def permitted_times(horizon: HorizonSpeeds, limit_m_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t_perm (k, m) [s], index (k, m) of the node at t_perm: N when it is the horizon's end) of the module
    docstring: the node after the last one where v_k > limit_j (``limit_m_s`` (m,), the margin applied); the
    first node (t_perm = its time) when no node is faster (the robot is slow enough from the start)."""
    faster = horizon.speed_m_s[:, :, None] > np.asarray(limit_m_s, dtype=float)[None, None, :]  # (N, k, m)
    n = faster.shape[0]
    first_slow = np.where(faster.any(axis=0), n - np.argmax(faster[::-1], axis=0), 0)  # last fast + 1
    times = np.append(horizon.node_s, horizon.end_s)
    return times[first_slow], first_slow


def cut_zones(
    full: Zones,
    horizon: HorizonSpeeds,
    permissible_speed_m_s: np.ndarray,
    speed_margin: float,
    v_h_m_s: float,
    xi_m: float,
    robot_radius_m: np.ndarray,
) -> PflZones:
    """Approach 1's zones ``full`` (sized over the same horizon) cut at t_perm per pair (module docstring).

    Pairs whose last fast node is the horizon's last keep ``full``'s values bit for bit (t_perm = L + t_s').
    """
    v_perm = np.asarray(permissible_speed_m_s, dtype=float)
    t_perm, first_slow = permitted_times(horizon, (1.0 - float(speed_margin)) * v_perm)
    n = horizon.speed_m_s.shape[0]
    upto = np.arange(n)[:, None, None] <= first_slow[None]  # (N, k, m): the cells up to t_perm's node
    swept = (horizon.distance_m * upto).sum(axis=0)  # (k, m)
    # the regions without contact (v_perm = 0) keep Approach 1's zone even for a robot at rest throughout
    whole = (first_slow == n) | (v_perm <= 0.0)[None, :]
    t_perm = np.where(whole, horizon.end_s, t_perm)
    s_h = np.where(whole, full.s_h_m, v_h_m_s * t_perm)
    sep = np.where(whole, full.separation_m, s_h + swept + xi_m)
    r_v = np.asarray(robot_radius_m, dtype=float)
    return PflZones(
        approach=5,
        stop_time_s=full.stop_time_s,
        s_h_m=full.s_h_m,
        s_r_m=full.s_r_m,
        s_s_m=full.s_s_m,
        s_s_free_m=full.s_s_free_m,
        separation_m=sep,
        radius_m=np.where(whole, full.radius_m, r_v[:, None] + sep),
        capsule_separation_m=full.capsule_separation_m,
        capsule_radius_m=full.capsule_radius_m,
        permitted_time_s=t_perm,
        permissible_speed_m_s=v_perm,
        pair_s_h_m=s_h,
    )
