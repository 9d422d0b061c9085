"""The study's numbers: per test, metric and approach across participants; per pair the paper's tests;
the comparison of every cell with the paper's Tables V and VI.

Statistics are ``fluency_logger.statistics`` (paper section 3.5): mean and sample standard deviation
across participants, Shapiro-Wilk per group, and per pair the paper's rule (paired t-test where both groups
are normal, Kruskal-Wallis where not) with every p-value (paired t, Kruskal-Wallis, Wilcoxon signed-rank)
and the paper's Delta% (difference of the means relative to the larger one).

Comparison with the paper, per cell:

- per (metric, approach): the simulated and the published mean, their difference and its ratio to the
  published mean (``rel_diff_pct``);
- per (metric, pair): the ordering (which approach has the larger mean, or equal means) in both, whether it is
  reproduced, the significance in both (p < 0.05 by the rule's test; the paper gives significant / not
  significant only) and whether it is reproduced, and both Delta%;
- per (metric): whether the ranking of all approaches by mean is the paper's.

JSON has no NaN or infinity: non-finite numbers are written as null (``json_safe``).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from fluency_logger.statistics import PAPER_PAIRS_TEST_A, compare, describe, shapiro_wilk
from ssm_bringup.batch_run import C_ACT_WS_OF_HUMAN, PAPER_METRICS, RunResult
from ssm_bringup.config import config_path, robot_config_name
from ssm_supervisor.params import SupervisorParams, from_ros_parameters, load_params, parameter_specs
from ssm_supervisor.robot_description import load_description
from ssm_supervisor.zones import size_zones

PAPER_RESULTS_FILE = Path(__file__).parent / "data" / "paper_results.json"
# Rows of the study's tables: the paper's, plus C-ACT-WS as a share of the human's time in the workspace
# (compared with the same published C-ACT-WS; README "Study" explains the two readings).
MEAN_OVERRIDE = "mean_speed_override"  # issue 14's extra row: the mean override alpha (1 for Approaches 1-3)
TABLE_METRICS = PAPER_METRICS + (C_ACT_WS_OF_HUMAN, MEAN_OVERRIDE)
PAPER_KEY = {C_ACT_WS_OF_HUMAN: "C_ACT_WS_pct"}
ORDERING_TARGETS = tuple(m for m in PAPER_METRICS if m != "R_STOPS_n")  # orderings the study targets
EXACT_TOLERANCE = 1e-9


class StudyResultsError(ValueError):
    """The runs of a test do not form complete participant groups, or the paper file is unreadable."""


def load_paper_results(path: str | Path | None = None) -> dict:
    """The paper's Tables V and VI (``data/paper_results.json``, a copy of the project's reference file)."""
    try:
        return json.loads(Path(path or PAPER_RESULTS_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StudyResultsError(f"cannot read the paper's results: {exc}") from exc


def json_safe(value):
    """Recursively replace NaN and infinities by None (strict JSON) and numpy scalars by Python numbers."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def pairs_of(approaches: Sequence[int]) -> tuple[tuple[int, int], ...]:
    """The paper's column order: (1-3), (2-3), (1-2) for Test A; (1-2) for Test B; else every pair; with
    Approach 4 (issue 14) the pairs of the others, then (1-4), (2-4), (3-4)."""
    a = tuple(sorted(approaches))
    if 4 in a and len(a) > 1:
        rest = tuple(x for x in a if x != 4)
        return (pairs_of(rest) if len(rest) > 1 else ()) + tuple((x, 4) for x in rest)
    if a == (1, 2, 3):
        return PAPER_PAIRS_TEST_A
    return tuple((a[i], a[j]) for i in range(len(a)) for j in range(i + 1, len(a)))


def groups_by_participant(runs: Sequence[RunResult], test: str, approaches: Sequence[int], metric: str):
    """{approach: values (participants,)} in participant order; NaN where a participant lacks the run."""
    participants = sorted({r.spec["participant"] for r in runs if r.spec["test"] == test})
    index = {p: i for i, p in enumerate(participants)}
    out = {a: np.full(len(participants), np.nan) for a in approaches}
    for r in runs:
        if r.spec["test"] == test and r.spec["approach"] in out:
            value = r.paper.get(metric, math.nan)
            out[r.spec["approach"]][index[r.spec["participant"]]] = math.nan if value is None else value
    return out, participants


def _ordering(a: float, b: float, tolerance: float) -> str:
    """'>' / '<' / '=' between two means (equal within ``tolerance``), '?' when one is missing."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return "?"
    if abs(a - b) <= tolerance:
        return "="
    return ">" if a > b else "<"


def _ranking(means: Mapping[int, float]) -> list[int]:
    return [a for a, _ in sorted(means.items(), key=lambda kv: (kv[1], kv[0]))]


def test_statistics(runs: Sequence[RunResult], test: str, approaches: Sequence[int]) -> dict:
    """Per metric: per approach the description and normality; per pair the paper's comparison."""
    metrics = {}
    for metric in TABLE_METRICS:
        groups, participants = groups_by_participant(runs, test, approaches, metric)
        per_approach = {}
        for a in approaches:
            d = describe(groups[a])
            n = shapiro_wilk(groups[a])
            per_approach[str(a)] = {
                **asdict(d),
                "shapiro_p": n.p_value,
                "normal": n.normal,
                "normality_note": n.note,
            }
        pairs = {f"{i}-{j}": compare(groups[i], groups[j]).as_dict() for i, j in pairs_of(approaches)}
        metrics[metric] = {
            "approaches": per_approach,
            "pairs": pairs,
            "values": {str(a): groups[a].tolist() for a in approaches},
        }
    return {"approaches": list(approaches), "participants": participants, "metrics": metrics}


def _cell_tolerance(metric: str) -> float:
    """Means closer than this are 'equal' for the ordering (the paper prints two decimals or one)."""
    return 5e-3 if metric.startswith(("t_s", "r_sz")) else 0.05


TIME_LIMITED_METRICS = ("T_TIME_s", "R_IDLE_pct", "C_ACT_WS_pct", "R_STOPS_n", C_ACT_WS_OF_HUMAN)


def compare_with_paper(stats: dict, paper_test: dict | None, time_limited: dict | None = None) -> dict:
    """Cell by cell comparison of one test's statistics with the paper's table (module docstring).

    ``time_limited``: approach -> number of its runs stopped at the time limit; a pair of the metrics that
    depend on the run's length (T-TIME, R-IDLE, C-ACT-WS, R-STOPS) with such runs gets
    ``ordering_censored`` True (its ordering compares lower bounds)."""
    time_limited = time_limited or {}
    if not paper_test:
        return {}
    approaches = stats["approaches"]
    out = {}
    paper_approaches = paper_test.get("approaches", [])
    for metric in TABLE_METRICS:
        published = paper_test["metrics"].get(PAPER_KEY.get(metric, metric))
        if published is None:
            continue
        sim = stats["metrics"][metric]
        tol = _cell_tolerance(metric)
        cells = {}
        sim_means, paper_means = {}, {}
        for a in approaches:
            if a not in paper_approaches:
                continue
            k = paper_approaches.index(a)
            pm, ps = float(published["mean"][k]), float(published["std"][k])
            sm, ss = sim["approaches"][str(a)]["mean"], sim["approaches"][str(a)]["std"]
            sim_means[a], paper_means[a] = sm, pm
            cells[str(a)] = {
                "sim_mean": sm,
                "sim_std": ss,
                "paper_mean": pm,
                "paper_std": ps,
                "diff": sm - pm,
                "rel_diff_pct": 100.0 * (sm - pm) / abs(pm) if pm != 0 else math.nan,
            }
        pair_cells = {}
        for key, sp in sim["pairs"].items():
            if key not in published.get("delta_pct", {}):
                continue
            i, j = (int(x) for x in key.split("-"))
            po, so = (
                _ordering(paper_means[i], paper_means[j], tol),
                _ordering(sp["mean_a"], sp["mean_b"], tol),
            )
            paper_sig = bool(published["sig"][key])
            limited = [int(time_limited.get(i, 0)), int(time_limited.get(j, 0))]
            pair_cells[key] = {
                "time_limited_runs": limited,
                "ordering_censored": metric in TIME_LIMITED_METRICS and any(limited),
                "sim_delta_pct": sp["delta_pct"],
                "paper_delta_pct": float(published["delta_pct"][key]),
                "sim_ordering": so,
                "paper_ordering": po,
                "ordering_reproduced": so == po,
                "sim_test": sp["test"],
                "sim_p_value": sp["p_value"],
                "sim_significant": sp["significant"],
                "paper_significant": paper_sig,
                "significance_reproduced": sp["significant"] == paper_sig,
            }
        out[metric] = {
            "approaches": cells,
            "pairs": pair_cells,
            "sim_ranking": _ranking(sim_means),
            "paper_ranking": _ranking(paper_means),
            "ranking_reproduced": all(c["ordering_reproduced"] for c in pair_cells.values()),
        }
    return out


def safety_summary(runs: Sequence[RunResult], test: str, approaches: Sequence[int]) -> dict:
    """Per approach: minimum clearances over all runs, contacts, stops by cause, faults."""
    out = {}
    for a in approaches:
        rs = [r for r in runs if r.spec["test"] == test and r.spec["approach"] == a]
        if not rs:
            continue

        def low(key: str, rs=rs) -> float:
            values = [r.safety[key] for r in rs if r.safety.get(key) is not None]
            return float(min(values)) if values else math.inf

        causes: dict[str, int] = {}
        faults: dict[str, int] = {}
        for r in rs:
            for k, v in r.stops.items():
                causes[k] = causes.get(k, 0) + int(v)
            for k, v in r.fault_codes.items():
                faults[k] = faults.get(k, 0) + int(v)
        out[str(a)] = {
            "runs": len(rs),
            "completed": sum(bool(r.completed) for r in rs),
            "min_clearance_moving_m": low("min_clearance_moving_m"),
            "min_clearance_m": low("min_clearance_m"),
            "contacts": sum(int(r.safety["contacts"]) for r in rs),
            "runs_with_contacts": sum(int(r.safety["contacts"]) > 0 for r in rs),
            "violations": sum(_violations(r) for r in rs),  # fluency_logger.contact_rule
            "runs_with_violations": sum(_violations(r) > 0 for r in rs),
            "permitted_contacts": sum(int(r.safety.get("permitted_contacts", 0)) for r in rs),
            "max_contact_speed_ratio": max(
                (float(r.safety.get("max_contact_speed_ratio", 0.0)) for r in rs), default=0.0
            ),
            "min_surface_clearance_moving_m": low("min_surface_clearance_moving_m"),
            "surface_contacts": sum(int(r.safety["surface_contacts"]) for r in rs),
            "runs_with_surface_contacts": sum(int(r.safety["surface_contacts"]) > 0 for r in rs),
            "stops_by_cause": causes,
            "fault_cycles_by_code": faults,
            "late_stops": sum(int(r.counts["late_stops"]) for r in rs),
            "watchdog_stops": sum(int(r.counts["watchdog_stops"]) for r in rs),
            "adjusted_stops": sum(int(r.counts["adjusted_stops"]) for r in rs),
            "errors": [r.error for r in rs if r.error],
            "t_s_all_cycles_s": _mean([r.diagnostics.get("t_s_all_cycles_s") for r in rs]),
            "r_sz_all_cycles_m": _column_means([r.diagnostics.get("r_sz_all_cycles_m") or [] for r in rs]),
        }
    return out


def _violations(r: RunResult) -> int:
    """A run's violations (``fluency_logger.contact_rule``); its contacts for results older than issue 23."""
    return int(r.safety.get("violations", r.safety["contacts"]))


def _column_means(rows: list) -> list[float]:
    """Per column (a robot capsule: as many as the robot has), the mean of the finite values."""
    width = max((len(row) for row in rows), default=0)
    return [_mean([row[k] for row in rows if len(row) > k]) for k in range(width)]


def _mean(values) -> float:
    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def recorded_parameters(parameters: Mapping) -> SupervisorParams:
    """The supervisor parameters recorded in a results file, read by this version: parameters added since
    take the packaged defaults of that robot's Approach 3 file (the timer trigger, ...), parameters since
    removed are dropped (``capsules.robot_radius_m``: now the robot description's)."""
    known = {spec.name for spec in parameter_specs()}
    robot = str(parameters.get("robot", "panda"))
    defaults = load_params(config_path(robot_config_name("static", robot))).to_ros_parameters()
    return from_ros_parameters({**defaults, **{k: v for k, v in parameters.items() if k in known}})


def static_radius_m(parameters: Mapping | None) -> float:
    """Approach 3's r_sz for a flat parameter set (the static zones of ``ssm_supervisor.zones``): 1.745 m
    with the paper's check, 1.925 m with zones valid until the next cycle; 1.745 m without parameters."""
    if not parameters:
        return 1.745
    p = recorded_parameters(dict(parameters))
    t_wc = p.stop_time.t_s_wc_s
    r_v = load_description(p.robot).capsule_radius_m
    zones = size_zones("static", p.zones, r_v, p.lead_time_s, t_wc, t_wc, None)
    return float(zones.capsule_radius_m.max())


def targets(
    tests: Mapping[str, dict], approach3_radius_m: float = 1.745, approach3_stop_time_s: float = 0.40
) -> dict:
    """The study's targets (issue): orderings, Approach 3's exact values, zero violations (``zero_contacts``:
    ``fluency_logger.contact_rule``, every contact while moving for Approaches 1-4)."""
    ordering, censored = {}, []
    for name, t in tests.items():
        comp = t.get("comparison", {})
        for metric in ORDERING_TARGETS:
            if metric in comp:
                ordering[f"{name}:{metric}"] = comp[metric]["ranking_reproduced"]
                if any(c.get("ordering_censored") for c in comp[metric]["pairs"].values()):
                    censored.append(f"{name}:{metric}")
    exact = {}
    for name, t in tests.items():
        m = t["statistics"]["metrics"]
        if "3" in m["t_s_s"]["approaches"]:
            ts = m["t_s_s"]["approaches"]["3"]
            exact[f"{name}:t_s_s"] = {
                "mean": ts["mean"],
                "std": ts["std"],
                "ok": _exactly(ts, approach3_stop_time_s),
                "expected": approach3_stop_time_s,
            }
            for k in range(1, 5):
                r = m[f"r_sz{k}_m"]["approaches"]["3"]
                exact[f"{name}:r_sz{k}_m"] = {
                    "mean": r["mean"],
                    "std": r["std"],
                    "ok": _exactly(r, approach3_radius_m),
                    "expected": approach3_radius_m,
                }
    contacts = {
        f"{name}:{a}": s.get("violations", s["contacts"])
        for name, t in tests.items()
        for a, s in t["safety"].items()
    }
    return {
        "ordering": ordering,
        "ordering_all_reproduced": all(ordering.values()) if ordering else False,
        "ordering_censored": censored,
        "approach3_exact": exact,
        "approach3_exact_ok": all(v["ok"] for v in exact.values()) if exact else None,
        "contacts": contacts,
        "zero_contacts": all(v == 0 for v in contacts.values()),
    }


def _exactly(d: Mapping, value: float) -> bool:
    return (
        d["mean"] is not None
        and abs(d["mean"] - value) <= EXACT_TOLERANCE
        and (d["std"] or 0.0) <= EXACT_TOLERANCE
    )


def run_results_from_json(runs: Sequence[Mapping]) -> list[RunResult]:
    """RunResult objects from the ``runs`` list of a results.json (to aggregate or report again)."""
    fields = {f.name for f in dataclasses.fields(RunResult)}
    renamed = {"fault_reasons": "fault_codes"}  # results of older versions (their keys: the reason's text)
    return [
        RunResult(**{renamed.get(k, k): v for k, v in r.items() if renamed.get(k, k) in fields}) for r in runs
    ]


def aggregate(
    runs: Sequence[RunResult],
    tests: Mapping[str, Sequence[int]],
    paper: dict | None,
    static_parameters: Mapping | None = None,
) -> dict:
    """Statistics, safety and the comparison with the paper for every test (``tests``: name -> approaches);
    ``static_parameters``: Approach 3's flat parameters (its exact r_sz target, ``static_radius_m``)."""
    out = {}
    for name, approaches in tests.items():
        stats = test_statistics(runs, name, approaches)
        paper_test = (paper or {}).get(f"test_{name}")
        limited = {
            a: sum(1 for r in runs if r.spec["test"] == name and r.spec["approach"] == a and not r.completed)
            for a in approaches
        }
        out[name] = {
            "statistics": stats,
            "safety": safety_summary(runs, name, approaches),
            "comparison": compare_with_paper(stats, paper_test, limited),
        }
    t_wc = recorded_parameters(dict(static_parameters)).stop_time.t_s_wc_s if static_parameters else 0.40
    return {"tests": out, "targets": targets(out, static_radius_m(static_parameters), t_wc)}
