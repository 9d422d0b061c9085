"""The supervisory cycle (docs/design.md, "Timing model" and "The supervisory cycle") as one pure function.

``supervise`` runs one cycle at time t0:

1. check the latest joint state (present, finite, within Table II, not older than
   ``timing.joint_state_max_age_s``) and the latest skeletons (present, not older than
   ``timing.skeleton_timeout_cycles`` cycles, well formed); the people of the frame continue their tracks
   (``person_tracking``: parts not seen are held or bounded by their reach; a person with neither trunk nor
   head seen within the hold time is unknown, a fault);
2. predict the robot state at t0 + t_r on the executor's reference window (quintic Hermite interpolation);
   without a usable reference (missing, too old, not covering t0 + t_r), from the measured state at constant
   velocity with zero acceleration (flag ``prediction == "measured"``);
3. plan the candidate stop from that state with the stop-time strategy (paper section 2.2), starting at
   t0 + t_r; with zones valid until the next cycle, also the stop the next cycle would plan, from the
   reference state at t0 + T + t_r (``zones`` docstring);
4. robot capsules at the measured configuration, closest points of all robot x human capsule pairs;
5. size the zones (Table I over the lead time L = t_r, or T + t_r; Approach 1 per pair with the pair's
   direction) and the human allowances (arm speed, the age of each capsule);
6. decide: ``fault`` when an input is unsafe or the strategy failed or fell back (stop with the strategy's
   feasible stop, else t_s,wc, and the reason with its stable code, ``faults.FaultCode``), else ``stop`` when
   a pair violates its zone (distance < r_sz + r_h + allowance), else ``clear``.

Nothing raises out of ``supervise``: any exception becomes a fault result. ``Supervisor`` (mutable holder)
and ``advance`` (pure) add what persists between cycles: the previous t_s, the resume hysteresis
(``resume_gate``), the person tracks and the stop count; the node and the in-process study share them, so
both run the exact same logic (the node only converts messages).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ssm_supervisor.approaches import PER_PAIR_APPROACHES
from ssm_supervisor.body_regions import capsule_limits
from ssm_supervisor.capsules import (
    HUMAN_CAPSULE_NAMES,
    HumanCapsules,
    body_parts,
    empty_human_capsules,
    valid_capsules,
)
from ssm_supervisor.cycle_data import (
    DECISION_CLEAR,
    DECISION_FAULT,
    DECISION_STOP,
    ClosestPair,
    CycleInputError,
    CycleInputs,
    CycleResult,
    crash_result,
)
from ssm_supervisor.distances import closest_points
from ssm_supervisor.faults import Fault, FaultCode, fault_code, fault_text
from ssm_supervisor.keypoints import NUM_KEYPOINTS
from ssm_supervisor.params import SupervisorParams
from ssm_supervisor.person_tracking import PeopleTracks, update_tracks
from ssm_supervisor.pfl_zones import PflZones, cut_zones, horizon_speeds
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.stop_trajectory import InvalidStateError, StopTrajectory, validate_state
from ssm_supervisor.zones import (
    LeadStates,
    Zones,
    capsule_speed_m_s,
    endpoint_speed,
    human_allowance_m,
    lead_states,
    size_zones,
    stop_and_lead_speeds,
)

# ----- the cycle -----------------------------------------------------------------------------------------


def supervise(
    inputs: CycleInputs,
    params: SupervisorParams,
    model,
    strategy,
    prev_stop_time_s: float,
    clock: Callable[[], float] = time.perf_counter,
    tracks: PeopleTracks | None = None,
) -> CycleResult:
    """One supervisory cycle (module docstring). Never raises: an exception becomes a fault result.

    ``model`` a RobotModel (``limits``, ``nq``, the capsules, ``capsule_points``, ``capsule_points_and_velocities``);
    ``strategy`` a StopTimeStrategy (``solve(q_i, dq_i, ddq_i, prev_stop_time_s)``); ``clock`` the timer of
    the cycle's own duration (wall clock by default); ``tracks`` the person tracker's state after the
    previous cycle (``person_tracking``; None: nobody tracked yet).
    """
    start = clock()
    tracks = tracks if tracks is not None else PeopleTracks()
    try:
        return Cycle(inputs, params, model, strategy, float(prev_stop_time_s), clock, start, tracks).run()
    except Exception as exc:
        return replace(crash_result(inputs, params, model, exc, clock() - start), tracks=tracks)


@dataclass
class Cycle:
    """Working state of one cycle (not part of the API)."""

    inputs: CycleInputs
    params: SupervisorParams
    model: object
    strategy: object
    prev_stop_time_s: float
    clock: Callable[[], float]
    start: float
    tracks: PeopleTracks
    faults: list[Fault] = field(default_factory=list)  # (code, text), ``faults`` module
    notes: list[str] = field(default_factory=list)

    def _fault(self, code: FaultCode, text: str) -> None:
        self.faults.append(Fault(code, text))

    def run(self) -> CycleResult:
        p = self.params
        t0 = float(self.inputs.t0_s)
        if not np.isfinite(t0):
            raise CycleInputError(f"cycle time is not finite: {t0}")
        t_r, t_wc = p.timing.reaction_time_s, p.stop_time.t_s_wc_s
        lead = p.lead_time_s
        q_meas, dq_meas, js_age = self.joint_state(t0)
        humans, sk_age = self.humans(t0)
        predicted, prediction = self.predict(t0 + t_r, q_meas, dq_meas)
        trajectory, stop_result, solve_time = self.plan(predicted, t_wc)
        sizing, lead_motion, sizing_solve = self._sizing_stop(t0, lead, trajectory, q_meas, dq_meas)
        robot_q = q_meas if q_meas is not None else (predicted[0] if predicted is not None else None)
        r_v = np.asarray(self.model.capsule_radius_m, dtype=float)
        segments, pairs = self.robot_pairs(robot_q, humans)
        zones = self._zones(sizing, pairs, r_v, lead, lead_motion, humans.names)
        ages = t0 - humans.seen_s if humans.seen_s is not None else sk_age
        allowance = _allowance(p, zones, humans.names, lead, ages)
        check = _check_pairs(pairs, zones, humans, r_v, allowance)
        decision = self._decide(check, humans)
        elapsed = self.clock() - self.start
        if elapsed > p.timing.cycle_budget_s:
            self._fault(
                FaultCode.CYCLE_OVERRUN,
                f"cycle overran its budget: {elapsed * 1e3:.1f} ms > {p.timing.cycle_budget_s * 1e3:.1f} ms",
            )
            decision = DECISION_FAULT
        if decision == DECISION_FAULT and predicted is not None and not self._fault_stop_ok(stop_result):
            trajectory = StopTrajectory.plan(*predicted, t_wc)
        names = tuple(self.model.capsule_names)
        closest = _closest(check, pairs, humans, names)
        if closest is not None and isinstance(zones, PflZones):
            closest = self._pfl_closest(closest, check, zones, humans.names, q_meas, dq_meas)
        zone_k, sep_k = _per_capsule(zones, check)
        return CycleResult(
            decision=decision,
            reasons=tuple(
                [fault_text(f) for f in self.faults] + check.violation_reasons(names, humans) + self.notes
            ),
            fault_codes=tuple(fault_code(f) for f in self.faults),
            t0_s=t0,
            stop_start_s=t0 + t_r,
            stop_time_s=trajectory.stop_time_s if trajectory is not None else t_wc,
            stop_trajectory=trajectory,
            stop_result=stop_result,
            approach=p.approach,
            solver=p.solver if p.approach == "optimal" else "",
            feasible=bool(getattr(stop_result, "feasible", False)),
            fallback=bool(getattr(stop_result, "fallback", stop_result is None)),
            binding_limit=str(getattr(stop_result, "binding", "")),
            prediction=prediction,
            predicted_state=predicted,
            capsule_names=names,
            robot_segments_m=segments,
            robot_radius_m=r_v,
            zone_radius_m=zone_k,
            separation_m=sep_k,
            zones=zones,
            humans=humans,
            pair_distance_m=check.distance,
            pair_zone_radius_m=check.radius,
            pair_zone_margin_m=check.margin,
            closest=closest,
            min_distance_m=_min(check.distance),
            min_clearance_m=_min(check.clearance),
            min_zone_margin_m=_min(check.margin),
            violations=int((check.margin < 0.0).sum()),
            people=humans.people,
            skeleton_age_s=sk_age,
            joint_state_age_s=js_age,
            solve_time_s=solve_time + sizing_solve,
            cycle_time_s=self.clock() - self.start,
            tracks=self.tracks,
            zone_stop_time_s=zones.stop_time_s,
        )

    # ----- inputs ---------------------------------------------------------------------------------------
    def joint_state(self, t0: float) -> tuple[np.ndarray | None, np.ndarray | None, float]:
        """Measured (q, dq) if usable (finite, shape (n,)), their age; faults for anything unsafe."""
        inp, lim = self.inputs, self.params.timing.joint_state_max_age_s
        if inp.joint_state_error:
            self._fault(FaultCode.JOINT_STATE_MALFORMED, f"malformed joint state: {inp.joint_state_error}")
            return None, None, float("nan")
        if inp.joint_state_stamp_s is None:
            self._fault(FaultCode.JOINT_STATE_MISSING, "no joint state received")
            return None, None, float("nan")
        age = t0 - float(inp.joint_state_stamp_s)
        try:
            q, dq, _ = validate_state(inp.q_rad, inp.dq_rad_s, np.zeros(self.model.nq), self.model.limits)
        except InvalidStateError as exc:
            self._fault(FaultCode.JOINT_STATE_INVALID, f"joint state invalid: {exc}")
            q = dq = None
            try:
                q, dq = (np.asarray(x, dtype=float) for x in (inp.q_rad, inp.dq_rad_s))
                if q.shape != (self.model.nq,) or dq.shape != q.shape or not np.isfinite([q, dq]).all():
                    q = dq = None
            except (TypeError, ValueError):
                q = dq = None
        if not np.isfinite(age) or age > lim:
            self._fault(
                FaultCode.JOINT_STATE_STALE,
                f"joint state stale: {age * 1e3:.1f} ms old (limit {lim * 1e3:.1f} ms)",
            )
        elif age < -self.params.timing.period_s:  # newer than t0 is fine (sim time quantises the clock)
            self._fault(
                FaultCode.JOINT_STATE_FUTURE,
                f"joint state stamped {-age * 1e3:.1f} ms in the future (clock mismatch)",
            )
        return q, dq, age

    def humans(self, t0: float) -> tuple[HumanCapsules, float]:
        """Human capsules of the latest skeletons and their age; faults for anything unsafe."""
        inp, timing = self.inputs, self.params.timing
        if inp.skeleton_error:
            self._fault(FaultCode.SKELETON_MALFORMED, f"malformed skeleton: {inp.skeleton_error}")
        if inp.skeleton_stamp_s is None:
            self._fault(FaultCode.SKELETON_MISSING, "no skeleton received")
            return empty_human_capsules(), float("nan")
        age = t0 - float(inp.skeleton_stamp_s)
        if not np.isfinite(age) or age > timing.skeleton_max_age_s:
            self._fault(
                FaultCode.SKELETON_STALE,
                f"no skeleton for {timing.skeleton_timeout_cycles} cycles "
                f"(latest {age * 1e3:.0f} ms old, limit {timing.skeleton_max_age_s * 1e3:.0f} ms)",
            )
        elif age < -timing.period_s:
            self._fault(
                FaultCode.SKELETON_FUTURE,
                f"skeleton stamped {-age * 1e3:.1f} ms in the future (clock mismatch)",
            )
        capsules = self.params.capsules
        try:
            if np.size(inp.keypoints_m) == 0 and np.size(inp.person_ids) == 0:
                parts = body_parts(np.zeros((0, NUM_KEYPOINTS, 3)), np.zeros((0, NUM_KEYPOINTS)), capsules)
            else:
                parts = body_parts(
                    inp.keypoints_m, inp.confidence, capsules, inp.person_ids, inp.position_uncertainty_m
                )
        except (TypeError, ValueError) as exc:
            self._fault(FaultCode.SKELETON_MALFORMED, f"malformed skeleton: {exc}")
            return empty_human_capsules(), age
        if parts.dropped:
            self.notes.append(f"{len(parts.dropped)} human capsule(s) dropped")
        if not self.params.tracking.enabled:
            humans = valid_capsules(parts, capsules)
            self.faults.extend(
                Fault(FaultCode.SKELETON_UNKNOWN, f"unknown skeleton: {r}") for _, r in humans.unknown
            )
            return humans, age
        speed = capsule_speed_m_s(self.params.zones, HUMAN_CAPSULE_NAMES[: capsules.count])
        tracked = update_tracks(
            self.tracks, parts, float(inp.skeleton_stamp_s), t0, capsules, self.params.tracking, speed
        )
        self.tracks = tracked.tracks
        self.faults.extend(Fault(FaultCode.SKELETON_UNKNOWN, text) for text in tracked.faults)
        self.notes.extend(tracked.notes)
        return tracked.humans, age

    def robot_pairs(self, robot_q, humans: HumanCapsules):
        """Robot capsules at ``robot_q`` (NaN when unknown) and their closest points to every human capsule."""
        if robot_q is None:
            return np.full((self.model.capsule_count, 2, 3), np.nan), None
        segments = self.model.capsule_points(robot_q)
        return segments, closest_points(segments, humans.segments_m)

    def _usable_reference(self, t0: float, t_end: float) -> tuple[ReferenceWindow | None, str]:
        """The reference window if it is fresh and covers [t0, t_end], else None and why not."""
        ref, timing = self.inputs.reference, self.params.timing
        if ref is None:
            return None, "no reference"
        ref_age = t0 - ref.start_s
        if ref_age > timing.reference_max_age_s:
            return None, f"reference {ref_age * 1e3:.0f} ms old"
        if not ref.covers(t_end):
            return None, f"reference [{ref.start_s:.3f}, {ref.end_s:.3f}] s misses {t_end:.3f} s"
        return ref, ""

    def predict(self, t_start: float, q, dq) -> tuple[tuple | None, str]:
        """State at t0 + t_r: on the reference if usable, else from the measured state (constant velocity)."""
        t0 = t_start - self.params.timing.reaction_time_s
        ref, why = self._usable_reference(t0, t_start)
        if ref is not None:
            state = ref.state_at(t_start)
            if self._valid_prediction(state, "reference"):
                return state, "reference"
            return None, "none"
        if q is None:
            self._fault(
                FaultCode.NO_ROBOT_STATE, f"no robot state to plan a stop from ({why}, no valid joint state)"
            )
            return None, "none"
        dt = t_start - float(self.inputs.joint_state_stamp_s)
        state = (q + dq * dt, dq.copy(), np.zeros_like(q))
        self.notes.append(f"{why}: state at t0 + t_r predicted from the measured state at constant velocity")
        if self._valid_prediction(state, "measured"):
            return state, "measured"
        return None, "none"

    def _valid_prediction(self, state, source: str) -> bool:
        try:
            validate_state(*state, self.model.limits)
        except InvalidStateError as exc:
            self._fault(FaultCode.PREDICTION_INVALID, f"predicted state ({source}) invalid: {exc}")
            return False
        return True

    # ----- stop, zones, decision ------------------------------------------------------------------------
    def plan(self, predicted, t_wc: float):
        """(trajectory, strategy result, solve time): the strategy's stop, or t_s,wc on a fault."""
        if predicted is None:
            return None, None, 0.0
        if self.faults and not self.params.stop_time.plan_fault_stops:  # the paper: t_s,wc, no optimisation
            return StopTrajectory.plan(*predicted, t_wc), None, 0.0
        try:
            res = self.strategy.solve(*predicted, self.prev_stop_time_s)
        except Exception as exc:
            self._fault(
                FaultCode.STRATEGY_ERROR,
                f"stop-time strategy failed ({type(exc).__name__}: {exc}): t_s,wc used",
            )
            return StopTrajectory.plan(*predicted, t_wc), None, 0.0
        if res.fallback:
            self._fault(FaultCode.STRATEGY_FALLBACK, f"stop-time strategy fell back to t_s,wc: {res.reason}")
        elif not res.feasible:
            self.notes.append(f"stop trajectory not feasible ({res.binding}): {res.reason}")
        return res.trajectory, res, float(res.solve_time_s)

    def _fault_stop_ok(self, stop_result) -> bool:
        """Whether a fault may use the strategy's stop (``stop_time.plan_fault_stops``: a feasible stop that
        is no fallback, planned from a valid state); else the fault stop has t_s,wc (the paper)."""
        return bool(
            self.params.stop_time.plan_fault_stops
            and stop_result is not None
            and stop_result.feasible
            and not stop_result.fallback
        )

    def _sizing_stop(self, t0: float, lead: float, trajectory, q, dq):
        """(stop, lead motion (k,), its states (``zones.LeadStates``, ``_zones`` computes it) or None, solve
        time) the zones are sized with (``zones`` docstring).

        Table I (lead = t_r): this cycle's stop, S_r from its start speed. Zones valid until the next cycle
        (lead = T + t_r): the stop the next cycle would plan, from the reference state at t0 + lead, and the
        distance the capsules move along the reference over [t0, t0 + lead] (from the measured state at
        constant velocity without a usable reference).
        """
        p = self.params
        if not p.zones.valid_until_next_cycle or trajectory is None or self.faults:
            return trajectory, None, 0.0
        ref, _ = self._usable_reference(t0, t0 + lead)
        nodes = p.zones.quadrature_nodes
        if ref is not None:
            state = ref.state_at(t0 + lead)
            # the lead motion's states; their velocities with the stop's (``_zones``: one batch)
            per_pair = p.approach in PER_PAIR_APPROACHES
            motion = lead_states(ref.state_at, t0, lead, nodes) if per_pair else None
        elif q is not None:
            dt = t0 + lead - float(self.inputs.joint_state_stamp_s)
            state = (q + dq * dt, dq.copy(), np.zeros_like(q))
            motion = endpoint_speed(self.model.capsule_points_and_velocities(q, dq)[1]) * lead
        else:
            return trajectory, None, 0.0
        if p.approach == "static":
            return StopTrajectory.plan(*state, p.stop_time.t_s_wc_s), None, 0.0
        try:
            res = self.strategy.solve(*state, self.prev_stop_time_s)
        except InvalidStateError as exc:  # beyond Table II at t0 + lead: the next cycle would fault
            self.notes.append(f"next cycle's stop not planned ({exc}): zones sized with this cycle's stop")
            return trajectory, motion, 0.0
        return res.trajectory, motion, float(res.solve_time_s)

    def _zones(self, trajectory, pairs, r_v: np.ndarray, lead: float, lead_motion, human_names) -> Zones:
        """Table I for the configured approach (the static zones when no stop could be planned); Approach 5
        cuts Approach 1's zones per pair where the robot is slow enough (``pfl_zones``)."""
        p = self.params
        approach = p.approach
        if trajectory is None:
            approach = "static"  # nothing to integrate: the largest zones, for display (this is a fault)
        kin, states = None, lead_motion if isinstance(lead_motion, LeadStates) else None
        if states is not None:
            lead_motion = None  # computed with the stop's kinematics (none for the static zones)
        lead_speed = None
        if approach != "static":
            kin, lead_speed = stop_and_lead_speeds(self.model, trajectory, p.zones.quadrature_nodes, states)
            lead_motion = lead_motion if states is None else states.weights_s @ lead_speed
        t_s = trajectory.stop_time_s if trajectory is not None else p.stop_time.t_s_wc_s
        directions = pairs.directions() if pairs is not None else None
        zones = size_zones(
            approach, p.zones, r_v, lead, t_s, p.stop_time.t_s_wc_s, kin, directions, lead_motion
        )
        if approach != "pfl_scaling" or directions is None:
            return zones
        # the lead at its nodes; else a constant speed: the measured one, or Table I's start speed
        if states is not None:
            horizon = horizon_speeds(lead, t_s, states.weights_s, lead_speed, kin, directions)
        else:
            speed = lead_motion / lead if lead_motion is not None else endpoint_speed(kin.start_velocity_m_s)
            horizon = horizon_speeds(lead, t_s, None, speed, kin, directions)
        limits = capsule_limits(p.contact, float(self.model.moving_mass_kg))
        _, v_perm = limits.of(human_names)
        return cut_zones(
            zones, horizon, np.asarray(v_perm), p.contact.speed_margin, p.zones.v_h_m_s, p.zones.xi_m, r_v
        )

    def measured_speeds(self, state) -> np.ndarray:
        """End-point speed v_k (k,) [m/s] of each robot capsule at the measured ``state`` (q, dq)."""
        return endpoint_speed(self.model.capsule_points_and_velocities(*state)[1])

    def _pfl_closest(self, closest: ClosestPair, check, zones: PflZones, human_names, q, dq) -> ClosestPair:
        """The closest pair with its body region, v_perm and the robot capsule's speed at the joint state."""
        p = self.params
        k, j = np.unravel_index(np.argmin(check.margin), check.margin.shape)
        regions, _ = capsule_limits(p.contact, float(self.model.moving_mass_kg)).of(human_names)
        speed = float("nan") if q is None or dq is None else float(self.measured_speeds((q, dq))[k])
        return replace(
            closest,
            body_region=regions[j],
            permissible_speed_m_s=float(zones.permissible_speed_m_s[j]),
            robot_speed_m_s=speed,
        )

    def _decide(self, check: _PairCheck, humans: HumanCapsules) -> str:
        if self.faults:
            return DECISION_FAULT
        if (check.margin < 0.0).any():
            return DECISION_STOP
        self.notes.insert(
            0,
            "nobody in view" if humans.count == 0 else f"clear: min zone margin {_min(check.margin):.3f} m",
        )
        return DECISION_CLEAR


@dataclass(frozen=True)
class _PairCheck:
    distance: np.ndarray  # (k, m)
    radius: np.ndarray  # (k, m) r_sz
    margin: np.ndarray  # (k, m) distance - r_sz - r_h
    clearance: np.ndarray  # (k, m) distance - r_v - r_h

    def violation_reasons(self, names, humans: HumanCapsules) -> list[str]:
        if not (self.margin < 0.0).any():
            return []
        k, j = np.unravel_index(np.argmin(self.margin), self.margin.shape)
        n = int((self.margin < 0.0).sum())
        return [
            f"zone violated: {names[k]} zone (r_sz {self.radius[k, j]:.3f} m) - "
            f"person {humans.person_ids[j]} {humans.names[j]}, margin {self.margin[k, j]:.3f} m ({n} pair(s))"
        ]


def _check_pairs(
    pairs, zones: Zones, humans: HumanCapsules, r_v: np.ndarray, allowance_m: np.ndarray
) -> _PairCheck:
    """Violation when distance < r_sz + r_h + allowance (``zones.human_allowance_m``), for every pair."""
    if pairs is None:
        empty = np.zeros((r_v.shape[0], 0))
        return _PairCheck(empty, empty, empty, empty)
    r_h = humans.radii_m[None, :]
    return _PairCheck(
        distance=pairs.distance_m,
        radius=zones.radius_m,
        margin=pairs.distance_m - zones.radius_m - r_h - _per_pair(allowance_m),
        clearance=pairs.distance_m - r_v[:, None] - r_h,
    )


def _per_pair(allowance_m) -> np.ndarray:
    """The allowance per human capsule (m,) as a row (1, m); per pair (k, m) as it is (Approach 5)."""
    a = np.asarray(allowance_m)
    return a if a.ndim == 2 else a[None, :]


def _allowance(p: SupervisorParams, zones: Zones, names, lead: float, ages) -> np.ndarray:
    """``zones.human_allowance_m`` over the zones' horizon: L + t_s' (m,), or per pair t_perm (k, m) for
    Approach 5: the arms' extra speed over the time the zone covers, plus the age term (the same floats
    where t_perm = L + t_s': addition commutes)."""
    if not isinstance(zones, PflZones):
        return human_allowance_m(p.zones, names, lead, zones.stop_time_s, ages)
    age_term = human_allowance_m(p.zones, names, 0.0, 0.0, ages)
    extra = capsule_speed_m_s(p.zones, names) - p.zones.v_h_m_s
    return age_term[None, :] + extra[None, :] * zones.permitted_time_s


def _closest(check: _PairCheck, pairs, humans: HumanCapsules, names) -> ClosestPair | None:
    if check.margin.size == 0:
        return None
    k, j = np.unravel_index(np.argmin(check.margin), check.margin.shape)
    return ClosestPair(
        robot_capsule=names[k],
        human_capsule=humans.names[j],
        person_id=int(humans.person_ids[j]),
        distance_m=float(check.distance[k, j]),
        clearance_m=float(check.clearance[k, j]),
        zone_margin_m=float(check.margin[k, j]),
        zone_radius_m=float(check.radius[k, j]),
        point_robot_m=pairs.point_robot_m[k, j].copy(),
        point_human_m=pairs.point_human_m[k, j].copy(),
    )


def _per_capsule(zones: Zones, check: _PairCheck) -> tuple[np.ndarray, np.ndarray]:
    """r_sz and S_p per robot capsule toward its closest human capsule (direction-free when nobody)."""
    if check.margin.shape[1] == 0:
        return zones.capsule_radius_m.copy(), zones.capsule_separation_m.copy()
    j = np.argmin(check.margin, axis=1)
    k = np.arange(check.margin.shape[0])
    return zones.radius_m[k, j].copy(), zones.separation_m[k, j].copy()


def _min(x: np.ndarray) -> float:
    return float(x.min()) if x.size else float("inf")
