"""The in-process recorder: its columns are the trace dataclasses' fields, its rows keep their types."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from fluency_logger.traces import SafetyTrace, TaskTrace
from ssm_bringup.run_recorder import Recorder, _append, array_fields, safety_row, task_row


def _status(t: float, state: int = 0) -> SimpleNamespace:
    return SimpleNamespace(
        time_s=t, state=state, elapsed_s=t, done=False, stops=1, late_stops=0, watchdog_stops=0,
        progress=0.5, nominal_time_s=10.0,
    )  # fmt: skip


def _out(t0: float) -> SimpleNamespace:
    result = SimpleNamespace(
        t0_s=t0, stop_time_s=0.2, zone_radius_m=np.full(4, 0.9), separation_m=np.full(4, 0.8),
        min_clearance_m=1.5, min_zone_margin_m=0.4, min_distance_m=1.7, people=1, solve_time_s=1e-4,
        cycle_time_s=2e-4, closest=None,
    )  # fmt: skip
    return SimpleNamespace(result=result, state_code=2, stop_requested=True, stops_requested=3)


def test_columns_are_the_array_fields_of_the_traces():
    ndarray_fields = {f.name for f in dataclasses.fields(SafetyTrace)} - {
        "capsule_names",
        "approach",
        "t_log_s",
    }
    assert set(array_fields(SafetyTrace)) == ndarray_fields
    rec = Recorder(("a", "b", "c", "d"), "optimal", copy_joints=False)
    assert set(rec.safety) == ndarray_fields - {"reaction_time_s", "reaction_budget_exceeded"}
    assert set(rec.task) == {f.name for f in dataclasses.fields(TaskTrace)} - {"task_name", "t_log_s"}
    assert set(safety_row(_out(0.0))) == set(rec.safety) and set(task_row(_status(0.0))) == set(rec.task)


def test_a_row_that_is_not_the_trace_is_refused():
    rec = Recorder((), "optimal", copy_joints=False)
    with pytest.raises(ValueError, match="stop_tim"):
        _append(rec.safety, {**safety_row(_out(0.0)), "stop_tim": 0.1})


def test_arrays_keep_the_row_types():
    rec = Recorder(("a", "b", "c", "d"), "optimal", copy_joints=True)
    for k in range(3):
        rec.joint(np.zeros(7), np.zeros(7))
        rec.cycle(_out(0.05 * k))
        rec.task_status(_status(0.05 * k, state=1))
    arrays = rec.arrays(0.001, "test_A")
    s, t = arrays.safety, arrays.task
    assert s.state.dtype == np.uint8 and s.stop_requested.dtype == bool and s.people.dtype == np.int64
    assert s.zone_radius_m.shape == (3, 4) and s.reaction_time_s.tolist() == [0.0] * 3
    assert s.solve_time_ms[0] == pytest.approx(0.1) and s.approach == "optimal"
    assert t.state.dtype == np.uint8 and t.done.dtype == bool and t.stops.dtype == np.int64
    assert t.task_name == "test_A" and len(arrays.joints) == 3 and len(arrays.human) == 0
