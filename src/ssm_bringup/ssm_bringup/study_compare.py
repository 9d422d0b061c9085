"""Studies side by side: the fluency cost of the project's safety choices and of real sensing (issue 13).

    ssm-study-compare NAME=RESULTS_DIR [NAME=RESULTS_DIR ...] [--out comparison.md]

``make study`` runs the study three times: the project's check with the camera pipeline (the default),
the project's check on true keypoints, and the paper's check (``ssm_supervisor.params.PAPER_CHECK``) on
true keypoints (the reproduction of Tables V and VI). This module reads their ``results.json`` and writes
one Markdown table per test: per approach, the mean T-TIME, R-STOPS, C-ACT-WS, the share of cycles that
faulted, the runs not completed within the time limit, and the contacts of the six capsules and of the
body surface while the robot moves. Exit status 0, or 2 on a missing or unreadable results file.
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
)


def _min(values) -> float:
    """Smallest finite value (results.json writes inf, "never moving near anyone", as null)."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return min(v) if v else math.inf


def _mean(values) -> float:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return sum(v) / len(v) if v else math.nan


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
                lines.append(f"| {name} | {a} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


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
