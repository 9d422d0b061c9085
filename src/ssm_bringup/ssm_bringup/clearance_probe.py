"""The study's fine clearance check: the robot capsules at the measured configuration of a tick against the
participant's *true* body at that same instant (the walker model, not the possibly late or noisy camera frame).

Two human models: the supervisor's six capsules (head, trunk, arms; paper section 3.2, the radii of the
parameter file; with hands when the parameters have them) from the true keypoints, which is the definition of
the study's contact target, and the walker's 17 body-surface capsules (with hands, legs and feet, which the
six capsules do not cover), reported for information. A contact is a human capsule overlapping a robot
capsule (clearance < 0) while any joint speed exceeds 1e-3 rad/s (``fluency_logger.metrics.contacts``); a
violation is one that ``fluency_logger.contact_rule`` says is (for Approach 5, faster than the body region's
permissible speed, or any with the head; for Approaches 1-4, every contact).
"""

from __future__ import annotations

import numpy as np

from fluency_logger.contact_rule import contact_speed_ratio, violation_gap_m
from human_tracker.sources import SyntheticSource
from ssm_bringup.cell_loop import ContactSample
from ssm_supervisor.body_regions import capsule_limits
from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES, human_capsules
from ssm_supervisor.distances import closest_points
from ssm_supervisor.params import SupervisorParams
from ssm_supervisor.robot_model import RobotModel
from ssm_supervisor.zones import endpoint_speed

BODY = len(HUMAN_CAPSULE_NAMES)  # the supervisor's capsules (hands included), then the walker's surface


def permissible_speeds(params: SupervisorParams, model, capsule_names) -> np.ndarray | None:
    """v_perm [m/s] of each of ``capsule_names`` for Approach 5 (``body_regions``); None for Approaches 1-4
    (the strict rule of ``fluency_logger.contact_rule``)."""
    if params.approach != "pfl_scaling":
        return None
    return np.asarray(capsule_limits(params.contact, float(model.moving_mass_kg)).of(capsule_names)[1])


def robot_speeds(model, q: list[np.ndarray], dq: list[np.ndarray]) -> np.ndarray:
    """End-point speed v_k [m/s] of every robot capsule at the n states (n, k) (one kinematics batch)."""
    return endpoint_speed(np.asarray(model.capsule_velocities_batch(np.stack(q), np.stack(dq)), dtype=float))


class ClearanceProbe:
    """Human-robot clearance [m] at given instants: robot capsules at q against the true human body.

    Two human models: the supervisor's six capsules (``ssm_supervisor.capsules``, radii of the parameter file)
    from the walker's true keypoints, and the walker's 17 body-surface capsules (``human_tracker.body``).
    Clearance = axis distance - r_robot - r_human, minimum over all pairs and people. The true bodies are
    computed in vectorised chunks of ``chunk`` check instants (the instants are multiples of ``period_s``).
    """

    def __init__(self, source: SyntheticSource, model: RobotModel, params: SupervisorParams, period_s: float):
        self.walkers = source.walkers
        self.model = model
        self.capsule_params = params.capsules
        self.r_robot = np.asarray(model.capsule_radius_m, dtype=float)
        self.period_s = float(period_s)
        self.chunk = 200
        self.v_perm = permissible_speeds(params, model, HUMAN_CAPSULE_NAMES)  # (BODY,) or None
        self._cache: dict[int, tuple] = {}

    def _chunk(self, c: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per person for the instants of chunk ``c``: segments (n, 6 + 17, 2, 3) (the six capsules, NaN where
        one is invalid, then the surface), radii (23,), and the mask (n, 23) of usable segments."""
        if c not in self._cache:
            t = (c * self.chunk + np.arange(self.chunk)) * self.period_s
            people = []
            for w in self.walkers:
                b = w.state(t)
                hum = human_capsules(b.keypoints_m, np.ones(b.keypoints_m.shape[:2]), self.capsule_params)
                six = np.full((len(t), BODY, 2, 3), np.nan)
                radii = np.zeros(BODY)
                for j, (pid, name) in enumerate(zip(hum.person_ids, hum.names, strict=True)):
                    k = HUMAN_CAPSULE_NAMES.index(name)
                    six[pid, k], radii[k] = hum.segments_m[j], hum.radii_m[j]
                segments = np.concatenate([six, b.capsules_m], axis=1)
                usable = np.isfinite(segments).all(axis=(2, 3))
                people.append(
                    (
                        np.where(usable[..., None, None], segments, 0.0),
                        np.concatenate([radii, b.capsule_radii_m]),
                        usable,
                    )
                )
            self._cache = {c: people}  # one chunk at a time: instants only move forward
        return self._cache[c]

    def clearances(
        self, ticks: list[int], dt_s: float, q: list[np.ndarray], dq: list[np.ndarray]
    ) -> ContactSample:
        """The supervisor's capsules' clearance (n,), the surface's (n,) [m] and the contact rule's figures
        (``ContactSample``) for the robot at ``q[i]``, ``dq[i]`` at tick ``ticks[i]``.

        One ``closest_points`` call for all n instants: every robot capsule of every instant against every
        human capsule of every instant, of which the n diagonal blocks (same instant) are used.
        """
        n = len(ticks)
        robot = np.concatenate([self.model.capsule_points(qi) for qi in q])  # (K n, 2, 3)
        six_out, surf_out = np.full(n, np.inf), np.full(n, np.inf)
        viol_out, ratio_out = np.full(n, np.inf), np.zeros(n)
        speed = robot_speeds(self.model, q, dq)[:, :, None]  # (n, K, 1), K robot capsules
        idx = [divmod(int(round(t * dt_s / self.period_s)), self.chunk) for t in ticks]
        for p in range(len(self.walkers)):
            people = [self._chunk(c)[p] for c, _ in idx]
            segments = np.concatenate([people[i][0][r] for i, (_, r) in enumerate(idx)])  # (23n, 2, 3)
            usable = np.stack([people[i][2][r] for i, (_, r) in enumerate(idx)])  # (n, 23)
            radii = people[0][1]
            k = self.r_robot.shape[0]
            d = closest_points(robot, segments).distance_m.reshape(n, k, n, -1)
            d = d[np.arange(n), :, np.arange(n), :]  # (n, K, 23): each instant against itself
            pair_gap = d - self.r_robot[None, :, None] - radii[None, None, :]  # (n, K, 23)
            gap = np.where(usable[:, None, :], pair_gap, np.inf).min(axis=1)  # (n, 23)
            body = np.where(usable[:, None, :BODY], pair_gap[:, :, :BODY], np.inf)  # (n, K, BODY)
            six_out = np.minimum(six_out, gap[:, :BODY].min(axis=1))
            surf_out = np.minimum(surf_out, gap[:, BODY:].min(axis=1))
            flat = body.reshape(n, -1)
            pair_speed = np.broadcast_to(speed, body.shape).reshape(n, -1)
            v_perm = None if self.v_perm is None else np.tile(self.v_perm, k)
            viol_out = np.minimum(viol_out, violation_gap_m(flat, pair_speed, v_perm))
            ratio_out = np.maximum(ratio_out, contact_speed_ratio(flat, pair_speed, v_perm))
        return ContactSample(six_out, surf_out, viol_out, ratio_out)
