"""Measure the per-keypoint bound table of human_tracker (``data/keypoint_bounds.yaml``) from study frames.

The study's walkers (participants ``--first`` .. ``--first + --participants - 1`` of the 27-participant
cohort) walk Tests A and B for ``--seconds`` each, seen through the rig of ``data/cameras.yaml`` with 1
camera and with 2 (each calibrated from its own ArUco view, camera seed = participant index), fused
(``human_tracker.fusion``). Every keypoint with a confidence > 0 gives one sample: its error
|x_fused - x_true| and its situation (cameras used, status, confidence band, distance band of its nearest
used camera). The table is the 99th percentile per situation (``keypoint_bound.measure``), times
(1 + ``--margin``); written with its provenance. The coverage of the shipped table on other participants is
tested in ``src/human_tracker/test/test_keypoint_bound.py``.

Run: ``.venv/bin/python bench/keypoint_bounds.py [--participants 12 --seconds 30]`` (about 2 min);
``--out`` defaults to the package's table.
"""

from __future__ import annotations

import argparse
import datetime
from pathlib import Path

import numpy as np
import yaml

from human_tracker.keypoint_bound import DATA_FILE, measure, table_document
from human_tracker.participants import participant
from human_tracker.sources import SyntheticSource

DISTANCE_EDGES_M = (0.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, float("inf"))
CONFIDENCE_EDGES = (0.0, 0.5, 1.0001)  # below and above the supervisor's min_confidence 0.5
PATHS = ("test_A", "test_B")


def samples(first: int, count: int, seconds: float, cameras_list=(1, 2)) -> dict[str, np.ndarray]:
    """Error and situation of every keypoint with confidence > 0 (flat arrays)."""
    cols: dict[str, list] = {k: [] for k in ("err", "depth", "status", "n", "conf", "gap")}
    frames = int(round(seconds * 30))
    for i in range(first, first + count):
        for path in PATHS:
            for cameras in cameras_list:
                src = SyntheticSource(participant(i), path, seed=i, camera_pipeline=True, cameras=cameras)
                a = src.arrays(0, frames)
                ok = a.confidence > 0
                cols["err"].append(np.linalg.norm(a.keypoints_m - a.truth_m, axis=-1)[ok])
                cols["depth"].append(a.depth_m[ok])
                cols["status"].append(a.status[ok])
                cols["n"].append(a.n_cameras[ok])
                cols["conf"].append(a.confidence[ok])
    return {k: np.concatenate(v) for k, v in cols.items() if v}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--first", type=int, default=0, help="first participant index (default 0)")
    ap.add_argument("--participants", type=int, default=12, help="participants measured (default 12)")
    ap.add_argument("--seconds", type=float, default=30.0, help="seconds of each path (default 30)")
    ap.add_argument("--margin", type=float, default=0.10, help="safety factor on the p99 (default 0.10)")
    ap.add_argument("--out", default=str(DATA_FILE), help="table to write (default: the package's)")
    args = ap.parse_args(argv)
    s = samples(args.first, args.participants, args.seconds)
    table, counts = measure(
        s["err"], s["depth"], s["status"], s["n"], s["conf"], DISTANCE_EDGES_M, CONFIDENCE_EDGES, cameras=2
    )
    provenance = {
        "tool": "bench/keypoint_bounds.py",
        "date": datetime.date.today().isoformat(),
        "participants": f"{args.first}..{args.first + args.participants - 1} of the cohort (seed 2024)",
        "paths": list(PATHS),
        "seconds_per_path": args.seconds,
        "camera_rigs": "data/cameras.yaml with 1 and with 2 cameras, calibrated (synthetic ArUco), fused",
        "camera_seed": "the participant index",
        "samples": int(s["err"].size),
        "statistic": "99th percentile of |x_fused - x_true| per situation, cells with < 200 samples empty",
    }
    doc = table_document(table, counts, DISTANCE_EDGES_M, CONFIDENCE_EDGES, args.margin, provenance)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", encoding="utf-8") as f:
        f.write(
            "# Per-keypoint position bound of the fused camera pipeline (human_tracker.keypoint_bound), measured\n"
            "# by bench/keypoint_bounds.py (provenance below). Regenerate after changing the camera model.\n"
        )
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None, width=110)
    print(f"keypoint_bounds: {s['err'].size} samples -> {out}")
    for n in range(2):
        for si, st in enumerate(("ok", "occluded")):
            print(f"  cameras {n + 1} {st:9s} conf>=0.5:", np.round(table[n, si, 1], 3).tolist())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
