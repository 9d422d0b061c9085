"""ROS 2 node ``sim``: the simulated Panda (``sim_step.RobotSim``) behind the cell's topics.

A dedicated loop thread owns the simulation: every 1 ms tick it applies the inputs that arrived, steps the
executor and the arm, and publishes /joint_states (and /clock in sim-time runs); every 10 ms the reference
window on /panda/reference, every 20 ms /panda/task_status. In real time the thread sleeps to absolute
deadlines (monotonic clock) and catches up back-to-back if it falls behind; the ROS executor thread only
turns incoming messages into queued inputs. Stamps are tick times: origin + k x 1 ms. When the executor
follows a speed override (Approach 4), also /panda/scaling_preview (``preview``: the planned rate and the
path ahead for the supervisor), at the tick an input changed it or the executor's mode changed, and once
per supervisor period otherwise.

A thin shell: the parameters are ``sim_params.SimParams`` (values: the ``sim`` section of ssm_bringup's
``cell.yaml``, taken when no parameter file is given; a given file must be complete), the pacing and the
sim-time lockstep are decided by ``lockstep`` (pure); this module declares the parameters, converts
messages, calls those and publishes. A missing or invalid parameter exits with status 2 and a one-line
message naming it.

Run ``sim --help`` for the parameters.
"""

from __future__ import annotations

import collections
import gc
import json
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from ssm_interfaces.msg import SafetyStatus, ScalingPreview, Skeletons, TaskStatus
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from panda_sim_bridge import lockstep as ls
from panda_sim_bridge.arm import ArmConfig
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.loop_stats import LoopStats
from panda_sim_bridge.preview import PreviewCadence, message_fields, scaling_preview
from panda_sim_bridge.sim_help import PARAMETERS as PARAMETERS
from panda_sim_bridge.sim_help import described, print_help
from panda_sim_bridge.sim_params import (
    NODE_NAME,
    ParameterError,
    SimParams,
    from_ros_parameters,
    off_if_zero,
    packaged_values,
    parameter_kinds,
    recorders,
    supervisor_timing,
    watchdog_timeout_s,
)
from panda_sim_bridge.sim_step import RobotSim
from panda_sim_bridge.stop_message import parse_stop_bytes
from panda_sim_bridge.stops import StopRequest
from panda_sim_bridge.tasks import load_task
from ssm_common.cdr import stamp_ns as header_stamp_ns
from ssm_common.cdr_arrays import JointStateEncoder, TrajectoryEncoder, durations_ns
from ssm_common.node_main import run_node
from ssm_common.realtime import raise_dds_threads_logged
from ssm_common.ros_time import ns_to_sec_nanosec, stamp_to_ns
from ssm_supervisor import topics
from ssm_supervisor.params import params_file_given
from ssm_supervisor.params_node import declare_parameters
from ssm_supervisor.robot_model import RobotModel

UNRECORDED_TOPICS = ls.UNRECORDED_TOPICS
DT_NS = ls.DT_NS  # 1 kHz
SETTLED_RAD_S = 1e-3  # "at rest" for exit_on_done
WARMUP_TICKS = 1000  # loop statistics leave out the first second (DDS discovery, first allocations)
STOP_DELAYS_KEPT = 10_000  # stop delays kept for the loop statistics (a stop every cycle for over 8 min)


def _deserialize_trajectory(data: bytes) -> JointTrajectory:
    return deserialize_message(data, JointTrajectory)


def declare_sim_parameters(node: Node, file_given: bool) -> SimParams:
    """Declare every parameter (``ssm_supervisor.params_node``) and build the validated ``SimParams``."""
    values = declare_parameters(
        node,
        parameter_kinds(),
        described(),
        None if file_given else packaged_values,
        lenient_doubles=True,
    )
    return from_ros_parameters(values)


class SimNode(Node):
    """Thin ROS shell of ``sim_step.RobotSim`` with its 1 kHz loop thread (module docstring)."""

    def __init__(self, file_given: bool = False) -> None:
        super().__init__(NODE_NAME)
        self.p = p = declare_sim_parameters(self, file_given)
        self.rate = p.rate
        self.sim_time = p.uses_sim_time
        timing = supervisor_timing(p)
        self.override_delay_s = timing.reaction_time_s  # t_r: as the stop of the same cycle
        # real time: each stop's delay from its cycle's start (stamp - t_r) to its arrival here (loop stats)
        self.stop_delays_ms: collections.deque = collections.deque(maxlen=STOP_DELAYS_KEPT)
        self.stop_time_wc_s = timing.stop_time_wc_s
        model = RobotModel(timing.robot, friction=p.plant_friction)  # the supervisor's robot
        task = load_task(p.task, robot=model.description)
        ex_config = ExecutorConfig(
            watchdog_timeout_s=watchdog_timeout_s(p, timing),
            missing_stop_timeout_s=off_if_zero(p.missing_stop_timeout_s),
            wait_for_clear_to_start=p.wait_for_clear,
            stop_time_wc_s=timing.stop_time_wc_s,
            speed_override=p.speed_override,
        )
        arm_config = ArmConfig(
            mode=p.mode, plant_friction=p.plant_friction, controller_friction=p.controller_friction
        )
        self.sim = RobotSim(task, executor_config=ex_config, arm_config=arm_config, model=model)
        self.inbox: collections.deque = collections.deque()
        self.status_seen = threading.Event()  # news for the lockstep (a status, a frame, a progress)
        self.lockstep = ls.Lockstep(
            ls.LockstepConfig.from_seconds(
                self.sim_time,
                p.lockstep_period_s,
                p.lockstep_skeleton_lag_s,
                p.lockstep_recorder_lag_s,
                p.lockstep_timeout_s,
                p.lockstep_skeletons,
                recorders(p),
            )
        )
        self.recorders = list(self.lockstep.config.recorders)
        self.lockstep_skeletons = self.lockstep.config.skeletons
        self.finished = threading.Event()
        self.exit_code = 0
        self.stats = LoopStats()
        self.origin_ns = 0
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

        def kept(rate_hz: float) -> QoSProfile:  # a subscriber may stall for publisher_history_s
            depth = ls.history_depth(rate_hz, p.publisher_history_s, reliable.depth)
            return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)

        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, kept(p.joint_state_rate_hz))
        self.pub_ref = self.create_publisher(
            JointTrajectory, topics.REFERENCE, kept(1.0 / p.reference_period_s)
        )
        self.pub_status = self.create_publisher(TaskStatus, topics.TASK_STATUS, kept(1.0 / p.status_period_s))
        self.pub_clock = (
            self.create_publisher(Clock, topics.CLOCK, kept(1.0 / p.clock_period_s))
            if self.sim_time
            else None
        )
        # raw: the supervisor's stops are read without deserializing their points (``stop_message``)
        self.create_subscription(JointTrajectory, topics.STOP_TRAJECTORY, self._on_stop, reliable, raw=True)
        self.create_subscription(SafetyStatus, topics.SAFETY_STATUS, self._on_status, reliable)
        self.follow_override = p.speed_override
        # Approach 4: the executor's plan for the supervisor's candidates (``preview``), only when it follows
        # an override; the horizon and the period are the supervisor's (its parameter file)
        self.pub_preview = (
            self.create_publisher(ScalingPreview, topics.SCALING_PREVIEW, kept(1.0 / timing.period_s))
            if self.follow_override
            else None
        )
        self.preview_horizon_s = timing.preview_horizon_s
        self.preview_cadence = PreviewCadence(ls.tick_every(timing.period_s))
        self.inputs_applied = 0  # inputs drained into the executor (a change of the preview)
        self.preview_status_ns = 0  # stamp of the newest status whose override the executor has
        if self.lockstep_skeletons:
            self.create_subscription(Skeletons, topics.SKELETONS, self._on_skeletons, reliable, raw=True)
        for name in self.recorders:
            self.create_subscription(
                Header, topics.recorder_progress(name), lambda data, n=name: self._on_progress(n, data), reliable,
                raw=True,
            )  # fmt: skip
        # the 1 kHz joint states and the reference windows are published pre-serialized (``cdr_arrays``)
        self._js = JointStateEncoder(model.joint_names)
        w = self.sim.reference_window()
        self._ref = TrajectoryEncoder(model.joint_names)
        self._ref_times_ns = durations_ns(w.times_s - w.times_s[0])
        self._thread = threading.Thread(target=self._loop, name="sim-1kHz", daemon=True)
        mode = "sim time (/clock)" if self.sim_time else "real time"
        self.get_logger().info(
            f"task {task.name} ({task.duration_s:.1f} s nominal), {arm_config.mode} arm, {mode}, "
            f"rate {self.rate:g}"
        )

    def start(self) -> None:
        self._ros_thread_id = threading.get_native_id()  # the thread that spins the ROS executor
        self._thread.start()

    def shutdown_loop(self) -> None:
        self.finished.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        path = self.p.loop_stats_file
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            skip = min(WARMUP_TICKS, max(self.stats.n - 1000, 0))  # without the first second (discovery)
            summary = {**self.stats.summary(skip), "warmup_ticks_skipped": skip, **self._task_summary(),
                       "stop_delays_ms": list(self.stop_delays_ms)}  # fmt: skip
            Path(path).write_text(json.dumps(summary, indent=2))

    def _task_summary(self) -> dict:
        s = self.sim.status()
        return {
            "task": s.task_name,
            "state": s.state_name,
            "elapsed_s": s.elapsed_s,
            "stops": s.stops,
            "watchdog_stops": s.watchdog_stops,
            "late_stops": s.late_stops,
            "max_tracking_error_rad": s.max_tracking_error_rad,
            "error": s.error,
            "sim_time": self.sim_time,
            "rate": self.rate,
        }

    # ----- callbacks (ROS executor thread): never raise, only queue inputs --------------------------
    def _on_stop(self, data: bytes) -> None:
        arrived_ns = time.time_ns()
        try:
            stop = parse_stop_bytes(data, _deserialize_trajectory, self.sim.joint_names)
            self.inbox.append(("stop", stop))
            if not self.sim_time:  # the cycle began t_r before the stop's start (wall clock)
                cycle_start_ns = stop[0] - int(round(self.override_delay_s * 1e9))  # stop[0]: start [ns]
                self.stop_delays_ms.append((arrived_ns - cycle_start_ns) * 1e-6)
        except Exception as exc:
            self.get_logger().error(f"malformed stop trajectory ({exc}): stopping now with t_s,wc")
            self.inbox.append(("malformed", str(exc)))

    def _on_skeletons(self, data: bytes) -> None:
        """Raw Skeletons: only the header stamp matters, for the lockstep."""
        try:
            if self.lockstep.on_skeletons(header_stamp_ns(data)):  # None: unset or unreadable
                self.status_seen.set()
        except Exception as exc:
            self.get_logger().error(f"unreadable skeletons ignored by the lockstep: {exc}")

    def _on_progress(self, name: str, data: bytes) -> None:
        """Raw std_msgs/Header of a recorder's progress: the newest instant it recorded."""
        try:
            if self.lockstep.on_progress(name, header_stamp_ns(data)):  # None: unset or unreadable
                self.status_seen.set()
        except Exception as exc:
            self.get_logger().error(f"unreadable progress of {name} ignored by the lockstep: {exc}")

    def _on_status(self, msg) -> None:
        try:
            stamp_ns = stamp_to_ns(msg.header.stamp)
            self.inbox.append(("status", (bool(msg.clear_to_resume), stamp_ns)))
            if self.follow_override:  # in the same message as clear_to_resume, stamped t0 (issue 14)
                self.inbox.append(("override", (msg.speed_override, stamp_ns)))
            if self.lockstep.on_status(stamp_ns):  # an unstamped status must not engage (and stall) it
                self.status_seen.set()
        except Exception as exc:
            self.get_logger().error(f"unreadable safety status ignored: {exc}")

    # ----- the 1 kHz loop --------------------------------------------------------------------------
    def _task_time(self, stamp_ns: int) -> float:
        return (stamp_ns - self.origin_ns) * 1e-9

    def _drain_inbox(self) -> None:
        sim = self.sim
        while self.inbox:
            kind, value = self.inbox.popleft()
            self.inputs_applied += 1
            try:
                if kind == "status":
                    clear, stamp_ns = value
                    sim.push_status(clear, self._task_time(stamp_ns) if stamp_ns else sim.time_s)
                elif kind == "override":  # takes effect at t0 + t_r, as the stop of the same cycle
                    alpha, stamp_ns = value
                    start = self._task_time(stamp_ns) if stamp_ns else sim.time_s
                    sim.push_override(alpha, start + self.override_delay_s)
                    self.preview_status_ns = max(self.preview_status_ns, stamp_ns)
                elif kind == "stop":
                    stamp_ns, t_s, q, dq, ddq = value
                    start = self._task_time(stamp_ns) if stamp_ns else sim.time_s
                    sim.push_stop(StopRequest(start, t_s, q, dq, ddq))
                else:
                    sim.push_stop(StopRequest(sim.time_s, self.stop_time_wc_s, source="malformed"))
            except Exception as exc:
                self.get_logger().error(f"bad input {kind} ({exc}): stopping now with t_s,wc")
                sim.push_stop(StopRequest(sim.time_s, self.stop_time_wc_s, source="malformed"))

    def _set_realtime_priority(self) -> None:
        """SCHED_FIFO for the loop thread in real-time runs (libfranka also asks for a realtime priority), one
        step lower for the ROS thread and two for the DDS threads that deliver the stops
        (``ssm_common.realtime``); the threads sleep most of each period, and the kernel's RT throttling
        caps them in any case."""
        priority = self.p.realtime_priority
        if self.sim_time or priority <= 0 or not hasattr(os, "sched_setscheduler"):
            return
        try:
            os.sched_setscheduler(threading.get_native_id(), os.SCHED_FIFO, os.sched_param(priority))
            # the ROS thread one step lower: it must not be preempted while it holds the GIL
            os.sched_setscheduler(self._ros_thread_id, os.SCHED_FIFO, os.sched_param(max(priority - 1, 1)))
            self.get_logger().info(f"1 kHz thread: SCHED_FIFO priority {priority}")
        except OSError as exc:
            self.get_logger().warning(f"no realtime priority for the 1 kHz thread ({exc}); timing may suffer")
            return
        # the DDS threads below the ROS thread they hand the stops to (ssm_common.realtime)
        dds_priority = max(priority - 2, 1)
        raise_dds_threads_logged(dds_priority, self.get_logger())

    def _loop(self) -> None:
        try:
            gc.freeze()  # objects made so far never need collecting: keeps collector pauses short
            self._set_realtime_priority()
            self._run_loop()
        except Exception as exc:
            if not self.context.ok():  # Ctrl-C / SIGINT shut ROS down under the loop: a normal end
                self.finished.set()
                return
            self.get_logger().fatal(f"simulation loop failed: {exc!r}")
            self.exit_code = 1
            self.finished.set()

    def _wait_for_clock_subscribers(self, timeout_s: float) -> None:
        """Sim time: let the nodes that follow /clock subscribe before time starts (at most timeout_s)."""
        deadline = time.monotonic() + timeout_s
        while self.pub_clock.get_subscription_count() == 0 and time.monotonic() < deadline:
            if self.finished.wait(0.01):
                return

    def _run_loop(self) -> None:
        sim, p = self.sim, self.p
        js_every = ls.ticks_per_sample(p.joint_state_rate_hz)
        ref_every = ls.tick_every(p.reference_period_s)
        status_every = ls.tick_every(p.status_period_s)
        clock_every = ls.tick_every(p.clock_period_s)
        wall_period_ns = ls.wall_period_ns(self.rate)
        lockstep = self.lockstep.config.period_ns > 0
        max_ticks = int(round(p.max_duration_s * 1000.0))
        if self.sim_time:
            self.origin_ns = int(round(p.sim_start_time_s * 1e9))
            self._wait_for_clock_subscribers(p.clock_subscriber_timeout_s)
            if lockstep:
                self._hold_clock_at_origin(p.lockstep_start_timeout_s, p.lockstep_start_settle_s)
        else:
            self.origin_ns = self.get_clock().now().nanoseconds
        mono0 = time.monotonic_ns()
        last_log = 0
        k = 0
        while not self.finished.is_set():
            deadline = mono0 + k * wall_period_ns
            if wall_period_ns:
                sleep_ns, catch_up = ls.pace(deadline, time.monotonic_ns())
                if sleep_ns:
                    time.sleep(sleep_ns * 1e-9)
                elif catch_up:
                    self.stats.catch_up_ticks += 1
            t_wake = time.monotonic_ns()
            stamp_ns = self.origin_ns + k * DT_NS
            if self.lockstep.engaged:
                self._wait_lockstep(stamp_ns)
            self._drain_inbox()
            if k > 0:
                sim.step()
            if self.pub_clock is not None and k % clock_every == 0:
                self._publish_clock(stamp_ns)
            if k % js_every == 0:
                self._publish_joint_state(stamp_ns)
                t_pub = time.monotonic_ns()
                self.stats.record(t_pub, int(t_wake - deadline), t_pub - t_wake)
            if k % ref_every == 0:
                self._publish_reference(stamp_ns)
            if self.pub_preview is not None and self.preview_cadence.due(k, (sim.mode, self.inputs_applied)):
                self._publish_preview(stamp_ns)
            if k % status_every == 0:
                self._publish_status(stamp_ns)
            if k - last_log >= 10_000 and not self.sim_time:
                last_log = k
                s = self.stats.summary(max(self.stats.n - 10_000, 0))
                self.get_logger().info(
                    f"loop: {s.get('rate_hz', 0):.1f} Hz, "
                    f"{100 * s.get('fraction_within_0p5ms', 0):.2f} % of periods within 1 +- 0.5 ms"
                )
            if p.exit_on_done and sim.done and float(np.abs(sim.arm.dq).max()) < SETTLED_RAD_S:
                self._publish_status(stamp_ns)
                self.get_logger().info(f"task done: T-TIME {sim.status().elapsed_s:.3f} s")
                self.finished.set()
            if max_ticks and k >= max_ticks:
                self.finished.set()
            k += 1

    def _hold_clock_at_origin(self, timeout_s: float, settle_s: float) -> None:
        """Sim time, lockstep: publish /clock = origin every 50 ms (wall) until the cell is up
        (``lockstep.cell_is_up``: the supervisor's first status, with lockstep_skeletons a skeleton
        publisher, every recorder subscribed to every published topic); then ``settle_s`` more, for the
        nodes to discover each other (the supervisor must not miss the tracker's first frames). Task time 0
        is then the same instant for every node however long each took to start, so two runs of a cell see
        the same sim-time history."""
        deadline = time.monotonic() + timeout_s
        settled_at = None
        while not self.finished.is_set():
            if settled_at is None and ls.cell_is_up(
                self.lockstep.latest_status_ns,
                self.origin_ns,
                self.lockstep_skeletons,
                self.count_publishers(topics.SKELETONS) if self.lockstep_skeletons else 0,
                self._topics_not_recorded(),
            ):
                settled_at = time.monotonic() + settle_s
            if settled_at is not None and time.monotonic() >= settled_at:
                return
            if time.monotonic() > deadline:
                self.get_logger().warning(
                    f"lockstep: the cell was not up after {timeout_s:.0f} s (first status, skeleton publisher,"
                    f" recorders; not recorded: {self._topics_not_recorded()}): starting the clock"
                )
                return
            self.status_seen.clear()
            self._publish_clock(self.origin_ns)
            self.status_seen.wait(0.05)

    def _topics_not_recorded(self) -> list[str]:
        """``lockstep.topics_not_recorded`` on the graph as this node sees it."""
        if not self.recorders:
            return []
        subscribers = {
            topic: [info.node_name for info in self.get_subscriptions_info_by_topic(topic)]
            for topic, _ in self.get_topic_names_and_types()
            if topic not in UNRECORDED_TOPICS and self.count_publishers(topic) > 0
        }
        return ls.topics_not_recorded(self.recorders, subscribers, topics.recorder_progress)

    def _publish_clock(self, stamp_ns: int) -> None:
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = ns_to_sec_nanosec(stamp_ns)
        self.pub_clock.publish(clock)

    def _wait_lockstep(self, stamp_ns: int) -> None:
        """Sim time: wait until the cell caught up with ``stamp_ns`` (``lockstep.LockstepWait``): a stopped
        node must not stall the cell (the supervisor reports a silent tracker and stops the robot, the
        executor's watchdog stops it without the supervisor; a silent recorder loses what it misses)."""
        wait = ls.LockstepWait(self.lockstep, stamp_ns, time.monotonic())
        while not self.finished.is_set():
            self.status_seen.clear()
            decision = wait.poll(time.monotonic())
            self._log_left_out(decision.left_out)
            if decision.wait_s is None:
                return
            self.status_seen.wait(decision.wait_s)

    def _log_left_out(self, names: tuple[str, ...]) -> None:
        timeout_s = self.lockstep.config.timeout_s
        for name in names:
            if name == ls.SUPERVISOR:
                self.get_logger().warning("lockstep: no status: running on without the supervisor")
            elif name != ls.SKELETONS:
                self.get_logger().warning(
                    f"lockstep: recorder {name} reported no progress for {timeout_s:.1f} s: running on"
                    " without it (it may miss messages)"
                )

    def _stamp(self, header, stamp_ns: int) -> None:
        header.stamp.sec, header.stamp.nanosec = ns_to_sec_nanosec(stamp_ns)

    def _publish_joint_state(self, stamp_ns: int) -> None:
        arm = self.sim.arm
        self.pub_js.publish(self._js.encode(stamp_ns, arm.q, arm.dq, arm.effort()))

    def _publish_reference(self, stamp_ns: int) -> None:
        w = self.sim.reference_window()
        self.pub_ref.publish(self._ref.encode(stamp_ns, self._ref_times_ns, w.q, w.dq, w.ddq))

    def _publish_preview(self, stamp_ns: int) -> None:
        """/panda/scaling_preview at this tick (``preview.message_fields``; times on the header's clock)."""
        fields = message_fields(
            scaling_preview(self.sim.executor, self.preview_horizon_s), self.origin_ns * 1e-9
        )
        msg = ScalingPreview()
        self._stamp(msg.header, stamp_ns)
        msg.status_stamp.sec, msg.status_stamp.nanosec = ns_to_sec_nanosec(self.preview_status_ns)
        msg.running = fields["running"]
        for name, value in (("schedule", fields["schedule"]), ("previous", fields["previous"])):
            if value is not None:
                target = getattr(msg, name)
                target.t_start_s, target.s_start_s, target.coeffs, target.duration_s, target.target = value
        msg.has_previous = fields["previous"] is not None
        msg.path_ends = fields["path_ends"]
        msg.s, msg.q, msg.dq_ds, msg.d2q_ds2 = fields["s"], fields["q"], fields["dq_ds"], fields["d2q_ds2"]
        self.pub_preview.publish(msg)

    def _publish_status(self, stamp_ns: int) -> None:
        s = self.sim.status()
        msg = TaskStatus()
        self._stamp(msg.header, stamp_ns)
        msg.task_name = s.task_name
        msg.state = s.state
        msg.state_name = s.state_name
        msg.progress = float(s.progress)
        msg.nominal_time_s = float(s.nominal_time_s)
        msg.elapsed_s = float(s.elapsed_s)
        msg.stops = s.stops
        msg.watchdog_stops = s.watchdog_stops
        msg.late_stops = s.late_stops
        msg.tracking_error_rad = float(s.tracking_error_rad)
        msg.done = bool(s.done)
        msg.error = s.error
        msg.speed_override = float(s.speed_override)
        msg.override_note = s.override_note
        self.pub_status.publish(msg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sim`` console script."""
    argv = list(sys.argv if argv is None else argv)
    user_args = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in user_args or "--help" in user_args:
        print_help()
        return 0
    sys.setswitchinterval(2e-4)  # let the 1 kHz thread take the GIL quickly from the ROS executor thread
    return run_node(
        "sim",
        argv,
        lambda: SimNode(file_given=params_file_given(argv)),
        _spin_until_done,
        start_failures=[
            (ParameterError, lambda exc: f"invalid parameters: {exc}"),
            # a task that cannot be loaded, ...: say why and exit
            (Exception, lambda exc: f"cannot start: {exc}"),
        ],
        failures=[(Exception, str)],
        finish=SimNode.shutdown_loop,
    )


def _spin_until_done(node: SimNode) -> int:
    """Spin the node's executor until the task is done or the context is shut down: the node's exit code."""
    if node.p.executor == "events":
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    node.start()
    while rclpy.ok() and not node.finished.is_set():
        executor.spin_once(timeout_sec=0.1)
    return node.exit_code


if __name__ == "__main__":
    sys.exit(main())
