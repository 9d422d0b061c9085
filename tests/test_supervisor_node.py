"""The supervisor node over DDS, in sim time, with fake publishers for the clock, joints and skeletons.

A test process plays the rest of the cell: it publishes /clock in 1 ms steps, the joint states and the
reference of the Test A task from the in-process simulated robot (which takes the supervisor's statuses and
stop trajectories, as the sim node does), and skeletons of one person placed by the test.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from ssm_common.ros_time import stamp_to_s as stamp_s
from ssm_supervisor.params import load_params

ROOT = Path(__file__).resolve().parent.parent
PARAMS = ROOT / "src/ssm_bringup/config/optimal.yaml"
PERIOD_S = load_params(PARAMS).timing.period_s  # the supervisor's cycle (timing.rate_hz)
LOCKSTEP_TIMEOUT_S = 2.0  # the longest wall-clock wait of the fake cell for a cycle's status
SUPERVISOR = str(Path(sys.executable).parent / "supervisor")
FAR = np.array([3.0, -3.0, 0.0])  # metres from the base: far from every zone


def standing_person(base_xy: np.ndarray) -> np.ndarray:
    """(18, 3) keypoints of a 1.75 m person standing at ``base_xy`` (COCO-18 order)."""
    from ssm_supervisor.keypoints import KEYPOINT_INDEX

    x, y = float(base_xy[0]), float(base_xy[1])
    pts = {
        "nose": (0.0, 0.0, 1.62), "neck": (0.0, 0.0, 1.45),
        "right_shoulder": (0.0, -0.2, 1.42), "right_elbow": (0.0, -0.22, 1.14), "right_wrist": (0.0, -0.22, 0.9),
        "left_shoulder": (0.0, 0.2, 1.42), "left_elbow": (0.0, 0.22, 1.14), "left_wrist": (0.0, 0.22, 0.9),
        "right_hip": (0.0, -0.1, 0.95), "right_knee": (0.0, -0.1, 0.5), "right_ankle": (0.0, -0.1, 0.08),
        "left_hip": (0.0, 0.1, 0.95), "left_knee": (0.0, 0.1, 0.5), "left_ankle": (0.0, 0.1, 0.08),
        "right_eye": (0.05, -0.03, 1.66), "left_eye": (0.05, 0.03, 1.66),
        "right_ear": (0.0, -0.07, 1.64), "left_ear": (0.0, 0.07, 1.64),
    }  # fmt: skip
    out = np.zeros((18, 3))
    for name, (dx, dy, z) in pts.items():
        out[KEYPOINT_INDEX[name]] = (x + dx, y + dy, z)
    return out


@dataclass
class FakeCell:
    """Publishes the inputs of the supervisor in sim time and records what it answers."""

    node: object
    statuses: list = field(default_factory=list)
    stops: list = field(default_factory=list)  # (receive sim time, msg)
    t_s: float = 0.0

    def __post_init__(self) -> None:
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from ssm_interfaces.msg import SafetyStatus, Skeletons
        from trajectory_msgs.msg import JointTrajectory

        from panda_sim_bridge.sim_step import RobotSim

        self.sim = RobotSim("test_A", mode="kinematic")
        self.clock_pub = self.node.create_publisher(Clock, "/clock", 10)
        self.js_pub = self.node.create_publisher(JointState, "/joint_states", 10)
        self.ref_pub = self.node.create_publisher(JointTrajectory, "/panda/reference", 10)
        self.sk_pub = self.node.create_publisher(Skeletons, "/human/skeletons", 10)
        self.node.create_subscription(SafetyStatus, "/ssm/status", self._on_status, 100)
        self.node.create_subscription(JointTrajectory, "/ssm/stop_trajectory", self._on_stop, 10)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.node.context)
        self.executor.add_node(self.node)
        self.person: np.ndarray | None = FAR
        self.publish_skeletons = True
        self.nan_joints = False
        self.malformed_skeleton = False
        self.last_frame_ms = -1  # tick of the newest skeleton frame published

    def _on_status(self, msg) -> None:
        self.statuses.append(msg)
        self.sim.push_status(msg.clear_to_resume, stamp_s(msg.header.stamp))

    def _on_stop(self, msg) -> None:
        from panda_sim_bridge.stops import StopRequest

        self.stops.append((self.t_s, msg))
        first, last = msg.points[0], msg.points[-1]
        t_s = last.time_from_start.sec + last.time_from_start.nanosec * 1e-9
        self.sim.push_stop(StopRequest(stamp_s(msg.header.stamp), t_s, np.array(first.positions),
                                       np.array(first.velocities), np.array(first.accelerations)))  # fmt: skip

    def wait_for_supervisor(self, processes, proc, timeout_s: float = 30.0) -> None:
        """Step 1 ms at a time until the supervisor answers (its timer runs on /clock)."""
        deadline = time.monotonic() + timeout_s
        while not self.statuses:
            assert proc.poll() is None, processes.output(proc)
            assert time.monotonic() < deadline, "supervisor did not publish a status\n" + processes.output(
                proc
            )
            self.step(50)
        self.statuses.clear()

    def step(self, n_ms: int) -> None:
        """Advance the fake cell by ``n_ms`` ms of sim time (publishing everything), about 2x real time, in
        lockstep with the supervisor as the simulated robot is (panda_sim_bridge.lockstep): never past the
        start of a cycle before that cycle's status came, so that a loaded machine changes nothing."""
        for _ in range(n_ms):
            self._wait_for_the_cycle()
            self.sim.step()
            self.t_s = round(self.t_s + 0.001, 6)
            self._publish()
            self.executor.spin_once(timeout_sec=0.0)
            time.sleep(0.0004)

    def _wait_for_the_cycle(self) -> None:
        """Before stepping past t_last + period (t_last: the newest status), wait for the next status (at
        most LOCKSTEP_TIMEOUT_S of wall time: a supervisor that stopped answering is the test's to see)."""
        if not self.statuses:
            return
        last = stamp_s(self.statuses[-1].header.stamp)
        if self.t_s + 0.001 <= last + PERIOD_S + 1e-9:
            return
        deadline = time.monotonic() + LOCKSTEP_TIMEOUT_S
        while stamp_s(self.statuses[-1].header.stamp) <= last and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def step_until(self, predicate, max_ms: int) -> bool:
        """Step 10 ms at a time until ``predicate()`` holds (at most ``max_ms``)."""
        for _ in range(max_ms // 10):
            if predicate():
                return True
            self.step(10)
        return predicate()

    def cleared(self) -> bool:
        return bool(self.statuses) and self.statuses[-1].state_name == "clear"

    def _publish(self) -> None:
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from ssm_supervisor.node_outputs import s_to_stamp

        stamp = s_to_stamp(self.t_s)
        self.clock_pub.publish(Clock(clock=stamp))
        js = self.sim.joint_state()
        q = np.full(7, np.nan) if self.nan_joints else js.position
        msg = JointState(name=[f"panda_joint{i}" for i in range(1, 8)], position=q.tolist(),
                         velocity=js.velocity.tolist(), effort=js.effort.tolist())  # fmt: skip
        msg.header.stamp = stamp
        self.js_pub.publish(msg)
        tick = int(round(self.t_s * 1000))
        if tick % 10 == 0:
            self.ref_pub.publish(self._reference(stamp))
        if tick % 33 == 0 and self.publish_skeletons:
            self.sk_pub.publish(self._skeletons(stamp))
            self.last_frame_ms = tick

    def _reference(self, _stamp):
        from builtin_interfaces.msg import Duration
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        from ssm_common.ros_time import s_to_stamp as stamp_of
        from ssm_supervisor.node_outputs import s_to_stamp

        window = self.sim.reference_window()
        msg = JointTrajectory(joint_names=[f"panda_joint{i}" for i in range(1, 8)])
        t_first = float(window.times_s[0])
        msg.header.stamp = s_to_stamp(t_first)
        msg.points = [
            JointTrajectoryPoint(positions=window.q[i].tolist(), velocities=window.dq[i].tolist(),
                                 accelerations=window.ddq[i].tolist(),
                                 time_from_start=stamp_of(float(window.times_s[i]) - t_first, Duration))
            for i in range(len(window.times_s))
        ]  # fmt: skip
        return msg

    def _skeletons(self, stamp):
        from geometry_msgs.msg import Point
        from ssm_interfaces.msg import Skeleton, Skeletons

        from ssm_supervisor.keypoints import KEYPOINT_NAMES

        msg = Skeletons()
        msg.header.stamp, msg.header.frame_id = stamp, "panda_link0"
        if self.person is not None:
            kp = standing_person(self.person)
            names = list(KEYPOINT_NAMES)
            if self.malformed_skeleton:
                names = names[:-1]  # 17 names for 18 points
            msg.skeletons = [Skeleton(person_id=1, keypoint_names=names, confidence=[1.0] * 18,
                                      keypoints=[Point(x=p[0], y=p[1], z=p[2]) for p in kp])]  # fmt: skip
        return msg


def start_cell(ros_node, processes, *parameters: str) -> FakeCell:
    """The supervisor in sim time (``parameters``: more ``-p name:=value``) and the fake cell around it."""
    overrides = [arg for p in parameters for arg in ("-p", p)]
    proc = processes.start(
        SUPERVISOR,
        "--ros-args", "--params-file", str(PARAMS), "-p", "use_sim_time:=true", *overrides,
        name="supervisor",
    )  # fmt: skip
    fake = FakeCell(ros_node)
    fake.wait_for_supervisor(processes, proc)
    fake.proc = proc
    fake.processes = processes
    return fake


@pytest.fixture
def cell(ros_node, processes):
    return start_cell(ros_node, processes)


@pytest.mark.ros
def test_far_person_no_stop_and_status_at_20_hz(cell) -> None:
    cell.step(2000)
    assert cell.proc.poll() is None
    assert not cell.stops, [
        (s.state_name, s.reason) for s in cell.statuses if s.state_name in ("stop", "fault")
    ]
    stamps = np.array([stamp_s(s.header.stamp) for s in cell.statuses])
    periods = np.diff(stamps)
    assert len(stamps) >= 30
    rate_hz = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert abs(rate_hz - 20.0) <= 2.0, rate_hz  # 20 Hz +/- 10 % in sim time
    assert periods.max() < 0.075, periods  # no cycle missed
    assert cell.statuses[-1].state_name == "clear" and cell.statuses[-1].clear_to_resume


@pytest.mark.ros
def test_person_walking_in_gets_a_stop_in_the_violating_cycle(cell) -> None:
    assert cell.step_until(cell.cleared, 3000)  # cleared first (hold time 0.5 s)
    start = np.array([2.5, -1.5])
    target = np.array([0.2, -0.85])  # into the Test A workspace
    for k in range(60):
        cell.person = start + (target - start) * min(1.0, k / 40)
        cell.step(50)
        if cell.stops:
            break
    cell.step(100)
    assert cell.stops, "no stop trajectory published"
    violating = next(s for s in cell.statuses if s.min_zone_margin_m < 0.0)
    assert violating.stop_requested and violating.state_name == "stop"
    before = [s for s in cell.statuses if stamp_s(s.header.stamp) < stamp_s(violating.header.stamp)]
    assert all(s.min_zone_margin_m >= 0.0 and not s.stop_requested for s in before[-5:])
    _, stop = cell.stops[0]
    t0 = stamp_s(violating.header.stamp)
    assert stamp_s(stop.header.stamp) == pytest.approx(t0 + violating.reaction_time_s, abs=1e-6)
    t_s = stop.points[-1].time_from_start.sec + stop.points[-1].time_from_start.nanosec * 1e-9
    assert t_s == pytest.approx(violating.stop_time_s, abs=1e-6)
    assert 0.01 <= t_s < 0.40  # Approach 1: smaller than the worst case
    end = np.array(stop.points[-1].positions)
    assert np.allclose(end, stop.points[0].positions, atol=1e-9)  # q_f = q_i
    assert np.allclose(stop.points[-1].velocities, 0.0, atol=1e-9)
    assert len(cell.stops) == 1


@pytest.mark.ros
@pytest.mark.parametrize(
    "fault, reason",
    [
        ("skeleton_stream_stops", "no skeleton"),
        ("nan_joints", "joint state"),
        ("malformed", "malformed skeleton"),
    ],
)
def test_faults_stop_with_the_reason_and_the_node_lives(cell, fault, reason) -> None:
    assert cell.step_until(cell.cleared, 3000)
    if fault == "skeleton_stream_stops":
        cell.publish_skeletons = False
    elif fault == "nan_joints":
        cell.nan_joints = True
    else:
        cell.malformed_skeleton = True
    cell.step(400)
    assert cell.proc.poll() is None, cell.processes.output(cell.proc)
    last = cell.statuses[-1]
    assert last.state_name == "fault" and not last.clear_to_resume
    assert reason in last.reason, last.reason
    # stop_time.plan_fault_stops: the strategy's feasible stop from the predicted state, never above t_s,wc
    assert 0.01 <= last.stop_time_s <= 0.40 + 1e-12
    if fault != "nan_joints":  # with NaN joints there is no state to plan a stop from
        assert cell.stops and len(cell.stops) == 1


@pytest.mark.ros
def test_resume_only_after_the_hold_time(cell) -> None:
    assert cell.step_until(cell.cleared, 3000)
    cell.person = np.array([0.2, -0.7])
    assert cell.step_until(lambda: bool(cell.stops), 8000), "the person did not make the robot stop"
    assert cell.step_until(lambda: cell.sim.status().state_name == "stopped", 1000)
    assert not cell.statuses[-1].clear_to_resume
    cell.person = FAR
    assert cell.step_until(lambda: cell.statuses[-1].clear_to_resume, 3000), (
        "not cleared after the person left"
    )
    names = [s.state_name for s in cell.statuses]
    first_clear = len(names) - 1
    run_start = first_clear
    while run_start > 0 and names[run_start - 1] == "hold":
        run_start -= 1
    assert run_start < first_clear, "cleared without a hold"
    assert names[run_start - 1] in ("stop", "fault")
    held_s = stamp_s(cell.statuses[first_clear].header.stamp) - stamp_s(cell.statuses[run_start].header.stamp)
    assert held_s >= 0.5 - 1e-6  # hysteresis: the check passed for the hold time before clearing
    cell.step(100)
    assert cell.sim.status().state_name in ("resuming", "running")


@pytest.mark.ros
def test_lockstep_cycle_waits_for_the_skeleton_the_robot_waited_for(ros_node, processes) -> None:
    """Sim time, lockstep: the cycle at t0 uses the frame stamped at or after t0 - lag even when it comes
    after the /clock of t0 (the robot had it; this node's copy was overtaken)."""
    from ssm_supervisor.node_outputs import s_to_stamp

    cell = start_cell(ros_node, processes, "lockstep_skeleton_lag_s:=0.04", "lockstep_timeout_s:=10.0")
    assert cell.step_until(cell.cleared, 3000)
    cell.publish_skeletons = False
    # the first cycle start more than 40 ms after the last frame (the cycle before it still has its frame)
    t0_ms = ((cell.last_frame_ms + 40) // 50 + 1) * 50
    cell.step(t0_ms - int(round(cell.t_s * 1000)))  # up to and with the /clock of t0: the cycle waits
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        cell.executor.spin_once(timeout_sec=0.01)
    assert not any(round(stamp_s(s.header.stamp) * 1000) == t0_ms for s in cell.statuses), "did not wait"
    cell.sk_pub.publish(cell._skeletons(s_to_stamp((t0_ms - 20) * 1e-3)))
    cell.publish_skeletons = True
    cell.step(60)
    status = next(s for s in cell.statuses if round(stamp_s(s.header.stamp) * 1000) == t0_ms)
    assert status.skeleton_age_ms == pytest.approx(20.0, abs=0.01)
    assert status.state_name != "fault", status.reason


def test_invalid_parameter_file_exits_non_zero_naming_the_parameter(tmp_path, processes) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(PARAMS.read_text().replace("v_h_m_s: 1.6", "v_h_m_s: -1.6"))
    proc = processes.start(
        SUPERVISOR, "--ros-args", "--params-file", str(bad),
        name="supervisor_bad",
    )  # fmt: skip
    assert proc.wait(timeout=60) == 2
    assert "zones.v_h_m_s" in processes.output(proc)


def test_a_bad_robot_description_exits_2_naming_its_file_and_field(tmp_path, processes) -> None:
    """Issue 25: a capsule on a frame the URDF lacks is found when the model is built: exit 2, no traceback."""
    from ssm_supervisor.robot_description import description_path

    (tmp_path / "arm").mkdir()
    text = description_path("ur10").read_text().replace("frame: forearm_link", "frame: no_such_link", 1)
    (tmp_path / "arm" / "description.yaml").write_text(text)
    proc = processes.start(
        SUPERVISOR, "--ros-args", "-p", f"robot:={tmp_path / 'arm'}", name="supervisor_arm"
    )
    assert proc.wait(timeout=60) == 2
    out = processes.output(proc)
    assert "capsules[2].a.frame" in out and "description.yaml" in out and "Traceback" not in out


def test_cycle_inputs_are_the_newest_samples_stamped_before_t0() -> None:
    """A sample stamped at t0 (published with the /clock that starts the cycle in sim time) waits for the
    next cycle; one stamped far in the future is passed on, for the cycle to report the clock mismatch.
    Stamps are read from the serialized messages."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    from ssm_supervisor.input_buffer import usable_sample
    from ssm_supervisor.node_inputs import header_stamp_s
    from ssm_supervisor.node_outputs import s_to_stamp

    def sample(t_s: float) -> tuple[float, bytes]:
        data = serialize_message(JointState(header=Header(stamp=s_to_stamp(t_s))))
        return header_stamp_s(data), data

    early, late, now, soon = sample(1.048), sample(1.049), sample(1.05), sample(1.06)
    assert late[0] == pytest.approx(1.049, abs=1e-9)
    use, held = usable_sample([early, late, now, soon], t0_s=1.05, period_s=0.05)
    assert use is late and held is soon
    use, held = usable_sample([late, early], t0_s=1.05, period_s=0.05)
    assert use is late and held is None
    future = sample(2.0)
    assert usable_sample([late, future], t0_s=1.05, period_s=0.05) == (future, None)
    assert usable_sample([], t0_s=1.05, period_s=0.05) == (None, None)
    assert usable_sample([now, soon], t0_s=1.05, period_s=0.05) == (soon, None)  # nothing older: no waiting
    t0_s = 1_200_000_000 * 1e-9  # the node clock's t0 as a float is 1.2000000000000002 > 1.2
    assert usable_sample([sample(1.2), sample(1.19)], t0_s=t0_s, period_s=0.05)[1][0] == pytest.approx(1.2)
    assert header_stamp_s(b"\x00\x01") == 0.0


@pytest.mark.ros
def test_starts_without_arguments_on_the_packaged_parameters(ros_node, spin, processes) -> None:
    """No parameter file, no -p: the packaged optimal.yaml; it publishes statuses (a fault: no inputs)."""
    from ssm_interfaces.msg import SafetyStatus

    statuses = []
    ros_node.create_subscription(SafetyStatus, "/ssm/status", statuses.append, 10)
    proc = processes.start(SUPERVISOR, name="supervisor_no_args")
    assert spin(ros_node, lambda: proc.poll() is not None or len(statuses) >= 3, 60.0), processes.output(proc)
    assert proc.poll() is None, processes.output(proc)
    last = statuses[-1]
    assert (
        last.approach == "optimal" and last.state_name == "fault" and "no joint state received" in last.reason
    )
    assert "approach optimal" in processes.output(proc)


@pytest.mark.ros
def test_takes_the_parameter_layers_as_two_params_files(ros_node, spin, processes) -> None:
    """The layers of ssm_bringup/config given as two --params-file, the later overriding (ROS 2 merges them):
    together they give every parameter (a missing one would exit 2), and the approach is the later one's."""
    from ssm_interfaces.msg import SafetyStatus

    config = PARAMS.parent
    statuses = []
    ros_node.create_subscription(SafetyStatus, "/ssm/status", statuses.append, 10)
    layers = [
        "--params-file",
        str(config / "supervisor_common.yaml"),
        "--params-file",
        str(config / "approaches/static.yaml"),
    ]
    proc = processes.start(SUPERVISOR, "--ros-args", *layers, name="supervisor_layers")
    assert spin(ros_node, lambda: proc.poll() is not None or len(statuses) >= 3, 60.0), processes.output(proc)
    assert proc.poll() is None, processes.output(proc)
    assert statuses[-1].approach == "static" and "approach static" in processes.output(proc)


@pytest.mark.parametrize(
    "old, new, named",
    [
        (
            "      v_h_m_s: 1.6                # human speed",
            "      # (removed)",
            "missing parameter(s): zones.v_h_m_s",
        ),
        ("rate_hz: 20.0", "rate_hz: fast", "timing.rate_hz: expected double"),
        ("rate_hz: 20.0", "rate_hz: 20", "timing.rate_hz: expected double"),
    ],
)
def test_incomplete_or_mistyped_parameter_file_exits_2_with_one_line(
    tmp_path, processes, old, new, named
) -> None:
    text = PARAMS.read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new))
    proc = processes.start(SUPERVISOR, "--ros-args", "--params-file", str(bad), name="supervisor_bad")
    assert proc.wait(timeout=60) == 2
    out = processes.output(proc).strip()
    assert named in out and "Traceback" not in out and len(out.splitlines()) == 1, out
