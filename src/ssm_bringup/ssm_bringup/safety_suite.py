"""One episode of the adversarial safety suite, and the figures of many: the in-process cell of ``batch_run``.

``run_episode(EpisodeSpec(family, approach, seed))`` builds the episode's ``Scenario`` (safety_scenarios),
then runs the cell exactly as ``batch_run`` does (its ``CellLoop``: RobotSim at 1 kHz, camera frames at 30 Hz
stamped with their capture time, the 20 Hz ``Supervisor`` on ``CONSTANT_CLOCK``, a stop pushed at t0 with
start t0 + t_r), with two differences:

- the skeletons come from the scripted people (``ScriptedSource``: true keypoints, confidence 1, except
  where a drop-out burst hides a group of keypoints or the whole person);
- the robot starts at the scenario's task phase: running at full speed (``RobotSim(start_s=...)`` without
  waiting), with the supervisor first cleared by ``resume.hold_time_s`` of person-free cycles at rest before
  t = 0 (``prime_supervisor``: the state a cleared supervisor has on a person-free cell), or at rest waiting
  to be cleared (``inside_at_resume``: the supervisor's start-up state).

Contact (issue 13): the TRUE body overlapping a robot capsule while any joint moves faster than
``check.contact_speed_rad_s`` (1e-3 rad/s), checked every ``check.period_s`` (5 ms) of cell time. The true
body = the supervisor's six capsules from the true keypoints (radii of the approach's parameter file) plus
the two hands (wrist -> tip, radius ``capsules.hand_radius_m`` if the supervisor has it, else
``body.hand_radius_m``); robot capsules from ``RobotModel.capsule_points`` with r_v of the robot description.
Clearance = axis distance - r_robot - r_human (``ssm_supervisor.distances.closest_points``).
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
from dataclasses import dataclass

import numpy as np

from fluency_logger.contact_rule import contact_speed_ratio, violation_gap_m
from fluency_logger.metrics import true_runs
from human_tracker import camera as cam
from human_tracker.body import load_body_constants, surface_to_joint_m
from human_tracker.cameras import load_rig, resolve_rig_calibration
from human_tracker.frames import Person, SkeletonFrame
from human_tracker.paths import load_floor_plan
from human_tracker.sources import camera_keypoints, resolve_calibration, rig_keypoints
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.segments import MODES
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_bringup.batch_run import CONSTANT_CLOCK, CellLoop, Recorder, shared_model
from ssm_bringup.cell_loop import ContactSample
from ssm_bringup.clearance_probe import permissible_speeds, robot_speeds
from ssm_bringup.config import config_path, robot_config_name
from ssm_bringup.safety_body import TRUE_CAPSULE_NAMES, true_capsule_radii, true_capsules
from ssm_bringup.safety_scenarios import Scenario, load_safety_config, scenario
from ssm_bringup.study_plan import load_design
from ssm_supervisor.cycle_data import CycleInputs, no_people
from ssm_supervisor.distances import closest_points
from ssm_supervisor.keypoints import KEYPOINT_INDEX, NUM_KEYPOINTS
from ssm_supervisor.params import PAPER_CHECK, SupervisorParams, load_params, with_values
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.robot_description import DEFAULT_ROBOT
from ssm_supervisor.supervisor import StepOutput, Supervisor

APPROACHES: tuple[str, ...] = (
    "optimal",
    "linear_search",
    "static",
    "speed_scaling",
    "pfl_scaling",
)  # 4, 5: issues 14, 23
"""Default approaches: parameter files ``ssm_bringup/config/<name>.yaml`` (a new approach = a new file)."""


PAPER_VARIANT = "+paper"  # "optimal+paper": the approach with the paper's check (params.PAPER_CHECK)


def approach_params(name: str, robot: str = DEFAULT_ROBOT) -> SupervisorParams:
    """The supervisor parameters of an approach by name on ``robot`` (``config/<name>.yaml``, or
    ``config/<robot>/<name>.yaml``); with the suffix ``+paper`` the same file with the paper's check
    (``ssm_supervisor.params.PAPER_CHECK``), to see what it misses."""
    base = name.removesuffix(PAPER_VARIANT)
    params = load_params(config_path(f"{robot_config_name(base, robot)}.yaml"))
    return with_values(params, PAPER_CHECK) if name.endswith(PAPER_VARIANT) else params


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode: reproducible from these alone (the robot: the Panda unless given)."""

    family: str
    approach: str
    seed: int
    robot: str = DEFAULT_ROBOT

    @property
    def label(self) -> str:
        base = f"{self.family}:{self.approach}:{self.seed}"
        return base if self.robot == DEFAULT_ROBOT else f"{base}@{self.robot}"


# ----- the people's skeletons ------------------------------------------------------------------------------
class ScriptedSource:
    """Camera frames of the scripted people (``human_tracker`` source interface: ``frame_index_at``,
    ``frame``): frame k captured at k / fps, true keypoints with confidence 1 (or, for a camera scenario,
    the keypoints, confidences and codes of human_tracker's camera pipeline), bursts as confidence 0."""

    def __init__(self, sc: Scenario, cfg: dict, fps: float = 30.0):
        self.frame_period_s = 1.0 / fps
        n = int(math.ceil(sc.duration_s / self.frame_period_s)) + 2
        t = np.arange(n) * self.frame_period_s
        self.t_s = t
        parts = cfg["families"]["occlusion"]["parts"]
        truth = [p.keypoints(t, cfg) for p in sc.people]
        bounds = [None] * len(truth)
        if sc.camera:
            seen, confidence, bounds = camera_view(sc, cfg, truth, t)
        else:
            seen = [kp for kp, _ in truth]
            confidence = [np.ones((n, NUM_KEYPOINTS)) for _ in truth]
        people = []
        for p, kp, conf, bound in zip(sc.people, seen, confidence, bounds, strict=True):
            conf = np.array(conf, dtype=float)
            present = np.ones(n, dtype=bool)
            for b in sc.bursts:
                if b.person_id != p.person_id:
                    continue
                hidden = (t >= b.t_start_s) & (t < b.t_start_s + b.duration_s)
                if parts[b.part] == ["person"]:
                    present &= ~hidden
                else:
                    idx = [KEYPOINT_INDEX[k] for k in parts[b.part]]
                    conf[np.ix_(hidden, idx)] = 0.0
            kp = np.where(conf[..., None] > 0, kp, np.nan)
            people.append((p.person_id, kp, conf, present, bound))
        self._people = people

    def frame_index_at(self, t_s: float) -> int | None:
        if t_s < 0:
            return None
        return min(int(math.floor(t_s / self.frame_period_s + 1e-9)), len(self.t_s) - 1)

    def frame(self, index: int) -> SkeletonFrame:
        people = tuple(
            Person(pid, kp[index], conf[index], position_uncertainty_m=None if u is None else u[index])
            for pid, kp, conf, present, u in self._people
            if present[index]
        )
        return SkeletonFrame(int(index), float(self.t_s[index]), people)


def camera_view(sc: Scenario, cfg: dict, truth, t_s=None) -> tuple[list[np.ndarray], list[np.ndarray], list]:
    """The scripted people's keypoints (n, 18, 3), confidences (n, 18) and keypoint bounds (n, 18) (None
    with the single camera) through human_tracker's camera pipeline (``sources.camera_keypoints``; with
    ``camera.cameras`` >= 1 of data/safety.yaml, the first N cameras of human_tracker's cameras.yaml, each
    calibrated, fused and bounded: ``sources.rig_keypoints``): the scene is their eight true capsules with
    surface radii (``camera`` in data/safety.yaml), the table and the floor; the noise seed is the
    episode's seed."""
    model, t_true = cam.load_camera()
    plan = load_floor_plan()
    tb = plan.table
    kps = np.stack([kp for kp, _ in truth], axis=1)  # (n, P, 18, 3)
    caps = np.concatenate([true_capsules(kp, tips) for kp, tips in truth], axis=1)  # (n, 8 P, 2, 3)
    scene = cam.Scene(
        caps,
        np.concatenate([_surface_radii(cfg, p.stature_m) for p in sc.people]),
        t_true,
        np.arange(kps.shape[0]),
        plan.floor_z_m,
        (tb.x_min_m, tb.x_max_m, tb.y_min_m, tb.y_max_m, plan.floor_z_m, tb.top_z_m),
    )
    count = int(cfg["camera"].get("cameras", 0))
    if count > 0:
        from human_tracker.fusion import load_fusion_params
        from human_tracker.keypoint_bound import load_keypoint_bounds

        specs = load_rig().select(count)
        fused = rig_keypoints(
            kps,
            scene,
            model,
            specs,
            resolve_rig_calibration(specs, None, sc.seed),
            surface_to_joint_m(),
            sc.seed,
            np.arange(kps.shape[0]) / 30.0 if t_s is None else np.asarray(t_s),
            load_fusion_params(model),
            load_keypoint_bounds(),
        )
        return (
            [fused.keypoints_m[:, i] for i in range(len(truth))],
            [fused.confidence[:, i] for i in range(len(truth))],
            [fused.uncertainty_m[:, i] for i in range(len(truth))],
        )
    t_est = resolve_calibration(cfg["camera"]["calibration"], t_true, sc.seed)
    kp, conf, _ = camera_keypoints(kps, scene, model, t_est, surface_to_joint_m(), sc.seed)
    return [kp[:, i] for i in range(len(truth))], [conf[:, i] for i in range(len(truth))], [None] * len(truth)


def _surface_radii(cfg: dict, stature_m: float) -> np.ndarray:
    """Surface radii (8,) [m] of ``TRUE_CAPSULE_NAMES`` for the depth camera (data/safety.yaml ``camera``)."""
    k = load_body_constants()
    head = 0.5 * float(cfg["body"]["head_breadth"]) * stature_m
    limbs = [k.upper_arm_radius_m, k.upper_arm_radius_m, k.forearm_radius_m, k.forearm_radius_m]
    return np.array([head, cfg["camera"]["trunk_surface_radius_m"], *limbs, k.hand_radius_m, k.hand_radius_m])


# ----- the contact probe --------------------------------------------------------------------------------------
class TrueBodyProbe:
    """Clearance [m] of the true body (module docstring) at the check instants, every ``period_s``.

    ``clearances(ticks, dt_s, qs, dqs)`` (``CellLoop``'s probe interface) returns the true-body clearance, the
    six-capsule clearance and the contact rule's figures (``cell_loop.ContactSample``), and keeps per instant
    the closest pair (robot capsule, human capsule, person).
    """

    def __init__(self, sc: Scenario, cfg: dict, model, params: SupervisorParams):
        self.model = model
        self.period_s = float(cfg["check"]["period_s"])
        n = int(math.ceil(sc.duration_s / self.period_s)) + 2
        t = np.arange(n) * self.period_s
        segs = [true_capsules(*p.keypoints(t, cfg)) for p in sc.people]
        self.segments = np.stack(segs, axis=1)  # (n, P, 8, 2, 3)
        hand_r = getattr(params.capsules, "hand_radius_m", None)
        hand_r = float(cfg["body"]["hand_radius_m"] if hand_r is None else hand_r)
        self.radii = true_capsule_radii(params.capsules, hand_r)
        self.r_robot = np.asarray(model.capsule_radius_m, dtype=float)
        self.v_perm = permissible_speeds(params, model, TRUE_CAPSULE_NAMES)  # (8,) or None (Approaches 1-4)
        self.pair_t: list[float] = []
        self.pair: list[tuple[int, int, int]] = []  # (robot capsule, human capsule, person index)

    def clearances(
        self, ticks: list[int], dt_s: float, q: list[np.ndarray], dq: list[np.ndarray]
    ) -> ContactSample:
        """One ``closest_points`` call for all instants; the diagonal (same-instant) blocks are used."""
        n = len(ticks)
        robot = np.concatenate([self.model.capsule_points(qi) for qi in q])  # (K n, 2, 3)
        idx = np.minimum(
            np.rint(np.asarray(ticks) * dt_s / self.period_s).astype(int), len(self.segments) - 1
        )
        hum = self.segments[idx]  # (n, P, 8, 2, 3)
        people, caps = hum.shape[1], hum.shape[2]
        n_robot = self.r_robot.shape[0]
        d = closest_points(robot, hum.reshape(-1, 2, 3)).distance_m.reshape(n, n_robot, n, people * caps)
        d = d[np.arange(n), :, np.arange(n), :]  # (n, K, P * 8)
        gap = d - self.r_robot[None, :, None] - np.tile(self.radii, people)[None, None, :]
        flat = gap.reshape(n, -1)
        best = flat.argmin(axis=1)
        for i in range(n):
            k, j = divmod(int(best[i]), people * caps)
            self.pair_t.append(ticks[i] * dt_s)
            self.pair.append((k, j % caps, j // caps))
        six = gap.reshape(n, n_robot, people, caps)[..., :6].reshape(n, -1).min(axis=1)
        speed = np.repeat(robot_speeds(self.model, q, dq), people * caps, axis=1)  # (n, K P 8), as ``flat``
        v_perm = None if self.v_perm is None else np.tile(self.v_perm, n_robot * people)
        return ContactSample(
            flat.min(axis=1),
            six,
            violation_gap_m(flat, speed, v_perm),
            contact_speed_ratio(flat, speed, v_perm),
        )


# ----- one episode --------------------------------------------------------------------------------------------
class _TimelineRecorder(Recorder):
    """``batch_run.Recorder`` plus each cycle's decision, reasons and the executor's mode (for --replay)."""

    def __init__(self, *args, sim=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.sim = sim
        self.cycles: list[dict] = []

    def cycle(self, out: StepOutput) -> None:
        super().cycle(out)
        r = out.result
        self.cycles.append(
            {
                "t0_s": r.t0_s,
                "state": out.state_name,
                "decision": r.decision,
                "stop_requested": bool(out.stop_requested),
                "stop_time_s": r.stop_time_s,
                "min_zone_margin_m": r.min_zone_margin_m,
                "min_clearance_m": r.min_clearance_m,
                "people": r.people,
                "executor": self.sim.mode if self.sim is not None else "",
                "reason": r.reasons[0] if r.reasons else "",
            }
        )


def prime_supervisor(supervisor: Supervisor, q_rad: np.ndarray, params: SupervisorParams) -> None:
    """Person-free cycles at rest at ``q_rad`` before t = 0 until the supervisor clears (module docstring).

    Cycles at t0 = -N T, ..., -T (T the period, N = hold time / T + 2); the reference window rests at q.
    """
    period = params.timing.period_s
    n = int(math.ceil(params.resume.hold_time_s / period)) + 2
    kp, conf, ids = no_people()
    times = np.arange(51) * 0.005
    out = None
    for i in range(n, 0, -1):
        t0 = -i * period
        q = np.tile(q_rad, (times.size, 1))
        inputs = CycleInputs(
            t0_s=t0,
            q_rad=np.array(q_rad),
            dq_rad_s=np.zeros_like(np.asarray(q_rad, dtype=float)),
            joint_state_stamp_s=t0,
            keypoints_m=kp,
            confidence=conf,
            person_ids=ids,
            skeleton_stamp_s=t0,
            reference=ReferenceWindow(t0 + times, q, np.zeros_like(q), np.zeros_like(q)),
        )
        out = supervisor.step(inputs, clock=CONSTANT_CLOCK)
    if out is None or not out.clear_to_resume:
        reason = "" if out is None else out.result.reason or out.hold_reason
        raise RuntimeError(f"the supervisor was not cleared by {n} person-free cycles at rest: {reason}")


def run_episode(spec: EpisodeSpec, keep_timeline: bool = False) -> dict:
    """Run one episode; never raises (an exception is returned as ``crash`` with its traceback)."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        out = _run(spec, keep_timeline)
        out["crash"] = None
    except Exception:
        out = {
            "family": spec.family,
            "approach": spec.approach,
            "seed": spec.seed,
            "robot": spec.robot,
            "crash": traceback.format_exc(),
        }
    out["wall_s"] = time.perf_counter() - wall0
    out["cpu_s"] = time.process_time() - cpu0
    return out


def _run(spec: EpisodeSpec, keep_timeline: bool) -> dict:
    cfg = load_safety_config()
    sc = scenario(spec.family, spec.seed, cfg, spec.robot)
    params = approach_params(spec.approach, spec.robot)
    if sc.camera and not int(cfg["camera"].get("cameras", 0)):  # one camera without bounds: Z_d in xi,
        # as the study's camera runs (study.yaml); with the rig the capsules grow by the keypoint bounds
        z_d = float(load_design().run["camera_position_uncertainty_m"])
        params = with_values(params, {"zones.xi_m": params.zones.xi_m + z_d})
    model = shared_model(params.stop_time.friction, params.robot)
    supervisor = Supervisor(params, model=model)
    sim = RobotSim(
        load_task(sc.task, robot=model.description),
        mode="kinematic",
        executor_config=ExecutorConfig(
            stop_time_wc_s=params.stop_time.t_s_wc_s,
            wait_for_clear_to_start=not sc.running,
            speed_override=params.speed_override,  # Approaches 4 and 5 (issues 14, 23)
            scaling_limits=params.speed_scaling.limits,
        ),
        model=model,
        start_s=sc.start_s,
    )
    if sc.running:
        prime_supervisor(supervisor, sim.joint_state().position, params)
    source = ScriptedSource(sc, cfg)
    probe = TrueBodyProbe(sc, cfg, model, params)
    names = tuple(model.capsule_names)
    rec = _TimelineRecorder(names, params.approach, copy_joints=False, joint_names=model.joint_names, sim=sim)
    loop = CellLoop(
        params, sim, supervisor, source, probe, rec, check_period_s=probe.period_s, max_time_s=sc.duration_s
    )
    loop.run()
    return _summary(spec, sc, cfg, sim, loop, rec, probe, names, keep_timeline)


def _summary(spec, sc, cfg, sim, loop, rec, probe, names, keep_timeline) -> dict:
    """Contacts, clearances, faults and stops of one episode (module docstring)."""
    dq = np.asarray(rec.dq, dtype=float).reshape(-1, sim.limits.nq)
    t = np.asarray(rec.clear_t, dtype=float)
    gap = np.asarray(rec.clear_m, dtype=float)
    six = np.asarray(rec.surface_m, dtype=float)
    ticks = np.minimum(np.rint(t / sim.dt_s).astype(int), dq.shape[0] - 1)
    speed = np.abs(dq[ticks]).max(axis=1) if ticks.size else np.zeros(0)
    moving = speed > float(cfg["check"]["contact_speed_rad_s"])
    hit = moving & (gap < 0.0)
    events = _contact_events(t, hit, gap, speed, probe, names)
    violation = moving & (np.asarray(rec.violation_gap_m, dtype=float) < 0.0)  # fluency_logger.contact_rule
    permitted = hit & ~violation
    ratio = np.asarray(rec.speed_ratio, dtype=float)
    cycles = len(rec.cycles)
    out = {
        "family": spec.family,
        "approach": spec.approach,
        "seed": spec.seed,
        "robot": spec.robot,
        "task": sc.task,
        "start_s": sc.start_s,
        "running_start": sc.running,
        "statures_m": [p.stature_m for p in sc.people],
        "contact": bool(hit.any()),
        "contact_events": len(events),
        "violation": bool(violation.any()),
        "violation_events": len(true_runs(violation)),
        "permitted_contact_events": len(true_runs(permitted)),
        "max_contact_speed_ratio": float(ratio[hit].max()) if hit.any() else 0.0,
        "contact_time_s": float(hit.sum() * probe.period_s),
        "depth_m": float(max(0.0, -gap[hit].min())) if hit.any() else 0.0,
        "hand_only_contact": bool(hit.any() and not (moving & (six < 0.0)).any()),
        "min_clearance_moving_m": float(gap[moving].min()) if moving.any() else None,
        "min_clearance_m": float(gap.min()) if gap.size else None,
        "cycles": cycles,
        "fault_cycles": int(loop.fault_cycles),
        "fault_codes": dict(loop.fault_codes),
        "stops": int(sim.status().stops),
        "stop_causes": dict(loop.stop_causes),
        "events": events[:5],
    }
    if keep_timeline:
        out["timeline"] = _timeline(rec, t, gap, speed, probe, names)
        out["scenario"] = _scenario_dict(sc)
    return out


def _contact_events(t, hit, gap, speed, probe: TrueBodyProbe, names) -> list[dict]:
    """Each run of consecutive contact instants: start, duration, depth, closest pair, joint speed."""
    events = []
    for i, j in true_runs(hit):
        k = i + int(np.argmin(gap[i : j + 1]))
        rk, hk, pk = probe.pair[k]
        events.append(
            {
                "t_s": float(t[i]),
                "duration_s": float(t[j] - t[i] + probe.period_s),
                "depth_m": float(-gap[k]),
                "robot_capsule": names[rk],
                "human_capsule": TRUE_CAPSULE_NAMES[hk],
                "person": int(pk),
                "max_joint_speed_rad_s": float(speed[i : j + 1].max()),
            }
        )
    return events


def _timeline(rec: _TimelineRecorder, t, gap, speed, probe, names) -> list[dict]:
    """Per supervisor cycle: its decision and the smallest true clearance until the next cycle."""
    rows = []
    for i, c in enumerate(rec.cycles):
        t_next = rec.cycles[i + 1]["t0_s"] if i + 1 < len(rec.cycles) else math.inf
        sel = np.flatnonzero((t > c["t0_s"]) & (t <= t_next))
        row = dict(c)
        if sel.size:
            k = sel[int(np.argmin(gap[sel]))]
            rk, hk, _ = probe.pair[k]
            row.update(
                true_clearance_m=float(gap[k]),
                pair=f"{names[rk]}-{TRUE_CAPSULE_NAMES[hk]}",
                joint_speed_rad_s=float(speed[sel].max()),
            )
        rows.append(row)
    return rows


def _scenario_dict(sc: Scenario) -> dict:
    d = dataclasses.asdict(sc)
    return d


def executor_mode_name(index: int) -> str:
    return MODES[index]


# ----- many episodes ----------------------------------------------------------------------------------------
def _percentile(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def aggregate(results: list[dict]) -> dict:
    """Per approach and family: episodes, contacts (episodes with a contact while moving), contact_events,
    violations (episodes with a violation, ``fluency_logger.contact_rule``), violation_events,
    permitted_contact_events, max_contact_speed_ratio,
    worst_depth_m, min_clearance_moving_m {p0, p1, p50}, fault_cycle_fraction, stops, crashes."""
    groups: dict[str, dict[str, list[dict]]] = {}
    for r in results:
        groups.setdefault(r["approach"], {}).setdefault(r["family"], []).append(r)
    out = {}
    for approach, fams in groups.items():
        out[approach] = {fam: _figures(rs) for fam, rs in sorted(fams.items())}
        out[approach]["all"] = _figures([r for rs in fams.values() for r in rs])
    return out


def _figures(rs: list[dict]) -> dict:
    ok = [r for r in rs if r.get("crash") is None]
    clear = [r["min_clearance_moving_m"] for r in ok if r["min_clearance_moving_m"] is not None]
    cycles = sum(r["cycles"] for r in ok)
    return {
        "episodes": len(rs),
        "contacts": sum(int(r["contact"]) for r in ok),
        "contact_events": sum(r["contact_events"] for r in ok),
        "violations": sum(int(r["violation"]) for r in ok),
        "violation_events": sum(r["violation_events"] for r in ok),
        "permitted_contact_events": sum(r["permitted_contact_events"] for r in ok),
        "max_contact_speed_ratio": max((r["max_contact_speed_ratio"] for r in ok), default=0.0),
        "hand_only_contacts": sum(int(r["hand_only_contact"]) for r in ok),
        "worst_depth_m": max((r["depth_m"] for r in ok), default=0.0),
        "min_clearance_moving_m": {
            "p0": _percentile(clear, 0),
            "p1": _percentile(clear, 1),
            "p50": _percentile(clear, 50),
        },
        "fault_cycle_fraction": (sum(r["fault_cycles"] for r in ok) / cycles) if cycles else 0.0,
        "stops": sum(r["stops"] for r in ok),
        "crashes": [{"seed": r["seed"], "traceback": r["crash"]} for r in rs if r.get("crash") is not None],
        "cpu_s_per_episode": (sum(r["cpu_s"] for r in rs) / len(rs)) if rs else 0.0,
    }


def worst_cases(results: list[dict], limit: int = 20) -> list[dict]:
    """The deepest contacts (then the smallest clearances while moving) per approach, for ``--replay``."""
    out = []
    for approach in sorted({r["approach"] for r in results}):
        rs = [r for r in results if r["approach"] == approach and r.get("crash") is None]
        rs.sort(
            key=lambda r: (
                -r["depth_m"],
                r["min_clearance_moving_m"] if r["min_clearance_moving_m"] is not None else math.inf,
            )
        )
        for r in rs[:limit]:
            out.append(
                {
                    "replay": f"{r['family']}:{approach}:{r['seed']}",
                    "family": r["family"],
                    "approach": approach,
                    "seed": r["seed"],
                    "depth_m": r["depth_m"],
                    "min_clearance_moving_m": r["min_clearance_moving_m"],
                    "events": r["events"],
                }
            )
    return out
