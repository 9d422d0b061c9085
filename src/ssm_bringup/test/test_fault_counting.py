"""The study counts faulted cycles by their stable code (``ssm_supervisor.faults``), never by reason text."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ssm_bringup.batch_run import RunResult
from ssm_bringup.cell_loop import CellLoop
from ssm_bringup.study_results import run_results_from_json, safety_summary
from ssm_supervisor.faults import FaultCode


class _Sim:
    """Just what ``CellLoop.cycle`` asks of a RobotSim."""

    dt_s, time_s = 0.001, 0.0

    def joint_state(self):
        return SimpleNamespace(position=np.zeros(7), velocity=np.zeros(7), time_s=self.time_s)

    def reference_window(self):
        t = np.arange(3) * 0.005
        return SimpleNamespace(times_s=t, q=np.zeros((3, 7)), dq=np.zeros((3, 7)), ddq=np.zeros((3, 7)))

    def push_status(self, clear, t0):
        pass


class _Supervisor:
    """Steps through scripted (decision, reasons, codes)."""

    def __init__(self, script):
        self.script = iter(script)

    def step(self, inputs, clock):
        decision, reasons, codes = next(self.script)
        result = SimpleNamespace(
            decision=decision, reasons=reasons, fault_codes=codes, fault_code=codes[0] if codes else None,
            fallback=False, stop_result=None, stop_start_s=0.05, t0_s=inputs.t0_s,
        )  # fmt: skip
        return SimpleNamespace(result=result, stop_requested=False, clear_to_resume=decision == "clear")


def test_faulted_cycles_are_counted_by_the_code_of_their_first_fault():
    script = [
        (
            "fault",
            ("no skeleton for 2 cycles (latest 120 ms old, limit 100 ms)",),
            (FaultCode.SKELETON_STALE,),
        ),
        (
            "fault",
            ("no skeleton for 2 cycles (latest 150 ms old, limit 100 ms)",),
            (FaultCode.SKELETON_STALE,),
        ),
        ("fault", ("speed override note", "joint state stale: 9 ms"), (FaultCode.JOINT_STATE_STALE,)),
        ("clear", ("nobody in view",), ()),
    ]
    params = SimpleNamespace(timing=SimpleNamespace(period_s=0.05), approach="optimal", speed_override=False)
    source = SimpleNamespace(frame_index_at=lambda t: None)
    rec = SimpleNamespace(cycle=lambda out: None)
    loop = CellLoop(
        params, _Sim(), _Supervisor(script), source, None, rec, check_period_s=0.01, max_time_s=1.0
    )
    for _ in script:
        loop.cycle()
    assert loop.fault_cycles == 3
    assert loop.fault_codes == {
        "skeleton_stale": 2,
        "joint_state_stale": 1,
    }  # texts differ, the code does not


def _run(codes: dict, **key) -> dict:
    return {
        "spec": {"test": "A", "approach": 1}, "paper": {}, "metrics": {}, "stops": {},
        "safety": {"contacts": 0, "surface_contacts": 0, "min_clearance_m": 0.5},
        "counts": {"late_stops": 0, "watchdog_stops": 0, "adjusted_stops": 0}, "stop_events": [],
        "contact_events": [], "diagnostics": {}, "timing": {}, "sim_time_s": 1.0, "completed": True,
        **{key.get("name", "fault_codes"): codes},
    }  # fmt: skip


def test_the_summary_adds_codes_and_reads_older_results():
    runs = run_results_from_json(
        [_run({"skeleton_stale": 2}), _run({"skeleton_stale": 1, "cycle_overrun": 1})]
    )
    assert all(isinstance(r, RunResult) for r in runs)
    assert safety_summary(runs, "A", [1])["1"]["fault_cycles_by_code"] == {
        "skeleton_stale": 3,
        "cycle_overrun": 1,
    }
    (old,) = run_results_from_json([_run({"no skeleton received": 4}, name="fault_reasons")])
    assert old.fault_codes == {"no skeleton received": 4}  # a results.json of before the codes
