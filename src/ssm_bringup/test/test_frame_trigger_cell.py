"""timing.trigger: frame in-process: a cycle on every camera frame, contact-free, and the missing-frame stop."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from study_fixtures import short_task

from human_tracker.sources import EmptySource
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.tasks import load_task
from ssm_bringup.batch_run import RunError, RunSpec, run_one, shared_model, supervisor_params
from ssm_bringup.cell_loop import CellLoop, ContactSample
from ssm_bringup.run_recorder import Recorder
from ssm_supervisor.faults import FaultCode
from ssm_supervisor.supervisor import Supervisor

FRAME = (("timing.trigger", "frame"),)


@pytest.fixture(scope="module")
def task_a(tmp_path_factory) -> str:
    return short_task(tmp_path_factory.mktemp("tasks"), "test_A")


def test_a_cycle_on_every_frame_without_contacts(task_a):
    """Participant 0 paces in front of the robot (the spec of test_batch_run): one cycle per frame at 30 fps,
    stops, no contact while moving, no fault."""
    r = run_one(
        RunSpec(test="A", approach=1, participant=0, task=task_a, start_fraction=0.3, overrides=FRAME)
    )
    assert r.completed and not r.error
    assert r.safety["contacts"] == 0 and r.safety["violations"] == 0
    assert r.counts["fault_cycles"] == 0 and r.counts["late_stops"] == 0 and r.counts["watchdog_stops"] == 0
    assert r.counts["cycles"] == r.counts["camera_frames"]  # one cycle per frame, none without one
    assert r.counts["cycles"] == pytest.approx(r.sim_time_s * 30.0, abs=2)
    assert r.paper["R_STOPS_n"] >= 1  # the walker came close enough to stop the robot


def test_camera_at_another_rate_needs_the_same_supervisor_frame_rate(task_a):
    spec = RunSpec(test="A", approach=1, participant=0, task=task_a, camera_fps=60.0, overrides=FRAME)
    with pytest.raises(
        RunError, match=r"timing\.frame_rate_hz \(30\) must be the camera's frame rate \(60 fps\)"
    ):
        run_one(spec)


class _FramesStop:
    """Nobody in view at ``fps``; no frame after ``stop_s`` (a tracker that stops publishing)."""

    def __init__(self, fps: float, stop_s: float):
        self.empty = EmptySource(fps)
        self.frame_period_s = self.empty.frame_period_s
        self.last = self.empty.frame_index_at(stop_s)

    def frame_index_at(self, t_s: float):
        k = self.empty.frame_index_at(t_s)
        return None if k is None else min(k, self.last)

    def frame(self, index: int):
        return self.empty.frame(index)


class _NoProbe:
    def clearances(self, ticks, dt_s, qs, dqs) -> ContactSample:
        n = len(ticks)
        return ContactSample(*(np.full(n, np.inf) for _ in range(3)), np.zeros(n))


def test_a_missing_frame_stops_the_robot(task_a):
    """Frames stop at 1.8 s while the robot moves: cycles go on without them, every T = T_f + jitter at the
    latest; the first whose skeleton is older than 2 frame periods is a fault, and its stop is published."""
    stop_s = 1.8  # near the peak speed of the first segment (0.5-3.0 s)
    params = supervisor_params(RunSpec(test="A", approach=1, participant=0, overrides=FRAME))
    model = shared_model(params.stop_time.friction)
    sim = RobotSim(
        load_task(task_a),
        executor_config=ExecutorConfig(stop_time_wc_s=params.stop_time.t_s_wc_s),
        model=model,
    )
    rec = Recorder(tuple(model.capsule_names), params.approach, copy_joints=False)
    loop = CellLoop(
        params, sim, Supervisor(params, model=model), _FramesStop(30.0, stop_s), _NoProbe(), rec,
        check_period_s=0.01, max_time_s=stop_s + 1.0,
    )  # fmt: skip
    loop.run()
    t0 = np.asarray(rec.safety["t_s"], dtype=float)
    assert np.diff(t0).max() <= params.timing.period_s + 1e-9  # never longer between two cycles than T
    [stop] = [e for e in loop.stop_events if e["cause"] == "fault_other"]
    # the last frame is stamped stop_s; the watchdog's limit is 2 frame periods, met within one more T
    assert stop_s + params.timing.skeleton_max_age_s < stop["t0_s"]
    assert stop["t0_s"] <= stop_s + params.timing.skeleton_max_age_s + params.timing.period_s
    assert "no skeleton for 2 cycles" in stop["reason"]
    assert loop.fault_codes.get(FaultCode.SKELETON_STALE.value, 0) > 0
    assert loop.stop_causes["zone"] == 0 and sim.status().stops == 1 and not sim.in_error
    moving = np.abs(np.asarray(rec.dq)[int(round(stop_s / sim.dt_s))]).max()
    assert moving > 0.1  # the robot was moving when the frames stopped
    assert np.abs(np.asarray(rec.dq)[-1]).max() < 1e-6  # and is at rest at the end


def test_the_packaged_frame_rate_is_the_cameras():
    """timing.frame_rate_hz repeats the camera's frame rate (the supervisor cannot read the tracker's files):
    the packaged values agree (human_tracker's data/camera.yaml fps and data/tracker.yaml rate_hz)."""
    from human_tracker.camera import load_camera
    from human_tracker.tracker_params import default_params

    timing = supervisor_params(RunSpec(test="A", approach=1, participant=0)).timing
    assert timing.frame_rate_hz == load_camera()[0].fps == default_params().rate_hz
