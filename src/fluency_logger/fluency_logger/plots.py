"""Figures: the study's box plots in the layout of the paper's Figs. 5 and 6, and a time plot of one run.

Matplotlib with the non-interactive Agg backend (no display needed); every function writes a PNG and
returns its path.

- :func:`plot_study_boxplots`: six panels (a) stop time, (b) zone radii r_sz,1..4 per approach, (c) T-TIME,
  (d) R-IDLE, (e) C-ACT-WS, (f) R-STOPS; one box per approach (values across participants), one colour per
  approach throughout, and beside each box the paper's mean ± SD when given.
- :func:`plot_run`: human-robot clearance, zone radii, stop time and robot joint speed over time, with the
  stop events (stop trajectory start times, else supervisor stop requests) as vertical lines.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from .metrics import contact_kinds, joint_speed_norm
from .traces import RunArrays

PANELS = (
    ("t_s_s", "(a) stop time $t_s$ [s]"),
    ("r_sz_m", "(b) zone radii $r_{sz,k}$ [m]"),
    ("T_TIME_s", "(c) T-TIME [s]"),
    ("R_IDLE_pct", "(d) R-IDLE [%]"),
    ("C_ACT_WS_pct", "(e) C-ACT-WS [%]"),
    ("R_STOPS_n", "(f) R-STOPS [no.]"),
)
ZONE_KEYS = ("r_sz1_m", "r_sz2_m", "r_sz3_m", "r_sz4_m")


# One colour per approach, the same in every panel and legend (matplotlib's default cycle: A1 blue, A2 orange,
# A3 green, A4 red); the paper's mean and SD are drawn in black beside each box.
APPROACH_COLORS = {1: "#1f77b4", 2: "#ff7f0e", 3: "#2ca02c", 4: "#d62728", 5: "#9467bd"}
CONTACT_GIDS = {"violation": "contact_violation", "permitted": "contact_permitted"}  # run plot markers
BOX_ALPHA = 0.45
BOX_WIDTH = 0.5
PAPER_OFFSET = 0.38  # x offset of the paper's marker from its box's centre (box positions 1 apart)
PAPER_GID = "paper_mean_sd"  # gid of the paper markers' artists (tests find them by it)
PAPER_LABEL = "paper mean ± SD (Tables V/VI)"


def approach_color(approach: int) -> str:
    extra = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return APPROACH_COLORS.get(int(approach), extra[(int(approach) - 1) % len(extra)])


def _values(data) -> np.ndarray:
    x = np.asarray(data, dtype=float).ravel()
    return x[np.isfinite(x)]


def plot_study_boxplots(
    results: Mapping[str, Mapping[int, Sequence[float]]],
    path: str | Path,
    title: str = "",
    paper: Mapping[str, Mapping[int, tuple[float, float]]] | None = None,
) -> Path:
    """Box plots of Figs. 5/6. ``results[metric][approach]`` = values across participants; metric keys as in
    paper_results.json (``t_s_s``, ``r_sz1_m`` .. ``r_sz4_m``, ``T_TIME_s``, ``R_IDLE_pct``, ``C_ACT_WS_pct``,
    ``R_STOPS_n``). Missing metrics leave their panel empty. ``paper[metric][approach] = (mean, sd)``: the
    paper's value, drawn beside the approach's box as a black diamond at the mean with an SD error bar.

    Each approach has one colour (``approach_color``) for its boxes (face, edges, whiskers and median: a box of
    identical values is a line in that colour) in every panel and in the legend."""
    path = Path(path)
    fig = study_boxplots_figure(results, title, paper)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def study_boxplots_figure(
    results: Mapping[str, Mapping[int, Sequence[float]]],
    title: str = "",
    paper: Mapping[str, Mapping[int, tuple[float, float]]] | None = None,
):
    """The figure of ``plot_study_boxplots`` (open: the caller saves and closes it)."""
    paper = paper or {}
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.8))
    shown: set[int] = set()
    for ax, (key, label) in zip(axes.ravel(), PANELS, strict=True):
        ax.set_title(label, fontsize=10)
        if key == "r_sz_m":
            shown |= _zone_panel(ax, results, paper)
            continue
        groups = results.get(key, {})
        approaches = sorted(groups)
        if not approaches:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
            continue
        positions = [float(i + 1) for i in range(len(approaches))]
        _boxes(ax, [_values(groups[a]) for a in approaches], positions, approaches)
        _paper_markers(ax, paper.get(key, {}), approaches, positions)
        ax.set_xticks(positions, [f"A{a}" for a in approaches])
        ax.set_xlim(0.4, len(approaches) + 0.75)
        ax.grid(axis="y", alpha=0.3)
        shown |= set(approaches)
    handles = [_approach_handle(a) for a in sorted(shown)]
    labels = [f"A{a} (simulation)" for a in sorted(shown)]
    if any(paper.get(key) for key in tuple(k for k, _ in PANELS) + ZONE_KEYS):
        handles.append(_paper_handle())
        labels.append(PAPER_LABEL)
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    return fig


def _boxes(ax, data, positions, approaches) -> dict:
    """Box plots at ``positions``, each in the colour of its approach."""
    boxes = ax.boxplot(data, positions=positions, widths=BOX_WIDTH, patch_artist=True, manage_ticks=False)
    for i, approach in enumerate(approaches):
        color = approach_color(approach)
        boxes["boxes"][i].set(facecolor=color, alpha=BOX_ALPHA, edgecolor=color, linewidth=1.2)
        boxes["boxes"][i].set_gid(f"box_A{approach}")
        boxes["medians"][i].set(color=color, linewidth=2.0, gid=f"median_A{approach}")
        for part in ("whiskers", "caps"):
            for line in boxes[part][2 * i : 2 * i + 2]:
                line.set(color=color)
        boxes["fliers"][i].set(markeredgecolor=color)
    return boxes


def _paper_markers(ax, published: Mapping[int, tuple[float, float]], approaches, positions) -> None:
    """The paper's mean ± SD beside each box that has one."""
    for approach, x in zip(approaches, positions, strict=True):
        value = published.get(approach)
        if value is None or not np.isfinite(value[0]):
            continue
        mean, sd = float(value[0]), float(value[1]) if np.isfinite(value[1]) else 0.0
        bars = ax.errorbar(
            [x + PAPER_OFFSET], [mean], yerr=[sd], fmt="D", color="black", markersize=4.5, capsize=3, lw=1.0
        )
        for artist in bars.get_children():
            artist.set_gid(PAPER_GID)


def _approach_handle(approach: int):
    color = approach_color(approach)
    return plt.Rectangle((0, 0), 1, 1, facecolor=color, edgecolor=color, alpha=BOX_ALPHA)


def _paper_handle():
    return Line2D([], [], marker="D", color="black", markersize=4.5, lw=1.0)


def _zone_panel(ax, results, paper) -> set[int]:
    present = [k for k in ZONE_KEYS if results.get(k)]
    if not present:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        return set()
    approaches = sorted({a for k in present for a in results[k]})
    ticks = []
    for ci, key in enumerate(present):
        positions = [float(ci * (len(approaches) + 1) + ai) for ai in range(len(approaches))]
        _boxes(ax, [_values(results[key].get(a, [])) for a in approaches], positions, approaches)
        _paper_markers(ax, paper.get(key, {}), approaches, positions)
        ticks.append((float(np.mean(positions)), f"$r_{{sz,{ZONE_KEYS.index(key) + 1}}}$"))
    ax.set_xticks([p for p, _ in ticks], [t for _, t in ticks])
    handles = [_approach_handle(a) for a in approaches]
    ax.legend(handles, [f"A{a}" for a in approaches], fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return set(approaches)


def plot_run(arrays: RunArrays, path: str | Path, title: str = "") -> Path:
    """Four stacked time plots of one run (clearance, zone radii, stop time, joint speed) with stop events."""
    path = Path(path)
    fig, axes = plt.subplots(4, 1, figsize=(11, 9), sharex=True)
    t0 = _origin(arrays)
    safety, joints = arrays.safety, arrays.joints
    if safety is not None and len(safety):
        t = safety.t_s - t0
        clearance = np.where(np.isfinite(safety.min_clearance_m), safety.min_clearance_m, np.nan)
        axes[0].plot(t, clearance, lw=1)
        axes[0].axhline(0.0, color="r", lw=0.8, ls="--")
        _contact_markers(axes[0], arrays, t0)
        radii = np.asarray(safety.zone_radius_m, dtype=float)
        for k in range(radii.shape[1] if radii.ndim == 2 else 0):
            name = safety.capsule_names[k] if k < len(safety.capsule_names) else f"capsule {k + 1}"
            axes[1].plot(t, radii[:, k], lw=1, label=name)
        if radii.ndim == 2 and radii.shape[1]:
            axes[1].legend(fontsize=8, ncol=4)
        axes[2].plot(t, safety.stop_time_s, lw=1)
    if joints is not None and len(joints):
        axes[3].plot(joints.t_s - t0, joint_speed_norm(joints), lw=0.8)
        axes[3].axhline(0.05, color="gray", lw=0.8, ls=":", label="idle threshold 0.05 rad/s")
        axes[3].legend(fontsize=8)
    for event in _stop_events(arrays) - t0:
        for ax in axes:
            ax.axvline(event, color="tab:red", alpha=0.35, lw=0.8)
    labels = ("clearance [m]", "zone radius $r_{sz}$ [m]", "stop time $t_s$ [s]", "$\\|\\dot q\\|$ [rad/s]")
    for ax, label in zip(axes, labels, strict=True):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title or Path(arrays.source).name or "run")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _contact_markers(ax, arrays: RunArrays, t0: float) -> None:
    """The supervisor's contacts while the robot moves (``metrics.contact_kinds``): violations as red
    crosses, Approach 5's permitted contacts (below the body region's v_perm) as green dots."""
    if arrays.joints is None or not len(arrays.joints):
        return
    t, gap, violation, permitted = contact_kinds(arrays)
    for kind, mask, style in (
        ("violation", violation, {"color": "tab:red", "marker": "x"}),
        ("permitted", permitted, {"color": "tab:green", "marker": "o"}),
    ):
        if mask.any():
            ax.scatter(
                t[mask] - t0,
                gap[mask],
                s=14,
                zorder=3,
                label=f"{kind} contact",
                gid=CONTACT_GIDS[kind],
                **style,
            )
    if violation.any() or permitted.any():
        ax.legend(fontsize=8)


def _origin(arrays: RunArrays) -> float:
    starts = [
        trace.t_s[0]
        for trace in (arrays.joints, arrays.safety, arrays.task)
        if trace is not None and len(trace)
    ]
    return float(min(starts)) if starts else 0.0


def _stop_events(arrays: RunArrays) -> np.ndarray:
    if arrays.stops is not None and len(arrays.stops):
        return np.asarray(arrays.stops.start_s, dtype=float)
    if arrays.safety is not None and len(arrays.safety):
        return np.asarray(arrays.safety.t_s, dtype=float)[
            np.asarray(arrays.safety.stop_requested, dtype=bool)
        ]
    return np.zeros(0)
