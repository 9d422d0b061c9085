"""The per-keypoint bound (keypoint_bound.py, data/keypoint_bounds.yaml): lookup rules, and its coverage of
the true error on study frames of participants it was not measured on (issue 24 target: >= 99 % of the
keypoints within their bound at every distance band)."""

from __future__ import annotations

import numpy as np
import pytest

from human_tracker import camera as cam
from human_tracker.keypoint_bound import KeypointBounds, load_keypoint_bounds, measure
from human_tracker.participants import participant
from human_tracker.sources import SyntheticSource

BOUNDS = load_keypoint_bounds()
HELD_OUT = (20, 21, 22)  # the table is measured on participants 0..11 (its provenance)
MIN_BAND_SAMPLES = 1000  # bands with fewer samples give no 1 % resolution


def test_lookup_by_situation_and_disagreement() -> None:
    t = np.full((2, 2, 1, 2), np.nan)
    t[0, 0, 0] = [0.1, 0.3]
    t[1, 0, 0] = [0.05, np.nan]
    b = KeypointBounds(np.array([0.0, 2.0, np.inf]), np.array([0.0, 1.1]), t, margin=0.1)
    ok = cam.STATUS["ok"]
    u = b.bound_m([1.0, 3.0, 1.0, 3.0, 1.0], [ok] * 5, [1, 1, 2, 2, 0], [0.9, 0.9, 0.9, 0.9, 0.9], 0.0)
    np.testing.assert_allclose(u[:4], [0.11, 0.33, 0.055, 0.055])  # empty cell: the worst of its camera count
    assert np.isnan(u[4])  # no camera used: unknown
    assert b.bound_m(1.0, ok, 1, 0.9, 0.2) == pytest.approx(0.31)  # disagreement added
    assert np.isnan(b.bound_m(1.0, ok, 1, 0.0))
    table, counts = measure(np.linspace(0, 1, 1000), np.full(1000, 1.0), np.zeros(1000), np.ones(1000),
                            np.full(1000, 0.9), [0, 2, np.inf], [0, 1.1], cameras=1)  # fmt: skip
    assert table[0, 0, 0, 0] == pytest.approx(0.99, abs=0.002) and counts[0, 0, 0, 0] == 1000
    assert np.isnan(table[0, 0, 0, 1])


def test_the_shipped_table_has_its_provenance() -> None:
    assert BOUNDS is not None and BOUNDS.p99_m.shape[0] == 2 and BOUNDS.margin >= 0


@pytest.mark.parametrize("cameras", [1, 2])
def test_bound_covers_99_percent_of_keypoints_at_every_distance(cameras: int) -> None:
    err, bound, depth = [], [], []
    for i in HELD_OUT:
        for path in ("test_A", "test_B"):
            src = SyntheticSource(participant(i), path, seed=i + 100, camera_pipeline=True, cameras=cameras)
            a = src.arrays(0, 600)
            ok = a.confidence >= 0.5  # the keypoints the supervisor uses
            err.append(np.linalg.norm(a.keypoints_m - a.truth_m, axis=-1)[ok])
            bound.append(a.uncertainty_m[ok])
            depth.append(a.depth_m[ok])
    err, bound, depth = np.concatenate(err), np.concatenate(bound), np.concatenate(depth)
    assert np.all(np.isfinite(bound))
    edges = BOUNDS.distance_edges_m
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        band = (depth >= lo) & (depth < hi)
        if band.sum() >= MIN_BAND_SAMPLES:
            assert np.mean(err[band] <= bound[band]) >= 0.99, (lo, hi, band.sum())
