"""The study's Markdown report and box plots: the simulation side by side with the paper's Tables V and VI.

``write_report(results, paper, out)`` writes ``report.md`` and, per test, the box plots in the layout of the
paper's Figs. 5 and 6 (``fluency_logger.plots.plot_study_boxplots``: stop time, zone radii, T-TIME, R-IDLE,
C-ACT-WS, R-STOPS). The report has, per test: the means (simulation, paper, relative difference), the pairs
(Delta%, the test the paper's rule picked and its p-value, significance in both, whether the ordering and the
significance are reproduced), safety (clearances, contacts, stop causes), then every parameter used, every
choice the paper leaves open, and an explanation of each large difference.

One module past 600 lines: every section formats the same results with the same helpers (``_f``, ``_yes``,
``LABELS``), and a section is read next to the ones beside it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from fluency_logger.metrics import load_metric_params
from fluency_logger.plots import plot_study_boxplots
from human_tracker.participants import load_ranges
from human_tracker.paths import load_floor_plan
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.tasks import load_task
from ssm_bringup.batch_run import APPROACH_NAMES, C_ACT_WS_OF_HUMAN, PAPER_METRICS
from ssm_bringup.study_results import MEAN_OVERRIDE, TABLE_METRICS

LABELS = {
    "t_s_s": "t_s [s]",
    "r_sz1_m": "r_sz,1 [m]",
    "r_sz2_m": "r_sz,2 [m]",
    "r_sz3_m": "r_sz,3 [m]",
    "r_sz4_m": "r_sz,4 [m]",
    "T_TIME_s": "T-TIME [s]",
    "R_IDLE_pct": "R-IDLE [%]",
    "C_ACT_WS_pct": "C-ACT-WS [%] (share of T-TIME)",
    C_ACT_WS_OF_HUMAN: "C-ACT-WS [%] (share of human-in-WS time)",
    "R_STOPS_n": "R-STOPS [no.]",
    MEAN_OVERRIDE: "mean speed override alpha (issue 14; 1 = nominal rate)",
}
DIGITS = {"t_s_s": 3, "r_sz1_m": 3, "r_sz2_m": 3, "r_sz3_m": 3, "r_sz4_m": 3}
FIGURE_NAMES = {"A": "fig5_test_A.png", "B": "fig6_test_B.png"}
LARGE_DIFF_PCT = 20.0  # a mean further than this from the paper's is discussed in the report


def _f(x, metric: str = "", digits: int | None = None) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    d = digits if digits is not None else DIGITS.get(metric, 1)
    return f"{x:.{d}f}"


def _p(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.2g}" if x >= 1e-3 else f"{x:.1e}"


def _yes(flag) -> str:
    return "yes" if flag else "**no**"


def figure_name(test: str) -> str:
    return FIGURE_NAMES.get(test, f"boxplots_test_{test}.png")


def write_figures(results: dict, out: Path) -> dict[str, Path]:
    """Box plots per test (Figs. 5 and 6 layout) with the paper's mean ± SD beside each box; returns test ->
    PNG path."""
    paths = {}
    for name, t in results["tests"].items():
        values = {
            m: {int(a): v for a, v in t["statistics"]["metrics"][m]["values"].items()} for m in PAPER_METRICS
        }
        values = {m: {a: [x for x in v if x is not None] for a, v in g.items()} for m, g in values.items()}
        n = len(t["statistics"]["participants"])
        paths[name] = plot_study_boxplots(
            values,
            out / figure_name(name),
            title=f"Test {name}: simulation, {n} participants (boxes); the paper's mean ± SD (black)",
            paper=paper_values(t),
        )
    return paths


def paper_values(t: dict) -> dict[str, dict[int, tuple[float, float]]]:
    """metric -> approach -> (mean, SD) of the paper's Table V/VI cells compared in ``t["comparison"]``."""
    out: dict[str, dict[int, tuple[float, float]]] = {}
    for m in PAPER_METRICS:
        cells = t.get("comparison", {}).get(m, {}).get("approaches", {})
        out[m] = {int(a): (float(c["paper_mean"]), float(c["paper_std"])) for a, c in cells.items()}
    return out


def means_table(name: str, t: dict) -> list[str]:
    approaches = t["statistics"]["approaches"]
    comp = t["comparison"]
    head = "| Metric | " + " | ".join(f"A{a} sim | A{a} paper | A{a} diff" for a in approaches) + " |"
    lines = [head, "|" + "---|" * (1 + 3 * len(approaches))]
    for m in TABLE_METRICS:
        st = t["statistics"]["metrics"][m]["approaches"]
        cells = []
        for a in approaches:
            s = st[str(a)]
            c = comp.get(m, {}).get("approaches", {}).get(str(a))
            sim = f"{_f(s['mean'], m)} ± {_f(s['std'], m)}"
            if c is None:
                cells += [sim, "", ""]
            else:
                rel = c["rel_diff_pct"]
                cells += [
                    sim,
                    f"{_f(c['paper_mean'], m, 2 if m in DIGITS else 1)} ± "
                    f"{_f(c['paper_std'], m, 2 if m in DIGITS else 1)}",
                    f"{'+' if (rel or 0) >= 0 else ''}{_f(rel, digits=0)} %",
                ]
        lines.append(f"| {LABELS[m]} | " + " | ".join(cells) + " |")
    return lines


def pairs_table(name: str, t: dict) -> list[str]:
    comp = t["comparison"]
    lines = [
        "| Metric | pair | Δ% sim | Δ% paper | sim test, p | sim sig. | paper sig. | order sim / paper "
        "| order reproduced | sig. reproduced |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m in TABLE_METRICS:
        pairs = t["statistics"]["metrics"][m]["pairs"]
        for key, sp in pairs.items():
            c = comp.get(m, {}).get("pairs", {}).get(key)
            test = "t" if sp["test"] == "paired_t" else "K-W"
            row = [LABELS[m], key, f"{_f(sp['delta_pct'])} %"]
            if c is None:
                row += ["", f"{test}, {_p(sp['p_value'])}", _yes(sp["significant"]), "", "", "", ""]
            else:
                i, j = key.split("-")
                row += [
                    f"{_f(c['paper_delta_pct'])} %",
                    f"{test}, {_p(sp['p_value'])} (Wilcoxon {_p(sp['p_wilcoxon'])})",
                    "yes" if c["sim_significant"] else "no",
                    "yes" if c["paper_significant"] else "no",
                    f"A{i} {c['sim_ordering']} A{j} / A{i} {c['paper_ordering']} A{j}"
                    + (" (time-limited runs)" if c.get("ordering_censored") else ""),
                    _yes(c["ordering_reproduced"]),
                    _yes(c["significance_reproduced"]),
                ]
            lines.append("| " + " | ".join(row) + " |")
    return lines


def safety_table(t: dict) -> list[str]:
    lines = [
        "| Approach | runs (completed) | min clearance while moving [m] | violations (runs) | contacts (runs) | "
        "permitted contacts, max speed / v_perm | min body-surface "
        "clearance while moving [m] | surface contacts (runs) | stops: zone / fault (fallback) / fault (other) "
        "| late stops | watchdog stops |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for a, s in t["safety"].items():
        c = s["stops_by_cause"]
        lines.append(
            f"| {a} ({APPROACH_NAMES[int(a)]}) | {s['runs']} ({s['completed']}) | "
            f"{_f(s['min_clearance_moving_m'], digits=3)} | {s.get('violations', s['contacts'])} "
            f"({s.get('runs_with_violations', s['runs_with_contacts'])}) | {s['contacts']} ({s['runs_with_contacts']}) | "
            f"{s.get('permitted_contacts', 0)}, {_f(s.get('max_contact_speed_ratio', 0.0), digits=2)} | "
            f"{_f(s['min_surface_clearance_moving_m'], digits=3)} | {s['surface_contacts']} "
            f"({s['runs_with_surface_contacts']}) | {c.get('zone', 0)} / {c.get('fault_strategy_fallback', 0)} / "
            f"{c.get('fault_other', 0)} | {s['late_stops']} | {s['watchdog_stops']} |"
        )
    faults = [(a, s["fault_cycles_by_code"]) for a, s in t["safety"].items() if s.get("fault_cycles_by_code")]
    if faults:
        lines.append("")
        lines.append(
            "Supervisor cycles that faulted, by the code of their first fault (`ssm_supervisor.faults`; a fault"
            " while the robot is cleared stops it):"
        )
        lines.append("")
        for a, f in faults:
            lines.append(f"- Approach {a}: " + "; ".join(f"{k}: {v}" for k, v in f.items()))
    return lines


def targets_section(results: dict) -> list[str]:
    tg = results["targets"]
    lines = ["| Target | Result |", "|---|---|"]
    censored = set(tg.get("ordering_censored", []))
    for key, ok in tg["ordering"].items():
        test, metric = key.split(":")
        note = (
            " (runs stopped at the time limit: the ordering compares lower bounds)" if key in censored else ""
        )
        lines.append(f"| Test {test}: ordering of the approaches for {LABELS[metric]} | {_yes(ok)}{note} |")
    for key, v in tg["approach3_exact"].items():
        test, metric = key.split(":")
        # the value of the run's parameters (results of older runs lack it: Table I's 1.745 m, t_s,wc 0.40 s)
        expected = v.get("expected", 0.40 if metric == "t_s_s" else 1.745)
        unit = "s" if metric == "t_s_s" else "m"
        lines.append(
            f"| Test {test}: Approach 3 {LABELS[metric]} = {expected:.3f} {unit} "
            f"exactly | {_yes(v['ok'])} (mean {_f(v['mean'], digits=4)}, std {_f(v['std'], digits=4)}) |"
        )
    lines.append(
        "| Zero violations, every run (`fluency_logger.contact_rule`: no contact while the robot moves for "
        f"Approaches 1-4; none above the body region's v_perm, none with the head for Approach 5) | "
        f"{_yes(tg['zero_contacts'])} |"
    )
    return lines


def large_differences(results: dict) -> list[str]:
    """Every mean further than LARGE_DIFF_PCT from the paper's, with the reasons known for that metric."""
    lines = []
    seen = set()
    for name, t in results["tests"].items():
        cells = []
        for m, c in t["comparison"].items():
            for a, cell in c["approaches"].items():
                rel = cell["rel_diff_pct"]
                if rel is not None and abs(rel) > LARGE_DIFF_PCT:
                    cells.append((m, a, cell))
        for m, a, cell in cells:
            lines.append(
                f"- Test {name}, Approach {a}, {LABELS[m]}: simulation {_f(cell['sim_mean'], m)}, paper "
                f"{_f(cell['paper_mean'], m, 2 if m in DIGITS else 1)} ({_f(cell['rel_diff_pct'], digits=0)} %)."
            )
            seen.add(_family(m))
    if not lines:
        return ["No simulated mean is further than 20 % from the paper's."]
    lines.append("")
    for family in ("t_s", "r_sz", "T_TIME", "R_IDLE", "C_ACT_WS", "R_STOPS"):
        if family in seen:
            lines += [EXPLANATIONS[family].format(**_diagnostics(results)), ""]
    return lines


def _family(metric: str) -> str:
    for f in ("t_s", "r_sz", "T_TIME", "R_IDLE", "C_ACT_WS", "R_STOPS"):
        if metric.startswith(f):
            return f
    return metric


def _diagnostics(results: dict) -> dict:
    """Numbers quoted in the explanations (means over all cycles, the t_s gap, ...)."""
    out = {"ts_all": "n/a", "ts_gap": "n/a", "radius_from_ts": "n/a"}
    a = results["tests"].get("A")
    if a and "1" in a["safety"]:
        out["ts_all"] = ", ".join(
            f"Approach {k} {_f(s['t_s_all_cycles_s'], digits=3)} s"
            for k, s in a["safety"].items()
            if k != "3"
        )
        c = a["comparison"].get("t_s_s", {}).get("approaches", {}).get("1")
        if c:
            gap = c["sim_mean"] - c["paper_mean"]
            out["ts_gap"] = f"{gap:+.3f} s"
            out["radius_from_ts"] = f"{1.6 * gap:+.3f} m"
    return out


EXPLANATIONS = {
    "t_s": (
        "**Stop time.** Here t_s is the smallest stop time whose quintic stop (q_f = q_i, paper section 2.2.1) "
        "meets every Table II limit times 0.8 at 11 samples (Approach 1 exactly, Approach 2 on the set "
        "0.05, 0.10, ..., 0.40 s), averaged per run over the cycles in which the robot moves. In Test A the "
        "Approach 1 mean differs from the paper's by {ts_gap}. Known contributors, none of which could be "
        "checked against the authors' data: (1) the paper does not say over which cycles its per-run mean is "
        "taken; over every cycle of the task, at rest included (where t_s falls to its 0.01 s bound), the "
        "simulation gives {ts_all}; (2) the lab code solved the problem with IPOPT limited to 7 iterations, "
        "which can stop at a t_s that is not the smallest feasible one (lower or higher); (3) the binding limits "
        "here are joint accelerations and the torque rate of joint 1 (ssm_supervisor README), which depend on "
        "the dynamic model (Gaz et al.) and the 0.8 factor; the real robot's controller model may differ. "
        "(4) The per-run mean is over the states the robot actually goes through, which differ between "
        "approaches: a run with more stops spends more of its moving time in resume ramps and decelerations, "
        "where t_s is small, so the means can be ordered differently from the stop times state by state "
        "(Approach 1 <= Approach 2 for every state, by construction); in a test where the robot rarely reaches "
        "its nominal speed (Test B here) the two means come close. The stop times were not tuned to the paper."
    ),
    "r_sz": (
        "**Zone radii.** r_sz = r_v + v_h (t_r + t_s) + S_r + S_s + xi (Table I) with r_v = 0.125 m, "
        "v_h = 1.6 m/s, t_r = 0.05 s, xi = 0: every 10 ms of t_s adds 16 mm, so the stop-time gap of Approach 1 "
        "in Test A alone accounts for {radius_from_ts} of radius. The rest comes from S_r + S_s, which depend "
        "on the robot's capsule speeds (Approach 2 uses v_r = 2 m/s in S_r and the unprojected speed in S_s; "
        "Approach 1 the projection on the human direction). The paper's radii of Approach 1 (0.46-0.49 m) are "
        "at or below r_v + v_h (t_r + t_s) = 0.125 + 1.6 x 0.22 = 0.477 m for its own mean t_s = 0.17 s, which "
        "suggests that its radii were averaged over cycles at rest too, or used smaller robot radii (the lab "
        "code's 2024 revision has 0.085/0.085/0.06/0.065 m); the simulation keeps the 2023 value 0.125 m of the "
        "reference parameters, which reproduces Approach 3's 1.75 m."
    ),
    "T_TIME": (
        "**T-TIME.** The task time depends on how often and how long the human is near the robot, i.e. on the "
        "dimensions of the paths of Fig. 4 (not in the paper's text; human_tracker's paths.yaml documents the "
        "chosen ones), the walking speeds, and on the resume rule (the check must pass for 0.5 s with the robot "
        "at rest, then a 0.5 s re-timing ramp): each stop costs t_s + the time stopped + about 0.25 s. In "
        "Approach 3 the robot can only move while the walker's trunk (0.15 m) is beyond the static r_sz from every "
        "robot capsule (1.745 m with Table I, 1.925 m with zones valid until the next cycle), so its T-TIME is "
        "set by the length of the path's far part."
    ),
    "R_IDLE": (
        "**R-IDLE.** Share of T-TIME with ||dq|| < 0.05 rad/s, on the 1 kHz joint velocities: the same causes as "
        "T-TIME (path geometry, resume rule); the nominal task itself has about 2-4 % idle time around its "
        "waypoints (rest-to-rest segments)."
    ),
    "C_ACT_WS": (
        "**C-ACT-WS.** The paper gives neither the workspace region nor, unambiguously, the denominator. The "
        "workspace here is fluency_logger's cylinder of radius 0.98 m (Panda reach 0.855 m + r_v) about the "
        "base axis, z in [0, 1.5] m, the human inside when any of its six capsules reaches into it. Two "
        "readings are reported: the share of T-TIME with the robot moving and the human inside "
        "(fluency_logger, Hoffman's C-ACT restricted to the workspace) and the share of the *human's time in the "
        "workspace* with the robot moving (the paper's 'out of which the human intrudes at least partially'). "
        "The paper's 79.8 % (Test A, Approach 1) cannot be a share of T-TIME with a path that must leave the "
        "1.75 m static zone every cycle (otherwise Approach 3 could never finish), which supports the second "
        "reading; both are compared with the published value."
    ),
    "R_STOPS": (
        "**R-STOPS.** The number of stops engaged follows the number of intrusions (path geometry, walking "
        "speed: a slower walker intrudes fewer times in the same time) and the resume rule; with Approach 3 a "
        "walker standing in the zone keeps the robot stopped without new stops, so R-STOPS is not monotonic in "
        "the zone size."
    ),
}


def incomplete_runs(results: dict) -> list[str]:
    """Runs that hit the time limit (their T-TIME is the limit, a lower bound of the true one)."""
    bad = [r["spec"] for r in results["runs"] if not r["completed"]]
    if not bad:
        return ["Every run completed its task."]
    by = {}
    for s in bad:
        by.setdefault((s["test"], s["approach"]), []).append(s["participant"])
    limit = bad[0]["max_time_s"]
    parts = [f"test {t} Approach {a}: {len(p)} run(s)" for (t, a), p in sorted(by.items())]
    text = (
        f"**Runs that did not finish within {limit:.0f} s** ({', '.join(parts)}): their T-TIME is the time limit "
        "(a lower bound of the true one) and their R-STOPS the stops until then."
    )
    for test in sorted({t for t, _ in by}):
        d = _path_distance_to_base(results, test)
        if d is not None:
            text += (
                f" Test {test}'s path comes within {d:.2f} m of the base axis (trunk axis; the arms reach "
                "0.2-0.3 m further): where the walker stays that close to the robot, a zone is violated most of "
                "the time (even the zone of a capsule at rest, r_v + v_h (t_r + t_s) >= 0.22 m, plus the human "
                "allowances), and the robot stops and resumes over and over (see R-STOPS)."
            )
    return [text]


def _path_distance_to_base(results: dict, test: str) -> float | None:
    """Smallest horizontal distance [m] of a test's walking path from the base axis, as recorded by the study."""
    return results["design"]["tests"].get(test, {}).get("path_min_distance_to_base_m")


def stop_cost_table(results: dict) -> list[str]:
    """Time lost per stop, (T-TIME - nominal task time) / R-STOPS, in the simulation and in the paper."""
    lines = [
        "| Test | Approach | sim: T-TIME, R-STOPS, s lost per stop | paper: T-TIME, R-STOPS, s lost per stop |",
        "|---|---|---|---|",
    ]
    for name, t in results["tests"].items():
        nominal = results["design"]["tests"][name].get("nominal_s", 30.0)
        comp = t["comparison"]
        for a in t["statistics"]["approaches"]:
            st = t["statistics"]["metrics"]
            tt, rs = (
                st["T_TIME_s"]["approaches"][str(a)]["mean"],
                st["R_STOPS_n"]["approaches"][str(a)]["mean"],
            )
            sim = f"{_f(tt)} s, {_f(rs)}, {_f((tt - nominal) / rs, digits=2) if rs else 'n/a'} s"
            pc_t = comp.get("T_TIME_s", {}).get("approaches", {}).get(str(a))
            pc_r = comp.get("R_STOPS_n", {}).get("approaches", {}).get(str(a))
            paper = "n/a"
            if pc_t and pc_r:
                pt, pr = pc_t["paper_mean"], pc_r["paper_mean"]
                paper = f"{_f(pt)} s, {_f(pr)}, {_f((pt - 30.0) / pr, digits=2)} s"
            lines.append(f"| {name} | {a} | {sim} | {paper} |")
    return lines


def contacts_section(results: dict) -> list[str]:
    """Every contact while the robot moved, and the mechanism behind it."""
    events = []
    for r in results["runs"]:
        for e in r.get("contact_events", []) or []:
            events.append((r["spec"], e))
    if not events:
        return ["No contact while the robot moved in any run (six-capsule model, 10 ms check)."]
    lines = [
        f"{len(events)} contact episode(s) while the robot moved:",
        "",
        "| run | t [s] | duration [s] | deepest overlap [m] | max joint speed [rad/s] | executor state | last stop "
        "request (t0, t_s, reason) | violation (speed / v_perm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    names = ("running", "stopping", "stopped", "resuming", "done", "error")
    for spec, e in events:
        last = e.get("last_stop_request") or {}
        lines.append(
            f"| test {spec['test']} A{spec['approach']} P{spec['participant']:02d} | {_f(e['t_s'], digits=2)} | "
            f"{_f(e['duration_s'], digits=2)} | {_f(e['min_clearance_m'], digits=3)} | "
            f"{_f(e['max_joint_speed_rad_s'], digits=3)} | {names[e['executor_state']]} | "
            f"{_f(last.get('t0_s'), digits=2)}, {_f(last.get('stop_time_s'), digits=3)} s, "
            f"{(last.get('reason') or '')[:60]} | {_violation_cell(e)} |"
        )
    lines += ["", contact_explanation(results)]
    return lines


def _violation_cell(event: dict) -> str:
    """ "yes" for a violation (``fluency_logger.contact_rule``; every contact of Approaches 1-4), "permitted"
    for Approach 5's contacts below v_perm; with the largest contact speed / v_perm."""
    ratio = event.get("max_contact_speed_ratio")
    tail = f" ({_f(ratio, digits=2)})" if ratio is not None and math.isfinite(ratio) else ""
    return ("yes" if event.get("violation", True) else "permitted") + tail


def contact_explanation(results: dict) -> str:
    """Why a contact can happen with the zone model as configured (depends on the human allowances)."""
    params = next(iter(results["design"].get("parameters", {}).values()), {})
    age = bool(params.get("zones.skeleton_age_allowance", False))
    arm = _human_speeds_m_s(params)[1]
    covered = (
        "The check adds v (skeleton age) to every human capsule (`zones.skeleton_age_allowance`), so the age a "
        "is covered; "
        if age
        else "The age a of the skeleton (0-33 ms) is not covered either (`zones.skeleton_age_allowance` off); "
    )
    return (
        "Why a contact can happen with the zones of Table I: a check at t0 that passes sizes S_h for "
        "v_h (t_r + t_s(t0)) of human motion (arms: "
        f"{arm} m/s, `zones.arm_speed_allowance`, `zones.v_h_arm_m_s`). If the next check, at t0 + T (T = 50 ms, the supervisor period), "
        "finds the zone violated, its stop starts at t0 + T + t_r and ends at t0 + T + t_r + t_s(t0 + T). From "
        "the last passing check to rest the human can therefore move for T + a + t_r + t_s(t0 + T), a the age "
        "of the skeleton used, while the zone covered only t_r + t_s(t0). "
        + covered
        + "the period T (v_h T = 0.08 m), the growth of t_s while the robot accelerates (resuming), the robot's "
        "own motion during T (S_r = v t_r covers t_r only), and arm swing faster than the allowed arm speed (the "
        "walkers' wrists reach 2.4-2.8 m/s, human_tracker README) are not. Look at the table: the executor "
        "state at the contact (mostly the end of a stop, the robot slow but not at rest) and the capsules in "
        "the stop's reason (a swinging forearm against the hand zone) tell which applies. Covering them (S_h "
        "over T + t_r + t_s, a larger arm speed, or a human allowance extended by v T) would remove these "
        "contacts at the cost of larger zones: a change of the supervisor's zone model, not of the study."
    )


def parameters_section(results: dict, options) -> list[str]:
    """Every parameter used: supervisor files, executor, metrics, participants, floor plan, tasks, seeds."""
    lines = []
    design = results["design"]
    lines += ["### Supervisor (per approach)", ""]
    flat = {int(a): p for a, p in design["parameters"].items()}
    used = sorted(flat)
    keys = sorted(flat[used[0]])
    lines += [
        "| parameter | " + " | ".join(f"Approach {a}" for a in used) + " |",
        "|---" * (1 + len(used)) + "|",
    ]
    for k in keys:
        lines.append(f"| `{k}` | " + " | ".join(f"{flat[a].get(k)}" for a in used) + " |")
    lines += [
        "",
        f"Overrides (`--set`): {design.get('overrides') or 'none'}. "
        "Sources of every value: the comments of `src/ssm_bringup/config/*.yaml` and ssm_supervisor's README.",
        "",
    ]
    ex = dataclasses.asdict(ExecutorConfig())
    lines += ["### Robot (panda_sim_bridge executor and arm)", ""]
    lines += [
        f"- arm mode: {design['run'].get('mode', 'kinematic')}; executor: "
        + ", ".join(f"{k} = {v}" for k, v in ex.items()),
        "",
    ]
    for name, t in design["tests"].items():
        task = load_task(t["task"])
        lines.append(
            f"- Test {name} task `{t['task']}`: {task.waypoints.shape[0]} waypoints, {task.cycles} cycles, "
            f"nominal {task.duration_s:.1f} s"
        )
    mp = load_metric_params()
    ws = mp.workspace
    lines += [
        "",
        "### Metrics (fluency_logger data/metrics.yaml)",
        "",
        f"- idle below ||dq|| = {mp.idle_speed_rad_s} rad/s (R-IDLE, 'moving' for C-ACT-WS and the means of t_s "
        f"and r_sz); contacts while max |dq_i| > {mp.contact_speed_rad_s} rad/s; a skeleton counts for at most "
        f"{mp.human_max_age_s} s",
        f"- workspace: cylinder about the base z axis, centre {ws.center_xy_m}, radius {ws.radius_m} m, z in "
        f"[{ws.z_min_m}, {ws.z_max_m}] m; human capsules: "
        + ", ".join(f"{c.name} {c.radius_m} m" for c in mp.human_capsules),
        f"- fine clearance and contact check every {design['run'].get('clearance_period_s', 0.01)} s against the "
        "walker's true body (module docstring of batch_run)",
        "",
        "### Participants and paths (human_tracker data/participants.yaml, data/paths.yaml)",
        "",
    ]
    r = load_ranges()
    lines.append(
        f"- cohort seed {design['cohort_seed']}, {design['participants']} participants; female share "
        f"{r['female_probability']}; stature men {r['stature_m']['male']}, women {r['stature_m']['female']} m "
        f"(truncated at +-{r['stature_m']['truncate_sd']} SD); walking speed {r['walking_speed_mps']} m/s; "
        f"arm swing {r['arm_swing_deg']} deg; lateral deviation {r['lateral_deviation_m']} m"
    )
    plan = load_floor_plan(getattr(options, "path_file", None) if options else None)
    tb = plan.table
    lines.append(
        f"- table x [{tb.x_min_m}, {tb.x_max_m}] m, y [{tb.y_min_m}, {tb.y_max_m}] m, top z {tb.top_z_m} m, floor "
        f"z {plan.floor_z_m} m (robot base frame)"
    )
    for name, t in design["tests"].items():
        path = plan.path(t["path"])
        if path.kind == "shuttle":
            lines.append(
                f"- Test {name} path `{t['path']}`: back and forth from {path.start_xy_m} to "
                f"{path.end_xy_m} m ({path.length_m:.2f} m), turning in place at the ends"
            )
        else:
            lines.append(
                f"- Test {name} path `{t['path']}`: counter-clockwise loop around the table, "
                f"perimeter {path.length_m:.2f} m"
            )
    lines += [
        f"- order seed {design['order_seed']} (each participant's runs in a random order; runs are independent, "
        f"the order labels them only); start of each walk on its path: `{design['start']}` (seed "
        f"{design['start_seed']}); skeletons: {'camera pipeline' if design['run'].get('camera') else 'true joint centres (confidence 1)'}",
        "",
    ]
    return lines


def choices(results: dict) -> list[str]:
    """The open choices, with the human allowances as configured."""
    params = next(iter(results["design"].get("parameters", {}).values()), {})
    extra = []
    v_h, v_arm = _human_speeds_m_s(params)
    if params.get("zones.skeleton_age_allowance") or v_arm > v_h:
        extra.append(
            "**Human allowances (project choice, stricter than the paper).** The check is distance < r_sz + r_h "
            f"+ allowance with arm capsules approaching at {v_arm} m/s (ISO 13855 K) "
            f"and skeleton-age allowance {params.get('zones.skeleton_age_allowance')} (ssm_supervisor README); "
            "the zones are sized as configured (Approach 3: 1.745 m with Table I, 1.925 m with zones valid until "
            "the next cycle). `--check paper` gives the paper's check."
        )
    return CHOICES + extra


def _human_speeds_m_s(params: dict) -> tuple[float, float]:
    """(v_h, the arms' approach speed) of a flat parameter set (``zones.capsule_speed_m_s``); results of runs
    before ``zones.arm_speed_allowance`` existed had it on."""
    v_h = float(params.get("zones.v_h_m_s", 1.6))
    if not params.get("zones.arm_speed_allowance", True):
        return v_h, v_h
    return v_h, max(float(params.get("zones.v_h_arm_m_s", v_h)), v_h)


CHOICES = [
    "**Human paths (Fig. 4).** The millimetres of Fig. 4 are not in the paper's text. Test A: a 2.5 m straight "
    "line perpendicular to the table's front edge, from 0.3 m to 2.8 m in front of it (its far end must leave "
    "the 1.75 m static zone or Approach 3 could never finish); Test B: a rounded rectangle 0.3 m from the edges "
    "of a 1.2 m x 1.0 m table (human_tracker data/paths.yaml gives the reasons).",
    "**Participants.** Stature and breadths from Bodyspace (the paper's ref. [41]), segment ratios from Winter, "
    "walking speed 1.25 +- 0.12 m/s in [1.0, 1.5] (slower than free walking on a taped path), arm swing, sway "
    "and lateral deviation ranges from the gait literature; sex not reported by the paper (balanced).",
    "**Approach 2's set.** Not published: {0.05, 0.10, ..., 0.40} s, the first feasible one (reference "
    "parameters).",
    "**Workspace region (C-ACT-WS).** Not given: a cylinder of radius 0.98 m about the base axis; and two "
    "readings of the metric's denominator (see the C-ACT-WS explanation).",
    "**Which cycles the per-run means of t_s and r_sz use.** Not stated: the cycles in which the robot moves "
    "(||dq|| >= 0.05 rad/s, fluency_logger's 'while the robot moves'); means over all cycles are quoted in "
    "the discussion of large differences.",
    "**Stop trajectories beyond 0.40 s.** Where no stop within t_s,max = 0.40 s meets the 0.8-scaled limits "
    "(peak speeds of the tasks), the strategies plan the smallest feasible t_s up to 1.0 s "
    "(`t_s_extend_max_s`, ssm_supervisor); the zones are sized with it.",
    "**Resume.** After a stop the robot resumes when the check has passed for 0.5 s with the robot at rest, "
    "with a 0.5 s re-timing ramp (lab code's minimum restart duration); the paper does not give its rule.",
    "**Start of each trial.** Where the walker is on its path when the robot starts is drawn per run (seeded); "
    "the paper's participants started wherever they were.",
    "**Timing.** Supervisor at 20 Hz, camera at 30 Hz (skeleton stamped with its capture time), arm at 1 kHz, "
    "zero transport latency in-process (a stop is taken exactly at t0 + t_r), a constant clock for the "
    "supervisor's cycle budget (deterministic).",
    "**Contacts.** The supervisor's six human capsules (from the true joint centres) against the four robot "
    "capsules every 10 ms, while any joint moves faster than 1e-3 rad/s; the walker's body surface (hands, legs "
    "included) is reported too.",
]


# Issue 14's targets for Approach 4 against Approach 1: (metric, required relative change, wording)
APPROACH4_TARGETS = (
    ("T_TIME_s", -10.0, "at least 10 % below A1"),
    ("R_STOPS_n", -50.0, "at least 50 % below A1"),
    ("C_ACT_WS_pct", 0.0, "above A1"),
)


def approach4_section(results: dict) -> list[str]:
    """Approach 4 (speed scaling) against Approach 1, simulated and as the paper published it (issue 14)."""
    lines = [
        "| Test | metric | A1 paper | A1 sim | A4 sim | A4 vs A1 sim | target | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, t in results["tests"].items():
        approaches = t["statistics"]["approaches"]
        if 1 not in approaches or 4 not in approaches:
            continue
        st, comp = t["statistics"]["metrics"], t["comparison"]
        for metric, change, wording in APPROACH4_TARGETS + ((MEAN_OVERRIDE, None, ""),):
            a1, a4 = st[metric]["approaches"]["1"]["mean"], st[metric]["approaches"]["4"]["mean"]
            paper_cell = comp.get(metric, {}).get("approaches", {}).get("1")
            rel = 100.0 * (a4 - a1) / abs(a1) if a1 else math.nan
            met = "" if change is None else _yes(rel < change if change < 0 else rel > change)
            lines.append(
                f"| {name} | {LABELS[metric]} | {_f(paper_cell['paper_mean'], metric) if paper_cell else ''} | "
                f"{_f(a1, metric)} | {_f(a4, metric)} | {_f(rel, digits=0)} % | {wording} | {met} |"
            )
        safety = t["safety"].get("4")
        if safety is not None:
            lines.append(
                f"| {name} | contacts (runs) | | | {safety['contacts']} ({safety['runs_with_contacts']}) | | 0 | "
                f"{_yes(safety['contacts'] == 0)} |"
            )
    if len(lines) == 2:
        return ["Approach 4 was not run."]
    return lines


# Issue 23's targets for Approach 5: T-TIME at most the paper's Approach 1 mean of each test (Tables V, VI)
APPROACH5_METRICS = ("T_TIME_s", "R_IDLE_pct", "C_ACT_WS_pct", "R_STOPS_n", MEAN_OVERRIDE)


def _paper_approach1(paper: dict, test: str, metric: str):
    """The paper's Approach 1 mean of ``metric`` in ``test`` (Tables V, VI; None where it has none)."""
    table = (paper or {}).get(f"test_{test}", {})
    if 1 not in table.get("approaches", []) or metric not in table.get("metrics", {}):
        return None
    return table["metrics"][metric]["mean"][table["approaches"].index(1)]


def approach5_section(results: dict, paper: dict | None = None) -> list[str]:
    """Approach 5 (SSM with power and force limiting) against Approaches 1-4 (issue 23): the means of each test,
    the paper's Approach 1, and the targets (T-TIME <= the paper's Approach 1, every run complete, 0 violations)."""
    lines: list[str] = []
    for name, t in results["tests"].items():
        approaches = [int(a) for a in t["statistics"]["approaches"]]
        if 5 not in approaches:
            continue
        st = t["statistics"]["metrics"]
        head = " | ".join(f"A{a} sim" for a in approaches)
        lines += [
            f"Test {name}:",
            "",
            f"| metric | A1 paper | {head} |",
            "|---|---|" + "---|" * len(approaches),
        ]
        for metric in APPROACH5_METRICS:
            cells = " | ".join(_f(st[metric]["approaches"][str(a)]["mean"], metric) for a in approaches)
            lines.append(
                f"| {LABELS[metric]} | {_f(_paper_approach1(paper, name, metric), metric)} | {cells} |"
            )
        tt = st["T_TIME_s"]["approaches"]["5"]["mean"]
        paper_tt = _paper_approach1(paper, name, "T_TIME_s")
        s5 = t["safety"].get("5", {})
        lines += [
            "",
            f"- T-TIME {_f(tt)} s against the paper's Approach 1 {_f(paper_tt)} s: "
            f"{_yes(paper_tt is not None and tt <= paper_tt)}",
            f"- runs completed: {s5.get('completed', 0)} of {s5.get('runs', 0)}: "
            f"{_yes(s5.get('runs') and s5.get('completed') == s5.get('runs'))}",
            f"- violations (head contacts included): {s5.get('violations', 'n/a')}: {_yes(s5.get('violations') == 0)}; "
            f"permitted contacts {s5.get('permitted_contacts', 0)}, largest contact speed / v_perm "
            f"{_f(s5.get('max_contact_speed_ratio', 0.0), digits=2)}",
            "",
        ]
    return lines or ["Approach 5 was not run."]


def _robot_note(results: dict) -> list[str]:
    """For another robot than the paper's: its tables are the Panda's, so only the safety target and
    Approach 3's exact values (the robot's own t_s,wc and r_sz) apply (docs/robots.md)."""
    robot = results.get("design", {}).get("robot", "panda")
    if robot == "panda":
        return []
    return [
        f"**Robot: {robot}.** The paper's Tables V and VI are the Panda's: the paper columns, the differences "
        "and the orderings below compare another robot with them, for reference only. The targets that apply "
        f"to the {robot} are zero violations and Approach 3's exact t_s and r_sz (from its own parameters). "
        "The robots side by side: `ssm-study-compare`, docs/robots.md.",
        "",
    ]


def write_report(results: dict, paper: dict, out: Path, options=None) -> Path:
    """Write ``report.md`` and the box plots into ``out``; returns the report's path."""
    out.mkdir(parents=True, exist_ok=True)
    figures = write_figures(results, out)
    t = results["timing"]
    lines = [
        "# Simulated study against Scalera et al., Robotica 42 (2024), Tables V and VI",
        "",
        f"Command: `{results.get('command') or 'ssm-study'}`. {t['runs']} runs on {t['jobs']} processes in "
        f"{t['wall_s']:.0f} s of wall time ({t['sim_s']:.0f} s simulated, {t['sim_to_wall']:.1f}x real time). "
        "Every number below is computed from `results.json` in this folder; nothing was tuned to the paper.",
        "",
        *_robot_note(results),
        "## Targets",
        "",
        *targets_section(results),
        "",
    ]
    for name, test in results["tests"].items():
        table = {"A": "Table V", "B": "Table VI"}.get(name, "no published table")
        n = len(test["statistics"]["participants"])
        lines += [
            f"## Test {name} ({table}), {n} participants",
            "",
            "Means ± standard deviation across participants; diff = (simulation - paper) / paper.",
            "",
            *means_table(name, test),
            "",
            "Pairs: Δ% as in the paper (difference of the means over the larger); the test is the paper's rule "
            "(paired t-test where both groups are normal by Shapiro-Wilk, else Kruskal-Wallis), p-value, and the "
            "Wilcoxon signed-rank p-value; significant: p < 0.05.",
            "",
            *pairs_table(name, test),
            "",
            f"![Test {name} box plots]({figures[name].name})",
            "",
            "### Safety",
            "",
            *safety_table(test),
            "",
        ]
    lines += [
        "## Approach 4 (speed scaling) against Approach 1",
        "",
        "Issue 14: slow down instead of stopping. The paper has no Approach 4; its Approach 1 is the reference.",
        "",
        *approach4_section(results),
        "",
    ]
    lines += [
        "## Approach 5 (SSM with power and force limiting) against Approaches 1-4",
        "",
        "Issue 23: contact allowed below the body region's permissible speed (ISO/TS 15066 Annex A), none with "
        "the head; the target is the paper's Approach 1 T-TIME, measured there with the holes issue 13 closed.",
        "",
        *approach5_section(results, paper),
        "",
    ]
    lines += ["## Contacts", "", *contacts_section(results), ""]
    lines += ["## Large differences and why", "", *large_differences(results), ""]
    lines += [
        "Time lost per stop (the resume rule's share of T-TIME; nominal task 30 s):",
        "",
        *stop_cost_table(results),
        "",
        *incomplete_runs(results),
        "",
    ]
    lines += ["## Parameters", "", *parameters_section(results, options)]
    lines += ["## Choices the paper leaves open", "", *[f"- {c}" for c in choices(results)], ""]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
