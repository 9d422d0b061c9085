"""The source of Approach 5's ``contact.speed_margin`` (``bench/pfl_sampling.py``): on the horizons of nominal
Test A and B states, the packaged margin covers the speed between the quadrature nodes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import pfl_sampling  # noqa: E402


def test_the_packaged_margin_covers_the_speed_between_the_nodes(tmp_path: Path) -> None:
    out = tmp_path / "pfl_sampling.json"
    assert pfl_sampling.main(["--states", "40", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["intervals"] > 100  # the speeds that matter were sampled
    assert doc["max_ratio"] >= 1.0 and doc["covered"]
    assert (1.0 - doc["packaged_speed_margin"]) * doc["max_ratio"] <= 1.0
