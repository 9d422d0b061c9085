"""The cell end to end: the four nodes as separate processes over DDS, started by the launcher (issue 8).

Every test runs cells in sim time (the simulated robot drives /clock) and checks their bags. Bags and logs
are in pytest's tmp_path; each cell has its own fresh ROS domain.
"""

from __future__ import annotations

import os
import random
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from fluency_logger.bag_reader import iter_raw_messages, read_bag
from fluency_logger.metrics import compute_metrics
from ssm_bringup.cell import CellOptions
from ssm_bringup.launcher import EXIT_OK, run_cell
from ssm_common.cdr import stamp_ns

# In `make test`; `make test-cell` runs only these. Sim-time cells are deterministic (ssm_bringup README).
pytestmark = [pytest.mark.ros, pytest.mark.cell]

T_R_S, PERIOD_S = 0.05, 0.05
T_S_LONGEST_S = 1.0  # a stop lengthened where t_s,wc is infeasible (optimal.yaml, t_s_extend_max_s)
# Sim time at 3x real time: fast, and leaves the cell's five processes time on two cores (at "as fast as
# possible" a starved tracker can make skeletons stale, a fault that stops the robot).
CELL_RATE = 3.0


# topics published on a fixed sim-time grid: a gap in their stamps is a message the recorder lost
PERIODIC_TOPICS_S = {"/joint_states": 0.001, "/panda/reference": 0.01, "/panda/task_status": 0.02,
                     "/ssm/status": 0.05, "/human/skeletons": 1 / 30}  # fmt: skip


def fresh_domain() -> int:
    return random.SystemRandom().randint(101, 230)


def cell(tmp_path: Path, name: str, time_limit_s: float = 240.0, **options):
    """Run one cell to the end of its task; return (report, arrays of its bag)."""
    opts = CellOptions(**{"rate": CELL_RATE, **options})
    report = run_cell(
        opts, tmp_path / name, domain_id=fresh_domain(), time_limit_s=time_limit_s, progress=False
    )
    logs = "\n".join(
        f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted((tmp_path / name / "logs").glob("*.log"))
    )
    assert report.exit_code == EXIT_OK, f"{report.message}\n{logs}"
    assert not lost_messages(report.bag_dir), (
        f"messages lost in the bag: {lost_messages(report.bag_dir)}\n{logs}"
    )
    return report, read_bag(report.bag_dir)


def lost_messages(bag_dir: Path) -> dict[str, int]:
    """Messages missing from the periodic topics of a bag (nothing recorded may be lost, however loaded
    the machine: the sim-time lockstep waits for the recorder)."""
    lost = {}
    for topic, period_s in PERIODIC_TOPICS_S.items():
        stamps_ns = [t for m in iter_raw_messages(bag_dir, [topic]) if (t := stamp_ns(m.data)) is not None]
        stamps_s = np.array(stamps_ns, dtype=float) * 1e-9
        steps = np.diff(np.round(stamps_s / period_s).astype(np.int64))
        lost[topic] = int((steps[steps > 1] - 1).sum())
    return {topic: n for topic, n in lost.items() if n}


def stop_times_s(arrays, until_s: float) -> list[float]:
    """Sim times of the supervisor's cycles up to ``until_s`` that requested a stop."""
    t_s = np.asarray(arrays.safety.t_s)
    stop = np.asarray(arrays.safety.stop_requested, dtype=bool) & (t_s <= until_s)
    return t_s[stop].tolist()


def decoded_field(bag_dir: Path, topic: str, name: str) -> list:
    """Field ``name`` of every message on ``topic`` of a bag (decoded with the schema stored in the bag)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from fluency_logger.bag_reader import resolve_mcap_path

    with open(resolve_mcap_path(bag_dir), "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        return [getattr(msg, name) for _, _, _, msg in reader.iter_decoded_messages(topics=[topic])]


def status_reasons(bag_dir: Path) -> list[str]:
    """SafetyStatus.reason of every cycle of a bag."""
    return decoded_field(bag_dir, "/ssm/status", "reason")


@pytest.fixture(scope="module")
def walking_cell(tmp_path_factory):
    """run(approach): the Test A cell of participant 7 (walking the robot's path) with ``approach``, run once
    per module: Approach 1's serves its own test and Approach 4's comparison."""
    cells: dict = {}

    def run(approach: str):
        if approach not in cells:
            cells[approach] = cell(
                tmp_path_factory.mktemp(approach), approach, approach=approach, participant=7
            )
        return cells[approach]

    return run


def test_no_human_task_takes_its_nominal_time(tmp_path) -> None:
    report, arrays = cell(tmp_path, "nobody", human="none")
    metrics = compute_metrics(arrays)
    assert report.done and metrics.completed
    assert metrics.t_time_s == pytest.approx(30.0, abs=0.1)
    assert metrics.r_stops == 0 and arrays.stops is None or len(arrays.stops) == 0


# Approach 3 is not here: its static zones plus the arms' 3.2 m/s allowance (about 2.7 m for an arm) hold the
# robot while a participant paces Test A's path, so the task does not end within the test's time limit (the
# in-process study measures it: src/ssm_bringup/README.md, "Study"); its zone radius is tested in-process.
@pytest.mark.parametrize("approach", ["optimal", "linear_search"])
def test_participant_walking_test_a_stops_and_resumes_without_contact(walking_cell, approach) -> None:
    report, arrays = walking_cell(approach)
    metrics = compute_metrics(arrays)
    assert report.done and metrics.completed
    assert metrics.r_stops >= 1, "the participant never made the robot stop"
    assert metrics.t_time_s > 30.0 + 0.5  # stopped, then resumed to the end
    assert metrics.contacts == 0  # no overlap while any joint moves (a person may touch a robot at rest)
    # every stop trajectory starts t_r after the cycle that asked for it, and the executor was on time
    safety, stops = arrays.safety, arrays.stops
    requested = np.asarray(safety.t_s)[np.asarray(safety.stop_requested, dtype=bool)]
    assert len(stops) == len(requested) >= 1
    assert np.allclose(np.asarray(stops.start_s) - requested, T_R_S, atol=1e-6)
    assert int(arrays.task.late_stops[-1]) == 0


def test_speed_scaling_slows_the_live_cell_down_on_the_robots_preview(walking_cell) -> None:
    """Approach 4 over DDS (issue 14): the supervisor predicts its candidates on /panda/scaling_preview, so it
    sends overrides between 0 and 1 (without a preview only 0 or 1: Approach 1's decision), the robot
    follows them, and the task ends with fewer stops than Approach 1's on the same walk, without contact."""
    report, arrays = walking_cell("speed_scaling")
    a4 = compute_metrics(arrays)
    assert report.done and a4.completed and a4.contacts == 0
    assert any(True for _ in iter_raw_messages(report.bag_dir, ["/panda/scaling_preview"]))
    commanded = np.asarray(decoded_field(report.bag_dir, "/ssm/status", "speed_override"))
    assert ((commanded > 0.0) & (commanded < 1.0)).sum() >= 5, "no override between 0 and 1: no preview used"
    followed = np.asarray(decoded_field(report.bag_dir, "/panda/task_status", "speed_override"))
    states = np.asarray(decoded_field(report.bag_dir, "/panda/task_status", "state_name"))
    assert ((followed > 0.05) & (followed < 0.95) & (states == "running")).any(), "the robot never ran slower"
    _, optimal = walking_cell("optimal")
    a1 = compute_metrics(optimal)
    assert (a4.t_time_s, a4.r_stops) != (a1.t_time_s, a1.r_stops)
    assert a4.r_stops < a1.r_stops, (a4.r_stops, a1.r_stops)  # slow down instead of stopping


def test_supervisor_killed_robot_rests_within_t_r_plus_t_s_wc(tmp_path, processes) -> None:
    """SIGKILL the supervisor while the robot moves: the executor's watchdog stops it."""
    from ssm_bringup.cell import cell_nodes
    from ssm_bringup.config import config_dir
    from ssm_bringup.launcher import Watcher, cell_environment, executable
    from ssm_bringup.processes import ProcessSet

    domain = fresh_domain()
    # the cell's lockstep waits lockstep_timeout_s (wall) for the dead supervisor, then runs on without it
    opts = CellOptions(rate=CELL_RATE, human="none", bag_dir=tmp_path / "bag")
    procs = ProcessSet(tmp_path / "logs", cell_environment(domain, tmp_path / "logs"))
    watcher = Watcher(domain)
    try:
        for spec in cell_nodes(opts):
            procs.start(spec.name, [executable(spec.executable), *spec.ros_args(config_dir())])
        supervisor = next(c for c in procs.children if c.name == "supervisor")
        deadline = time.monotonic() + 120
        while not (
            watcher.task is not None and watcher.task.state_name == "running" and watcher.task.elapsed_s > 3.0
        ):
            watcher.spin_for(0.05)
            assert time.monotonic() < deadline and procs.first_dead() is None
        os.killpg(supervisor.pid, signal.SIGKILL)
        while watcher.task.state_name not in ("stopped", "done") and time.monotonic() < deadline:
            watcher.spin_for(0.05)
        watcher.spin_for(1.0)
    finally:
        watcher.close()
        procs.stop_in_order(["tracker", "supervisor", "sim", "recorder"])
    arrays = read_bag(tmp_path / "bag")
    last_status = float(np.asarray(arrays.safety.t_s)[-1])
    first_missed = last_status + PERIOD_S
    t, speed = arrays.joints.t_s, np.abs(arrays.joints.velocity).max(axis=1)
    after = t > first_missed
    moving_after = t[after & (speed > 1e-3)]
    assert moving_after.size > 0, "the robot did not move after the supervisor died"
    rest_at = moving_after.max()
    # watchdog after 0.10 s = t_r + 0.05 s; its stop is t_s,wc, lengthened where 0.40 s is infeasible from the
    # robot's state (up to T_S_LONGEST_S; panda_sim_bridge README)
    assert rest_at - first_missed <= T_R_S + 0.05 + T_S_LONGEST_S + 1e-3
    assert int(arrays.task.watchdog_stops[-1]) >= 1


def test_tracker_stops_publishing_robot_stops_and_status_says_why(tmp_path) -> None:
    opts = {"human": "none", "extra": {"tracker": {"stop_publishing_after_s": 8.0}}}
    report = run_cell(CellOptions(rate=CELL_RATE, **opts), tmp_path / "silent", domain_id=fresh_domain(),
                      time_limit_s=90.0, progress=False)  # fmt: skip
    arrays = read_bag(report.bag_dir)
    reasons = status_reasons(report.bag_dir)
    states = np.asarray(arrays.safety.state)
    # the last entry into fault (the cell also starts in fault: no skeleton before the tracker is up)
    entries = np.flatnonzero((states == 3) & np.r_[True, states[:-1] != 3])
    assert entries.size > 0, "the supervisor never reported a fault"
    last = int(entries[-1])
    assert "no skeleton" in reasons[last], f"fault reason: {reasons[last]!r}"
    assert (states[last:] == 3).all(), "the fault cleared without skeletons"
    t_fault = float(np.asarray(arrays.safety.t_s)[last])
    t, speed = arrays.joints.t_s, np.abs(arrays.joints.velocity).max(axis=1)
    assert (speed[t < t_fault] > 1e-3).any(), "the robot never moved before the tracker fell silent"
    assert not (speed[t > t_fault + T_R_S + T_S_LONGEST_S] > 1e-3).any(), "the robot kept moving"
    assert not report.done


def test_replayed_skeletons_give_the_same_stop_decisions(tmp_path) -> None:
    report, original = cell(tmp_path, "original", approach="optimal", participant=3)
    skeleton_bag = report.bag_dir
    assert any(True for _ in iter_raw_messages(skeleton_bag, ["/human/skeletons"]))
    replayed_report, replayed = cell(
        tmp_path, "replayed", approach="optimal", human="replay", human_file=str(skeleton_bag)
    )
    # The replay has the frames of the original bag, which ends when the launcher stopped the original cell
    # (after its task was done); the replayed cell may run on past the last frame and then faults ("no
    # skeleton", a stop request: a CI run). Compared: the cycles that had their frame in both cells.
    last_frame_s = max(stamp_ns(m.data) for m in iter_raw_messages(skeleton_bag, ["/human/skeletons"])) * 1e-9
    a, b = (stop_times_s(arrays, until_s=last_frame_s) for arrays in (original, replayed))
    # sim time in lockstep: the same inputs in every cycle, so the very same decisions (not one cycle apart)
    assert len(a) >= 1 and a == b, f"stops at {a} and, replayed, at {b} (frames until {last_frame_s:.3f} s)"
    assert replayed_report.message == report.message


def test_two_cells_with_different_domains_do_not_see_each_other(tmp_path) -> None:
    results: dict = {}

    def run(name: str, **options) -> None:
        results[name] = run_cell(CellOptions(rate=CELL_RATE, **options), tmp_path / name, domain_id=fresh_domain(),
                                 time_limit_s=240.0, progress=False)  # fmt: skip

    threads = [
        threading.Thread(target=run, args=("walker",), kwargs={"participant": 7}),
        threading.Thread(target=run, args=("alone",), kwargs={"human": "none"}),
    ]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    walker, alone = (read_bag(results[n].bag_dir) for n in ("walker", "alone"))
    assert results["walker"].exit_code == EXIT_OK and results["alone"].exit_code == EXIT_OK
    assert compute_metrics(walker).r_stops >= 1
    lonely = compute_metrics(alone)
    assert lonely.r_stops == 0 and lonely.t_time_s == pytest.approx(30.0, abs=0.1)
    assert (
        alone.human is None
        or np.all(np.asarray(alone.human.confidence) == 0)
        or alone.human.keypoints.shape[1] == 0
    )


def test_sigterm_to_the_launcher_stops_every_node_and_keeps_the_bag(tmp_path, processes) -> None:
    """`timeout ssm-cell ...` or a CI job's kill must not leave the cell's nodes running."""
    import sys

    out, domain = tmp_path / "cell", fresh_domain()
    launcher = processes.start(
        str(Path(sys.executable).parent / "ssm-cell"), "run", "--human", "none", "--rate", str(CELL_RATE),
        "--out", str(out), "--no-plot", "--domain-id", str(domain), name="ssm-cell",
        env={"PYTHONUNBUFFERED": "1"},  # its progress lines reach the log at once
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while "all nodes up" not in launcher.log_path.read_text():
        assert launcher.poll() is None and time.monotonic() < deadline, launcher.log_path.read_text()
        time.sleep(0.2)
    time.sleep(1.0)
    os.kill(launcher.pid, signal.SIGTERM)  # the launcher alone, not its process group
    assert launcher.wait(timeout=60) == 1
    assert "interrupted" in launcher.log_path.read_text()

    def cell_processes() -> list[int]:
        """Processes of this cell's ROS domain (the nodes inherit the launcher's ROS_DOMAIN_ID)."""
        mark = f"ROS_DOMAIN_ID={domain}".encode()
        pids = []
        for proc in Path("/proc").iterdir():
            try:
                if proc.name.isdigit() and mark in (proc / "environ").read_bytes().split(b"\0"):
                    pids.append(int(proc.name))
            except OSError:
                continue
        return pids

    assert cell_processes() == [], "nodes of the cell still running after the launcher's SIGTERM"
    assert (out / "bag" / "metadata.yaml").is_file()
    assert any(True for _ in iter_raw_messages(out / "bag", ["/panda/task_status"]))
