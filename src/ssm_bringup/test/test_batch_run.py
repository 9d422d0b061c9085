"""One in-process run per approach: deterministic, contact-free, Approach 3's exact zones, bag round trip."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from fluency_logger.bag_reader import read_bag
from fluency_logger.metrics import compute_metrics

sys.path.insert(0, str(Path(__file__).parent))
from study_fixtures import short_task

from ssm_bringup.batch_run import (
    PAPER_METRICS,
    RunError,
    RunSpec,
    apply_overrides,
    run_one,
    supervisor_params,
)
from ssm_supervisor.params import PAPER_CHECK


@pytest.fixture(scope="module")
def task_a(tmp_path_factory) -> str:
    return short_task(tmp_path_factory.mktemp("tasks"), "test_A")


@pytest.fixture(scope="module")
def runs(task_a):
    """Participant 0, Test A (one cycle), each approach."""
    return {
        a: run_one(RunSpec(test="A", approach=a, participant=0, task=task_a, start_fraction=0.3))
        for a in (1, 2, 3)
    }


@pytest.mark.parametrize("approach", [1, 2, 3])
def test_run_completes_without_contacts(runs, approach):
    r = runs[approach]
    # Approach 3's static zones plus the arms' 3.2 m/s allowance (about 2.7 m for an arm) hold the robot
    # while this walker paces in front of it: the run ends at its time limit, still without contact
    assert (r.completed or approach == 3) and not r.error
    assert r.safety["contacts"] == 0
    assert r.counts["late_stops"] == 0 and r.counts["watchdog_stops"] == 0
    assert set(PAPER_METRICS) <= set(r.paper)
    assert r.paper["T_TIME_s"] >= 10.0 or not r.completed  # the one-cycle task takes 10 s without stops
    assert r.paper["R_STOPS_n"] == r.counts["stops_engaged"] == sum(r.stops.values())
    assert r.safety["min_clearance_moving_m"] >= 0.0


def test_approach_3_has_the_static_zones_exactly(runs, task_a):
    """Zones valid until the next cycle: r_v + v_h (T + t_r + t_s,wc) + v_r (T + t_r + t_s,wc) = 1.925 m;
    the paper's check gives Table I's 1.745 m."""
    r = runs[3].paper
    assert r["t_s_s"] == 0.40
    for k in range(1, 5):
        assert r[f"r_sz{k}_m"] == pytest.approx(1.925, abs=1e-12)
    spec = RunSpec(test="A", approach=3, participant=0, task=task_a, overrides=tuple(PAPER_CHECK.items()))
    paper = run_one(spec).paper
    for k in range(1, 5):
        assert paper[f"r_sz{k}_m"] == pytest.approx(1.745, abs=1e-12)


def test_dynamic_zones_are_smaller_than_static(runs):
    for a in (1, 2):
        assert 0.0 < runs[a].paper["t_s_s"] < 0.40 + 1e-9
        assert runs[a].paper["r_sz4_m"] < runs[3].paper["r_sz4_m"]
    assert runs[1].paper["r_sz4_m"] < runs[2].paper["r_sz4_m"]  # projection + v_s,k t_r (Table I)


def test_same_spec_gives_identical_results(runs, task_a):
    again = run_one(RunSpec(test="A", approach=1, participant=0, task=task_a, start_fraction=0.3))
    assert again.deterministic_view() == runs[1].deterministic_view()


def test_bag_reads_back_to_the_same_metrics(tmp_path, task_a):
    """Approach 1 (its stops vary in t_s; Approach 3's static zones hold the one-cycle task for 40 s)."""
    r = run_one(RunSpec(test="A", approach=1, participant=1, task=task_a, bag_dir=str(tmp_path / "bag")))
    m = compute_metrics(read_bag(r.bag))
    assert r.paper["R_STOPS_n"] > 0  # the bag has stops to read back
    assert m.t_time_s == pytest.approx(r.paper["T_TIME_s"], abs=1e-9)
    assert m.r_stops == r.paper["R_STOPS_n"]
    assert m.r_idle_pct == pytest.approx(r.paper["R_IDLE_pct"], abs=1e-6)
    assert m.mean_stop_time_s == pytest.approx(r.paper["t_s_s"], abs=1e-9)


def test_overrides_and_bad_specs():
    spec = RunSpec(test="A", approach=2, participant=0, overrides=(("zones.xi_m", 0),))  # int for a double
    assert supervisor_params(spec).zones.xi_m == 0.0
    with pytest.raises(RunError, match="unknown supervisor parameter"):
        apply_overrides(supervisor_params(RunSpec(test="A", approach=1, participant=0)), {"zones.nope": 1.0})
    with pytest.raises(RunError, match="approach"):
        run_one(RunSpec(test="A", approach=6, participant=0))  # 1-5 exist (4: speed_scaling, 5: pfl_scaling)
    with pytest.raises(RunError):
        run_one(RunSpec(test="A", approach=1, participant=0, task="no_such_task"))
    assert math.isfinite(RunSpec(test="A", approach=1, participant=0).max_time_s)
