"""The trajectory executor: the state machine that produces the commanded (q, dq, ddq) every 1 ms.

States (names as in ssm_interfaces/TaskStatus):

    start --(wait_for_clear_to_start)--> stopped(waiting) --clear--> running
    running   --stop due / watchdog------------------------> stopping
    stopping  --quintic finished (at rest at q_i)----------> stopped
    stopped   --status clear_to_resume (fresh, newer)------> resuming   (or running, at a waypoint)
    resuming  --ds/dt reached 1-----------------------------> running
    resuming  --stop due / watchdog------------------------> stopping   (stop from the current state)
    running / resuming --nominal time reaches the end------> done       (at rest at the last point)
    any       --arm error (libfranka-like check)------------> error      (held; no recovery)

Time is "task time" on the executor's clock: tick k commands the state at t_k = k dt (dt = 1 ms). The path
parameter is the nominal time s: running ds/dt = 1; stopping and stopped keep s_i, the nominal time where the
stop started (q_i = q_n(s_i): the stop of sec. 2.2.1 ends where it started); resuming uses the ramp of
``retiming`` from s_i.

Inputs (between ticks):
- ``push_stop(request)``: a stop with start time t0 + t_r and t_s. If the start is still ahead it is taken
  exactly at that time, from the reference state at that instant (between ticks if need be); if it is already
  past, it starts at once from the last commanded state and counts as a late stop (reaction-time violation).
  A stop that arrives while stopping, stopped, done or in error is ignored and counted (``ignored_stops``):
  the engaged stop already ends at rest on the path, and a second quintic planned from a point of the first
  would come to rest off the nominal path.
- ``push_status(clear_to_resume, stamp_s)``: feeds the watchdog (arrival time) and gates resuming. The robot
  resumes only when stopped and the latest status is clear, not older than the stop's start, and fresh.

Watchdogs (fail-safe, executor-side):
- no status for ``watchdog_timeout_s`` (two supervisor periods, 0.1 s) while moving: stop by itself with
  t_s,wc = 0.40 s from the current commanded state; stay stopped until fresh statuses clear it;
- the latest status says "not clear" for ``missing_stop_timeout_s`` while moving and no stop trajectory has
  come: the same stop (counted as a watchdog stop, source "missing_stop").

Outputs: ``next_block`` (the next commands, vectorised up to the next event), ``reference_window`` (the next
0.25 s every 5 ms of the planned reference, including a pending stop, for the supervisor's prediction at
t0 + t_r), counters and ``status``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from panda_sim_bridge.retiming import MIN_DURATION_S, SAFETY_FACTOR, plan_resume
from panda_sim_bridge.scaled import DEFAULT_LIMITS, ScaledSegment
from panda_sim_bridge.segments import (
    DONE,
    ERROR,
    MODES,
    MOVING,
    RUNNING,
    STOPPED,
    HoldSegment,
    NominalSegment,
    ResumeSegment,
    StopSegment,
)
from panda_sim_bridge.stops import STOP_TIME_WC_S, StopRequest, StopRequestError, plan_feasible_stop
from panda_sim_bridge.tasks import Task
from ssm_supervisor.robot_model import JointLimits, load_limits
from ssm_supervisor.time_scaling import AlphaTransition, ScalingLimits, clamp_override, retarget

EPS_S = 1e-9  # time comparisons on the tick grid


@dataclass(frozen=True)
class ExecutorConfig:
    """Executor parameters (defaults with their sources)."""

    dt_s: float = 0.001  # libfranka joint position interface at 1 kHz (docs/parameters.md)
    watchdog_timeout_s: float | None = 0.10  # two supervisor periods at 20 Hz (paper sec. 3.1); None = off
    missing_stop_timeout_s: float | None = 0.10  # "not clear" without a stop trajectory; None = off
    wait_for_clear_to_start: bool = True  # start the task only once the supervisor clears it
    stop_time_wc_s: float = STOP_TIME_WC_S  # t_s,wc = 0.40 s, paper Table V
    resume_min_duration_s: float = MIN_DURATION_S  # lab code restart >= 0.5 s (docs/parameters.md)
    resume_safety_factor: float = SAFETY_FACTOR  # lab code toll = 0.8 (docs/parameters.md)
    reference_horizon_s: float = 0.25  # reference window published for the supervisor (COMMON brief)
    reference_step_s: float = 0.005
    # speed override (issue 14, ``push_override``): off = the nominal rate, as Approaches 1-3
    speed_override: bool = False
    override_timeout_s: float | None = 0.10  # none for two supervisor periods -> stop (as the watchdog)
    scaling_limits: ScalingLimits = DEFAULT_LIMITS  # |d alpha/dt|, |d2 alpha/dt2| (``scaled.DEFAULT_LIMITS``)


@dataclass
class Counters:
    """What happened so far (the counts of ssm_interfaces/TaskStatus and a few more)."""

    stops: int = 0  # stops engaged (supervisor, watchdog, missing-stop guard, malformed messages)
    overrides: int = 0  # speed overrides applied (slow-downs and speed-ups are not stops)
    watchdog_stops: int = 0  # of which started by the executor itself (watchdog or missing-stop guard)
    late_stops: int = 0  # stops whose start time had passed on arrival (reaction-time violations)
    ignored_stops: int = 0  # stops received while already stopping / stopped / done / in error
    adjusted_stops: int = 0  # stops whose t_s had to be raised to meet Table II
    resumes: int = 0
    max_lateness_s: float = 0.0
    max_start_mismatch_rad: float = 0.0  # |supervisor's predicted q_i - commanded q at the start|
    events: list = field(default_factory=list)  # (time_s, kind, detail) for logs and tests


@dataclass(frozen=True)
class Block:
    """Commands for ticks k0 .. k0 + n - 1 (times t = k dt), all in one mode: arrays (n, n_q)."""

    k0: int
    mode: str
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    @property
    def n(self) -> int:
        return self.q.shape[0]


@dataclass(frozen=True)
class ReferenceWindow:
    """The planned reference: times [s] (m,), and q, dq, ddq (m, n)."""

    times_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


class Executor:
    """Runs a task with stops, resumes and a watchdog (module docstring). Pure: no clock, no ROS."""

    def __init__(
        self,
        task: Task,
        limits: JointLimits | None = None,
        config: ExecutorConfig | None = None,
        model=None,
        start_s: float = 0.0,
    ):
        """``start_s``: the nominal time the task starts from at t = 0 (default its beginning). Waiting for
        the first clear, the robot rests at q_n(start_s) and starts with a resume ramp from there; without
        waiting it is already running there at full speed (a cell joined mid-task, e.g. the safety suite)."""
        if not (math.isfinite(start_s) and 0.0 <= start_s < task.duration_s):
            raise ValueError(f"start_s must be in [0, {task.duration_s}) s, got {start_s!r}")
        self.task = task
        self.limits = limits or load_limits()  # the Panda's without limits
        self.config = config or ExecutorConfig()
        self.model = model  # optional RobotModel: torque and torque-rate check of the resume ramp
        self.dt_s = float(self.config.dt_s)
        self.tick = 0  # the last commanded tick; the robot rests at the task's start at t = 0
        self.counters = Counters()
        self._pending: list[StopRequest] = []
        self._last_status_arrival_s = 0.0  # the executor starts as if a status had just arrived
        self._status_clear = False
        self._status_stamp_s = -math.inf
        self._not_clear_since_s: float | None = None
        self._resume_after_stamp_s = -math.inf
        self.start_time_s: float | None = None  # first time the task started moving
        self.done_time_s: float | None = None
        self.error_reason = ""
        self.last_resume = None  # retiming.RampCheck of the last resume
        self._alpha_target = 1.0  # the latest applied speed override (``push_override``)
        self._overrides: list[tuple[float, float]] = []  # pending (start time, alpha)
        self._last_override_arrival_s = 0.0  # as the status watchdog: starts as if one had just arrived
        self.override_note = ""  # why the latest override was changed (NaN, outside [0, 1]); "" if valid
        if self.config.wait_for_clear_to_start:
            self._segment = HoldSegment(STOPPED, 0.0, task.state(start_s)[0], float(start_s), waiting=True)
        else:
            self._segment = NominalSegment(task, 0.0, float(start_s))
            self.start_time_s = 0.0

    # ----- state --------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Task time of the last commanded tick [s]."""
        return self.tick * self.dt_s

    @property
    def mode(self) -> str:
        return self._segment.mode

    @property
    def mode_index(self) -> int:
        """Index of the mode in ``segments.MODES`` = ssm_interfaces/TaskStatus.STATE_*."""
        return MODES.index(self._segment.mode)

    @property
    def waiting(self) -> bool:
        """Stopped before the task started (waiting for the first clear)."""
        return bool(getattr(self._segment, "waiting", False))

    @property
    def nominal_time_s(self) -> float:
        """Nominal time s of the last commanded tick [s]."""
        return min(max(self._segment.nominal_time(self.time_s), 0.0), self.task.duration_s)

    @property
    def progress(self) -> float:
        return self.nominal_time_s / self.task.duration_s

    @property
    def done(self) -> bool:
        return self._segment.mode == DONE

    @property
    def elapsed_s(self) -> float:
        """Time since the task first started moving [s] (T-TIME once done)."""
        if self.start_time_s is None:
            return 0.0
        end = self.done_time_s if self.done_time_s is not None else self.time_s
        return end - self.start_time_s

    def commanded_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) commanded at the last tick."""
        q, dq, ddq = self._segment.evaluate(np.array([self.time_s]))
        return q[0], dq[0], ddq[0]

    # ----- inputs -------------------------------------------------------------------------------------
    def push_stop(self, request: StopRequest) -> None:
        """A stop from the supervisor (or a fail-safe stop from the node); see the module docstring.
        StopRequestError if its predicted state is not one of this robot's (a joint count of another)."""
        for name in ("q_i", "dq_i", "ddq_i"):
            value = getattr(request, name)
            if value is not None and np.shape(value) != (self.limits.nq,):
                raise StopRequestError(
                    f"{name} must have {self.limits.nq} values (one per joint), got {value!r}"
                )
        if self._segment.mode not in MOVING:
            self.counters.ignored_stops += 1
            self._event("stop_ignored", f"{request.source} stop while {self._segment.mode}")
            return
        self._pending.append(request)
        self._pending.sort(key=lambda r: r.start_time_s)

    def push_status(self, clear_to_resume: bool, stamp_s: float) -> None:
        """A supervisor status arrived now (watchdog), stamped ``stamp_s`` (its cycle time t0)."""
        self._last_status_arrival_s = self.time_s
        if stamp_s >= self._status_stamp_s:
            self._status_stamp_s = float(stamp_s)
            self._status_clear = bool(clear_to_resume)
        if self._status_clear:
            self._not_clear_since_s = None
        elif self._not_clear_since_s is None:
            self._not_clear_since_s = self.time_s

    def push_override(self, alpha, start_time_s: float) -> None:
        """A speed override alpha (``/ssm/speed_override``) to apply from ``start_time_s`` (t0 + t_r; at once
        if past). NaN -> 0 and outside [0, 1] -> the nearer bound, with the reason in ``override_note``.
        Ignored (counted in events) unless ``config.speed_override``."""
        if not self.config.speed_override:
            self._event("override_ignored", "speed override while the executor does not follow one")
            return
        value, note = clamp_override(alpha)
        self.override_note = note
        if note:
            self._event("override_clamped", note)
        self._last_override_arrival_s = self.time_s
        start = float(start_time_s) if math.isfinite(float(start_time_s)) else self.time_s
        self._overrides.append((max(start, self.time_s), value))
        self._overrides.sort(key=lambda o: o[0])

    @property
    def speed_override(self) -> float:
        """alpha commanded at the last tick (1 at the nominal rate; 0 at rest when not moving)."""
        seg = self._segment
        if isinstance(seg, ScaledSegment):
            return seg.alpha_state(self.time_s)[0]
        return 1.0 if isinstance(seg, NominalSegment) else 0.0

    def fail(self, reason: str, q_hold: np.ndarray) -> None:
        """The arm went into its error state: hold at ``q_hold`` from now on (no recovery)."""
        if self._segment.mode == ERROR:
            return
        self.error_reason = reason
        self._pending.clear()
        s = self._segment.nominal_time(self.time_s)
        self._segment = HoldSegment(ERROR, self.time_s, q_hold, s)
        self._event("error", reason)

    # ----- stepping -----------------------------------------------------------------------------------
    def next_block(self, max_ticks: int = 50) -> Block:
        """Commands for the ticks after ``tick``, up to the next event (at most ``max_ticks``).

        Applies the transitions due at the next tick; does not advance ``tick`` (call ``advance``).
        """
        t_next = (self.tick + 1) * self.dt_s
        self._apply_transitions(t_next)
        t_event = self._next_event_time()
        n = max_ticks
        if t_event < math.inf:
            n = min(n, int(math.floor((t_event - EPS_S - t_next) / self.dt_s)) + 1)
        n = max(n, 1)
        times = (self.tick + 1 + np.arange(n)) * self.dt_s
        q, dq, ddq = self._segment.evaluate(times)
        return Block(self.tick + 1, self._segment.mode, q, dq, ddq)

    def advance(self, n_ticks: int = 1) -> None:
        """The commands of ``n_ticks`` more ticks were sent."""
        self.tick += n_ticks

    def _apply_transitions(self, t: float) -> None:
        for _ in range(16):  # a handful of transitions can fall on one tick
            if not self._transition(t):
                return

    def _transition(self, t: float) -> bool:
        """Apply the earliest event due at tick time ``t``, if any; True if something changed."""
        seg = self._segment
        now = self.time_s
        due = []  # (time, priority, action)
        if t >= seg.t_end - EPS_S:
            due.append((seg.t_end, 0, lambda: self._enter_successor(seg)))
        if seg.mode in MOVING:
            wc = self.config.stop_time_wc_s
            if self._pending and self._pending[0].start_time_s <= t + EPS_S:
                due.append((self._pending[0].start_time_s, 1, lambda: self._start_stop(self._pending.pop(0))))
            wd = self._watchdog_deadline()
            if wd <= t + EPS_S:
                due.append(
                    (wd, 2, lambda: self._start_stop(StopRequest(max(wd, now), wc, source="watchdog")))
                )
            ms = self._missing_stop_deadline()
            if ms <= t + EPS_S:
                due.append(
                    (ms, 3, lambda: self._start_stop(StopRequest(max(ms, now), wc, source="missing_stop")))
                )
            ow = self._override_deadline()
            if ow <= t + EPS_S:
                stale = StopRequest(max(ow, now), wc, source="override_watchdog")
                due.append((ow, 3, lambda: self._start_stop(stale)))
        elif seg.mode == STOPPED and self._may_resume():
            due.append((now, 4, lambda: self._start_resume(max(now, seg.t_start))))
        if self._overrides and self._overrides[0][0] <= t + EPS_S:
            t_o = max(self._overrides[0][0], now)
            due.append((t_o, 5, lambda: self._apply_override(*self._overrides.pop(0))))
        if not due:
            return False
        min(due, key=lambda d: (d[0], d[1]))[2]()
        return True

    def _next_event_time(self) -> float:
        times = [self._segment.t_end]
        if self._segment.mode in MOVING:
            if self._pending:
                times.append(self._pending[0].start_time_s)
            times.append(self._watchdog_deadline())
            times.append(self._missing_stop_deadline())
            times.append(self._override_deadline())
        if self._overrides:
            times.append(self._overrides[0][0])
        return min(times)

    def _override_deadline(self) -> float:
        """No speed override for ``override_timeout_s`` while moving: the robot stops (never holds its speed)."""
        timeout = self.config.override_timeout_s
        if not self.config.speed_override or timeout is None:
            return math.inf
        return self._last_override_arrival_s + timeout

    def _override_fresh(self) -> bool:
        deadline = self._override_deadline()
        return deadline == math.inf or self.time_s < deadline - EPS_S

    def _watchdog_deadline(self) -> float:
        timeout = self.config.watchdog_timeout_s
        return math.inf if timeout is None else self._last_status_arrival_s + timeout

    def _missing_stop_deadline(self) -> float:
        timeout = self.config.missing_stop_timeout_s
        if timeout is None or self._not_clear_since_s is None or self._pending:
            return math.inf
        return self._not_clear_since_s + timeout

    def _status_fresh(self) -> bool:
        timeout = self.config.watchdog_timeout_s
        return timeout is None or self.time_s - self._last_status_arrival_s < timeout - EPS_S

    def _may_resume(self) -> bool:
        return (
            self._status_clear
            and self._status_fresh()
            and self._override_fresh()
            and self._status_stamp_s >= self._resume_after_stamp_s - EPS_S
        )

    # ----- transitions --------------------------------------------------------------------------------
    def _enter_successor(self, seg) -> None:
        """The next segment once ``seg`` has run its course."""
        self._segment = self._successor(seg)
        if self._segment.mode == DONE and self.done_time_s is None:
            self.done_time_s = seg.t_end
            self._pending.clear()
            self._event("done", f"T-TIME {self.elapsed_s:.3f} s", seg.t_end)
        elif self._segment.mode == STOPPED:
            self._event("stopped", f"at rest at s = {self._segment.s:.3f} s", seg.t_end)

    def _successor(self, seg, target: float | None = None):
        """The segment after ``seg``; after a resume the rate goes on toward ``target`` (default: the latest
        applied override)."""
        if isinstance(seg, (NominalSegment, ScaledSegment)):
            return HoldSegment(DONE, seg.t_end, self.task.q_end, self.task.duration_s)
        if isinstance(seg, ResumeSegment):
            if seg.reaches_end:
                return HoldSegment(DONE, seg.t_end, self.task.q_end, self.task.duration_s)
            nominal = NominalSegment(self.task, seg.t_end, seg.ramp.s_end)
            target = self._alpha_target if target is None else target
            return self._scaled(nominal, seg.t_end, target) if target < 1.0 else nominal
        if isinstance(seg, StopSegment):
            return HoldSegment(STOPPED, seg.t_end, seg.q_rest, seg.s_hold)
        raise AssertionError(f"segment {seg!r} has no successor")

    def _stop_segment(self, seg, request: StopRequest) -> tuple[StopSegment, float, float, bool]:
        """The stop segment ``request`` gives from ``seg`` (pure), with its lateness and start mismatch."""
        now = self.time_s
        start = request.start_time_s
        late_by = now - start
        if start < now:
            start = now  # too late: start at once from the last commanded state
        q, dq, ddq = (x[0] for x in seg.evaluate(np.array([start])))
        mismatch = 0.0 if request.q_i is None else float(np.max(np.abs(request.q_i - q)))
        plan = plan_feasible_stop(q, dq, ddq, request.stop_time_s, self.limits, self.config.stop_time_wc_s)
        stop = StopSegment(start, plan.quintic, seg.nominal_time(start), request.source)
        return stop, max(late_by, 0.0), mismatch, plan.adjusted

    def _start_stop(self, request: StopRequest) -> None:
        stop, late_by, mismatch, adjusted = self._stop_segment(self._segment, request)
        c = self.counters
        c.stops += 1
        if request.source in ("watchdog", "missing_stop", "override_watchdog"):
            c.watchdog_stops += 1
        if late_by > EPS_S:
            c.late_stops += 1
            c.max_lateness_s = max(c.max_lateness_s, late_by)
        c.adjusted_stops += int(adjusted)
        c.max_start_mismatch_rad = max(c.max_start_mismatch_rad, mismatch)
        c.ignored_stops += len(self._pending)
        self._pending.clear()
        self._segment = stop
        self._resume_after_stamp_s = stop.t_start
        detail = f"{request.source} t_s = {stop.quintic.duration_s:.3f} s at s_i = {stop.s_hold:.3f} s"
        if late_by > EPS_S:
            detail += f", late by {1e3 * late_by:.1f} ms"
        self._event("stop", detail, stop.t_start)

    def _scaled(self, seg, t: float, alpha: float):
        """``seg`` with the override ``alpha`` commanded at ``t`` (pure): a running segment is re-timed
        (``time_scaling.retarget``); other segments are returned as they are."""
        if isinstance(seg, ScaledSegment):
            current = seg.transition
        elif isinstance(seg, NominalSegment):
            current = AlphaTransition.constant(t, seg.nominal_time(t), 1.0)
        else:
            return seg
        new = retarget(current, t, alpha, self.config.scaling_limits)
        if new is current and isinstance(seg, ScaledSegment):
            return seg
        if new.duration_s == 0.0 and new.target == 1.0:
            return NominalSegment(self.task, t, new.s_start_s)
        return ScaledSegment(self.task, new)

    def _apply_override(self, t: float, alpha: float) -> None:
        self._alpha_target = alpha
        self.counters.overrides += 1
        self._segment = self._scaled(self._segment, max(t, self.time_s), alpha)

    def _start_resume(self, t_start: float) -> None:
        hold = self._segment
        if self.start_time_s is None:
            self.start_time_s = t_start
        s_i = hold.s
        at_knot = np.any(np.abs(self.task.knots_s - s_i) < EPS_S)
        if at_knot:  # rest point of the task (zero velocity and acceleration): no ramp needed
            self._segment = NominalSegment(self.task, t_start, s_i)
        else:
            check = plan_resume(
                self.task,
                s_i,
                self.limits,
                self.model,
                min_duration_s=self.config.resume_min_duration_s,
                safety_factor=self.config.resume_safety_factor,
            )
            self.last_resume = check
            self._segment = ResumeSegment(self.task, t_start, check.ramp)
        if not hold.waiting:
            self.counters.resumes += 1
        self._event("resume" if not hold.waiting else "start", f"from s = {s_i:.3f} s", t_start)

    def _event(self, kind: str, detail: str, time_s: float | None = None) -> None:
        self.counters.events.append((self.time_s if time_s is None else time_s, kind, detail))

    # ----- reference ----------------------------------------------------------------------------------
    def reference_window(self) -> ReferenceWindow:
        """The next ``reference_horizon_s`` of the planned reference every ``reference_step_s``, from the
        last commanded tick: the current segment, its successors, and a pending stop (not the watchdog)."""
        cfg = self.config
        m = int(round(cfg.reference_horizon_s / cfg.reference_step_s)) + 1
        times = self.time_s + np.arange(m) * cfg.reference_step_s
        n = self.limits.nq
        q, dq, ddq = np.empty((m, n)), np.empty((m, n)), np.empty((m, n))
        seg = self._segment
        pending = list(self._pending) if seg.mode in MOVING else []
        overrides = list(self._overrides)
        target = self._alpha_target
        i = 0
        for _ in range(64):
            end = seg.t_end
            stop_next = bool(pending) and pending[0].start_time_s < end
            if stop_next:
                end = pending[0].start_time_s
            override_next = bool(overrides) and overrides[0][0] < end
            if override_next:
                end, stop_next = overrides[0][0], False
            j = int(np.searchsorted(times, end - EPS_S, side="left")) if end < math.inf else m
            j = max(j, i)
            if j > i:
                q[i:j], dq[i:j], ddq[i:j] = seg.evaluate(times[i:j])
            i = j
            if i >= m:
                break
            if override_next:
                t_o, target = overrides.pop(0)
                seg = self._scaled(seg, max(t_o, self.time_s), target)
            elif stop_next:
                seg = self._stop_segment(seg, pending.pop(0))[0]
                pending.clear()
            else:
                seg = self._successor(seg, target)
        return ReferenceWindow(times, q, dq, ddq)

    def scaling_preview(self):
        """The planned rate of a running task: the ``AlphaTransition`` from the last tick with the pending
        overrides applied (what the supervisor's ``speed_scaling`` predicts from), or None when the task is not
        running (stopping, stopped, resuming, done: the override does not act there) or the executor does not
        follow an override (``config.speed_override`` false: a supervisor must not plan on one)."""
        seg = self._segment
        if seg.mode != RUNNING or self._pending or not self.config.speed_override:
            return None
        t = self.time_s
        for t_o, alpha in self._overrides:
            seg = self._scaled(seg, max(t_o, t), alpha)
        if isinstance(seg, ScaledSegment):
            return seg.transition
        return AlphaTransition.constant(t, seg.nominal_time(t), 1.0)
