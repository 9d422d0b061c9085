"""The stepping loop of one cell in-process: the nodes' own cores stepped together, deterministically.

The same code as the nodes: ``ssm_supervisor.supervisor.Supervisor`` (the supervisor node's core),
``panda_sim_bridge.sim_step.RobotSim`` (executor, libfranka-like checks and arm of the ``sim`` node) and a
``human_tracker`` skeleton source (the tracker node's). Time is the executor's task time t (tick k at
t = k ms). The timing model of the nodes (docs/design.md, "Timing model"):

- the arm steps at 1 kHz (``RobotSim.step``), kinematic (default) or through its dynamics;
- the camera delivers a frame every 1/30 s (frame k captured at k / 30 s); the tracker publishes it, stamped
  with its capture time;
- the supervisor runs at t0 = 0, 50 ms, 100 ms, ... (20 Hz) with the latest joint state (stamp t0, the tick
  at t0), the latest skeleton frame (stamp = its capture time <= t0, so 0 to 33 ms old) and the executor's
  reference window (``RobotSim.reference_window``: the next 0.25 s every 5 ms);
- with ``timing.trigger: frame`` (``ssm_supervisor.cycle_trigger``) the supervisor runs instead at the first
  tick at which a new frame is there (frame k at the tick at or after k / fps, 0 to 1 ms old), and at the
  latest at the last tick within T = T_f + ``timing.frame_jitter_s`` of the previous cycle (a missing frame:
  a cycle on the previous one, then the watchdog's fault after ``timing.skeleton_timeout_cycles`` frames);
- a stop requested at t0 is pushed to the robot at once with start time t0 + t_r, then the status
  (clear_to_resume, stamp t0) of every cycle, in the node's order (stop before status). Transport latency is
  zero here (over DDS it is a few ms, far below t_r = 50 ms, so a stop is never late in either case);
- the supervisor's cycle-time budget check reads a constant clock (``CONSTANT_CLOCK``): every cycle takes
  "0 s", so no run depends on the machine's load and the same inputs give identical results. The strategies'
  own solve times are still measured with the wall clock and reported but decide nothing.

What the loop sees goes to a recorder (``run_recorder.Recorder``): the joint state of every tick, each
cycle's output, the task status, every camera frame and, every ``check_period_s``, the clearances of a probe
(``clearance_probe.ClearanceProbe`` for the study). Faulted cycles are counted by their stable code
(``ssm_supervisor.faults.FaultCode``), never by their text.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from human_tracker.frames import frame_bounds
from ssm_supervisor.candidate_window import PathPreview
from ssm_supervisor.cycle_data import CycleInputs, no_people
from ssm_supervisor.cycle_trigger import FrameTrigger
from ssm_supervisor.faults import FaultCode
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.stop_trajectory import StopTrajectory
from ssm_supervisor.supervisor import StepOutput


def CONSTANT_CLOCK() -> float:
    """The supervisor's cycle clock in batch runs: always 0 s, so no cycle overruns its budget (module doc)."""
    return 0.0


class ContactSample(NamedTuple):
    """A probe's clearances [m] at n check instants: ``clearance_m`` (n,) the true body's (the contact target),
    ``second_m`` (n,) a second body model's (for information), ``violation_gap_m`` (n,) the smallest clearance
    of the pairs whose contact would be a violation and ``speed_ratio`` (n,) the largest v_k / v_perm of the
    pairs in contact (``fluency_logger.contact_rule``)."""

    clearance_m: np.ndarray
    second_m: np.ndarray
    violation_gap_m: np.ndarray
    speed_ratio: np.ndarray


class CellLoop:
    """The stepping loop of one cell (module docstring, timing model), from the sim's current tick on.

    ``source``: ``frame_index_at(t)`` and ``frame(k)`` as a ``human_tracker`` skeleton source; ``probe``:
    ``clearances(ticks, dt_s, qs, dqs) -> ContactSample`` at the check instants, every ``check_period_s``; ``rec``: a ``Recorder``. Stops when the task is done, on an arm error or at
    ``max_time_s`` of task time. ``fault_codes``: faulted cycles by the code of their first fault.
    """

    def __init__(
        self, params, sim, supervisor, source, probe, rec, *, check_period_s: float, max_time_s: float
    ):
        self.params, self.sim, self.supervisor = params, sim, supervisor
        self.source, self.probe, self.rec = source, probe, rec
        dt = sim.dt_s
        self.period_ticks = max(int(round(params.timing.period_s / dt)), 1)
        self.check_ticks = max(int(round(check_period_s / dt)), 1)
        self.max_ticks = int(round(max_time_s / dt))
        # timing.trigger "frame": a cycle on every new frame, or at the deadline (None: the timer's grid)
        frame_trigger = getattr(params.timing, "trigger", "timer") == "frame"
        self.trigger = FrameTrigger(params.timing.period_s, dt) if frame_trigger else None
        self.last_cycle_s: float | None = None
        self.last_frame: int | None = None
        self.stop_causes: dict[str, int] = {"zone": 0, "fault_strategy_fallback": 0, "fault_other": 0}
        self.stop_events: list[dict] = []
        self.published: list[tuple[float, StopTrajectory]] = []
        self.fault_cycles = 0
        self.fault_codes: dict[str, int] = {}  # FaultCode value -> faulted cycles
        self.fallback_cycles = 0
        self.speed_overrides: list[tuple[float, float]] = []  # (t0, alpha commanded) per cycle (Approach 4)

    def run(self) -> None:
        sim = self.sim
        self.rec.joint(sim.joint_state().position, sim.joint_state().velocity)
        while True:
            self.rec.task_status(sim.status())
            if sim.done or sim.in_error or sim.tick >= self.max_ticks:
                break
            self.cycle()
            self.advance()

    def cycle(self) -> None:
        """One supervisory cycle at t0 = now, and its outputs pushed to the robot."""
        sim = self.sim
        t0 = sim.time_s
        js = sim.joint_state()
        frame = self._latest_frame(t0)
        if frame is not None and frame.people:
            kp = np.stack([p.keypoints_m for p in frame.people])
            conf = np.stack([p.confidence for p in frame.people]).astype(float)
            ids = np.array([p.person_id for p in frame.people], dtype=np.int64)
            bound = frame_bounds(frame.people)
        else:
            kp, conf, ids = no_people()
            bound = None
        window = sim.reference_window()
        inputs = CycleInputs(
            t0_s=t0,
            q_rad=js.position,
            dq_rad_s=js.velocity,
            joint_state_stamp_s=js.time_s,
            keypoints_m=kp,
            confidence=conf,
            person_ids=ids,
            skeleton_stamp_s=None if frame is None else frame.t_s,
            reference=ReferenceWindow(window.times_s, window.q, window.dq, window.ddq),
            path_preview=self._path_preview(),
            position_uncertainty_m=bound,
        )
        out = self.supervisor.step(inputs, clock=CONSTANT_CLOCK)
        self.last_cycle_s = t0
        r = out.result
        if r.decision == "fault":
            self.fault_cycles += 1
            code = (r.fault_code or FaultCode.UNCLASSIFIED).value
            self.fault_codes[code] = self.fault_codes.get(code, 0) + 1
            self.fallback_cycles += int(bool(r.fallback and r.stop_result is not None))
        if out.stop_requested:
            sim.push_stop(r.stop_trajectory, r.stop_start_s)
            self.published.append((t0, r.stop_trajectory))
            self._count_stop(out)
        if self.params.speed_override:  # every cycle: without it the robot stops (executor)
            sim.push_override(out.speed_override, r.stop_start_s)
            self.speed_overrides.append((t0, float(out.speed_override)))
        sim.push_status(out.clear_to_resume, t0)
        self.rec.cycle(out)

    def _path_preview(self) -> PathPreview | None:
        """Approaches 4, 5: the executor's planned rate and the task's path (None otherwise, or not running)."""
        if not self.params.speed_override:
            return None
        schedule = self.sim.scaling_preview()
        if schedule is None:
            return None
        task = self.sim.task
        return PathPreview(schedule, lambda s: task.evaluate(s, 2))

    def _latest_frame(self, t0: float):
        """The latest camera frame at or before t0; every frame since the last cycle is recorded."""
        k = self.source.frame_index_at(t0)
        if k is None:
            return None
        start = 0 if self.last_frame is None else self.last_frame + 1
        for i in range(start, k + 1):
            self.rec.frame(self.source.frame(i))
        self.last_frame = k
        return self.source.frame(k)

    def _count_stop(self, out: StepOutput) -> None:
        r = out.result
        if r.decision == "fault":
            cause = "fault_strategy_fallback" if (r.fallback and r.stop_result is not None) else "fault_other"
        else:
            cause = "zone"
        self.stop_causes[cause] += 1
        self.stop_events.append(
            {
                "t0_s": r.t0_s,
                "start_s": r.stop_start_s,
                "stop_time_s": r.stop_time_s,
                "cause": cause,
                "reason": r.reasons[0] if r.reasons else "",
            }
        )

    def _cycle_due(self) -> bool:
        """Trigger ``frame``: whether the next cycle is due at this tick (``FrameTrigger.due``)."""
        t = self.sim.time_s
        return (
            self.trigger.due(t, self.last_cycle_s, self.source.frame_index_at(t), self.last_frame) is not None
        )

    def advance(self) -> None:
        """1 kHz steps up to the next cycle: one supervisor period (timer), or until a new frame or the
        deadline (trigger ``frame``); the fine clearance check every ``check_ticks``."""
        sim, rec = self.sim, self.rec
        n = min(self.period_ticks if self.trigger is None else self.max_ticks, self.max_ticks - sim.tick)
        ticks, qs, dqs = [], [], []
        for _ in range(n):
            sim.step()
            arm = sim.arm
            rec.joint(arm.q, arm.dq)
            if sim.tick % self.check_ticks == 0:
                ticks.append(sim.tick)
                qs.append(np.array(arm.q))
                dqs.append(np.array(arm.dq))
            if sim.done or sim.in_error or (self.trigger is not None and self._cycle_due()):
                break
        if ticks:
            rec.clearances([t * sim.dt_s for t in ticks], self.probe.clearances(ticks, sim.dt_s, qs, dqs))
