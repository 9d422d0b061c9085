"""The executor's scaling preview for the supervisor's Approach 4 (issue 14; pure: no rclpy).

``scaling_preview``: what the in-process cell hands ``speed_scaling`` directly (``Executor.scaling_preview``,
the planned path-time rate with the pending overrides applied, and the task's path q_n(s)), as the content
of ``ssm_interfaces/ScalingPreview`` on ``/panda/scaling_preview``: the rate, and the path as samples in
path time at the task's knots, from the knot at or before the preview's path time s(t) to the first knot at
or after s(t) + ``horizon_s`` (the task's end at the latest). Every interval between two samples is then
one rest-to-rest quintic segment of the task, which the supervisor's quintic Hermite interpolation of the
samples (``ssm_supervisor.path_preview_msg.SampledPath``) reproduces exactly (to rounding): a handful of
samples (a 10 s horizon on Test A's 2.5 s segments: 6) stand for the whole horizon.

``horizon_s``: ``ssm_supervisor.path_preview_msg.preview_horizon_s`` of the supervisor's period and t_r (the
node reads both from the supervisor's parameter file, ``sim_params.supervisor_timing``): the largest path
time a candidate of ``speed_scaling`` asks for.

``PreviewCadence``: when the node publishes one (checked every tick, costing a comparison): whenever what the
preview depends on changed (an input applied: a status with its override, a stop; the executor's mode: a
stop started, stopped, a resume, running again) and otherwise once per supervisor period.

``message_fields``: the preview as the message's plain fields, its times moved from the executor's task time
to the header's clock (ROS time = task time + the clock's origin).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from panda_sim_bridge.tasks import Task
from ssm_supervisor.time_scaling import AlphaTransition


@dataclass(frozen=True)
class ScalingPreview:
    """The preview at task time ``time_s``: ``schedule`` None when the task is not running (or the executor
    does not follow overrides); the path samples ``s`` (m,), ``q``, ``dq_ds``, ``d2q_ds2`` (m, n) and
    whether the last sample is the task's end (``path_ends``)."""

    time_s: float
    schedule: AlphaTransition | None
    s: np.ndarray
    q: np.ndarray
    dq_ds: np.ndarray
    d2q_ds2: np.ndarray
    path_ends: bool

    @property
    def running(self) -> bool:
        return self.schedule is not None


def path_samples(task: Task, s0: float, horizon_s: float) -> tuple[np.ndarray, bool]:
    """The sample path times (module docstring): the task's knots from the one at or before ``s0`` to the
    first at or after ``s0 + horizon_s`` (the end at the latest), at least two; and whether they reach the
    task's end."""
    knots = np.asarray(task.knots_s, dtype=float)
    last = knots.shape[0] - 1
    first = int(np.clip(np.searchsorted(knots, s0, side="right") - 1, 0, last - 1))
    end = min(float(s0) + float(horizon_s), float(knots[-1]))
    stop = int(np.clip(np.searchsorted(knots, end, side="left"), first + 1, last))
    return knots[first : stop + 1].copy(), stop == last


def scaling_preview(executor, horizon_s: float) -> ScalingPreview:
    """The preview of ``executor`` (a ``panda_sim_bridge.executor.Executor``) at its last tick."""
    t = executor.time_s
    schedule = executor.scaling_preview()
    empty = np.zeros((0, executor.limits.nq))
    if schedule is None:
        return ScalingPreview(t, None, np.zeros(0), empty, empty, empty, False)
    s, ends = path_samples(executor.task, float(schedule.path_time(t)), horizon_s)
    q, dq, ddq = executor.task.evaluate(s, 2)
    return ScalingPreview(t, schedule, s, q, dq, ddq, ends)


def shifted(transition: AlphaTransition, offset_s: float) -> AlphaTransition:
    """``transition`` (and its previous) with its start times moved by ``offset_s``."""
    previous = None if transition.previous is None else shifted(transition.previous, offset_s)
    return replace(transition, t_start_s=transition.t_start_s + offset_s, previous=previous)


def _fields(transition: AlphaTransition) -> tuple:
    return (
        float(transition.t_start_s),
        float(transition.s_start_s),
        [float(c) for c in transition.coeffs],
        float(transition.duration_s),
        float(transition.target),
    )


def message_fields(preview: ScalingPreview, clock_offset_s: float) -> dict:
    """The fields of ``ssm_interfaces/ScalingPreview`` (header and status stamp aside): ``running``,
    ``schedule`` and ``previous`` (None: none) as (t_start_s, s_start_s, coeffs, duration_s, target) on the
    header's clock (task time + ``clock_offset_s``), ``path_ends`` and the flat row-major arrays."""
    if preview.schedule is None:
        return {"running": False, "schedule": None, "previous": None, "path_ends": False,
                "s": [], "q": [], "dq_ds": [], "d2q_ds2": []}  # fmt: skip
    schedule = shifted(preview.schedule, clock_offset_s)
    return {
        "running": True,
        "schedule": _fields(schedule),
        "previous": None if schedule.previous is None else _fields(schedule.previous),
        "path_ends": bool(preview.path_ends),
        "s": preview.s.tolist(),
        "q": preview.q.reshape(-1).tolist(),
        "dq_ds": preview.dq_ds.reshape(-1).tolist(),
        "d2q_ds2": preview.d2q_ds2.reshape(-1).tolist(),
    }


@dataclass
class PreviewCadence:
    """``due(tick, state)``: publish at this tick? Yes at the first call, whenever ``state`` (what the preview
    depends on: the executor's mode and a count of the inputs applied) differs from the last published one,
    and ``period_ticks`` after the last publication otherwise (module docstring)."""

    period_ticks: int
    last_tick: int | None = None
    state: object = None

    def due(self, tick: int, state) -> bool:
        if self.last_tick is None or state != self.state or tick - self.last_tick >= self.period_ticks:
            self.last_tick, self.state = tick, state
            return True
        return False
