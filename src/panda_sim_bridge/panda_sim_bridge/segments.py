"""Pieces of the executor's reference, each a function of task time t [s] on the executor's clock.

- ``NominalSegment``: the task at rate 1, s(t) = s_start + (t - t_start)  (mode "running").
- ``ResumeSegment``: the re-timed path of ``retiming.ResumeRamp`` from rest  (mode "resuming").
- ``StopSegment``: a stop quintic of sec. 2.2.1 from its start state back to rest at q_i  (mode "stopping").
- ``HoldSegment``: at rest at a fixed position  (modes "stopped", "done", "error").

Every segment evaluates (q, dq, ddq) for an array of times at once, so the executor can produce a block of
1 kHz commands with a few vectorised operations. ``nominal_time(t)`` is the nominal time s the segment
stands for at t (for a stop: the s_i where it started, which is where it comes to rest).
"""

from __future__ import annotations

import math

import numpy as np

from panda_sim_bridge.retiming import ResumeRamp, ramp
from panda_sim_bridge.tasks import Task
from ssm_supervisor.quintic import Quintic

RUNNING = "running"
STOPPING = "stopping"
STOPPED = "stopped"
RESUMING = "resuming"
DONE = "done"
ERROR = "error"
MODES = (RUNNING, STOPPING, STOPPED, RESUMING, DONE, ERROR)  # index = ssm_interfaces/TaskStatus.STATE_*
MOVING = (RUNNING, RESUMING)


class NominalSegment:
    """The nominal task at rate ds/dt = 1 from nominal time ``s_start`` at task time ``t_start``."""

    mode = RUNNING

    def __init__(self, task: Task, t_start: float, s_start: float):
        self.task, self.t_start, self.s_start = task, float(t_start), float(s_start)
        self.t_end = self.t_start + max(task.duration_s - self.s_start, 0.0)

    def nominal_time(self, t: float) -> float:
        return self.s_start + (t - self.t_start)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.task.evaluate(self.s_start + (t - self.t_start), order=2)


class ResumeSegment:
    """Resume along the path from rest at ``ramp.s_start``; ends when ds/dt = 1 or at the task end."""

    mode = RESUMING

    def __init__(self, task: Task, t_start: float, resume: ResumeRamp):
        self.task, self.t_start, self.ramp = task, float(t_start), resume
        self.t_end = self.t_start + self._time_to_reach(task.duration_s)

    def _time_to_reach(self, s_target: float) -> float:
        """Time from the ramp start at which s reaches ``s_target`` (bisection; ramp duration if never)."""
        r = self.ramp
        if r.s_end <= s_target:
            return r.duration_s
        lo, hi = 0.0, 1.0  # s - s_start = T sigma(tau) is increasing in tau
        goal = s_target - r.s_start
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if ramp(np.array(mid), r.duration_s)[0] < goal:
                lo = mid
            else:
                hi = mid
        return hi * r.duration_s

    @property
    def reaches_end(self) -> bool:
        return self.ramp.s_end >= self.task.duration_s

    def nominal_time(self, t: float) -> float:
        return float(self.ramp.scaling(np.array([t - self.t_start]))[0][0])

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.ramp.joint_motion(self.task, t - self.t_start, order=2)


class StopSegment:
    """A stop quintic started at ``t_start``; the robot rests at q_i = quintic(0), nominal time ``s_hold``."""

    mode = STOPPING

    def __init__(self, t_start: float, quintic: Quintic, s_hold: float, source: str):
        self.t_start, self.quintic, self.s_hold, self.source = float(t_start), quintic, float(s_hold), source
        self.t_end = self.t_start + quintic.duration_s

    @property
    def q_rest(self) -> np.ndarray:
        return self.quintic.coeffs[0].copy()

    def nominal_time(self, t: float) -> float:
        return self.s_hold

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.quintic.state(t - self.t_start)


class HoldSegment:
    """At rest at ``q`` from ``t_start`` on (never ends by itself)."""

    t_end = math.inf

    def __init__(self, mode: str, t_start: float, q: np.ndarray, s: float, waiting: bool = False):
        self.mode, self.t_start, self.q, self.s, self.waiting = (
            mode,
            float(t_start),
            np.array(q, float),
            float(s),
            waiting,
        )

    def nominal_time(self, t: float) -> float:
        return self.s

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = np.shape(t)[0]
        z = np.zeros((n, self.q.shape[0]))
        return np.tile(self.q, (n, 1)), z, z.copy()
