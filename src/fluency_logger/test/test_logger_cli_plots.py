"""fluency-metrics CLI (table, JSON, CSV, plot, recovery) and the figures."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fluency_logger.bag_reader import read_bag
from fluency_logger.bag_writer import BagWriter
from fluency_logger.metrics_cli import main
from fluency_logger.plots import PAPER_GID, plot_run, plot_study_boxplots, study_boxplots_figure

sys.path.insert(0, str(Path(__file__).parent))
import logger_messages as lm
from logger_runs import MS, write_ten_second_run

PNG = b"\x89PNG\r\n\x1a\n"


def _run_bag(folder: Path, approach: str = "optimal") -> None:
    """10 s run: moves at 0.5 rad/s except [4, 6) s; one stop trajectory at 4 s; task done at 10 s."""
    with BagWriter(folder, run_metadata={"approach": approach}) as bag:
        js = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        st = bag.add_topic("/ssm/status", "ssm_interfaces/msg/SafetyStatus")
        ts = bag.add_topic("/panda/task_status", "ssm_interfaces/msg/TaskStatus")
        stop = bag.add_topic("/ssm/stop_trajectory", "trajectory_msgs/msg/JointTrajectory")

        def stop_trajectory(i: int, stamp: int) -> None:
            if i == 3950:
                bag.write(stop, lm.stop_trajectory(stamp + 50 * MS, 0.2), stamp)

        write_ten_second_run(bag, js, st, ts, stop_ms=3950, each=stop_trajectory)


def test_cli_table_json_csv_plot(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    _run_bag(tmp_path / "a1", "optimal")
    _run_bag(tmp_path / "a3", "static")
    out = tmp_path / "out"
    code = main([str(tmp_path / "a1"), str(tmp_path / "a3"), "--json", str(out / "m.json"), "--csv",
                 str(out / "m.csv"), "--plot", str(out / "run.png")])  # fmt: skip
    assert code == 0
    table = capsys.readouterr().out
    assert "T-TIME[s]" in table and "optimal" in table and "static" in table
    rows = json.loads((out / "m.json").read_text())
    assert [r["approach"] for r in rows] == ["optimal", "static"]
    assert rows[0]["t_time_s"] == pytest.approx(10.0, abs=1e-6)
    assert rows[0]["r_idle_pct"] == pytest.approx(20.0, abs=0.05)
    assert rows[0]["r_stops"] == 1 and rows[0]["contacts"] == 0
    with (out / "m.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == 2
    for name in ("run_a1.png", "run_a3.png"):
        assert (out / name).read_bytes()[:8] == PNG


def test_cli_errors_help_and_recover(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main([str(tmp_path / "missing")]) == 1
    assert "no bag" in capsys.readouterr().err
    assert main([]) == 2
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    _run_bag(tmp_path / "good")
    data = (tmp_path / "good" / "good_0.mcap").read_bytes()
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "cut_0.mcap").write_bytes(data[: int(len(data) * 0.6)])
    assert main([str(tmp_path / "cut")]) == 1  # truncated: refused without --allow-truncated
    assert main(["--recover", str(tmp_path / "cut"), str(tmp_path / "fixed")]) == 0
    assert 0 < len(read_bag(tmp_path / "fixed").joints) <= len(read_bag(tmp_path / "good").joints)
    assert main([str(tmp_path / "cut"), "--allow-truncated"]) == 0
    assert main(["--recover", str(tmp_path / "good"), str(tmp_path / "copy")]) == 0
    assert len(read_bag(tmp_path / "copy").joints) == len(read_bag(tmp_path / "good").joints)
    assert main(["--recover", str(tmp_path / "good"), str(tmp_path / "copy")]) == 1  # never overwrite


def test_box_plots_and_run_plot(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    results = {
        "t_s_s": {1: rng.normal(0.17, 0.01, 27), 2: rng.normal(0.2, 0.01, 27), 3: np.full(27, 0.4)},
        "T_TIME_s": {1: rng.normal(35, 4, 27), 2: rng.normal(42, 6, 27), 3: rng.normal(90, 11, 27)},
        "R_STOPS_n": {1: rng.poisson(7, 27), 2: rng.poisson(16, 27)},
    }
    for k in range(1, 5):
        results[f"r_sz{k}_m"] = {
            1: rng.normal(0.46, 0.01, 27),
            2: rng.normal(0.6, 0.02, 27),
            3: np.full(27, 1.75),
        }
    path = plot_study_boxplots(results, tmp_path / "fig5.png", title="Test A")
    assert path.read_bytes()[:8] == PNG
    _run_bag(tmp_path / "bag")
    assert plot_run(read_bag(tmp_path / "bag"), tmp_path / "run.png").read_bytes()[:8] == PNG


def _box_colors(ax) -> dict[str, tuple]:
    """Colour (RGB) of each approach's boxes in ``ax`` (face, edge and median: one colour), keyed "1", "2", ...
    by the artists' gid (box_A1, median_A1, ...)."""
    from matplotlib.colors import to_rgb
    from matplotlib.patches import PathPatch

    out: dict[str, set] = {}
    for patch in ax.patches:
        if isinstance(patch, PathPatch) and (patch.get_gid() or "").startswith("box_"):
            out.setdefault(patch.get_gid().removeprefix("box_A"), set()).add(to_rgb(patch.get_facecolor()))
    for line in ax.lines:  # a box of equal values shows only its median and edges: the same colour
        if (line.get_gid() or "").startswith("median_"):
            out.setdefault(line.get_gid().removeprefix("median_A"), set()).add(to_rgb(line.get_color()))
    for patch in ax.patches:
        if (patch.get_gid() or "").startswith("box_"):
            out[patch.get_gid().removeprefix("box_A")].add(to_rgb(patch.get_edgecolor()))
    assert all(len(colors) == 1 for colors in out.values()), out  # one colour per approach
    return {a: colors.pop() for a, colors in out.items()}


def test_box_plot_legend_colours_are_the_box_colours_and_the_paper_is_marked() -> None:
    """Panel (b)'s legend (and the figure's) shows each approach in its boxes' colour, every panel uses the
    same colours, and the paper's mean ± SD is drawn beside each box it has (artists, not pixels)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb

    rng = np.random.default_rng(1)
    results = {
        "t_s_s": {1: rng.normal(0.17, 0.01, 5), 2: rng.normal(0.2, 0.01, 5), 3: np.full(5, 0.4)},
        "T_TIME_s": {1: rng.normal(35, 4, 5), 2: rng.normal(42, 6, 5), 3: rng.normal(90, 11, 5)},
    }
    for k in range(1, 5):
        results[f"r_sz{k}_m"] = {
            1: rng.normal(0.46, 0.01, 5),
            2: rng.normal(0.6, 0.02, 5),
            3: np.full(5, 1.75),
        }
    paper = {
        "t_s_s": {1: (0.17, 0.01), 2: (0.20, 0.01), 3: (0.40, 0.0)},
        "T_TIME_s": {1: (35.5, 3.9), 2: (42.5, 5.7)},  # no value for A3: no marker there
        **{f"r_sz{k}_m": {1: (0.46, 0.01), 2: (0.6, 0.02), 3: (1.75, 0.0)} for k in range(1, 5)},
    }
    fig = study_boxplots_figure(results, "Test A", paper)
    try:
        ax_ts, ax_zones, ax_time = fig.axes[0], fig.axes[1], fig.axes[2]
        box_colors = _box_colors(ax_zones)
        assert set(box_colors) == {"1", "2", "3"} and len(set(box_colors.values())) == 3
        legend = ax_zones.get_legend()
        legend_colors = {
            text.get_text().removeprefix("A"): to_rgb(handle.get_facecolor())
            for text, handle in zip(legend.get_texts(), legend.legend_handles, strict=True)
        }
        assert legend_colors == box_colors
        for ax in (ax_ts, ax_time):  # the other panels: the same colour per approach
            assert _box_colors(ax) == box_colors
        figure_legend = {
            t.get_text().split(" ")[0].removeprefix("A"): to_rgb(h.get_facecolor())
            for t, h in zip(fig.legends[0].get_texts(), fig.legends[0].legend_handles, strict=True)
            if t.get_text().startswith("A")
        }
        assert figure_legend == box_colors
        assert any("paper" in t.get_text() for t in fig.legends[0].get_texts())

        def markers(ax):
            """(x, y) of the paper's mean markers, and the SD bars' (y_low, y_high), sorted by x."""
            points, bars = [], []
            for line in ax.lines:
                if line.get_gid() == PAPER_GID and line.get_marker() == "D":
                    points += list(zip(line.get_xdata(), line.get_ydata(), strict=True))
            for coll in ax.collections:
                if coll.get_gid() == PAPER_GID:
                    bars += [tuple(sorted(seg[:, 1])) for seg in coll.get_segments()]
            return sorted(points), sorted(bars)

        points, bars = markers(ax_ts)
        assert [y for _, y in points] == pytest.approx([0.17, 0.20, 0.40])
        assert [x for x, _ in points] == pytest.approx([1.38, 2.38, 3.38])  # beside boxes 1, 2, 3
        assert np.allclose(bars, [(0.16, 0.18), (0.19, 0.21), (0.40, 0.40)])  # mean ± SD
        points, _ = markers(ax_time)
        assert [y for _, y in points] == pytest.approx([35.5, 42.5])
        points, _ = markers(ax_zones)
        assert len(points) == 12  # 4 radii x 3 approaches
        assert sorted(y for _, y in points) == pytest.approx(sorted([0.46, 0.6, 1.75] * 4))
        assert markers(fig.axes[3]) == ([], [])  # R-IDLE: no data, no paper value given
    finally:
        plt.close(fig)
