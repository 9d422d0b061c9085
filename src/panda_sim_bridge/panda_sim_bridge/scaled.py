"""The task at a path-time rate alpha(t) in [0, 1]: the executor's speed override (issue 14).

``ScaledSegment`` follows the nominal path q_n(s) with s(t) and alpha(t) = ds/dt of an
``ssm_supervisor.time_scaling.AlphaTransition`` (mode "running"):

    q = q_n(s),  dq = q_n' alpha,  ddq = q_n'' alpha^2 + q_n' alpha_dot          (' = d/ds)

The bounds on alpha_dot and alpha_ddot (``ScalingLimits``) are chosen so that this stays within 0.8 x Table II
on both tasks (``DEFAULT_LIMITS``, tested at the worst instants). Stops from a scaled state are planned from
the commanded (q, dq, ddq) as from any other segment; at alpha = 0 the robot rests on the path, still
"running" (a slow-down is not a stop: R-STOPS does not count it).
"""

from __future__ import annotations

import numpy as np

from panda_sim_bridge.segments import RUNNING
from panda_sim_bridge.tasks import Task
from ssm_supervisor.time_scaling import AlphaTransition, ScalingLimits

# Bounds of the override's motion, from the limits (test_scaling.py recomputes the headroom and checks both
# tasks at their worst instants):
# - acceleration: |q''| alpha^2 + |q'| |alpha_dot| <= 0.8 ddq_max needs |alpha_dot| <= 7.44 1/s on Test A
#   (9.44 on Test B; min over the path of (0.8 ddq_max - |q''|) / |q'|): 6.0 1/s is 81 % of that, and a full
#   1 -> 0 slow-down takes 15 / (8 x 6) = 0.31 s (the slow-down option of speed_scaling is that long);
# - jerk and torque rate: q' alpha_ddot adds to the jerk and M q' alpha_ddot to the torque rate; at
#   100 1/s^2 the worst instant of either task stays far below 0.8 Table II jerk and torque rate (tested),
#   and the acceleration-bound duration sqrt(10 / (sqrt(3) 100)) = 0.24 s stays below the rate-bound 0.31 s;
# - torque: gravity dominates (about 62 % of Table II at the worst instant, whatever alpha).
DEFAULT_LIMITS = ScalingLimits(rate_max_1_s=6.0, accel_max_1_s2=100.0)


class ScaledSegment:
    """The task at the rate of ``transition`` from its start (``transition.s_start_s`` at its t_start)."""

    mode = RUNNING

    def __init__(self, task: Task, transition: AlphaTransition):
        self.task, self.transition = task, transition
        self.t_start = transition.t_start_s
        self.s_start = transition.s_start_s
        self.t_end = transition.time_to_reach(task.duration_s)

    def nominal_time(self, t: float) -> float:
        return float(self.transition.path_time(t))

    def alpha_state(self, t: float) -> tuple[float, float, float]:
        """(alpha, d alpha/dt, d2 alpha/dt2) at ``t``."""
        return tuple(float(x) for x in self.transition.state(t))

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.minimum(self.transition.path_time(t), self.task.duration_s)
        a, ad, _ = self.transition.state(t)
        q, q1, q2 = self.task.evaluate(s, order=2)
        a_, ad_ = np.asarray(a)[:, None], np.asarray(ad)[:, None]
        return q, q1 * a_, q2 * a_**2 + q1 * ad_
