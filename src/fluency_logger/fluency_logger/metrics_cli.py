"""``fluency-metrics``: fluency metrics of recorded bags, as a table, JSON and CSV; bag recovery.

Examples::

    fluency-metrics bags/run_*                     # table of T-TIME, R-IDLE, C-ACT-WS, R-STOPS, ...
    fluency-metrics BAG --json m.json --csv m.csv --plot run.png
    fluency-metrics --recover BROKEN_BAG NEW_BAG    # after a recorder crash (see recovery.py)

Exit status: 0 if every bag was read, 1 if any failed (its error is printed), 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

from .bag_reader import BagError, read_bag
from .bag_writer import BagWriteError
from .metrics import MetricsError, compute_metrics, load_metric_params

COLUMNS = (
    ("bag", "bag", "{}"),
    ("approach", "approach", "{}"),
    ("t_time_s", "T-TIME[s]", "{:.2f}"),
    ("r_idle_pct", "R-IDLE[%]", "{:.1f}"),
    ("c_act_ws_pct", "C-ACT-WS[%]", "{:.1f}"),
    ("r_stops", "R-STOPS", "{}"),
    ("mean_stop_time_s", "t_s[s]", "{:.3f}"),
    ("min_clearance_m", "min_gap[m]", "{:.3f}"),
    ("contacts", "contacts", "{}"),
    ("violations", "violations", "{}"),  # contact_rule: Approaches 1-4 every contact; 5 above v_perm, head
    ("permitted_contacts", "permitted", "{}"),
    ("reaction_time_violations", "late_stops", "{}"),
    ("completed", "done", "{}"),
    ("undecodable_total", "skipped", "{}"),  # messages that did not decode (per topic: JSON, stderr)
)


def _format(value, fmt: str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    try:
        return fmt.format(value)
    except (ValueError, TypeError):
        return str(value)


def _row(bag: str, metrics) -> dict:
    row = {"bag": bag, **metrics.as_dict()}
    row["undecodable_total"] = sum(metrics.undecodable_messages.values())
    for k, radius in enumerate(metrics.mean_zone_radius_m, start=1):
        row[f"mean_zone_radius_{k}_m"] = radius
    return row


def print_table(rows: list[dict], out=None) -> None:
    out = out or sys.stdout
    cells = [[label for _, label, _ in COLUMNS]]
    cells += [[_format(row.get(key, ""), fmt) for key, _, fmt in COLUMNS] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(COLUMNS))]
    for r in cells:
        print(
            "  ".join(
                c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))
            ),
            file=out,
        )


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _csv_value(value):
    """A CSV cell: lists joined with ';', dicts (undecodable messages per topic) as 'key=value;...'."""
    if isinstance(value, dict):
        return ";".join(f"{k}={v}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ";".join(map(str, value))
    return value


def _plot_path(base: Path, bag: Path, many: bool) -> Path:
    return base if not many else base.with_name(f"{base.stem}_{bag.name}{base.suffix or '.png'}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="fluency-metrics",
        description="Fluency metrics (paper section 3.5: T-TIME, R-IDLE, C-ACT-WS, R-STOPS) and safety "
        "figures "
        "of recorded bags (rosbag2 folders or .mcap files).",
    )
    parser.add_argument("bags", nargs="*", type=Path, help="bag folders or .mcap files")
    parser.add_argument("--json", type=Path, help="write the metrics of every bag to this JSON file")
    parser.add_argument("--csv", type=Path, help="write one CSV row per bag")
    parser.add_argument("--plot", type=Path, help="run plot PNG (one per bag: NAME_<bag>.png when several)")
    parser.add_argument(
        "--params", type=Path, help="metrics parameters YAML (default: package data/metrics.yaml)"
    )
    parser.add_argument(
        "--allow-truncated", action="store_true", help="read crashed bags up to their last chunk"
    )
    parser.add_argument(
        "--recover", nargs=2, metavar=("BROKEN", "NEW"), help="rewrite a crashed bag into NEW"
    )
    args = parser.parse_args(argv)

    if args.recover:
        from .recovery import recover_bag

        try:
            counts = recover_bag(*args.recover)
        except (BagError, BagWriteError) as err:
            print(f"fluency-metrics: {err}", file=sys.stderr)
            return 1
        print(f"recovered {sum(counts.values())} messages into {args.recover[1]}")
        for topic, n in sorted(counts.items()):
            print(f"  {topic}: {n}")
        return 0
    if not args.bags:
        parser.print_usage(sys.stderr)
        print("fluency-metrics: give at least one bag (or --recover)", file=sys.stderr)
        return 2
    params = load_metric_params(args.params)
    rows, failed = [], 0
    for bag in args.bags:
        try:
            arrays = read_bag(bag, allow_truncated=args.allow_truncated)
            metrics = compute_metrics(arrays, params)
        except (BagError, MetricsError) as err:
            print(f"fluency-metrics: {bag}: {err}", file=sys.stderr)
            failed += 1
            continue
        rows.append(_row(str(bag), metrics))
        for note in metrics.notes:
            print(f"fluency-metrics: {bag}: {note}", file=sys.stderr)
        if args.plot:
            from .plots import plot_run

            plot_run(arrays, _plot_path(args.plot, bag, len(args.bags) > 1))
    print_table(rows)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(_json_safe(rows), indent=2) + "\n", encoding="utf-8")
    if args.csv and rows:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        keys = list(dict.fromkeys(k for row in rows for k in row))
        with args.csv.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=keys)
            writer.writeheader()
            for row in rows:
                writer.writerow({k: _csv_value(v) for k, v in row.items()})
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
