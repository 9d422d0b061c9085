"""Benchmark of the supervisory cycle (ssm_supervisor.cycle.supervise) and its stop-time strategies.

1. **States**: recorded-like inputs of the cell: the nominal Test A and Test B tasks (paper Tables III and IV,
   rest-to-rest quintics of 2.5 s through the four waypoints and back) sampled at the supervisor's 20 Hz for
   5 task cycles each (phase shifted by 3 ms per cycle), 2000 states in all. Each state comes with the
   executor's reference window (the next 0.25 s every 5 ms, as on /panda/reference), a joint state 1 ms old
   and one person nearby, 20 ms old: Test A walks back and forth on a line 1.0 m in front of the robot
   (y in [-1.2, 1.2] m, 1.0 m/s); Test B walks counter-clockwise on a circle of radius 1.1 m around the
   base (0.8 m/s). The person is a standing adult skeleton (18 keypoints) facing the robot.
2. **Cycle time** (wall clock around ``supervise``, everything included: input checks, prediction, stop
   time, capsules, distances, zones, decision) for each strategy, p50 / p99, with the parameter files of
   ``src/ssm_bringup/config`` (optimal.yaml with solver exact or ipopt, linear_search.yaml, static.yaml);
   the previous t_s is carried from cycle to cycle as in the node.
3. **optimal_exact against optimal_ipopt** on the same predicted states (the prediction does not depend on
   the strategy): per-state time ratio (median), t_s differences (exact minus ipopt over the states where
   ipopt did not fall back), fallback counts; the same for an IPOPT allowed to converge (max_iter 100).
4. **Distance step** (``distances.closest_points`` of the 4 robot capsules against 6 capsules per person) for
   1, 4 and 16 people, p50 / p99 over 2000 calls.
5. **speed_scaling against optimal_exact** (issue 14, target p99 <= 2x): step 2 gives both p99 from runs one
   after the other; ``speed_scaling_vs_optimal_exact_interleaved`` times the two state by state, alternately
   (a load that comes and goes hits both alike), on the states above ("near": the search ends at alpha_min
   after 3 candidate checks) and with the person twice as far ("far": the override is kept, raised or
   bisected, up to 8 checks), with the checks per cycle. Each state is the robot at the nominal rate, the
   override 1 before the cycle (``speed_scaling_cycle``).
6. **pfl_scaling against optimal_exact** (issue 23, Approach 5, target p99 <= 2x): as step 5, with Approach 5's
   check (the zones cut where the robot is slow enough for the body region).

Times are wall clock (``*_ms``) and, next to them, the CPU time of this thread (``cpu_*_ms``, which leaves out
the time the thread waited for a core): on a machine shared with other jobs the wall-clock p99 shows their
load, the CPU p99 the cost of the computation. The 1-minute load average is recorded.

``--robot ur10`` (issue 25) runs the same on another robot: its description, its own Tests A and B, its
parameter files (``config/ur10/``), the same number of states; it writes build/bench/supervisor_ur10.json.
The target: the UR10's cycle p99 within 1.2x the Panda's.

Writes build/bench/supervisor.json (``--out``). Run: ``.venv/bin/python bench/supervisor.py`` from the
repository root (about 1-2 minutes on 2 cores; ``--states N`` for a shorter run). Issue 14 alone:
``--strategies optimal_exact speed_scaling --distance-calls 0`` (steps 2 and 5 for those two).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "bench" / "supervisor.json"
CONFIG = ROOT / "src" / "ssm_bringup" / "config"

SEGMENT_S = 2.5  # paper Tables III and IV
PERIOD_S = 0.05  # 20 Hz supervisor (paper section 3.1)
REFERENCE_STEP_S, REFERENCE_SPAN_S = 0.005, 0.25  # /panda/reference (COMMON brief)
STRATEGIES = ("optimal_exact", "optimal_ipopt", "linear_search", "static", "speed_scaling", "pfl_scaling")
OVERRIDE_SEARCHES = ("speed_scaling", "pfl_scaling")  # Approaches 4 and 5: the override search per cycle

# A standing adult facing -x (toward the robot), keypoint offsets [m] from the point between the feet.
BODY = {
    "nose": (-0.10, 0.0, 1.62),
    "neck": (0.0, 0.0, 1.46),
    "right_shoulder": (0.0, 0.20, 1.43),
    "right_elbow": (0.02, 0.23, 1.14),
    "right_wrist": (-0.04, 0.24, 0.89),
    "left_shoulder": (0.0, -0.20, 1.43),
    "left_elbow": (0.02, -0.23, 1.14),
    "left_wrist": (-0.04, -0.24, 0.89),
    "right_hip": (0.0, 0.10, 0.96),
    "right_knee": (0.0, 0.10, 0.52),
    "right_ankle": (0.0, 0.10, 0.09),
    "left_hip": (0.0, -0.10, 0.96),
    "left_knee": (0.0, -0.10, 0.52),
    "left_ankle": (0.0, -0.10, 0.09),
    "right_eye": (-0.07, 0.03, 1.66),
    "left_eye": (-0.07, -0.03, 1.66),
    "right_ear": (0.0, 0.07, 1.64),
    "left_ear": (0.0, -0.07, 1.64),
}


ROBOT = {"name": "panda"}  # the robot of the run (``--robot``): its description, tasks and parameter files


def task(key: str):
    """The robot's nominal task (test_A / test_B: for the Panda paper Tables III and IV) as a function
    t -> (q, dq, ddq), periodic with one task cycle (4 x 2.5 s)."""
    from panda_sim_bridge.tasks import load_task

    nominal = load_task(f"test_{key}", robot=ROBOT["name"])
    per_cycle = len(nominal.segments) // nominal.cycles
    segments, knots = nominal.segments[:per_cycle], nominal.knots_s[: per_cycle + 1]

    def state(t: float):
        t = t % knots[-1]
        k = min(int(np.searchsorted(knots, t, side="right")) - 1, per_cycle - 1)
        return segments[k].state(t - knots[k])

    return state


def skeleton(key: str, t: float) -> np.ndarray:
    """Keypoints (18, 3) of the person of Test ``key`` at time t, in the robot base frame."""
    from ssm_supervisor.keypoints import KEYPOINT_INDEX, NUM_KEYPOINTS

    if key == "A":  # back and forth on y in [-1.2, 1.2] m at x = 1.0 m, 1.0 m/s
        phase = (t * 1.0) % 4.8
        pos, heading = np.array([1.0, -1.2 + (phase if phase < 2.4 else 4.8 - phase), 0.0]), 0.0
    else:  # counter-clockwise circle of radius 1.1 m, 0.8 m/s
        a = 0.8 * t / 1.1
        pos, heading = np.array([1.1 * np.cos(a), 1.1 * np.sin(a), 0.0]), a
    c, s = np.cos(heading), np.sin(heading)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # faces the base
    kp = np.zeros((NUM_KEYPOINTS, 3))
    for name, xyz in BODY.items():
        kp[KEYPOINT_INDEX[name]] = R @ np.array(xyz) + pos
    return kp


def make_inputs(n_states: int):
    """Recorded-like cycle inputs from both tasks (module docstring)."""
    from ssm_supervisor.cycle_data import CycleInputs
    from ssm_supervisor.reference import ReferenceWindow

    per_task = n_states // 2
    inputs = []
    for key in ("A", "B"):
        state = task(key)
        for i in range(per_task):
            cycle = i // int(4 * SEGMENT_S / PERIOD_S)
            t0 = 1.0 + i * PERIOD_S + 0.003 * cycle
            times = t0 + np.arange(int(round(REFERENCE_SPAN_S / REFERENCE_STEP_S)) + 1) * REFERENCE_STEP_S
            ref = np.array([np.concatenate(state(t)) for t in times])
            q, dq, _ = state(t0 - 0.001)
            n = q.shape[0]
            inputs.append(
                (
                    key,
                    CycleInputs(
                        t0_s=t0,
                        q_rad=q,
                        dq_rad_s=dq,
                        joint_state_stamp_s=t0 - 0.001,
                        keypoints_m=skeleton(key, t0 - 0.02)[None],
                        confidence=np.ones((1, 18)),
                        person_ids=np.array([1]),
                        skeleton_stamp_s=t0 - 0.02,
                        reference=ReferenceWindow(times, ref[:, :n], ref[:, n : 2 * n], ref[:, 2 * n :]),
                    ),
                )
            )
    return inputs


def params_for(name: str):
    from ssm_bringup.config import robot_config_name
    from ssm_supervisor.params import load_params

    def file(approach: str):
        return CONFIG / f"{robot_config_name(approach, ROBOT['name'])}.yaml"

    if name.startswith("optimal"):
        return dataclasses.replace(load_params(file("optimal")), solver=name.removeprefix("optimal_"))
    return load_params(file(name))


def percentiles_ms(x, cpu=None) -> dict:
    """p50 / p99 / max [ms] of wall times ``x`` [s], and of thread CPU times ``cpu`` [s] if given."""
    x = np.asarray(x, dtype=float) * 1e3
    out = {
        "p50_ms": float(np.percentile(x, 50)),
        "p99_ms": float(np.percentile(x, 99)),
        "max_ms": float(x.max()),
    }
    if cpu is not None:
        c = np.asarray(cpu, dtype=float) * 1e3
        out.update(cpu_p50_ms=float(np.percentile(c, 50)), cpu_p99_ms=float(np.percentile(c, 99)))
    return out


def run_cycles(name: str, inputs, model):
    """Every state through ``supervise`` with the strategy ``name``; per-state records."""
    from ssm_supervisor.cycle import supervise
    from ssm_supervisor.stop_time import make_strategy

    params = params_for(name)
    strategy = make_strategy(params.strategy_name, model, params.stop_time)
    prev = params.stop_time.t_s_wc_s
    if name in OVERRIDE_SEARCHES:
        cycle = speed_scaling_cycle(params, model, strategy)
    else:

        def cycle(key, inp, prev):
            return supervise(inp, params, model, strategy, prev)

    for key, inp in inputs[:20]:  # warm-up (first calls allocate)
        cycle(key, inp, prev)
    scaler = getattr(cycle, "scaler", None)
    records = []
    for key, inp in inputs:
        c, t = time.thread_time(), time.perf_counter()
        res = cycle(key, inp, prev)
        wall, cpu = time.perf_counter() - t, time.thread_time() - c
        sr = res.stop_result
        records.append(
            {
                "task": key,
                "cycle_s": wall,
                "cycle_cpu_s": cpu,
                "solve_s": float(getattr(sr, "solve_time_s", np.nan)),
                "t_s": float(res.stop_time_s),
                "fallback": bool(getattr(sr, "fallback", True)),
                "feasible": bool(res.feasible),
                "decision": res.decision,
                "binding": res.binding_limit,
                "reason": getattr(sr, "reason", res.reason),
                "state": res.predicted_state,
                "checks": scaler.checks if scaler is not None else None,
            }
        )
        prev = res.stop_time_s
    return records


def speed_scaling_cycle(params, model, strategy):
    """Approach 4's cycle on the same states (issue 14): each state is the robot at the nominal rate on its
    task's path (path time = the state's time), deciding from alpha = 1 with the raise hold passed, so the
    search runs in full where a person is near (its worst case on these states)."""
    import dataclasses

    from panda_sim_bridge.tasks import load_task
    from ssm_supervisor.candidate_window import PathPreview
    from ssm_supervisor.speed_scaling import SpeedScaler
    from ssm_supervisor.time_scaling import AlphaTransition

    def periodic(key: str):
        """The task's path at nominal times s, periodic with one task cycle as ``task`` (vectorised)."""
        nominal = load_task(f"test_{key}", robot=ROBOT["name"])
        period = float(nominal.knots_s[len(nominal.segments) // nominal.cycles])
        return lambda s: nominal.evaluate(np.mod(np.asarray(s, dtype=float), period), 2)

    paths = {key: periodic(key) for key in ("A", "B")}
    scaler = SpeedScaler(params)

    def cycle(key, inp, prev):
        t0 = float(inp.t0_s)
        preview = PathPreview(AlphaTransition.constant(t0, t0, 1.0), paths[key])
        scaler.alpha, scaler.passing_since_s = 1.0, None
        return scaler.supervise(dataclasses.replace(inp, path_preview=preview), model, strategy, prev)

    cycle.scaler = scaler  # its ``checks``: candidate checks of the last cycle
    return cycle


def farther(inputs, factor: float = 2.0):
    """The same states with the person ``factor`` times as far from the base (x, y scaled): at about 2 m the
    override search of speed_scaling bisects (at 1 m it ends at alpha_min after 3 checks)."""
    return [
        (key, dataclasses.replace(inp, keypoints_m=inp.keypoints_m * np.array([factor, factor, 1.0])))
        for key, inp in inputs
    ]


def speed_scaling_against_optimal(inputs, model, name: str = "speed_scaling") -> dict:
    """``name``'s cycle (speed_scaling or pfl_scaling) against optimal_exact's, interleaved state by state (the machine's load, shared
    with other jobs, hits both alike), on the states of the benchmark ("near": the person at 1.0-1.1 m, the
    search ends at alpha_min) and on the same states with the person twice as far ("far": the search raises
    or bisects). Wall and thread CPU p50 / p99 of each and the p99 ratios, the checks per cycle."""
    from ssm_supervisor.cycle import supervise
    from ssm_supervisor.stop_time import make_strategy

    p_opt = params_for("optimal_exact")
    s_opt = make_strategy(p_opt.strategy_name, model, p_opt.stop_time)
    p_ss = params_for(name)
    s_ss = make_strategy(p_ss.strategy_name, model, p_ss.stop_time)
    out = {}
    for label, states in (("near", inputs), ("far", farther(inputs))):
        ss_cycle = speed_scaling_cycle(p_ss, model, s_ss)
        times = {"optimal_exact": ([], []), name: ([], [])}
        checks: dict[int, int] = {}
        prev_opt = prev_ss = p_opt.stop_time.t_s_wc_s
        for i, (key, inp) in enumerate(states):
            for which in ("optimal_exact", name):
                c, t = time.thread_time(), time.perf_counter()
                if which == "optimal_exact":
                    res = supervise(inp, p_opt, model, s_opt, prev_opt)
                else:
                    res = ss_cycle(key, inp, prev_ss)
                wall, cpu = time.perf_counter() - t, time.thread_time() - c
                if i >= 20:  # warm-up
                    times[which][0].append(wall)
                    times[which][1].append(cpu)
                if which == "optimal_exact":
                    prev_opt = res.stop_time_s
                else:
                    prev_ss = res.stop_time_s
                    checks[ss_cycle.scaler.checks] = checks.get(ss_cycle.scaler.checks, 0) + 1
        summary = {which: percentiles_ms(*t) for which, t in times.items()}
        o, s = summary["optimal_exact"], summary[name]
        out[label] = {
            **summary,
            "p99_ratio": s["p99_ms"] / o["p99_ms"],
            "cpu_p99_ratio": s["cpu_p99_ms"] / o["cpu_p99_ms"],
            "p50_ratio": s["p50_ms"] / o["p50_ms"],
            "speed_scaling_checks_per_cycle": {str(k): v for k, v in sorted(checks.items())},
        }
    return out


def strategy_summary(records) -> dict:
    fb = np.array([r["fallback"] for r in records])
    ts = np.array([r["t_s"] for r in records])
    task_key = np.array([r["task"] for r in records])
    out = percentiles_ms([r["cycle_s"] for r in records], [r["cycle_cpu_s"] for r in records])
    solve = [r["solve_s"] for r in records if np.isfinite(r["solve_s"])]
    out["strategy_step"] = percentiles_ms(solve) if solve else {}
    out["fallbacks"] = int(fb.sum())
    out["mean_t_s_s"] = {k: float(ts[task_key == k].mean()) for k in ("A", "B")}
    ok = ~fb
    out["mean_t_s_without_fallbacks_s"] = {k: float(ts[(task_key == k) & ok].mean()) for k in ("A", "B")}
    out["decisions"] = {d: int(sum(r["decision"] == d for r in records)) for d in ("clear", "stop", "fault")}
    kinds = [r["binding"].split(" ")[0] for r in records if r["binding"] and not r["fallback"]]
    out["binding_limits"] = {k: kinds.count(k) for k in sorted(set(kinds))}
    checks = [r["checks"] for r in records if r.get("checks") is not None]
    if checks:  # speed_scaling: candidate checks per cycle
        out["checks_per_cycle"] = {str(k): checks.count(k) for k in sorted(set(checks))}
    return out


def compare(exact_records, ipopt_records) -> dict:
    """optimal_exact against optimal_ipopt on the same states."""
    ratio, excess = [], []
    for e, i in zip(exact_records, ipopt_records, strict=True):
        if e["state"] is None or i["state"] is None:
            continue
        assert all(np.array_equal(a, b) for a, b in zip(e["state"], i["state"], strict=True))
        if np.isfinite(e["solve_s"]) and np.isfinite(i["solve_s"]):
            ratio.append(i["solve_s"] / e["solve_s"])
        if not i["fallback"] and not e["fallback"]:
            excess.append(e["t_s"] - i["t_s"])
    excess = np.array(excess)
    reasons: dict[str, int] = {}
    for r in ipopt_records:
        if r["fallback"]:
            key = re.sub(r"\d+\.\d+", "#", r["reason"])  # group by reason, numbers left out
            reasons[key] = reasons.get(key, 0) + 1
    return {
        "speedup_median": float(np.median(ratio)),
        "max_ts_excess_s": float(excess.max()) if excess.size else float("nan"),
        "min_ts_excess_s": float(excess.min()) if excess.size else float("nan"),
        "mean_abs_ts_difference_s": float(np.abs(excess).mean()) if excess.size else float("nan"),
        "states_compared": int(excess.size),
        "ipopt_fallbacks": int(sum(r["fallback"] for r in ipopt_records)),
        "exact_fallbacks": int(sum(r["fallback"] for r in exact_records)),
        "ipopt_fallback_reasons": reasons,
    }


def converged_ipopt(exact_records, model, n: int) -> dict:
    """optimal_ipopt with max_iter 100 on every k-th state: t_s against optimal_exact."""
    from ssm_supervisor.stop_time import make_strategy

    params = params_for("optimal_ipopt").stop_time
    ipopt = make_strategy("optimal_ipopt", model, dataclasses.replace(params, ipopt_max_iter=100))
    step = max(1, len(exact_records) // n)
    diffs, times, fallbacks, prev = [], [], 0, params.t_s_wc_s
    for e in exact_records[::step]:
        if e["state"] is None:
            continue
        r = ipopt.solve(*e["state"], prev)
        times.append(r.solve_time_s)
        if r.fallback:
            fallbacks += 1
        elif not e["fallback"]:
            diffs.append(e["t_s"] - r.stop_time_s)
        prev = e["t_s"]
    diffs = np.array(diffs)
    return {
        "states": len(times),
        "solve": percentiles_ms(times),
        "max_ts_excess_s": float(diffs.max()) if diffs.size else float("nan"),
        "max_abs_ts_difference_s": float(np.abs(diffs).max()) if diffs.size else float("nan"),
        "fallbacks": fallbacks,
    }


def distance_step(n_calls: int) -> dict:
    """closest_points for 1, 4, 16 people around the robot (random places, 1-2 m from the base)."""
    from panda_sim_bridge.tasks import load_task
    from ssm_supervisor.capsules import human_capsules
    from ssm_supervisor.distances import closest_points
    from ssm_supervisor.robot_model import RobotModel

    model = RobotModel(ROBOT["name"])
    robot = model.capsule_points(load_task("test_A", robot=ROBOT["name"]).q_start)
    rng = np.random.default_rng(0)
    out = {}
    for people in (1, 4, 16):
        kps = []
        for _ in range(people):
            kp = skeleton("B", rng.uniform(0, 30))
            kps.append(kp * [rng.uniform(0.9, 1.8), rng.uniform(0.9, 1.8), 1.0])
        humans = human_capsules(np.array(kps), np.ones((people, 18)), params_for("static").capsules)
        segs = humans.segments_m
        for _ in range(50):
            closest_points(robot, segs)
        times, cpu = [], []
        for _ in range(n_calls):
            c, t = time.thread_time(), time.perf_counter()
            closest_points(robot, segs)
            times.append(time.perf_counter() - t)
            cpu.append(time.thread_time() - c)
        out[str(people)] = {"capsules": int(segs.shape[0]), **percentiles_ms(times, cpu)}
    return out


def time_strategies(names, inputs, model) -> tuple[dict, dict]:
    """Step 2 for the strategies ``names``: per-state records and summaries, printed."""
    records, summary = {}, {}
    for name in names:
        records[name] = run_cycles(name, inputs, model)
        summary[name] = s = strategy_summary(records[name])
        st = s["strategy_step"]
        print(
            f"{name:14s} cycle p50 {s['p50_ms']:.3f} ms  p99 {s['p99_ms']:.3f} ms  "
            f"(CPU p99 {s['cpu_p99_ms']:.3f} ms)  (strategy step p50 "
            f"{st.get('p50_ms', float('nan')):.3f} p99 {st.get('p99_ms', float('nan')):.3f} ms)  fallbacks "
            f"{s['fallbacks']}  mean t_s A {s['mean_t_s_s']['A']:.3f} B {s['mean_t_s_s']['B']:.3f} s"
        )
    return records, summary


def exact_against_ipopt(records, model, converged_states: int) -> dict:
    """Step 3, printed."""
    cmp_ = compare(records["optimal_exact"], records["optimal_ipopt"])
    print(
        f"exact vs ipopt: speedup median {cmp_['speedup_median']:.1f}x, "
        f"max t_s excess {cmp_['max_ts_excess_s']:.2e} s"
        f" over {cmp_['states_compared']} states, ipopt fallbacks {cmp_['ipopt_fallbacks']}"
    )
    conv = converged_ipopt(records["optimal_exact"], model, converged_states)
    cmp_["ipopt_max_iter_100"] = conv
    print(
        f"ipopt max_iter 100 on {conv['states']} states: solve p50 {conv['solve']['p50_ms']:.2f} ms, "
        f"max |t_s difference| {conv['max_abs_ts_difference_s']:.2e} s, fallbacks {conv['fallbacks']}"
    )
    return cmp_


def print_distance(dist: dict) -> None:
    for k, v in dist.items():
        print(
            f"distance step {k:>2s} people ({v['capsules']} capsules): "
            f"p50 {v['p50_ms']:.4f} ms  p99 {v['p99_ms']:.4f} ms  (CPU p99 {v['cpu_p99_ms']:.4f} ms)"
        )


def speed_scaling_steps(summary, inputs, model, name: str = "speed_scaling") -> dict:
    """Step 5 or 6 (``name`` and optimal_exact both timed), printed: the result's entries of issues 14, 23."""
    ss, opt = summary[name], summary["optimal_exact"]
    ratio, cpu_ratio = ss["p99_ms"] / opt["p99_ms"], ss["cpu_p99_ms"] / opt["cpu_p99_ms"]
    print(f"{name} cycle p99 / optimal_exact cycle p99 = {ratio:.2f} (CPU {cpu_ratio:.2f}; target <= 2)")
    interleaved = speed_scaling_against_optimal(inputs, model, name)
    for label, v in interleaved.items():
        print(
            f"interleaved, person {label}: p99 {name} {v[name]['p99_ms']:.2f} ms / "
            f"optimal_exact {v['optimal_exact']['p99_ms']:.2f} ms = {v['p99_ratio']:.2f} "
            f"(CPU {v['cpu_p99_ratio']:.2f}); checks per cycle {v['speed_scaling_checks_per_cycle']}"
        )
    return {
        f"{name}_p99_over_optimal_exact_p99": ratio,
        f"{name}_cpu_p99_over_optimal_exact_cpu_p99": cpu_ratio,
        f"{name}_vs_optimal_exact_interleaved": interleaved,
    }


def targets(summary, cmp_, dist, ss) -> dict:
    """The targets whose measures ran."""
    out = {}
    if "optimal_exact" in summary:
        out["optimal_exact_cycle_p99_le_2ms"] = summary["optimal_exact"]["p99_ms"] <= 2.0
        out["optimal_exact_cycle_cpu_p99_le_2ms"] = summary["optimal_exact"]["cpu_p99_ms"] <= 2.0
    if cmp_:
        out["exact_at_least_10x_faster_than_ipopt"] = cmp_["speedup_median"] >= 10.0
    if dist:
        out["distance_16_people_p99_le_0p2ms"] = dist["16"]["p99_ms"] <= 0.2
        out["distance_16_people_cpu_p99_le_0p2ms"] = dist["16"]["cpu_p99_ms"] <= 0.2
    for name in OVERRIDE_SEARCHES:
        if f"{name}_p99_over_optimal_exact_p99" not in ss:
            continue
        out[f"{name}_cycle_p99_le_2x_optimal_exact"] = ss[f"{name}_p99_over_optimal_exact_p99"] <= 2.0
        out[f"{name}_cycle_cpu_p99_le_2x_optimal_exact"] = (
            ss[f"{name}_cpu_p99_over_optimal_exact_cpu_p99"] <= 2.0
        )
        near = ss[f"{name}_vs_optimal_exact_interleaved"]["near"]
        out[f"{name}_interleaved_p99_le_2x_optimal_exact"] = near["p99_ratio"] <= 2.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=2000, help="number of states (half per task)")
    ap.add_argument("--distance-calls", type=int, default=2000, help="0: no distance step (step 4)")
    ap.add_argument("--converged-states", type=int, default=200, help="states for IPOPT with max_iter 100")
    ap.add_argument(
        "--strategies",
        nargs="+",
        choices=STRATEGIES,
        default=list(STRATEGIES),
        help="strategies of step 2 (default all); step 3 runs with optimal_exact and optimal_ipopt, step 5 "
        "with optimal_exact and speed_scaling (e.g. --strategies optimal_exact speed_scaling)",
    )
    ap.add_argument("--robot", default="panda", help="panda, or a robot with a layer in config/robots (ur10)")
    ap.add_argument("--out", type=Path, default=None, help="result file (default build/bench/supervisor.json, "
                    "supervisor_<robot>.json for another robot)")  # fmt: skip
    args = ap.parse_args()
    from ssm_supervisor.robot_model import RobotModel

    ROBOT["name"] = args.robot
    args.out = args.out or (OUT if args.robot == "panda" else OUT.with_name(f"supervisor_{args.robot}.json"))
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]
    model = RobotModel(args.robot)
    inputs = make_inputs(args.states)
    records, summary = time_strategies([n for n in STRATEGIES if n in args.strategies], inputs, model)
    both = {"optimal_exact", "optimal_ipopt"} <= records.keys()
    cmp_ = exact_against_ipopt(records, model, args.converged_states) if both else {}
    dist = distance_step(args.distance_calls) if args.distance_calls > 0 else {}
    print_distance(dist)
    ss = {}
    for name in OVERRIDE_SEARCHES:  # steps 5 and 6
        if {"optimal_exact", name} <= records.keys():
            ss.update(speed_scaling_steps(summary, inputs, model, name))
    result = {
        "robot": args.robot,
        "states": len(inputs),
        "states_per_task": {"A": args.states // 2, "B": args.states // 2},
        "strategies": summary,
        "exact_vs_ipopt": cmp_,
        "distance_p99_ms": {k: v["p99_ms"] for k, v in dist.items()},
        "distance_cpu_p99_ms": {k: v["cpu_p99_ms"] for k, v in dist.items()},
        "distance": dist,
        "targets": targets(summary, cmp_, dist, ss),
        **ss,
        "load_average_1min_start": load_start,
        "load_average_1min": os.getloadavg()[0],
        "wall_time_s": time.perf_counter() - t_start,
    }
    out = args.out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2))
    print(f"targets: {result['targets']}  ({result['wall_time_s']:.0f} s) -> {out}")


if __name__ == "__main__":
    main()
