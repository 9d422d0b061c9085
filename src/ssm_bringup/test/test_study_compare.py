"""Studies side by side (study_compare): the table and the CLI's bad input."""

from __future__ import annotations

import json

from ssm_bringup.study_compare import comparison_markdown, main


def run(test, approach, t_time, contacts=0, faults=0, completed=True, clearance=0.3):
    return {
        "spec": {"test": test, "approach": approach},
        "paper": {"T_TIME_s": t_time, "R_STOPS_n": 2.0, "C_ACT_WS_pct": 10.0},
        "counts": {"cycles": 100, "fault_cycles": faults},
        "completed": completed,
        "safety": {"contacts": contacts, "surface_contacts": 0, "min_clearance_moving_m": clearance},
    }


def test_table_has_a_row_per_study_and_approach():
    studies = {
        "camera": {"runs": [run("A", 1, 40.0, faults=2), run("A", 1, 60.0, clearance=None)]},
        "paper": {"runs": [run("A", 1, 30.0, contacts=1), run("B", 2, 50.0, completed=False)]},
    }
    text = comparison_markdown(studies)
    assert "## Test A" in text and "## Test B" in text
    assert "| camera | 1 | 50.0 | 2.000 | 10.0 | 1.000 | 0 | 0 | 0 | 0.300 |" in text
    assert "| paper | 1 | 30.0 | 2.000 | 10.0 | 0.000 | 0 | 1 | 0 | 0.300 |" in text
    assert "| paper | 2 | 50.0 |" in text and "| 1 | 0 | 0 |" in text


def test_cli_writes_the_file_and_refuses_a_missing_study(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "results.json").write_text(json.dumps({"runs": [run("A", 3, 90.0)]}))
    out = tmp_path / "c.md"
    assert main([f"a={tmp_path / 'a'}", "--out", str(out)]) == 0
    assert "| a | 3 | 90.0 |" in out.read_text()
    assert main([f"b={tmp_path / 'missing'}"]) == 2
    assert "error" in capsys.readouterr().err


def test_the_gain_of_approach_1_over_3_per_robot():
    """Issue 25: per study (robot) and test, T-TIME of Approaches 1 and 3 and the gain 1 - T1 / T3; with no
    Approach 3 run completed, the time limit bounds the gain from below."""
    ur10 = [
        run("A", 1, 60.0),
        {**run("A", 3, 0.0, completed=False), "spec": {"test": "A", "approach": 3, "max_time_s": 300.0}},
    ]
    studies = {"panda": {"runs": [run("A", 1, 40.0), run("A", 3, 80.0)]},
               "ur10": {"design": {"robot": "ur10"}, "runs": ur10}}  # fmt: skip
    text = comparison_markdown(studies)
    assert "| panda | panda | A | 40.0 | 1/1 | 80.0 | 1/1 | 50.0 |" in text
    assert "| ur10 | ur10 | A | 60.0 | 1/1 | > 300 | 0/1 | 80.0 (at least) |" in text
    assert "| ur10 (ur10) | 1 |" in text
