"""The report's Approach 5 section (issue 23): A5 beside the other approaches, the paper's Approach 1 and the
targets (T-TIME at most the paper's Approach 1, every run complete, zero violations)."""

from __future__ import annotations

from ssm_bringup.study_report import APPROACH5_METRICS, approach5_section
from ssm_bringup.study_results import MEAN_OVERRIDE, load_paper_results


def _results(t_time_a5: float, completed: int) -> dict:
    means = {1: 40.0, 5: t_time_a5}
    metrics = {
        m: {"approaches": {str(a): {"mean": means[a] if m == "T_TIME_s" else 1.0} for a in (1, 5)}}
        for m in APPROACH5_METRICS
    }
    safety = {"5": {"runs": 3, "completed": completed, "violations": 0, "permitted_contacts": 2,
                    "max_contact_speed_ratio": 0.4}}  # fmt: skip
    return {"tests": {"A": {"statistics": {"approaches": [1, 5], "metrics": metrics}, "safety": safety}}}


def test_the_section_compares_approach_5_with_the_papers_approach_1() -> None:
    paper = load_paper_results()
    lines = approach5_section(_results(30.0, 3), paper)
    text = "\n".join(lines)
    assert "| T-TIME [s] | 35.5 | 40.0 | 30.0 |" in text  # paper A1, A1 sim, A5 sim
    assert "against the paper's Approach 1 35.5 s: yes" in text
    assert "runs completed: 3 of 3: yes" in text and "permitted contacts 2" in text
    missed = "\n".join(approach5_section(_results(51.6, 2), paper))
    assert "35.5 s: **no**" in missed and "runs completed: 2 of 3: **no**" in missed
    assert MEAN_OVERRIDE in APPROACH5_METRICS
    assert approach5_section({"tests": {}}) == ["Approach 5 was not run."]
