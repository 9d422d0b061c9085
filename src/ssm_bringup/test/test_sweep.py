"""ssm-sweep: grid and random designs, the refusal of bad grids before any run, the table and the plots."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import yaml

from ssm_bringup.batch_runner import RESULTS_FILE
from ssm_bringup.sweep import DATA_EXAMPLE, load_grid, main, plan

SHORT_RUN_S = 0.5  # sim time of a sweep test's run: a few supervisor cycles, enough for every metric column


def grid_file(tmp: Path, doc: dict) -> str:
    path = tmp / "grid.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_example_grid_plans_its_runs():
    specs, swept = plan(load_grid(DATA_EXAMPLE))
    assert len(specs) == len(swept) == 2 * 3 * 2 * 2
    assert {s.approach for s in specs} == {1, 2}
    assert {dict(s.overrides)["zones.v_h_m_s"] for s in specs} == {1.2, 1.6, 2.0}
    assert all(dict(s.parameters)["zones.v_h_m_s"] == dict(s.overrides)["zones.v_h_m_s"] for s in specs)


def test_random_design_is_seeded(tmp_path):
    doc = {
        "design": "random",
        "samples": 5,
        "seed": 3,
        "sweep": {"zones.v_h_m_s": {"uniform": [1.0, 2.0]}, "participant": {"integers": [0, 26]}},
    }
    _, first = plan(load_grid(grid_file(tmp_path, doc)))
    _, again = plan(load_grid(grid_file(tmp_path, doc)))
    assert first == again and len(first) == 5
    assert all(1.0 <= p["zones.v_h_m_s"] <= 2.0 and 0 <= p["participant"] <= 26 for p in first)


def test_a_sweep_runs_on_any_robot_with_its_own_files(tmp_path):
    """Issue 25: ``robot`` is a run field; each robot's parameter files and tasks."""
    specs, _ = plan(load_grid(grid_file(tmp_path, {"sweep": {"robot": ["panda", "ur10"]}})))
    params = {s.robot: dict(s.parameters) for s in specs}
    assert params["ur10"]["robot"] == "ur10" and params["ur10"]["stop_time.t_s_wc_s"] == 0.80
    assert params["panda"]["robot"] == "panda" and params["panda"]["stop_time.t_s_wc_s"] == 0.40


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"zones.v_hh_m_s": [1.0]}, "zones.v_hh_m_s: unknown name"),
        ({"zones.v_h_m_s": [1.6, "fast"]}, "zones.v_h_m_s: expected float or int, got str 'fast'"),
        ({"capsules.hands": [1]}, "capsules.hands: expected bool"),
        ({"approach": [99]}, "approach: expected one of"),
        ({"zones.v_h_m_s": {"uniform": [1.0, 2.0]}}, "needs design: random"),
        ({"zones.v_h_m_s": [-1.0]}, "zones.v_h_m_s must be > 0"),
        ({"path": ["nowhere"]}, "unknown path 'nowhere'"),
        ({"robot": ["kuka"]}, "robot must be one of"),
    ],
)
def test_bad_grid_is_refused_before_any_run(tmp_path, capsys, sweep, message):
    out = tmp_path / "out"
    assert main([grid_file(tmp_path, {"sweep": sweep}), "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not (out / RESULTS_FILE).exists()


def test_sweep_writes_a_tidy_table_and_plots(tmp_path, capsys):
    doc = {
        "fixed": {"max_time_s": SHORT_RUN_S, "camera": False},
        "sweep": {"approach": [1, "static"], "zones.v_h_m_s": [1.2, 2.0]},
    }
    out = tmp_path / "out"
    assert main([grid_file(tmp_path, doc), "--out", str(out), "--jobs", "1"]) == 0
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert len(rows) == 4 and {r["status"] for r in rows} == {"done"}
    assert {"approach", "participant", "path", "seed", "zones.v_h_m_s", "T_TIME_s", "contacts"} <= set(
        rows[0]
    )
    assert sorted((r["approach"], r["zones.v_h_m_s"]) for r in rows) == [
        ("1", "1.2"),
        ("1", "2.0"),
        ("3", "1.2"),
        ("3", "2.0"),
    ]
    assert {p.name for p in (out / "plots").iterdir()} == {"approach.png", "zones_v_h_m_s.png"}
    assert "violations 0" in capsys.readouterr().err  # the progress bar
