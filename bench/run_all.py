"""``make bench``: every benchmark of the project, one after the other, each writing build/bench/<name>.json.

    python bench/run_all.py            # all
    python bench/run_all.py sim cell   # some

Benchmarks print their figures; this script prints a summary of the JSON files at the end. The machine
should be otherwise idle: the figures are wall-clock measurements on 2 cores. Every JSON file a benchmark
wrote gets ``load_average`` (os.getloadavg() before and after that benchmark) unless it has its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
OUT = BENCH.parent / "build" / "bench"
ORDER = ("supervisor", "pfl_sampling", "stop_times", "sim", "tracker", "logger", "cell", "study", "scale")


def record_load(since_monotonic: float, load_before: tuple[float, float, float]) -> None:
    """Add ``load_average`` (before, now) to every build/bench JSON file written since then, if it lacks it."""
    since_epoch = time.time() - (time.monotonic() - since_monotonic)
    for path in OUT.glob("*.json"):
        if path.stat().st_mtime < since_epoch:
            continue
        data = json.loads(path.read_text())
        if isinstance(data, dict) and "load_average" not in data:
            data["load_average"] = {"before": list(load_before), "after": list(os.getloadavg())}
            path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def main(argv: list[str]) -> int:
    names = argv or list(ORDER)
    unknown = [n for n in names if not (BENCH / f"{n}.py").is_file()]
    if unknown:
        print(f"run_all: no benchmark {unknown}; have {list(ORDER)}", file=sys.stderr)
        return 2
    failed = []
    for name in names:
        print(f"\n=== bench/{name}.py ===", flush=True)
        start, load_before = time.monotonic(), os.getloadavg()
        code = subprocess.call([sys.executable, str(BENCH / f"{name}.py")])
        record_load(start, load_before)
        print(f"=== bench/{name}.py: exit {code} in {time.monotonic() - start:.0f} s ===", flush=True)
        if code != 0:
            failed.append(name)
    print("\nsummary (build/bench/*.json):")
    for path in sorted(OUT.glob("*.json")):
        data = json.loads(path.read_text())
        flat = {k: v for k, v in data.items() if isinstance(v, (int, float, str, bool))}
        print(f"  {path.name}: " + ", ".join(f"{k}={v}" for k, v in list(flat.items())[:8]))
    if failed:
        print(f"run_all: failed: {failed}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
