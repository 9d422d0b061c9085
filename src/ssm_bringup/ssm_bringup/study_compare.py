"""Studies side by side: the fluency cost of the project's safety choices and of real sensing (issue 13).

    ssm-study-compare NAME=RESULTS_DIR [NAME=RESULTS_DIR ...] [--out comparison.md]

``make study`` runs the study three times: the project's check with the camera pipeline (the default),
the project's check on true keypoints, and the paper's check (``ssm_supervisor.params.PAPER_CHECK``) on
true keypoints (the reproduction of Tables V and VI). This module reads their ``results.json`` and writes
one Markdown table per test: per approach, the mean T-TIME, R-STOPS, C-ACT-WS, the share of cycles that
faulted, the runs not completed within the time limit, the contacts of the six capsules and of the body
surface while the robot moves, the smallest clearance, the mean t_s and r_sz (over the robot's capsules); then
the gain of Approach 1 over Approach 3 per study and test (issue 25: the paper's claim for heavier robots,
studies of several robots side by side). Exit status 0, or 2 on a missing or unreadable results file.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

COLUMNS = (
    ("T-TIME [s]", lambda rs: _mean(r["paper"]["T_TIME_s"] for r in rs)),
    ("R-STOPS", lambda rs: _mean(r["paper"]["R_STOPS_n"] for r in rs)),
    ("C-ACT-WS [%]", lambda rs: _mean(r["paper"]["C_ACT_WS_pct"] for r in rs)),
    ("faults [% of cycles]", lambda rs: _fault_pct(rs)),
    ("not completed", lambda rs: sum(not r["completed"] for r in rs)),
    ("contacts (six capsules)", lambda rs: sum(r["safety"]["contacts"] for r in rs)),
    ("surface contacts", lambda rs: sum(r["safety"]["surface_contacts"] for r in rs)),
    ("min clearance moving [m]", lambda rs: _min(r["safety"]["min_clearance_moving_m"] for r in rs)),
    ("t_s [s]", lambda rs: _mean(r["paper"].get("t_s_s") for r in rs)),
    ("r_sz [m]", lambda rs: _mean(_zone_radius(r) for r in rs)),
)


def _min(values) -> float:
    """Smallest finite value (results.json writes inf, "never moving near anyone", as null)."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return min(v) if v else math.inf


def _mean(values) -> float:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return sum(v) / len(v) if v else math.nan


def _zone_radius(run: Mapping) -> float:
    """r_sz of a run over all the robot's capsules (``r_sz_mean_m``; the paper's four for older results)."""
    paper = run["paper"]
    if paper.get("r_sz_mean_m") is not None:
        return paper["r_sz_mean_m"]
    return _mean(paper.get(f"r_sz{k}_m") for k in range(1, 5))


def _robot(study: Mapping) -> str:
    return str(study.get("design", {}).get("robot", "panda"))


def gain_lines(studies: Mapping[str, Mapping]) -> list[str]:
    """Approach 1 against Approach 3 per study and test: mean T-TIME of the completed runs, the runs
    completed, and the gain 1 - T1 / T3 (T3 over its completed runs; none completed: the time limit)."""
    lines = ["## Approach 1 over Approach 3", "",
             "| study | robot | test | T-TIME 1 [s] | completed 1 | T-TIME 3 [s] | completed 3 | gain of 1 [%] |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, s in studies.items():
        for test in sorted({r["spec"]["test"] for r in s["runs"]}):
            by = {
                a: [r for r in s["runs"] if r["spec"]["test"] == test and r["spec"]["approach"] == a]
                for a in (1, 3)
            }
            if not by[1] or not by[3]:
                continue
            done = {a: [r for r in rs if r["completed"]] for a, rs in by.items()}
            t = {a: _mean(r["paper"]["T_TIME_s"] for r in done[a]) for a in (1, 3)}
            limit = max(float(r["spec"].get("max_time_s", math.nan)) for r in by[3])
            t3 = t[3] if done[3] else limit
            gain = 100.0 * (1.0 - t[1] / t3) if math.isfinite(t[1]) and t3 > 0 else math.nan
            lines.append(
                f"| {name} | {_robot(s)} | {test} | {_cell(t[1])} | {len(done[1])}/{len(by[1])} | "
                f"{_cell(t[3]) if done[3] else f'> {limit:g}'} | {len(done[3])}/{len(by[3])} | "
                f"{_cell(gain)}{'' if done[3] else ' (at least)'} |"
            )
    return lines + [""]


def _fault_pct(runs: Sequence[Mapping]) -> float:
    cycles = sum(r["counts"]["cycles"] for r in runs)
    return 100.0 * sum(r["counts"]["fault_cycles"] for r in runs) / cycles if cycles else math.nan


def _cell(x) -> str:
    if isinstance(x, float):
        return "-" if not math.isfinite(x) else f"{x:.3f}" if abs(x) < 10 else f"{x:.1f}"
    return str(x)


def comparison_markdown(studies: Mapping[str, Mapping]) -> str:
    """One table per test: a row per (study, approach), the columns of ``COLUMNS``."""
    lines = ["# Studies side by side", ""]
    tests = sorted({r["spec"]["test"] for s in studies.values() for r in s["runs"]})
    for test in tests:
        lines += [f"## Test {test}", "", "| study | approach | " + " | ".join(c for c, _ in COLUMNS) + " |"]
        lines.append("|---|---|" + "---|" * len(COLUMNS))
        for name, s in studies.items():
            for a in sorted({r["spec"]["approach"] for r in s["runs"] if r["spec"]["test"] == test}):
                rs = [r for r in s["runs"] if r["spec"]["test"] == test and r["spec"]["approach"] == a]
                row = [_cell(f(rs)) for _, f in COLUMNS]
                label = name if _robot(s) == "panda" else f"{name} ({_robot(s)})"
                lines.append(f"| {label} | {a} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines + gain_lines(studies))


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="ssm-study-compare", description=__doc__.split("\n\n")[0])
    p.add_argument("studies", nargs="+", metavar="NAME=RESULTS_DIR", help="a study's name and output folder")
    p.add_argument("--out", default=None, help="write the Markdown here (default: standard output)")
    args = p.parse_args(argv)
    studies = {}
    for item in args.studies:
        name, sep, folder = item.partition("=")
        if not sep:
            p.error(f"expected NAME=RESULTS_DIR, got {item!r}")
        try:
            studies[name] = json.loads((Path(folder) / "results.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            print(f"ssm-study-compare: error: {folder}: {exc}", file=sys.stderr)
            return 2
    text = comparison_markdown(studies)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n", encoding="utf-8")
        print(f"ssm-study-compare: wrote {args.out}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
