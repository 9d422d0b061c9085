"""Approach 4 (speed_scaling, issue 14) in the in-process cell, the study design and the cell options."""

from __future__ import annotations

from pathlib import Path

import pytest

from panda_sim_bridge.scaled import DEFAULT_LIMITS
from ssm_bringup.batch_run import APPROACH_NAMES, RunSpec, mean_speed_override, run_one
from ssm_bringup.cell import CellOptions, cell_nodes
from ssm_bringup.config import config_path
from ssm_bringup.study_plan import PlanOptions, load_design, plan_runs
from ssm_bringup.study_results import pairs_of
from ssm_supervisor.params import load_params

DATA = Path(__file__).resolve().parents[1] / "ssm_bringup" / "data"


def test_the_supervisor_predicts_with_the_executors_bounds():
    sp = load_params(config_path("speed_scaling")).speed_scaling
    assert (sp.rate_max_1_s, sp.accel_max_1_s2) == (
        DEFAULT_LIMITS.rate_max_1_s,
        DEFAULT_LIMITS.accel_max_1_s2,
    )
    for name in ("optimal", "linear_search", "static"):
        assert load_params(config_path(name)).speed_scaling == sp


def test_pairs_with_approach_4():
    assert pairs_of((1, 2, 3, 4))[-3:] == ((1, 4), (2, 4), (3, 4))
    assert pairs_of((1, 2, 3, 4))[:3] == pairs_of((1, 2, 3))
    assert pairs_of((1, 2, 4)) == ((1, 2), (1, 4), (2, 4))


def test_the_study_design_runs_approach_4_in_both_tests():
    design = load_design()
    assert design.tests["A"].approaches == (1, 2, 3, 4, 5) and design.tests["B"].approaches == (1, 2, 4, 5)
    assert APPROACH_NAMES[4] == "speed_scaling" and APPROACH_NAMES[5] == "pfl_scaling"
    paper = plan_runs(design, PlanOptions(participants=1, tests=("A", "B"), approaches=(1, 2, 3)))
    assert sorted((s.test, s.approach) for s in paper) == [("A", 1), ("A", 2), ("A", 3), ("B", 1), ("B", 2)]


def test_mean_override_metric():
    assert mean_speed_override([], 0.0, 1.0) == 1.0
    assert mean_speed_override([(0.5, 0.2), (1.0, 0.6), (3.0, 0.0)], 0.0, 2.0) == pytest.approx(0.4)


def test_a_short_approach_4_run_slows_down_without_contact():
    result = run_one(RunSpec(test="A", approach=4, participant=1, camera=False, max_time_s=8.0))
    assert result.safety["contacts"] == 0
    assert (
        0.0 <= result.paper["mean_speed_override"] < 1.0
    )  # the person of participant 1 is near at the start
    assert result.counts["watchdog_stops"] == 0  # an override every cycle: the executor never went stale


def test_the_cell_runs_the_sim_on_the_override():
    nodes = {n.name: n for n in cell_nodes(CellOptions(approach="speed_scaling"))}
    assert nodes["sim"].parameters["speed_override"] is True
    assert nodes["supervisor"].params_files == ("speed_scaling.yaml",)
    assert "speed_override" not in {n.name: n for n in cell_nodes(CellOptions())}["sim"].parameters
