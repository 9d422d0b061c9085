"""Per-keypoint position bound: the p99 of the pipeline's measured error for the keypoint's situation.

A fused keypoint's situation is (number of cameras used, status of its best observation: ``ok`` or
``occluded``, confidence band, distance band of its nearest used camera's depth z). The table
``data/keypoint_bounds.yaml`` holds, per situation, the 99th percentile of |x_fused - x_true| over study
frames (written by ``bench/keypoint_bounds.py``, which records its provenance: participants, paths,
seeds, frames, cameras). The bound of a keypoint is

    u = table[situation] x (1 + margin) + disagreement,

``disagreement`` the half-gap of two cameras that disagree beyond their expected errors (``fusion.py``:
the bound then covers both), ``margin`` a safety factor of the file. A situation with fewer than
``min_samples`` samples in the measurement takes the largest value of its camera count (a conservative
stand-in); a keypoint without confidence gets NaN (unknown).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import yaml

from human_tracker import camera as cam

DATA_FILE = Path(__file__).parent / "data" / "keypoint_bounds.yaml"
STATUS_KEYS = ("ok", "occluded")
FORMAT = "human_tracker.keypoint_bounds"


class BoundError(ValueError):
    """An invalid bound table."""


@dataclass(frozen=True)
class KeypointBounds:
    """p99 error table [m] of shape (cameras, 2 statuses, confidence bands, distance bands)."""

    distance_edges_m: np.ndarray  # (D + 1,) band edges, last may be inf
    confidence_edges: np.ndarray  # (B + 1,)
    p99_m: np.ndarray  # (N, 2, B, D), NaN where too few samples
    margin: float = 0.0

    def _filled(self) -> np.ndarray:
        t = self.p99_m.copy()
        for n in range(t.shape[0]):
            worst = np.nanmax(t[n]) if np.isfinite(t[n]).any() else np.nanmax(t)
            t[n][~np.isfinite(t[n])] = worst
        return t

    def bound_m(self, depth_m, status, n_cameras, confidence, disagreement_m=0.0) -> np.ndarray:
        """u [m] per keypoint (module docstring); NaN where the confidence is 0 or no camera was used."""
        depth = np.asarray(depth_m, dtype=float)
        conf = np.asarray(confidence, dtype=float)
        n = np.asarray(n_cameras)
        table = self._filled()
        ni = np.clip(n - 1, 0, table.shape[0] - 1)
        si = np.where(np.asarray(status) == cam.STATUS["occluded"], 1, 0)
        bi = np.clip(np.searchsorted(self.confidence_edges, conf, side="right") - 1, 0, table.shape[2] - 1)
        di = np.clip(
            np.searchsorted(self.distance_edges_m, np.nan_to_num(depth, nan=1e9), side="right") - 1,
            0,
            table.shape[3] - 1,
        )
        u = table[ni, si, bi, di] * (1.0 + self.margin) + np.asarray(disagreement_m, dtype=float)
        return np.where((conf > 0) & (n > 0) & np.isfinite(depth), u, np.nan)


def measure(
    errors_m,
    depth_m,
    status,
    n_cameras,
    confidence,
    distance_edges_m,
    confidence_edges,
    cameras: int,
    min_samples: int = 200,
):
    """(p99 table (cameras, 2, B, D) [m], sample counts) of measured errors per situation; cells with fewer
    than ``min_samples`` samples are NaN."""
    err = np.asarray(errors_m, float).ravel()
    depth = np.asarray(depth_m, float).ravel()
    st = np.asarray(status).ravel()
    n = np.asarray(n_cameras).ravel()
    conf = np.asarray(confidence, float).ravel()
    keep = np.isfinite(err) & (conf > 0) & (n > 0)
    d_edges, c_edges = np.asarray(distance_edges_m, float), np.asarray(confidence_edges, float)
    shape = (cameras, 2, len(c_edges) - 1, len(d_edges) - 1)
    table, counts = np.full(shape, np.nan), np.zeros(shape, int)
    ni = np.clip(n - 1, 0, cameras - 1)
    si = np.where(st == cam.STATUS["occluded"], 1, 0)
    bi = np.clip(np.searchsorted(c_edges, conf, side="right") - 1, 0, shape[2] - 1)
    di = np.clip(np.searchsorted(d_edges, np.nan_to_num(depth, nan=1e9), side="right") - 1, 0, shape[3] - 1)
    for idx in np.ndindex(shape):
        m = keep & (ni == idx[0]) & (si == idx[1]) & (bi == idx[2]) & (di == idx[3])
        counts[idx] = int(m.sum())
        if counts[idx] >= min_samples:
            table[idx] = float(np.quantile(err[m], 0.99))
    return table, counts


def _parse(doc, src: str) -> KeypointBounds:
    try:
        if doc.get("format") != FORMAT:
            raise BoundError(f"{src}: not a {FORMAT} file")
        t = np.array(doc["p99_m"], dtype=float)
        d = np.array([float("inf") if v is None else float(v) for v in doc["distance_edges_m"]])
        c = np.array(doc["confidence_edges"], dtype=float)
        if t.ndim != 4 or t.shape[1] != 2 or t.shape[2] != len(c) - 1 or t.shape[3] != len(d) - 1:
            raise BoundError(f"{src}: p99_m of shape {t.shape} does not match the band edges")
        return KeypointBounds(d, c, t, float(doc.get("margin", 0.0)))
    except (KeyError, TypeError, ValueError) as e:
        raise BoundError(f"{src}: invalid bound table: {e}") from e


@cache
def _default() -> KeypointBounds | None:
    if not DATA_FILE.is_file():
        return None
    with open(DATA_FILE, encoding="utf-8") as f:
        return _parse(yaml.safe_load(f), str(DATA_FILE))


def load_keypoint_bounds(path: str | None = None) -> KeypointBounds | None:
    """The package's table (None when it has none) or another file's."""
    if path is None:
        return _default()
    with open(path, encoding="utf-8") as f:
        return _parse(yaml.safe_load(f), str(path))


def table_document(
    table, counts, distance_edges_m, confidence_edges, margin: float, provenance: dict
) -> dict:
    """The YAML document of a measured table (``load_keypoint_bounds`` reads it)."""
    return {
        "format": FORMAT,
        "version": 1,
        "provenance": provenance,
        "margin": float(margin),
        "index": "p99_m[cameras - 1][status: ok, occluded][confidence band][distance band]",
        "distance_edges_m": [None if not np.isfinite(v) else float(v) for v in distance_edges_m],
        "confidence_edges": [float(v) for v in confidence_edges],
        "p99_m": np.where(np.isfinite(table), np.round(table, 4), np.nan).tolist(),
        "samples": counts.tolist(),
    }


__all__ = ["BoundError", "KeypointBounds", "load_keypoint_bounds", "measure", "table_document"]
