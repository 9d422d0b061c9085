"""Approach 4, ``speed_scaling``: slow down instead of stopping (issue 14; paper section 5, ISO/TS 15066 SSM).

The executor follows the task's path at a rate alpha in [0, 1] (``time_scaling``). Each cycle at t0 this
module commands the largest override alpha, applied from t0 + t_r, for which Approach 1's check with the
zones valid until the next cycle passes on the motion the executor will then command:

- the candidate's reference: the executor's planned rate (``PathPreview.schedule``) re-targeted to alpha at
  t0 + t_r by the executor's own law (``time_scaling.retarget``), on the nominal path q_n(s):
  q = q_n(s(t)), dq = q_n' alpha(t), ddq = q_n'' alpha(t)^2 + q_n' alpha_dot(t);
- on it, ``cycle.supervise`` with Approach 1 (``optimal``, exact solver): this cycle's stop from the state at
  t0 + t_r (the same for every candidate: alpha acts from t0 + t_r on), the stop the next cycle would plan
  from the state at t0 + L (L = T + t_r, ``SupervisorParams.lead_time_s``) with its smallest feasible t_s',
  S_r = the capsules' motion along the candidate over [t0, t0 + L], S_s = the projected eq. (4) integral of
  that stop, S_h = v_h (L + t_s'), the hands and the arm and age allowances (``zones``).

So alpha enters S_r through the speeds along the slower motion (S_r ~ alpha v_s L when alpha is steady) and
S_s through the slower state at t0 + L (dq = alpha q_n', so a shorter feasible t_s' and a smaller integral,
roughly alpha^2 for the distance travelled while stopping).

Search (exact enough, and cheap in the common cases): a candidate passes when (a) Approach 1's check on its
motion passes and (b) the slow-down option does (alpha_min commanded by the next cycle, checked with the lead
time extended to when alpha_min is reached; ``_CandidateCheck``). With a the override of the last cycle,
first a_up = min(a + raise_step, alpha_max) (taken only once candidates above a have passed for
``raise_hold_time_s`` without interruption: the hysteresis of the resume gate), then a itself, then
alpha_min; if alpha_min fails (b), the slowest alpha is sent if it passes (a), else the decision is the stop
of Approaches 1-3 (this cycle's stop, published by ``supervisor.advance``). Otherwise ``bisection_steps``
bisection steps on [alpha_min, a] with (b), and (a) once at the result (alpha_min if it fails there). The
result errs on the safe side by at most (a - alpha_min) / 2^steps (1/16 with the defaults): a slightly
slower robot, never an unchecked one; every alpha commanded is one whose checks passed. The bisection stops
early after ``SEARCH_BUDGET_SHARE`` of the cycle budget on the wall clock (never with a driven clock).

When the task is not running (stopping, stopped, resuming: no preview), the cycle is Approach 1's on the
executor's reference, and the override is alpha_max (the resume ramp ends at the nominal rate). When the
preview is missing, stale or invalid while the task may run (the live cell: ``path_preview_missing``), the
cycle is Approach 1's on the executor's reference too, but a passing check holds the last override: that
reference is the motion at that rate, and raising it would command a motion no check saw.

Cost per cycle. A check is ``cycle.supervise`` on the candidate's reference, but most of a cycle does not
depend on alpha: the input checks, the human capsules and their tracking, the prediction at t0 + t_r and this
cycle's stop (one exact solve), the robot capsules at the measured configuration (and, for Approach 5, their
speeds at the measured state) and the closest points of every pair. ``_SharedStepsCycle`` runs those steps
(``SHARED_STEPS``) once per cycle, for the first candidate, and replays what they returned and added
(faults, notes, the tracks) for the others; a candidate computes only what alpha changes: its rate (``retarget``, once per alpha, shared by (a) and (b)), its
reference samples (``CandidateWindow``), the state at t0 + L (or L + D_b), the lead motion S_r, one exact
solve of t_s' from that state, the stop kinematics of S_s, the zones, the human allowances and the pair
check. Each candidate's result is bit for bit the one of a whole ``cycle.supervise`` (``reuse=False`` runs
those, as before; ``test_speed_scaling`` compares both on an in-process run), so the decisions are the same.
What a candidate computes is shared where it is the same (issue 14): the sample times of its window and the
powers of their spacing once per cycle (``SampleGrid``); the (a) check of a schedule whose (b) check sampled
it already (alpha_min: (b) keeps the schedule) takes the first samples of that window (``prefix``); the
window is evaluated at the 10 times the cycle reads in one batch (``CandidateWindow.prepare``), with the
Hermite coefficients of those segments only; the lead motion's kinematics are computed with the stop's
(``zones.stop_and_lead_kinematics``, one batch); the rate is read with Python floats at one time and with one
stacked Horner pass over the window (``time_scaling``). Every shortcut performs the same floating-point
operations (tests compare them bit for bit).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ssm_supervisor.candidate_window import (
    REFERENCE_STEP_S,
    CandidateWindow,
    SampleGrid,
    candidate_reference,
    reference_samples,
)
from ssm_supervisor.cycle import Cycle, supervise
from ssm_supervisor.cycle_data import DECISION_CLEAR, DECISION_FAULT, DECISION_STOP, crash_result
from ssm_supervisor.faults import FaultCode
from ssm_supervisor.params import SupervisorParams
from ssm_supervisor.person_tracking import PeopleTracks
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.time_scaling import AlphaTransition, retarget
from ssm_supervisor.zones import gauss_legendre

# The bisection stops after this share of timing.cycle_budget_s (the rest of the cycle and its publishing get
# the other half, as the budget's own split of t_r); the result is the largest alpha that passed so far.
SEARCH_BUDGET_SHARE = 0.5


@dataclass(frozen=True)
class _LongerLead(SupervisorParams):
    """The parameters with the zones' lead time L extended by ``extra_lead_s`` (the slow-down option)."""

    extra_lead_s: float = 0.0

    @property
    def lead_time_s(self) -> float:
        return super().lead_time_s + self.extra_lead_s


def with_extra_lead(params: SupervisorParams, extra_lead_s: float) -> SupervisorParams:
    """``params`` whose ``lead_time_s`` is longer by ``extra_lead_s`` (everything else unchanged)."""
    longer = object.__new__(_LongerLead)  # the fields as they are (``_LongerLead(**fields, extra)``)
    for f in fields(SupervisorParams):
        object.__setattr__(longer, f.name, getattr(params, f.name))
    object.__setattr__(longer, "extra_lead_s", float(extra_lead_s))
    return longer


class _CachedStrategy:
    """The stop-time strategy with its last solves remembered: this cycle's stop from t0 + t_r is the same
    for every candidate (same state), so it is solved once per cycle."""

    def __init__(self, strategy):
        self.strategy = strategy
        self._cache: dict = {}

    def solve(self, q_i, dq_i, ddq_i, prev_t_s):
        key = tuple(np.asarray(x, dtype=float).tobytes() for x in (q_i, dq_i, ddq_i)) + (float(prev_t_s),)
        if key not in self._cache:
            if len(self._cache) > 32:
                self._cache.clear()
            self._cache[key] = self.strategy.solve(q_i, dq_i, ddq_i, prev_t_s)
        return self._cache[key]


# The steps of cycle.Cycle that no candidate changes (module docstring, "Cost per cycle"): they depend on the
# inputs and on the parameters other than the lead time (the same for all candidates), and the prediction on
# the two reference samples around t0 + t_r (the same for all candidates when t0 + t_r is a sample time, as
# with the defaults: alpha acts from t0 + t_r on). Each is remembered under what it depends on besides those
# (``_memo_key``), so that a candidate whose samples differ there gets its own (the result stays exact).
SHARED_STEPS = ("joint_state", "humans", "predict", "plan", "robot_pairs", "measured_speeds")


def _arrays_key(value) -> tuple:
    """A hashable image of None, an array or a tuple of arrays (bytes: equal means bit for bit equal)."""
    if value is None:
        return (None,)
    items = value if isinstance(value, tuple) else (value,)
    return tuple(np.asarray(x, dtype=float).tobytes() for x in items)


def _memo_key(cycle: Cycle, name: str, args) -> tuple:
    """What the step ``name`` reads that may differ between the candidates of one cycle."""
    if name == "predict":  # the reference window: its start (age), cover, and the samples around t0 + t_r
        ref, t = cycle.inputs.reference, float(args[0])
        if ref is None:
            return (None,)
        times = np.asarray(ref.times_s)
        if not ref.covers(t):
            return (ref.start_s, ref.end_s)
        i = min(max(int(np.searchsorted(times, t, side="right")) - 1, 0), times.shape[0] - 2)
        return (
            ref.start_s,
            *_arrays_key((times[i : i + 2], ref.q[i : i + 2], ref.dq[i : i + 2], ref.ddq[i : i + 2])),
        )
    # the predicted state, the configuration of the robot capsules, the measured state
    if name in ("plan", "robot_pairs", "measured_speeds"):
        return _arrays_key(args[0])
    return ()


@dataclass
class _SharedStepsCycle(Cycle):
    """``cycle.Cycle`` whose ``SHARED_STEPS`` run once per supervisor cycle: the first candidate runs them
    and records in ``memo`` what each returned and added (faults, notes, the person tracks); the others replay
    that. What is left per candidate is its own: the sizing stop (state at t0 + L, lead motion, solve), the
    zones, the allowances and the pair check, so a candidate's result is the one ``cycle.supervise`` gives."""

    memo: dict = field(default_factory=dict)


def _shared_step(name: str):
    step = getattr(Cycle, name)

    def method(self, *args):
        key = (name, *_memo_key(self, name, args))
        entry = self.memo.get(key)
        if entry is None:
            n_faults, n_notes = len(self.faults), len(self.notes)
            value = step(self, *args)
            entry = self.memo[key] = (value, self.faults[n_faults:], self.notes[n_notes:], self.tracks)
            return value
        value, faults, notes, tracks = entry
        self.faults.extend(faults)
        self.notes.extend(notes)
        self.tracks = tracks
        return value

    method.__name__ = method.__qualname__ = name
    method.__doc__ = f"``Cycle.{name}``, once per supervisor cycle (``_SharedStepsCycle``)."
    return method


for _name in SHARED_STEPS:
    setattr(_SharedStepsCycle, _name, _shared_step(_name))


class _CycleRunner:
    """run(reference, params): the CycleResult of ``cycle.supervise`` on ``inputs`` with ``reference`` (None:
    the inputs' own) and ``params`` (the base parameters, or them with a longer lead time), on the clock of
    the search (never an overrun: the scaler checks the whole cycle's time). ``reuse``: the shared steps once
    per cycle (``_SharedStepsCycle``); False: every call runs the whole cycle (the reference implementation)."""

    def __init__(self, inputs, model, strategy, prev_stop_time_s, tracks, reuse: bool = True):
        self.inputs, self.model, self.strategy = inputs, model, strategy
        self.prev_stop_time_s = float(prev_stop_time_s)
        self.tracks = tracks if tracks is not None else PeopleTracks()
        self.reuse = reuse
        self.memo: dict = {}

    def __call__(self, reference, params):
        inp = self.inputs if reference is None else replace(self.inputs, reference=reference)
        if not self.reuse:
            return supervise(
                inp, params, self.model, self.strategy, self.prev_stop_time_s, _no_time, self.tracks
            )
        cycle = _SharedStepsCycle(
            inp,
            params,
            self.model,
            self.strategy,
            self.prev_stop_time_s,
            _no_time,
            0.0,
            self.tracks,
            memo=self.memo,
        )
        try:
            return cycle.run()
        except Exception as exc:  # as cycle.supervise: never raises
            return replace(crash_result(inp, params, self.model, exc, 0.0), tracks=self.tracks)


def _no_time() -> float:
    return 0.0


@dataclass
class SpeedScaler:
    """The override between cycles (last alpha, since when a higher one passes) and the search."""

    params: SupervisorParams  # approach "speed_scaling"
    alpha: float = 1.0
    passing_since_s: float | None = None
    checks: int = 0  # cycle checks run in the last cycle (benchmark)
    reuse: bool = True  # the steps no candidate changes once per cycle (False: a whole cycle per check)
    _clock: Callable[[], float] = time.perf_counter  # the cycle's clock and its start (search budget)
    _start: float = 0.0

    def supervise(self, inputs, model, strategy, prev_stop_time_s, clock=time.perf_counter, tracks=None):
        """One cycle (module docstring): the CycleResult of the chosen alpha, with ``speed_override`` set."""
        p, sp = self.params, self.params.speed_scaling
        start = clock()
        self._clock, self._start = clock, start
        base = self._base()
        cached = _CachedStrategy(strategy)
        self.checks = 0

        runner = _CycleRunner(inputs, model, cached, prev_stop_time_s, tracks, self.reuse)

        def run(reference, params):
            self.checks += 1
            return runner(reference, params)

        if getattr(inputs, "path_preview", None) is None:
            result = run(None, base)
            alpha = self._without_preview(inputs) if result.decision == DECISION_CLEAR else sp.alpha_min
            self.passing_since_s = None
        else:
            try:
                check = _CandidateCheck(inputs, base, sp, run, DECISION_CLEAR)
                alpha, result = self._search(check, float(inputs.t0_s), DECISION_CLEAR, DECISION_FAULT)
            except Exception as exc:  # never raise (as supervise): the slowest override, Approach 1's check
                result = run(None, base)
                note = f"speed scaling failed ({type(exc).__name__}: {exc}): override {sp.alpha_min:g}"
                result = replace(result, reasons=(note,) + result.reasons)
                alpha, self.passing_since_s = sp.alpha_min, None
        reasons, decision, codes = result.reasons, result.decision, result.fault_codes
        if decision == DECISION_STOP and self._held_at_rest(inputs):
            decision = DECISION_CLEAR
            reasons = (f"held at rest by speed override {sp.alpha_min:g} (no stop needed)",) + reasons
        elapsed = clock() - start
        if elapsed > p.timing.cycle_budget_s:
            budget = p.timing.cycle_budget_s
            reasons = (f"cycle overran its budget: {elapsed * 1e3:.1f} ms > {budget * 1e3:.1f} ms",) + reasons
            codes = (FaultCode.CYCLE_OVERRUN,) + codes
            decision = DECISION_FAULT
        if decision != DECISION_CLEAR:
            alpha = sp.alpha_min
        self.alpha = alpha
        return replace(
            result,
            decision=decision,
            reasons=reasons + (f"speed override {alpha:.3f} ({self.checks} check(s))",),
            fault_codes=codes,
            approach=p.approach,
            cycle_time_s=elapsed,
            speed_override=float(alpha),
        )

    def _base(self) -> SupervisorParams:
        """The parameters of the checks, made once per ``params``: approach "optimal" (Approach 4: Approach 1's
        check), or "pfl_scaling" as it is (Approach 5: Approach 1's check with the zones cut where the robot
        is slow enough for the body region, ``pfl_zones``)."""
        if self.__dict__.get("_base_of") is not self.params:
            check = "pfl_scaling" if self.params.approach == "pfl_scaling" else "optimal"
            self._base_params, self._base_of = replace(self.params, approach=check), self.params
        return self._base_params

    def _without_preview(self, inputs) -> float:
        """The override when Approach 1's check on the executor's own reference passed and there is no
        preview: alpha_max when the task is not running (the override does not act; the resume ramp ends at
        the nominal rate), but the last override when the preview is missing, stale or invalid while the
        task may run (``CycleInputs.path_preview_missing``, the live cell): the reference checked is the
        motion at that rate, and a higher one would be a motion no check saw."""
        sp = self.params.speed_scaling
        if getattr(inputs, "path_preview_missing", False):
            return min(max(self.alpha, sp.alpha_min), sp.alpha_max)
        return sp.alpha_max

    def _held_at_rest(self, inputs) -> bool:
        """The robot rests on the path at override 0 and stays there whatever this cycle commands until a later
        check passes: its schedule is at alpha = 0 with no rate change left, and the measured speed is at
        rest (``resume.rest_speed_rad_s``). A zone violation then needs no stop trajectory (the override holds
        it: "slow down instead of stopping"); faults still stop."""
        preview = getattr(inputs, "path_preview", None)
        if preview is None or self.params.speed_scaling.alpha_min != 0.0:
            return False
        schedule, t0 = preview.schedule, float(inputs.t0_s)
        state = np.abs(np.asarray(schedule.state(t0), dtype=float))
        resting = schedule.target == 0.0 and t0 >= schedule.t_end_s - 1e-9 and not state.any()
        try:
            dq = np.asarray(inputs.dq_rad_s, dtype=float)
            still = bool(np.isfinite(dq).all() and np.linalg.norm(dq) < self.params.resume.rest_speed_rad_s)
        except (TypeError, ValueError):
            still = False
        return bool(resting and still)

    def _search(self, check, t0: float, clear: str, fault: str):
        """(alpha, result) of the module docstring's search."""
        sp = self.params.speed_scaling
        prev = min(max(self.alpha, sp.alpha_min), sp.alpha_max)
        up = min(prev + sp.raise_step, sp.alpha_max)
        if up > prev:
            r_up = check(up)
            if r_up.decision == clear:
                since = self.passing_since_s = (
                    self.passing_since_s if self.passing_since_s is not None else t0
                )
                if t0 - since >= sp.raise_hold_time_s - 1e-9:
                    return up, r_up
            else:
                self.passing_since_s = None
                if r_up.decision == fault:
                    return sp.alpha_min, r_up
        r_prev = check(prev)
        if r_prev.decision == clear:
            return prev, r_prev
        self.passing_since_s = None
        if r_prev.decision == fault:
            return sp.alpha_min, r_prev
        lo, r_lo = sp.alpha_min, r_prev if prev <= sp.alpha_min else check(sp.alpha_min)
        if r_lo.decision != clear:  # clear: the slowest without the slow-down option; else the stop
            return sp.alpha_min, check.safety_only(sp.alpha_min)
        hi, best = prev, None  # bisection on (b) alone; (a) once, at the result (else alpha_min, checked)
        for _ in range(sp.bisection_steps):
            if self.over_search_budget():
                break  # keep the largest alpha that passed (always on the safe side)
            mid = 0.5 * (lo + hi)
            if check.option(mid).decision == clear:
                lo, best = mid, mid
            else:
                hi = mid
        if best is not None:
            r_best = check.safety_only(best)
            if r_best.decision == clear:
                return best, r_best
        return sp.alpha_min, r_lo

    def over_search_budget(self) -> bool:
        """The search has used ``SEARCH_BUDGET_SHARE`` of ``timing.cycle_budget_s`` (wall clock of the
        cycle's ``clock``; never with the driven clocks of tests and batch runs)."""
        return self._clock() - self._start > SEARCH_BUDGET_SHARE * self.params.timing.cycle_budget_s


class _CandidateCheck:
    """check(alpha): a candidate override commanded at t0 + t_r passes when both pass (module docstring):

    (a) the next-cycle check: Approach 1 with zones valid until the next cycle on the candidate's motion;
    (b) the slow-down option: the same motion, then alpha_min commanded by the next cycle at t0 + T + t_r,
        checked with the lead time extended to when alpha_min is reached (L + D_b).
    (b) first (it is the stricter one); with nobody in view (a) cannot fail where (b) passed (the inputs and
    this cycle's stop are the same), so it is skipped.
    """

    def __init__(self, inputs, base, sp, run, clear: str):
        self.inputs, self.base, self.sp, self.run, self.clear = inputs, base, sp, run, clear
        self.t0 = float(inputs.t0_s)
        self.t_apply = self.t0 + base.timing.reaction_time_s
        self.t_next = self.t_apply + base.timing.period_s  # the next cycle's command takes effect
        self._schedules: dict[float, AlphaTransition] = {}
        self._windows: dict[int, tuple[AlphaTransition, CandidateWindow]] = {}  # id(schedule): the longest
        self._grid = SampleGrid(self.t0)

    def _schedule(self, alpha: float):
        """The executor's rate after alpha is commanded at t0 + t_r (once per alpha: (a) and (b) share it)."""
        if alpha not in self._schedules:
            schedule = self.inputs.path_preview.schedule
            self._schedules[alpha] = retarget(schedule, self.t_apply, alpha, self.sp.limits)
        return self._schedules[alpha]

    def _window(self, schedule: AlphaTransition, lead_s: float) -> ReferenceWindow:
        """The candidate's reference over [t0, t0 + lead + 2 samples] (the cycle reads it at t0 + t_r, at
        t0 + lead and at the lead-motion nodes). A shorter window on a schedule already sampled (the (a) and
        (b) checks of alpha_min: (b) keeps the schedule) is the prefix of the longer one (the same samples)."""
        horizon = lead_s + 2 * REFERENCE_STEP_S
        known = self._windows.get(id(schedule))
        if (
            known is not None
            and known[0] is schedule
            and known[1].times_s.shape[0] >= reference_samples(horizon)
        ):
            window = known[1].prefix(reference_samples(horizon))
        else:
            window = candidate_reference(self.inputs.path_preview, schedule, self.t0, horizon, self._grid)
            self._windows[id(schedule)] = (schedule, window)
        nodes, _ = gauss_legendre(self.t0, self.t0 + lead_s, self.base.zones.quadrature_nodes)
        # what the cycle reads: t0 + t_r (``predict``), the lead-motion nodes and t0 + L (``_sizing_stop``)
        window.prepare([self.t_apply, *nodes, self.t0 + lead_s])
        return window

    def safety_only(self, alpha: float):
        """(a) alone."""
        return self.run(self._window(self._schedule(alpha), self.base.lead_time_s), self.base)

    def __call__(self, alpha: float):
        """(b), then (a) where (b) passed and people are in view."""
        r_b = self.option(alpha)
        if r_b.decision != self.clear or r_b.humans.count == 0:
            return r_b
        return self.safety_only(alpha)

    def option(self, alpha: float):
        """(b) alone: the slow-down option."""
        slow = retarget(self._schedule(alpha), self.t_next, self.sp.alpha_min, self.sp.limits)
        reached = max(slow.t_end_s, self.t_next)  # alpha_min reached (the next cycle's slow-down is over)
        extra = max(reached - self.t0 - self.base.lead_time_s, 0.0)
        params = with_extra_lead(self.base, extra)
        return self.run(self._window(slow, params.lead_time_s), params)
