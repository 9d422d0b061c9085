"""ROS 2 node ``sim``: the simulated Panda (``sim_step.RobotSim``) behind the cell's topics.

A dedicated loop thread owns the simulation: every 1 ms tick it applies the inputs that arrived, steps the
executor and the arm, and publishes /joint_states (and /clock in sim-time runs); every 10 ms the reference
window on /panda/reference, every 20 ms /panda/task_status. In real time the thread sleeps to absolute
deadlines (monotonic clock) and catches up back-to-back if it falls behind; the ROS executor thread only
turns incoming messages into queued inputs. Stamps are tick times: origin + k x 1 ms.

Run ``sim --help`` for the parameters.
"""

from __future__ import annotations

import collections
import gc
import json
import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

from fluency_logger.ros_time import ns_to_sec_nanosec, s_to_sec_nanosec, stamp_to_ns, stamp_to_s

UNRECORDED_TOPICS = ("/rosout", "/parameter_events")  # the recorder's default exclusions

PARAMETERS = (
    ("task", "test_A", "packaged task name (test_A, test_B) or path of a task YAML file"),
    ("mode", "kinematic", "arm model: kinematic (ideal tracking) or dynamic (Pinocchio forward dynamics)"),
    ("rate", 1.0, "speed: 1.0 = real time; other values (5.0, ..., 0 = as fast as possible) publish /clock"),
    ("sim_time", False, "publish /clock also at rate 1.0 (sim-time run at real-time speed)"),
    ("sim_start_time_s", 1.0, "value of /clock at task time 0 in sim-time runs [s]"),
    ("joint_state_rate_hz", 1000.0, "publication rate of /joint_states [Hz] (simulation always at 1 kHz)"),
    ("reference_period_s", 0.01, "period of /panda/reference [s]"),
    ("status_period_s", 0.02, "period of /panda/task_status [s]"),
    ("watchdog_timeout_s", 0.10, "stop by itself after this long without /ssm/status [s]; 0 = off"),
    (
        "missing_stop_timeout_s",
        0.10,
        "stop when /ssm/status says not clear this long without a stop [s]; 0 = off",
    ),
    ("wait_for_clear", True, "start the task only after a /ssm/status with clear_to_resume"),
    ("stop_time_wc_s", 0.40, "t_s,wc of watchdog and fail-safe stops [s] (paper Table V)"),
    (
        "speed_override",
        False,
        "follow the speed override (Approach 4, issue 14): SafetyStatus.speed_override, the value of"
        " /ssm/speed_override in the stamped status of its cycle; none for 0.1 s while moving -> stop",
    ),
    (
        "speed_override_delay_s",
        0.05,
        "an override takes effect this long after its status stamp t0: t_r, as the stops [s]",
    ),
    ("plant_friction", "none", "dynamic mode: friction of the simulated robot (none, viscous_coulomb, gaz)"),
    ("controller_friction", "none", "dynamic mode: friction the tracking controller compensates"),
    (
        "clock_period_s",
        0.001,
        "sim time: publish /clock every this much sim time [s], a multiple of 1 ms (the other nodes' timer"
        " periods should be multiples of it)",
    ),
    (
        "lockstep_period_s",
        0.0,
        "sim time: the supervisor's period: the robot does not step past the start of a cycle before that"
        " cycle's /ssm/status came [s]; 0 = off",
    ),
    ("lockstep_skeletons", False, "sim time: the lockstep also waits for the tracker's /human/skeletons"),
    (
        "lockstep_skeleton_lag_s",
        0.04,
        "sim time, lockstep_skeletons: the newest skeleton frame may lag the robot by at most this [s] (a"
        " 30 Hz camera period and a /clock period)",
    ),
    (
        "lockstep_timeout_s",
        1.0,
        "sim time: longest wall-clock wait for the supervisor, the skeletons or a recorder in lockstep, after"
        " which it is left out until it publishes again [s]",
    ),
    (
        "lockstep_start_timeout_s",
        30.0,
        "sim time, lockstep: hold the clock at sim_start_time_s until the supervisor's first status came (and"
        " with lockstep_skeletons a skeleton publisher is up), at most this long [s]",
    ),
    (
        "lockstep_recorders",
        [""],
        "sim time, lockstep: recorders (fluency_logger recorder node names) the lockstep waits for: the clock"
        " is held at the start until each subscribes to every topic that has a publisher (not /rosout,"
        " /parameter_events), and the robot does not step past t until each reported on /<name>/progress that"
        " it recorded up to t - lockstep_recorder_lag_s; empty = none",
    ),
    (
        "lockstep_recorder_lag_s",
        0.25,
        "sim time, lockstep_recorders: a recorder may lag the robot by at most this [s] (its queues hold 1 s of"
        " /joint_states)",
    ),
    (
        "lockstep_start_settle_s",
        1.0,
        "sim time, lockstep: once the cell is up, hold the clock this long (wall) more, for the nodes to"
        " match each other's topics (DDS discovery) [s]",
    ),
    (
        "clock_subscriber_timeout_s",
        5.0,
        "sim time: wait up to this long for a /clock subscriber before starting [s]",
    ),
    ("exit_on_done", False, "exit with code 0 once the task is done and the arm is at rest"),
    ("max_duration_s", 0.0, "exit with code 0 after this much task time [s]; 0 = never"),
    ("loop_stats_file", "", "write the loop's timing statistics (JSON) to this file at exit"),
    ("executor", "events", "ROS executor for the subscriptions: events (EventsExecutor) or single"),
    (
        "realtime_priority",
        20,
        "real time: SCHED_FIFO priority of the 1 kHz thread (as libfranka); 0 = normal",
    ),
)

TOPICS = (
    (
        "publishes",
        "/joint_states",
        "sensor_msgs/JointState",
        "1 kHz, panda_joint1..7, position velocity effort",
    ),
    ("publishes", "/panda/reference", "trajectory_msgs/JointTrajectory", "next 0.25 s every 5 ms, 100 Hz"),
    ("publishes", "/panda/task_status", "ssm_interfaces/TaskStatus", "50 Hz"),
    ("publishes", "/clock", "rosgraph_msgs/Clock", "every clock_period_s of sim time (sim-time runs only)"),
    (
        "subscribes",
        "/ssm/stop_trajectory",
        "trajectory_msgs/JointTrajectory",
        "header.stamp = start t0 + t_r",
    ),
    ("subscribes", "/ssm/status", "ssm_interfaces/SafetyStatus", "watchdog and clear_to_resume"),
)

DT_NS = 1_000_000  # 1 kHz
SETTLED_RAD_S = 1e-3  # "at rest" for exit_on_done
WARMUP_TICKS = 1000  # loop statistics leave out the first second (DDS discovery, first allocations)


def print_help() -> None:
    print("sim: the simulated Franka Emika Panda (panda_sim_bridge)\n")
    print("usage: sim [--ros-args -p name:=value ...]\n\nparameters:")
    for name, default, text in PARAMETERS:
        print(f"  {name:<24} {default!r:<12} {text}")
    print("\ntopics:")
    for kind, topic, msg_type, text in TOPICS:
        print(f"  {kind:<10} {topic:<22} {msg_type:<32} {text}")


class StopMessageError(ValueError):
    """A stop trajectory message that cannot be read (the node then stops at once with t_s,wc)."""


def parse_stop_message(msg) -> tuple[int, float, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(start stamp [ns], t_s [s], q_i, dq_i, ddq_i) of a JointTrajectory stop message (see COMMON topics).

    Start = header.stamp + first point's time_from_start; t_s = last - first time_from_start; joints are
    reordered to panda_joint1..7 when names are given.
    """
    from ssm_supervisor.robot_model import JOINT_NAMES

    if not msg.points:
        raise StopMessageError("stop trajectory without points")
    names = list(msg.joint_names)
    if names:
        if sorted(names) != sorted(JOINT_NAMES) or len(names) != 7:
            raise StopMessageError(f"stop trajectory joint names {names} are not panda_joint1..7")
        order = [names.index(n) for n in JOINT_NAMES]
    else:
        order = list(range(7))
    first, last = msg.points[0], msg.points[-1]

    def vec(values, what: str, optional: bool) -> np.ndarray | None:
        if len(values) == 0 and optional:
            return None
        if len(values) != 7:
            raise StopMessageError(f"stop trajectory first point has {len(values)} {what}, expected 7")
        arr = np.asarray(values, dtype=float)[order]
        if not np.all(np.isfinite(arr)):
            raise StopMessageError(f"stop trajectory {what} contain NaN or inf")
        return arr

    q = vec(first.positions, "positions", optional=False)
    dq = vec(first.velocities, "velocities", optional=True)
    ddq = vec(first.accelerations, "accelerations", optional=True)
    t0 = stamp_to_s(first.time_from_start)
    t1 = stamp_to_s(last.time_from_start)
    stop_time_s = t1 - t0
    if not (math.isfinite(stop_time_s) and stop_time_s > 0.0):
        raise StopMessageError(f"stop trajectory duration must be positive, got {stop_time_s!r} s")
    stamp_ns = stamp_to_ns(msg.header.stamp) + int(round(t0 * 1e9))
    return stamp_ns, stop_time_s, q, dq, ddq


class LoopStats:
    """Publication instants of /joint_states (monotonic ns) and what they say about the 1 ms loop."""

    def __init__(self, capacity: int = 20 * 60 * 1000):
        self.t_ns = np.zeros(capacity, dtype=np.int64)  # publication instant
        self.late_ns = np.zeros(capacity, dtype=np.int64)  # wake-up after the tick's deadline
        self.work_ns = np.zeros(capacity, dtype=np.int64)  # wake-up to publication (inputs, step, message)
        self.n = 0
        self.catch_up_ticks = 0

    def record(self, t_ns: int, late_ns: int, work_ns: int) -> None:
        if self.n < self.t_ns.shape[0]:
            self.t_ns[self.n] = t_ns
            self.late_ns[self.n] = late_ns
            self.work_ns[self.n] = work_ns
            self.n += 1

    def summary(self, start: int = 0, expected_period_s: float = 1e-3) -> dict:
        t = self.t_ns[start : self.n].astype(float) * 1e-9
        if t.shape[0] < 3:
            return {"ticks": int(t.shape[0])}
        periods = np.diff(t)
        within = np.abs(periods - expected_period_s) <= 0.5e-3
        return {
            "ticks": int(t.shape[0]),
            "duration_s": float(t[-1] - t[0]),
            "rate_hz": float(periods.shape[0] / (t[-1] - t[0])),
            "period_ms_mean": float(1e3 * periods.mean()),
            "period_ms_p50": float(1e3 * np.percentile(periods, 50)),
            "period_ms_p99": float(1e3 * np.percentile(periods, 99)),
            "period_ms_max": float(1e3 * periods.max()),
            "period_ms_min": float(1e3 * periods.min()),
            "fraction_within_0p5ms": float(within.mean()),
            "catch_up_ticks": int(self.catch_up_ticks),
            "wake_late_ms_p99": float(1e-6 * np.percentile(self.late_ns[start : self.n], 99)),
            "wake_late_ms_max": float(1e-6 * self.late_ns[start : self.n].max()),
            "work_ms_p99": float(1e-6 * np.percentile(self.work_ns[start : self.n], 99)),
            "work_ms_max": float(1e-6 * self.work_ns[start : self.n].max()),
        }


def _make_node_class():
    """The rclpy Node subclass (built lazily so that ``sim --help`` needs no ROS import)."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import SafetyStatus, TaskStatus
    from std_msgs.msg import Header
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from fluency_logger.cdr import stamp_ns as header_stamp_ns
    from panda_sim_bridge.arm import ArmConfig
    from panda_sim_bridge.executor import ExecutorConfig
    from panda_sim_bridge.sim_step import RobotSim
    from panda_sim_bridge.stops import StopRequest
    from panda_sim_bridge.tasks import load_task
    from ssm_supervisor import topics
    from ssm_supervisor.robot_model import JOINT_NAMES, PandaModel

    class SimNode(Node):
        def __init__(self):
            super().__init__("sim")
            for name, default, text in PARAMETERS:
                numeric = isinstance(default, float)  # accept 5 as well as 5.0
                self.declare_parameter(
                    name, default, ParameterDescriptor(description=text, dynamic_typing=numeric)
                )
            p = {name: self.get_parameter(name).value for name, _, _ in PARAMETERS}
            self.p = p
            self.rate = float(p["rate"])
            self.sim_time = bool(p["sim_time"]) or self.rate != 1.0
            task = load_task(p["task"])
            off = lambda x: None if float(x) <= 0.0 else float(x)  # noqa: E731
            ex_config = ExecutorConfig(
                watchdog_timeout_s=off(p["watchdog_timeout_s"]),
                missing_stop_timeout_s=off(p["missing_stop_timeout_s"]),
                wait_for_clear_to_start=bool(p["wait_for_clear"]),
                stop_time_wc_s=float(p["stop_time_wc_s"]),
                speed_override=bool(p["speed_override"]),
            )
            arm_config = ArmConfig(
                mode=str(p["mode"]),
                plant_friction=str(p["plant_friction"]),
                controller_friction=str(p["controller_friction"]),
            )
            model = PandaModel(friction=arm_config.plant_friction)
            self.sim = RobotSim(task, executor_config=ex_config, arm_config=arm_config, model=model)
            self.stop_time_wc_s = float(p["stop_time_wc_s"])
            self.inbox: collections.deque = collections.deque()
            self.status_seen = threading.Event()
            self.latest_status_ns = -1
            self.latest_skeleton_ns = -1  # lockstep also on the tracker (sim time), see _wait_lockstep
            self.skeletons_silent = False
            self.status_silent = False  # lockstep: the supervisor did not answer within lockstep_timeout_s
            # lockstep_recorders: name -> newest instant it reported recorded (ns; -1 none yet); silent ones
            self.recorders = [str(n) for n in p["lockstep_recorders"] if str(n)] if self.sim_time else []
            self.recorded_ns = dict.fromkeys(self.recorders, -1)
            self.recorders_silent: set[str] = set()
            self.finished = threading.Event()
            self.exit_code = 0
            self.stats = LoopStats()
            self.origin_ns = 0
            reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, reliable)
            self.pub_ref = self.create_publisher(JointTrajectory, topics.REFERENCE, reliable)
            self.pub_status = self.create_publisher(TaskStatus, topics.TASK_STATUS, reliable)
            self.pub_clock = self.create_publisher(Clock, topics.CLOCK, reliable) if self.sim_time else None
            self.create_subscription(JointTrajectory, topics.STOP_TRAJECTORY, self._on_stop, reliable)
            self.create_subscription(SafetyStatus, topics.SAFETY_STATUS, self._on_status, reliable)
            self.follow_override = bool(p["speed_override"])
            self.lockstep_skeletons = self.sim_time and bool(p["lockstep_skeletons"])
            if self.lockstep_skeletons:
                from ssm_interfaces.msg import Skeletons

                self.create_subscription(Skeletons, topics.SKELETONS, self._on_skeletons, reliable, raw=True)
            for name in self.recorders:
                self.create_subscription(
                    Header, topics.recorder_progress(name), lambda data, n=name: self._on_progress(n, data), reliable,
                    raw=True,
                )  # fmt: skip
            self._js = JointState(name=list(JOINT_NAMES))
            self._ref = JointTrajectory(joint_names=list(JOINT_NAMES))
            self._ref_points = []
            w = self.sim.reference_window()
            for t in w.times_s - w.times_s[0]:
                pt = JointTrajectoryPoint()
                pt.time_from_start.sec, pt.time_from_start.nanosec = s_to_sec_nanosec(t)
                self._ref_points.append(pt)
            self._TaskStatus = TaskStatus
            self._Clock = Clock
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
            path = str(self.p["loop_stats_file"])
            if path:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                skip = min(WARMUP_TICKS, max(self.stats.n - 1000, 0))  # without the first second (discovery)
                summary = {**self.stats.summary(skip), "warmup_ticks_skipped": skip, **self._task_summary()}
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

        # ----- callbacks (ROS executor thread): never raise, only queue inputs ----------------------
        def _on_stop(self, msg) -> None:
            try:
                self.inbox.append(("stop", parse_stop_message(msg)))
            except Exception as exc:
                self.get_logger().error(f"malformed stop trajectory ({exc}): stopping now with t_s,wc")
                self.inbox.append(("malformed", str(exc)))

        def _on_skeletons(self, data: bytes) -> None:
            """Raw Skeletons: only the header stamp matters, for the lockstep."""
            try:
                stamp_ns = header_stamp_ns(data)  # None: unset or unreadable
                if stamp_ns is not None:
                    self.latest_skeleton_ns = max(self.latest_skeleton_ns, stamp_ns)
                    self.skeletons_silent = False
                    self.status_seen.set()
            except Exception as exc:
                self.get_logger().error(f"unreadable skeletons ignored by the lockstep: {exc}")

        def _on_progress(self, name: str, data: bytes) -> None:
            """Raw std_msgs/Header of a recorder's progress: the newest instant it recorded."""
            try:
                stamp_ns = header_stamp_ns(data)  # None: unset or unreadable
                if stamp_ns is not None:
                    self.recorded_ns[name] = max(self.recorded_ns[name], stamp_ns)
                    self.recorders_silent.discard(name)
                    self.status_seen.set()
            except Exception as exc:
                self.get_logger().error(f"unreadable progress of {name} ignored by the lockstep: {exc}")

        def _on_status(self, msg) -> None:
            try:
                stamp_ns = stamp_to_ns(msg.header.stamp)
                self.inbox.append(("status", (bool(msg.clear_to_resume), stamp_ns)))
                if self.follow_override:  # in the same message as clear_to_resume, stamped t0 (issue 14)
                    self.inbox.append(("override", (msg.speed_override, stamp_ns)))
                if stamp_ns > 0:  # an unstamped status must not engage (and stall) the lockstep
                    self.latest_status_ns = max(self.latest_status_ns, stamp_ns)
                    self.status_silent = False
                    self.status_seen.set()
            except Exception as exc:
                self.get_logger().error(f"unreadable safety status ignored: {exc}")

        # ----- the 1 kHz loop ----------------------------------------------------------------------
        def _task_time(self, stamp_ns: int) -> float:
            return (stamp_ns - self.origin_ns) * 1e-9

        def _drain_inbox(self) -> None:
            sim = self.sim
            while self.inbox:
                kind, value = self.inbox.popleft()
                try:
                    if kind == "status":
                        clear, stamp_ns = value
                        sim.push_status(clear, self._task_time(stamp_ns) if stamp_ns else sim.time_s)
                    elif kind == "override":  # takes effect at t0 + t_r, as the stop of the same cycle
                        alpha, stamp_ns = value
                        start = self._task_time(stamp_ns) if stamp_ns else sim.time_s
                        sim.push_override(alpha, start + float(self.p["speed_override_delay_s"]))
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
            """SCHED_FIFO for the loop thread in real-time runs (libfranka also asks for a realtime priority);
            the thread sleeps most of each period, and the kernel's RT throttling caps it in any case."""
            priority = int(self.p["realtime_priority"])
            if self.sim_time or priority <= 0 or not hasattr(os, "sched_setscheduler"):
                return
            try:
                os.sched_setscheduler(threading.get_native_id(), os.SCHED_FIFO, os.sched_param(priority))
                # the ROS thread one step lower: it must not be preempted while it holds the GIL
                os.sched_setscheduler(
                    self._ros_thread_id, os.SCHED_FIFO, os.sched_param(max(priority - 1, 1))
                )
                self.get_logger().info(f"1 kHz thread: SCHED_FIFO priority {priority}")
            except OSError as exc:
                self.get_logger().warning(
                    f"no realtime priority for the 1 kHz thread ({exc}); timing may suffer"
                )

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
            js_every = max(int(round(1000.0 / float(p["joint_state_rate_hz"]))), 1)
            ref_every = max(int(round(float(p["reference_period_s"]) * 1000.0)), 1)
            status_every = max(int(round(float(p["status_period_s"]) * 1000.0)), 1)
            wall_period_ns = DT_NS / self.rate if self.rate > 0.0 else 0.0
            lockstep_ns = int(float(p["lockstep_period_s"]) * 1e9) if self.sim_time else 0
            clock_every = max(int(round(float(p["clock_period_s"]) * 1000.0)), 1)
            lags_ns = {
                "status": lockstep_ns,
                "skeletons": int(float(p["lockstep_skeleton_lag_s"]) * 1e9),
                "recorder": int(float(p["lockstep_recorder_lag_s"]) * 1e9),
            }
            lockstep_timeout = float(p["lockstep_timeout_s"])
            max_ticks = int(round(float(p["max_duration_s"]) * 1000.0))
            exit_on_done = bool(p["exit_on_done"])
            if self.sim_time:
                self.origin_ns = int(round(float(p["sim_start_time_s"]) * 1e9))
                self._wait_for_clock_subscribers(float(p["clock_subscriber_timeout_s"]))
                if lockstep_ns:
                    self._hold_clock_at_origin(
                        float(p["lockstep_start_timeout_s"]), float(p["lockstep_start_settle_s"])
                    )
            else:
                self.origin_ns = self.get_clock().now().nanoseconds
            mono0 = time.monotonic_ns()
            last_log = 0
            k = 0
            while not self.finished.is_set():
                deadline = mono0 + k * wall_period_ns
                if wall_period_ns:
                    delay = deadline - time.monotonic_ns()
                    if delay > 0:
                        time.sleep(delay * 1e-9)
                    elif delay < -DT_NS:
                        self.stats.catch_up_ticks += 1
                t_wake = time.monotonic_ns()
                stamp_ns = self.origin_ns + k * DT_NS
                if lockstep_ns and self.latest_status_ns >= 0:
                    self._wait_lockstep(stamp_ns, lags_ns, lockstep_timeout)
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
                if k % status_every == 0:
                    self._publish_status(stamp_ns)
                if k - last_log >= 10_000 and not self.sim_time:
                    last_log = k
                    s = self.stats.summary(max(self.stats.n - 10_000, 0))
                    self.get_logger().info(
                        f"loop: {s.get('rate_hz', 0):.1f} Hz, "
                        f"{100 * s.get('fraction_within_0p5ms', 0):.2f} % of periods within 1 +- 0.5 ms"
                    )
                if exit_on_done and sim.done and float(np.abs(sim.arm.dq).max()) < SETTLED_RAD_S:
                    self._publish_status(stamp_ns)
                    self.get_logger().info(f"task done: T-TIME {sim.status().elapsed_s:.3f} s")
                    self.finished.set()
                if max_ticks and k >= max_ticks:
                    self.finished.set()
                k += 1

        def _hold_clock_at_origin(self, timeout_s: float, settle_s: float) -> None:
            """Sim time, lockstep: publish /clock = origin every 50 ms (wall) until the cell is up: the
            supervisor's first status (its first cycle runs at the first /clock), with lockstep_skeletons a
            publisher of skeletons (tracker or replay), and every recorder of lockstep_recorders
            subscribed to every published topic; then ``settle_s`` more, for the nodes to discover each other
            (the supervisor must not miss the tracker's first frames). Task time 0 is then the same instant for
            every node however long each took to start, so two runs of a cell see the same sim-time history."""
            deadline = time.monotonic() + timeout_s
            settled_at = None
            while not self.finished.is_set():
                if (
                    settled_at is None
                    and self.latest_status_ns >= self.origin_ns
                    and (not self.lockstep_skeletons or self.count_publishers(topics.SKELETONS) > 0)
                    and not self._topics_not_recorded()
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
            """Topics with a publisher that a node of lockstep_recorders does not subscribe to yet (their own
            progress topics aside: a recorder does not record them)."""
            recorders = set(self.recorders)
            unrecorded = {*UNRECORDED_TOPICS, *(topics.recorder_progress(name) for name in recorders)}
            missing = []
            if not recorders:
                return missing
            for topic, _ in self.get_topic_names_and_types():
                if topic in unrecorded or self.count_publishers(topic) == 0:
                    continue
                subscribers = {info.node_name for info in self.get_subscriptions_info_by_topic(topic)}
                missing += [f"{name}: {topic}" for name in sorted(recorders - subscribers)]
            return missing

        def _publish_clock(self, stamp_ns: int) -> None:
            clock = self._Clock()
            clock.clock.sec, clock.clock.nanosec = ns_to_sec_nanosec(stamp_ns)
            self.pub_clock.publish(clock)

        def _behind(self, stamp_ns: int, lags_ns: dict) -> list[str]:
            """What has not followed the robot to ``stamp_ns`` yet (empty: the robot may step there):
            ``supervisor`` (the status of the cycle that began at or before ``stamp_ns - lags_ns["status"]``
            has not come), ``skeletons`` (with lockstep_skeletons, no frame stamped at or after ``stamp_ns -
            lags_ns["skeletons"]``) and each recorder of lockstep_recorders that has not recorded up to
            ``stamp_ns - lags_ns["recorder"]``. Skeletons and recorders count once they first reported;
            whatever was left out as silent (``_wait_lockstep``) counts again when it publishes again."""
            behind = []
            if self.latest_status_ns < stamp_ns - lags_ns["status"] and not self.status_silent:
                behind.append("supervisor")
            if (
                self.lockstep_skeletons
                and not self.skeletons_silent
                and 0 <= self.latest_skeleton_ns < stamp_ns - lags_ns["skeletons"]
            ):
                behind.append("skeletons")
            for name, recorded_ns in self.recorded_ns.items():
                if name not in self.recorders_silent and 0 <= recorded_ns < stamp_ns - lags_ns["recorder"]:
                    behind.append(name)
            return behind

        def _wait_lockstep(self, stamp_ns: int, lags_ns: dict, timeout_s: float) -> None:
            """Sim time: wait until the cell caught up with ``stamp_ns`` (``_behind``), at most ``timeout_s``;
            whatever does not answer in that time is left out until it publishes again (a stopped node must
            not stall the cell: the supervisor reports a silent tracker and stops the robot, the executor's
            watchdog stops it without the supervisor; a silent recorder loses what it misses). Silent
            skeletons are left out first, alone, with a new timeout for the rest: the supervisor waits for
            the same frame (its own lockstep_timeout_s) and answers once it gives up on it."""
            deadline = time.monotonic() + timeout_s
            while (behind := self._behind(stamp_ns, lags_ns)) and not self.finished.is_set():
                self.status_seen.clear()
                if not self._behind(stamp_ns, lags_ns):
                    break
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    if "skeletons" in behind and len(behind) > 1:
                        self._leave_out(["skeletons"], timeout_s)
                        deadline = time.monotonic() + timeout_s
                        continue
                    self._leave_out(behind, timeout_s)
                    return
                self.status_seen.wait(min(remaining, 0.05))

        def _leave_out(self, behind: list[str], timeout_s: float) -> None:
            """Lockstep: stop waiting for what did not answer within timeout_s (see ``_wait_lockstep``)."""
            for name in behind:
                if name == "supervisor":  # the executor's watchdog deals with it: do not crawl meanwhile
                    self.status_silent = True
                    self.get_logger().warning("lockstep: no status: running on without the supervisor")
                elif name == "skeletons":
                    self.skeletons_silent = True
                else:
                    self.recorders_silent.add(name)
                    self.get_logger().warning(
                        f"lockstep: recorder {name} reported no progress for {timeout_s:.1f} s: running on"
                        " without it (it may miss messages)"
                    )

        def _stamp(self, header, stamp_ns: int) -> None:
            header.stamp.sec, header.stamp.nanosec = ns_to_sec_nanosec(stamp_ns)

        def _publish_joint_state(self, stamp_ns: int) -> None:
            arm = self.sim.arm
            msg = self._js
            self._stamp(msg.header, stamp_ns)
            msg.position = arm.q.tolist()
            msg.velocity = arm.dq.tolist()
            msg.effort = arm.effort().tolist()
            self.pub_js.publish(msg)

        def _publish_reference(self, stamp_ns: int) -> None:
            w = self.sim.reference_window()
            msg = self._ref
            self._stamp(msg.header, stamp_ns)
            for i, pt in enumerate(self._ref_points):
                pt.positions = w.q[i].tolist()
                pt.velocities = w.dq[i].tolist()
                pt.accelerations = w.ddq[i].tolist()
            msg.points = self._ref_points
            self.pub_ref.publish(msg)

        def _publish_status(self, stamp_ns: int) -> None:
            s = self.sim.status()
            msg = self._TaskStatus()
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

    return SimNode


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sim`` console script."""
    argv = list(sys.argv if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv[1:]) and "--ros-args" not in argv:
        print_help()
        return 0
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    sys.setswitchinterval(2e-4)  # let the 1 kHz thread take the GIL quickly from the ROS executor thread
    rclpy.init(args=argv)
    node = None
    code = 0
    try:
        node = _make_node_class()()
        if node.p["executor"] == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor()
        else:
            executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.start()
        while rclpy.ok() and not node.finished.is_set():
            executor.spin_once(timeout_sec=0.1)
        code = node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except Exception as exc:
        print(f"sim: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.shutdown_loop()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
