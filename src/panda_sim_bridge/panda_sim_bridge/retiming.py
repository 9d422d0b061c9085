"""Resume after a stop: a smooth re-timing of the nominal path from rest back to the nominal speed.

After a stop of paper sec. 2.2.1 the robot rests at q_i = q_n(s_i), a point of the nominal path q_n(s) at
nominal time s_i. It resumes along the same path with a time scaling s(t), t in [0, T] from the resume start:

    s(t) = s_i + T sigma(tau),  tau = t / T,  sigma(tau) = 5/2 tau^4 - 3 tau^5 + tau^6
    ds/dt = 10 tau^3 - 15 tau^4 + 6 tau^5                (the quintic "smoothstep" from 0 to 1)
    d2s/dt2 = (30 tau^2 - 60 tau^3 + 30 tau^4) / T       (max 15 / (8 T) at tau = 1/2)
    d3s/dt3 = (60 tau - 180 tau^2 + 120 tau^3) / T^2     (max 10 / (sqrt(3) T^2) at tau = 1/2 -+ sqrt(3)/6)

ds/dt, d2s/dt2 and d3s/dt3 are 0 at tau = 0 (rest, as the stop left the robot) and ds/dt = 1, d2s/dt2 =
d3s/dt3 = 0 at tau = 1, where the nominal task continues at rate 1 from s_i + T / 2. The commanded joint
motion follows from the chain rule (' = d/ds of the nominal path):

    dq = q' ds,  ddq = q'' ds^2 + q' d2s,  dddq = q''' ds^3 + 3 q'' ds d2s + q' d3s

so position, velocity, acceleration and jerk are continuous at the end of the ramp, and position, velocity
and acceleration at its start (the jerk may step there, from the stop's final jerk to 0).

Duration rule: the smallest T >= ``min_duration_s`` of the sequence min_duration_s * growth^k for which the
sampled ramp (1 ms) meets every Table II limit times ``safety_factor`` (velocity, acceleration, jerk, and,
with a robot model, torque and torque rate by inverse dynamics). The authors' lab code restarts with a new
rest-to-rest quintic of duration max(15 dq / (8 v_peak), sqrt(10 dq / (sqrt(3) a_peak))), at least 0.5 s
(docs/parameters.md, "Supervisory controller", "restart after a stop"): the same peak formulas for a quintic, and the same 0.5 s floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panda_sim_bridge.tasks import Task
from ssm_supervisor.robot_model import JointLimits

MIN_DURATION_S = 0.5  # lab code stop_trajectory.py: restart quintic of at least 0.5 s (docs/parameters.md)
SAFETY_FACTOR = 0.8  # lab code toll = 0.8 on every limit (docs/parameters.md)
SAMPLE_S = 0.001  # check the ramp at the 1 kHz command rate


def ramp(tau: np.ndarray, duration_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(s - s_i, ds/dt, d2s/dt2, d3s/dt3) of the ramp at normalised times tau in [0, 1] (clamped)."""
    u = np.clip(tau, 0.0, 1.0)
    u2 = u * u
    u3 = u2 * u
    T = float(duration_s)
    pos = T * u2 * u2 * (2.5 - 3.0 * u + u2)
    vel = u3 * (10.0 - 15.0 * u + 6.0 * u2)
    acc = u2 * (30.0 - 60.0 * u + 30.0 * u2) / T
    jerk = u * (60.0 - 180.0 * u + 120.0 * u2) / (T * T)
    return pos, vel, acc, jerk


@dataclass(frozen=True)
class ResumeRamp:
    """The resume of one stop: from rest at nominal time ``s_start`` [s], ``duration_s`` [s] long."""

    s_start: float
    duration_s: float

    @property
    def s_end(self) -> float:
        """Nominal time reached at the end of the ramp: s_i + T / 2."""
        return self.s_start + 0.5 * self.duration_s

    def scaling(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, ds/dt, d2s/dt2, d3s/dt3) at times ``t_s`` [s] from the resume start."""
        pos, vel, acc, jerk = ramp(np.asarray(t_s, dtype=float) / self.duration_s, self.duration_s)
        return self.s_start + pos, vel, acc, jerk

    def joint_motion(self, task: Task, t_s: np.ndarray, order: int = 2) -> tuple[np.ndarray, ...]:
        """(q, dq, ddq[, dddq]), each (m, n), of the re-timed path at ``t_s`` [s] from the resume start."""
        s, sd, sdd, sddd = self.scaling(t_s)
        derivs = task.evaluate(s, order=max(order, 2))
        q, q1, q2 = derivs[0], derivs[1], derivs[2]
        sd_, sdd_ = sd[:, None], sdd[:, None]
        dq = q1 * sd_
        ddq = q2 * sd_**2 + q1 * sdd_
        if order < 3:
            return q, dq, ddq
        dddq = derivs[3] * sd_**3 + 3.0 * q2 * sd_ * sdd_ + q1 * sddd[:, None]
        return q, dq, ddq, dddq


@dataclass(frozen=True)
class RampCheck:
    """Result of planning a resume: the ramp, whether it meets the limits, and the binding limit."""

    ramp: ResumeRamp
    feasible: bool
    binding: str  # the limit with the highest use at the chosen duration, e.g. "acceleration joint 5 (41 %)"


def limit_use(task: Task, candidate: ResumeRamp, limits: JointLimits, model=None) -> tuple[float, str]:
    """Highest ratio |value| / limit over the ramp sampled at 1 ms, and which limit it is."""
    n = max(int(np.ceil(candidate.duration_s / SAMPLE_S)), 2)
    t = np.linspace(0.0, candidate.duration_s, n + 1)
    q, dq, ddq, dddq = candidate.joint_motion(task, t, order=3)
    ratios = [
        ("velocity", np.abs(dq) / limits.dq_max),
        ("acceleration", np.abs(ddq) / limits.ddq_max),
        ("jerk", np.abs(dddq) / limits.dddq_max),
    ]
    if model is not None:
        tau = model.rnea_batch_unchecked(q, dq, ddq)
        ratios.append(("torque", np.abs(tau) / limits.tau_max))
        ratios.append(("torque rate", np.abs(np.diff(tau, axis=0)) / (t[1] - t[0]) / limits.dtau_max))
    best, name = -1.0, ""
    for what, r in ratios:
        k = np.unravel_index(int(np.argmax(r)), r.shape)
        if r[k] > best:
            best, name = float(r[k]), f"{what} joint {k[1] + 1}"
    return best, name


def plan_resume(
    task: Task,
    s_start: float,
    limits: JointLimits,
    model=None,
    min_duration_s: float = MIN_DURATION_S,
    safety_factor: float = SAFETY_FACTOR,
    growth: float = 1.25,
    max_duration_s: float = 10.0,
) -> RampCheck:
    """The shortest ramp of the duration rule (module docstring) that keeps every sampled value within
    ``safety_factor`` x Table II; if none up to ``max_duration_s`` does, the longest, marked infeasible."""
    duration = float(min_duration_s)
    while True:
        candidate = ResumeRamp(float(s_start), duration)
        use, binding = limit_use(task, candidate, limits, model)
        label = f"{binding} ({100.0 * use:.0f} % of Table II)"
        if use <= safety_factor:
            return RampCheck(candidate, True, label)
        if duration * growth > max_duration_s:
            return RampCheck(candidate, False, label)
        duration *= growth
