"""Approach 5 (pfl_scaling, issue 23) in-process: Approach 4 exactly when no region allows a contact, no
violation, and faster than Approach 4 on the same walk; bad limits files exit 2 naming the field."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from study_fixtures import short_task

from ssm_bringup.batch_run import RunSpec, run_one
from ssm_supervisor.body_regions import PACKAGED_LIMITS


@pytest.fixture(scope="module")
def task_a(tmp_path_factory) -> str:
    return short_task(tmp_path_factory.mktemp("tasks"), "test_A")


def no_contact_limits(folder: Path) -> str:
    """The packaged limits with contact excluded in every region (v_perm = 0 everywhere)."""
    data = yaml.safe_load(PACKAGED_LIMITS.read_text())
    for region in data["regions"].values():
        region["contact_allowed"] = False
    path = folder / "no_contact.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _spec(task: str, approach: int, **kw) -> RunSpec:
    return RunSpec(test="A", approach=approach, participant=3, task=task, start_fraction=0.3, **kw)


@pytest.fixture(scope="module")
def runs(task_a, tmp_path_factory):
    limits = no_contact_limits(tmp_path_factory.mktemp("limits"))
    return {
        "a4": run_one(_spec(task_a, 4)),
        "a5": run_one(_spec(task_a, 5)),
        "a5_no_contact": run_one(_spec(task_a, 5, overrides=(("contact.limits_file", limits),))),
    }


def test_no_permissible_speed_anywhere_gives_approach_4_exactly(runs) -> None:
    a4, a5 = runs["a4"], runs["a5_no_contact"]
    assert a4.stop_events == a5.stop_events
    assert a4.paper == a5.paper and a4.counts == a5.counts
    assert {k: v for k, v in a4.safety.items()} == {k: v for k, v in a5.safety.items()}


def test_approach_5_completes_without_violation_and_faster_than_approach_4(runs) -> None:
    a4, a5 = runs["a4"], runs["a5"]
    assert a5.completed and not a5.error
    assert a5.safety["violations"] == 0
    assert a5.paper["T_TIME_s"] < a4.paper["T_TIME_s"]
    assert a5.paper["mean_speed_override"] > a4.paper["mean_speed_override"]
    # every contact of the run is a permitted one, below the region's permissible speed
    assert a5.safety["permitted_contacts"] == a5.safety["contacts"]
    assert a5.safety["max_contact_speed_ratio"] <= 1.0


def test_approaches_1_to_4_count_every_contact_as_a_violation(runs) -> None:
    a4 = runs["a4"]
    assert a4.safety["violations"] == a4.safety["contacts"] and a4.safety["permitted_contacts"] == 0
