"""The study: its plan (cohort, seeded order of runs) and the CLI end to end on a small, shortened study."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from study_fixtures import short_task

from ssm_bringup.study import main, parse_overrides
from ssm_bringup.study_plan import PlanOptions, StudyPlanError, load_design, plan_runs, session_order


def test_design_is_the_papers():
    d = load_design()
    assert d.participants == 27
    # 4: issue 14, 5: issue 23
    assert d.tests["A"].approaches == (1, 2, 3, 4, 5) and d.tests["B"].approaches == (1, 2, 4, 5)
    assert (d.tests["A"].task, d.tests["B"].path) == ("test_A", "test_B")


def test_plan_orders_each_participants_five_runs():
    d = load_design()
    specs = plan_runs(d, PlanOptions(participants=3, tests=("A", "B"), approaches=(1, 2, 3)))  # the paper's
    assert len(specs) == 15
    for p in range(3):
        mine = [s for s in specs if s.participant == p]
        assert sorted(s.order for s in mine) == [1, 2, 3, 4, 5]
        assert sorted((s.test, s.approach) for s in mine) == [
            ("A", 1),
            ("A", 2),
            ("A", 3),
            ("B", 1),
            ("B", 2),
        ]
        assert all(0.0 <= s.start_fraction < 1.0 for s in mine)
    assert (
        plan_runs(d, PlanOptions(participants=3, tests=("A", "B"), approaches=(1, 2, 3))) == specs
    )  # seeded
    runs = [("A", 1), ("A", 2), ("A", 3), ("B", 1), ("B", 2)]
    orders = {tuple(session_order(p, runs, d.order_seed)) for p in range(10)}
    assert len(orders) > 1  # not the same order for everyone


def test_plan_options_for_own_tasks_and_errors(tmp_path):
    d = load_design()
    task = short_task(tmp_path)
    specs = plan_runs(
        d, PlanOptions(participants=1, tests=("A",), task_files=(("A", task),), approaches=(2,))
    )
    assert [(s.test, s.approach, s.task) for s in specs] == [("A", 2, task)]
    with pytest.raises(StudyPlanError):
        plan_runs(d, PlanOptions(participants=1, tests=("C",)))
    with pytest.raises(StudyPlanError):
        parse_overrides(["no_equals_sign"])
    assert parse_overrides(["zones.xi_m=0.1"]) == (("zones.xi_m", 0.1),)


def test_cli_writes_results_and_report(tmp_path):
    out = tmp_path / "study"
    args = [
        "--participants",
        "2",
        "--out",
        str(out),
        "--jobs",
        "2",
        "--quiet",
        "--max-time",
        "12",
        "--task-file",
        f"A={short_task(tmp_path, 'test_A')}",
        "--task-file",
        f"B={short_task(tmp_path, 'test_B')}",
        # the paper's check on true keypoints: in 12 s the project's larger zones (and the camera's) can hold
        # Approach 3 at rest the whole time, and t_s is averaged over the cycles in which the robot moves
        "--check",
        "paper",
        "--no-camera",
        "--approaches",  # the paper's three (Approach 4 has its own tests)
        "1",
        "2",
        "3",
    ]
    assert main(args) == 0
    results = json.loads((out / "results.json").read_text())  # strict JSON (no NaN)
    assert results["schema"] == "ssm_study_results/1"
    assert results["timing"]["runs"] == 10 and results["timing"]["wall_s"] > 0
    assert len(results["runs"]) == 10
    a = results["tests"]["A"]
    assert a["statistics"]["participants"] == [0, 1]
    ts = a["statistics"]["metrics"]["t_s_s"]
    assert set(ts["approaches"]) == {"1", "2", "3"}
    assert {"mean", "std", "shapiro_p", "normal"} <= set(ts["approaches"]["1"])
    assert ts["approaches"]["3"]["mean"] == 0.4 and ts["approaches"]["3"]["std"] == 0.0
    pair = ts["pairs"]["1-3"]
    assert {
        "p_paired_t",
        "p_kruskal_wallis",
        "p_wilcoxon",
        "test",
        "p_value",
        "significant",
        "delta_pct",
    } <= set(pair)
    assert pair["test"] in ("paired_t", "kruskal_wallis")
    cell = a["comparison"]["T_TIME_s"]
    assert {"sim_mean", "paper_mean", "rel_diff_pct"} <= set(cell["approaches"]["1"])
    assert {"ordering_reproduced", "significance_reproduced"} <= set(cell["pairs"]["1-2"])
    assert set(results["tests"]["B"]["statistics"]["metrics"]["R_STOPS_n"]["pairs"]) == {"1-2"}
    assert results["targets"]["approach3_exact_ok"] is True
    assert "zero_contacts" in results["targets"]
    report = (out / "report.md").read_text()
    assert "Table V" in report and "Table VI" in report and "Choices the paper leaves open" in report
    assert (out / "fig5_test_A.png").stat().st_size > 0 and (out / "fig6_test_B.png").stat().st_size > 0
    again = tmp_path / "again"  # report again from the results, without running
    assert main(["--from-results", str(out / "results.json"), "--out", str(again)]) == 0
    assert json.loads((again / "results.json").read_text())["tests"]["A"]["statistics"] == a["statistics"]
    assert (again / "report.md").read_text().startswith("# Simulated study")


def test_cli_rejects_bad_options(tmp_path, capsys):
    assert main(["--participants", "1", "--tests", "Z", "--out", str(tmp_path)]) == 2
    assert "unknown test" in capsys.readouterr().err
