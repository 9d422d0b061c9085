"""The ``supervisor`` node: the 20 Hz supervisory controller on live topics (a thin shell over ``cycle``).

Subscribes to ``/joint_states``, ``/panda/reference`` and ``/human/skeletons``; every cycle (timer on the
node clock, so sim time works) installs the newest sample of each stamped before the cycle's t0 (the
1 kHz joint states are polled, not spun: see ``PolledCallbackGroup``), runs
``ssm_supervisor.cycle.Supervisor.step`` and publishes ``/ssm/status`` (SafetyStatus), the stop trajectory
on ``/ssm/stop_trajectory`` when one is requested, and ``/ssm/markers``. Parameters are declared typed from
``ssm_supervisor.params.parameter_specs()`` and must all be given by a parameter file of ssm_bringup:

    ros2 run ssm_supervisor supervisor --ros-args --params-file .../ssm_bringup/config/optimal.yaml
    supervisor --ros-args --params-file src/ssm_bringup/config/optimal.yaml        # the venv

An invalid parameter set makes the node exit with status 2 and a message naming the parameter. No callback
raises: a message that cannot be converted becomes an input fault (the robot stops, the reason is in
SafetyStatus.reason).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from ssm_interfaces.msg import SafetyStatus, Skeletons
from std_msgs.msg import ColorRGBA, Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from fluency_logger import ros_time
from fluency_logger.cdr import stamp_ns
from fluency_logger.ros_time import stamp_to_s
from ssm_supervisor import topics
from ssm_supervisor.capsule_markers import capsule_cylinder
from ssm_supervisor.capsules import SkeletonError, reorder_keypoints
from ssm_supervisor.cycle import CycleInputs, CycleResult, StepOutput, Supervisor, no_people
from ssm_supervisor.input_checks import (
    InputLimits,
    frame_error,
    joint_state_error,
    reference_error,
    skeletons_error,
    undecodable_error,
)
from ssm_supervisor.params import NODE_NAME, ParameterError, from_ros_parameters, parameter_specs
from ssm_supervisor.reference import ReferenceWindow, ReferenceWindowError
from ssm_supervisor.robot_model import JOINT_NAMES

STOP_SAMPLE_PERIOD_S = 0.005  # stop trajectory points every 5 ms (exact reconstruction: quintic)
WARN_THROTTLE_S = 2.0
MAX_PENDING = 8  # converted samples kept per input between two cycles
INPUT_QUEUE_DEPTH = 4  # keep-last depth of the inputs: the cycle uses the newest before t0
MAX_TAKEN = 2 * INPUT_QUEUE_DEPTH  # taken per input and cycle: the queue and as many again (a flood waits)
SAME_INSTANT_S = 1e-6  # stamps this close to t0 are of t0 (float seconds: 1200000000 ns * 1e-9 > 1.2)
LOCKSTEP_POLL_S = 0.0002  # sim time: poll period of the wait for an awaited skeleton frame (wall)
LOCKSTEP_PARAMETERS = (  # sim time only (use_sim_time); the cell passes the robot's (cell.yaml)
    (
        "lockstep_skeleton_lag_s",
        0.0,
        "sim time: wait for a skeleton stamped at or after t0 - this [s]; 0 = off",
    ),
    ("lockstep_timeout_s", 1.0, "sim time: longest wall-clock wait for that skeleton [s]"),
)
INPUT_LIMIT_PARAMETERS = (  # the largest input converted (input_checks.InputLimits); larger: an input fault
    # 16: the people bench/supervisor.py sizes the distance computation for (p99 <= 0.2 ms)
    ("max_skeleton_people", 16, "people per Skeletons message; more: malformed skeleton"),
    # 32: the 18 COCO keypoints (keypoints.py) with room for a body model with a few more
    ("max_skeleton_keypoints", 32, "keypoint names, points, confidences per Skeleton; more: malformed"),
    # 32: the Panda's 7 joints (9 with the fingers) with room; also the values per reference point
    ("max_joint_state_joints", 32, "names and values per JointState and per reference point"),
    # 256: the executor's 0.25 s window (51 points, panda_sim_bridge executor) even at 1 ms steps
    ("max_reference_points", 256, "points per /panda/reference window; more: the window is ignored"),
)
_ROS_TYPES = {
    "double": Parameter.Type.DOUBLE,
    "integer": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "string": Parameter.Type.STRING,
    "double_array": Parameter.Type.DOUBLE_ARRAY,
    "integer_array": Parameter.Type.INTEGER_ARRAY,
    "string_array": Parameter.Type.STRING_ARRAY,
}
# Zone colours by supervisor state (clear, stop, hold, fault), RGBA.
_STATE_COLOURS = ((0.1, 0.8, 0.2, 0.15), (0.9, 0.1, 0.1, 0.25), (0.95, 0.7, 0.1, 0.2), (0.6, 0.0, 0.6, 0.3))


def s_to_stamp(t_s: float) -> Time:
    """A time [s] as a builtin_interfaces/Time (``fluency_logger.ros_time``)."""
    return ros_time.s_to_stamp(t_s, Time)


def s_to_duration(t_s: float) -> Duration:
    """A duration [s] as a builtin_interfaces/Duration (``fluency_logger.ros_time``)."""
    return ros_time.s_to_stamp(t_s, Duration)


def joint_state_arrays(msg: JointState) -> tuple[np.ndarray, np.ndarray]:
    """(q, dq) in panda_joint1..7 order from a JointState (names may be in any order); ValueError if not."""
    if list(msg.name) == list(JOINT_NAMES):
        q, dq = np.asarray(msg.position, dtype=float), np.asarray(msg.velocity, dtype=float)
    else:
        index = {n: i for i, n in enumerate(msg.name)}
        missing = [n for n in JOINT_NAMES if n not in index]
        if missing:
            raise ValueError(f"joint state lacks {missing}")
        order = [index[n] for n in JOINT_NAMES]
        q, dq = np.asarray(msg.position, dtype=float)[order], np.asarray(msg.velocity, dtype=float)[order]
    if q.shape != (7,) or dq.shape != (7,):
        raise ValueError(f"joint state has {q.shape[0]} positions and {dq.shape[0]} velocities, expected 7")
    return q, dq


def skeleton_arrays(msg: Skeletons) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(keypoints (n, 18, 3), confidence (n, 18), person ids (n,)) from a Skeletons message."""
    if not msg.skeletons:
        return no_people()
    kps, confs, ids = [], [], []
    for sk in msg.skeletons:
        points = np.array([(p.x, p.y, p.z) for p in sk.keypoints], dtype=float).reshape(-1, 3)
        kp, conf = reorder_keypoints(list(sk.keypoint_names), points, np.asarray(sk.confidence, dtype=float))
        kps.append(kp)
        confs.append(conf)
        ids.append(int(sk.person_id))
    return np.stack(kps), np.stack(confs), np.asarray(ids, dtype=np.int64)


def reference_window(msg: JointTrajectory) -> ReferenceWindow:
    """The executor's reference window (absolute times = header stamp + time_from_start)."""
    if list(msg.joint_names) != list(JOINT_NAMES):
        raise ReferenceWindowError(f"reference joint names {list(msg.joint_names)} are not panda_joint1..7")
    t0 = stamp_to_s(msg.header.stamp)
    times = [t0 + p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points]
    return ReferenceWindow(
        np.asarray(times),
        np.array([p.positions for p in msg.points], dtype=float),
        np.array([p.velocities for p in msg.points], dtype=float),
        np.array([p.accelerations for p in msg.points], dtype=float),
    )


def stop_trajectory_message(result: CycleResult, stamp_s: float) -> JointTrajectory:
    """The stop as a JointTrajectory: stamp = start time t0 + t_r, points every 5 ms to rest at t_s."""
    traj = result.stop_trajectory
    msg = JointTrajectory()
    msg.header.stamp = s_to_stamp(result.stop_start_s)
    msg.header.frame_id = topics.BASE_FRAME
    msg.joint_names = list(JOINT_NAMES)
    n = max(1, int(math.ceil(traj.stop_time_s / STOP_SAMPLE_PERIOD_S - 1e-9)))
    times = np.minimum(np.arange(n + 1) * STOP_SAMPLE_PERIOD_S, traj.stop_time_s)
    q, dq, ddq = traj.state(times)
    msg.points = [
        JointTrajectoryPoint(
            positions=q[i].tolist(),
            velocities=dq[i].tolist(),
            accelerations=ddq[i].tolist(),
            time_from_start=s_to_duration(float(times[i])),
        )
        for i in range(n + 1)
    ]
    return msg


def header_stamp_s(data: bytes) -> float:
    """header.stamp [s] of a serialized message whose first field is a std_msgs/Header; 0.0 when it has
    none (``fluency_logger.cdr.stamp_ns`` is None: too short, unset or invalid), so that such a sample is
    the oldest one, which the cycle reports as stale."""
    stamp = stamp_ns(data)
    return 0.0 if stamp is None else stamp * 1e-9


def _checked_message(data: bytes, msg_type, check, limits: InputLimits):
    """``data`` deserialized as ``msg_type`` if ``check(data, limits)`` passes; else ValueError with its
    reason, or with ``undecodable_error`` (not the DDS layer's text, which may be another topic's)."""
    reason = check(data, limits)
    if reason:
        raise ValueError(reason)
    try:
        return deserialize_message(data, msg_type)
    except Exception:
        raise ValueError(undecodable_error(len(data))) from None


def _take_raw(sub) -> list[bytes]:
    """At most ``MAX_TAKEN`` serialized samples queued on the raw subscription ``sub``: a flood of
    messages arriving while the cycle takes them must not hold the cycle."""
    out: list[bytes] = []
    with sub.handle:
        while len(out) < MAX_TAKEN and (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
            out.append(taken[0])
    return out


def usable_sample(samples: list, t0_s: float, period_s: float) -> tuple[object | None, object | None]:
    """Of ``samples`` [(stamp_s, sample), ...]: (the sample to use, the sample to hold for the next cycle),
    each a (stamp_s, sample) pair or None. Used: the newest stamped before t0; held: the newest stamped in
    [t0, t0 + period]. With nothing before t0 the held one is used at once (a sim-time robot running ahead
    of the supervisor without lockstep). Samples stamped more than a period after t0 are usable: the cycle
    reports their clock mismatch."""
    use = held = None
    for pair in samples:
        t = pair[0]
        if t0_s - SAME_INSTANT_S <= t <= t0_s + period_s:
            if held is None or t >= held[0]:
                held = pair
        elif use is None or t >= use[0]:
            use = pair
    if use is None:
        return held, None
    return use, held


def lockstep_parameters(node: Node) -> tuple[float, float]:
    """(lockstep_skeleton_lag_s, lockstep_timeout_s): the sim-time lockstep parameters, declared on the node
    (the cell passes the simulated robot's values; ``_await_lockstep_skeleton``). Not supervisor parameters:
    a real-time supervisor never waits for an input."""
    values = []
    for name, default, text in LOCKSTEP_PARAMETERS:
        value = node.declare_parameter(
            name, default, ParameterDescriptor(description=text, dynamic_typing=True)
        ).value
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not (math.isfinite(value) and value >= 0)
        ):
            raise ParameterError(f"{name} must be a number >= 0 [s] (got {value!r})")
        values.append(float(value))
    return values[0], values[1]


def input_limits(node: Node) -> InputLimits:
    """The input limits (``INPUT_LIMIT_PARAMETERS``), declared on the node like the lockstep parameters:
    they bound what the node converts, not a safety decision, and default to the values above.
    ``ParameterError`` (exit status 2) for a value that is not an integer >= 1."""
    values = {
        name: node.declare_parameter(
            name, default, ParameterDescriptor(description=text, dynamic_typing=True)
        ).value
        for name, default, text in INPUT_LIMIT_PARAMETERS
    }
    return InputLimits(**values)


class PolledCallbackGroup(CallbackGroup):
    """Subscriptions the executor never waits on nor runs: the cycle takes their samples itself.

    The cycle needs only the newest joint state before its start t0. Letting the executor run a Python
    callback for each of the 1 kHz joint states cost about half a core and delayed the cycle behind a queue
    of them; a keep-last reader keeps the newest few samples until the cycle takes them
    (``SupervisorNode._take_newest_inputs``)."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class SupervisorNode(Node):
    """Thin ROS shell of ``ssm_supervisor.cycle.Supervisor`` (module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.params = self._declare_and_read_parameters()
        self.supervisor = Supervisor(self.params)
        t_r = self.params.timing.reaction_time_s
        self.get_logger().info(
            f"approach {self.params.approach} (strategy {self.params.strategy_name}), "
            f"t_r {t_r:.3f} s, rate {self.params.timing.rate_hz:.1f} Hz"
        )
        # (q, dq, stamp, error) of the latest joint state, replaced as one tuple (one consistent sample)
        self._js: tuple = (None, None, None, "")
        self._skeletons = no_people()
        self._sk_stamp: float | None = None
        self._sk_error = ""
        self._reference: ReferenceWindow | None = None
        self._last_warn = {}
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # Inputs keep their latest few samples; the cycle uses the newest one stamped before its t0. The 1 kHz
        # joint states are polled (PolledCallbackGroup, taken serialized by the cycle); the reference and the
        # skeletons are converted in their callbacks, off the cycle's critical path.
        latest = QoSProfile(depth=INPUT_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._pending: dict[str, list] = {topics.JOINT_STATES: [], topics.REFERENCE: [], topics.SKELETONS: []}
        self._js_sub = self.create_subscription(
            JointState,
            topics.JOINT_STATES,
            lambda _: None,
            latest,
            callback_group=PolledCallbackGroup(),
            raw=True,
        )
        # Every input is taken serialized (raw) and checked (``input_checks``) before it is deserialized: a
        # message over the limits costs the callback a few length words, and an undecodable one is this
        # node's error on its own topic (a take that deserializes drops it silently in the DDS layer and
        # leaves its error text behind for the next unrelated rclpy error: the old "sample of
        # /joint_states dropped: ... Skeletons_").
        self._limits = input_limits(self)
        self._spun_subs = {  # topic (as named in ``topics``, whatever the remapping) -> (subscription, convert)
            topic: (self.create_subscription(msg_type, topic,
                                             lambda m, t=topic, f=convert: self._spun_sample(t, f, m), latest,
                                             raw=True),
                    convert)
            for msg_type, topic, convert in (
                (JointTrajectory, topics.REFERENCE, self._reference_sample),
                (Skeletons, topics.SKELETONS, self._skeleton_sample),
            )
        }  # fmt: skip
        self.status_pub = self.create_publisher(SafetyStatus, topics.SAFETY_STATUS, reliable)
        self.stop_pub = self.create_publisher(JointTrajectory, topics.STOP_TRAJECTORY, reliable)
        self.marker_pub = self.create_publisher(MarkerArray, topics.SSM_MARKERS, 10)
        latched = QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )  # issue 14: the override is latched, so a late subscriber has the current value at once
        self.override_pub = self.create_publisher(Float64, topics.SPEED_OVERRIDE, latched)
        self.create_timer(self.params.timing.period_s, self._on_cycle)
        # The cycle budget is a deadline on the node clock: wall time in real time. In sim time the node clock
        # does not move during a cycle (it follows /clock between callbacks), so the budget is not enforced
        # there: in a lockstep cell the simulated robot waits for every cycle (panda_sim_bridge README).
        sim_time = bool(self.get_parameter("use_sim_time").value)
        self._budget_clock = (
            (lambda: self.get_clock().now().nanoseconds * 1e-9) if sim_time else time.perf_counter
        )
        self._lockstep = lockstep_parameters(self) if sim_time else None
        self._skeletons_silent = False  # lockstep: the awaited frame did not come within its timeout

    # ----- parameters ---------------------------------------------------------------------------------
    def _declare_and_read_parameters(self):
        """Declare every supervisor parameter typed (no defaults: the params file is the one home)."""
        values = {}
        for spec in parameter_specs():
            self.declare_parameter(spec.name, _ROS_TYPES[spec.kind])
            param = self.get_parameter(spec.name)
            if param.type_ != Parameter.Type.NOT_SET:
                values[spec.name] = list(param.value) if spec.kind.endswith("_array") else param.value
        return from_ros_parameters(values)

    # ----- inputs (never raise) -----------------------------------------------------------------------
    # Each converter turns a message into an "apply" function that installs it as the cycle's input.
    # Each takes the serialized message (``_checked_message``).
    def _joint_state_sample(self, data: bytes):
        stamp = header_stamp_s(data)
        try:
            q, dq = joint_state_arrays(_checked_message(data, JointState, joint_state_error, self._limits))
            value = (q, dq, stamp, "")
        except Exception as exc:  # a bad message is an input fault, not a crash
            value = (None, None, stamp, f"malformed joint state: {exc}")
        return lambda: setattr(self, "_js", value)

    def _reference_sample(self, data: bytes):
        try:
            window = reference_window(_checked_message(data, JointTrajectory, reference_error, self._limits))
            return lambda: setattr(self, "_reference", window)
        except Exception as exc:
            text = f"reference window ignored: {exc}"

            def ignore() -> None:
                self._reference = None
                self._warn("reference", text)

            return ignore

    def _skeleton_sample(self, data: bytes):
        stamp = header_stamp_s(data)
        try:
            msg = _checked_message(data, Skeletons, skeletons_error, self._limits)
            wrong_frame = frame_error(msg.header.frame_id)
            if wrong_frame:  # keypoints in another frame: not compared with the robot (cycle: a fault)
                raise ValueError(wrong_frame)
            value = (skeleton_arrays(msg), "")
        except (SkeletonError, ValueError, TypeError) as exc:
            value = (no_people(), str(exc))

        def install() -> None:
            self._sk_stamp = stamp
            self._skeletons, self._sk_error = value

        return install

    def _spun_sample(self, topic: str, convert, data: bytes) -> None:
        """Executor callback of the reference and the skeletons (serialized): convert now, keep for the
        cycle."""
        try:
            if topic == topics.SKELETONS:
                self._skeletons_silent = False
            pending = self._pending[topic]
            pending.append((header_stamp_s(data), convert(data)))
            del pending[:-MAX_PENDING]  # a cycle that does not come (clock stopped) must not pile them up
        except Exception as exc:  # never raise from a callback: the input ages into a fault
            self._warn(f"convert {topic}", f"sample of {topic} dropped: {exc}")

    # ----- the cycle ----------------------------------------------------------------------------------
    def _inputs(self, t0_s: float) -> CycleInputs:
        kp, conf, ids = self._skeletons
        q, dq, js_stamp, js_error = self._js
        nan7 = np.full(7, np.nan)
        return CycleInputs(
            t0_s=t0_s,
            q_rad=q if q is not None else nan7,
            dq_rad_s=dq if dq is not None else nan7,
            joint_state_stamp_s=js_stamp if not js_error else None,
            keypoints_m=kp,
            confidence=conf,
            person_ids=ids,
            skeleton_stamp_s=self._sk_stamp,
            reference=self._reference,
            skeleton_error=self._sk_error,
        )

    def _take_newest_inputs(self, t0_s: float) -> None:
        """Install, for each input, the newest sample stamped before t0 (``usable_sample``); one stamped at
        t0 or later waits for the next cycle. The joint states are taken here (serialized; only the one used
        is converted); the others were converted by their callbacks, or are taken here if they arrived
        after the executor's last pass (it runs a ready timer before ready subscriptions).

        In sim time the tracker and the robot publish the samples of instant t0 together with the /clock
        that starts the cycle, so whether they are in yet is a race; leaving them to the next cycle makes
        the cycle's inputs, and so every decision of a sim-time cell, reproducible. In real time every
        sample is stamped before t0 (it was captured before it was sent). A sample that cannot be taken or
        converted is dropped with a warning: its input then ages into a fault."""
        period_s = self.params.timing.period_s
        js = self._pending[topics.JOINT_STATES]
        try:
            js.extend((header_stamp_s(data), data) for data in _take_raw(self._js_sub))
            # what arrived for the spun inputs but the executor has not run yet (it runs a ready timer first)
            for topic in self._spun_subs:
                self._take_queued(topic)
            if self._lockstep is not None:
                self._await_lockstep_skeleton(t0_s)
        except Exception as exc:
            if self.context.ok():
                self._warn("take inputs", f"inputs not taken: {exc}")
        for topic, samples in self._pending.items():
            use, held = usable_sample(samples, t0_s, period_s)
            self._pending[topic] = [held] if held is not None else []
            if use is None:
                continue
            try:
                apply = use[1]
                if topic == topics.JOINT_STATES:  # polled: only the sample used is checked and converted
                    apply = self._joint_state_sample(apply)
                apply()
            except Exception as exc:
                if self.context.ok():
                    self._warn(f"use {topic}", f"sample of {topic} dropped: {exc}")

    def _take_queued(self, topic: str) -> None:
        """Take and convert what the subscription of a spun input has queued (``_spun_sample``)."""
        sub, convert = self._spun_subs[topic]
        for data in _take_raw(sub):
            self._spun_sample(topic, convert, data)

    def _newest_skeleton_stamp_s(self) -> float:
        stamps = [t for t, _ in self._pending[topics.SKELETONS]]
        if self._sk_stamp is not None:
            stamps.append(self._sk_stamp)
        return max(stamps, default=-math.inf)

    def _await_lockstep_skeleton(self, t0_s: float) -> None:
        """Sim time, lockstep: wait (wall clock, at most lockstep_timeout_s) for a skeleton frame stamped at
        or after t0 - lockstep_skeleton_lag_s. The simulated robot did not step to t0 before it had such a
        frame (panda_sim_bridge ``lockstep_skeletons``, same lag), so the frame is on its way: the tracker
        sent it to the robot and to this node at once, but over separate connections, and the robot's /clock
        can overtake it. Without this wait a loaded machine decides some cycles on the frame before, and two
        runs of a cell differ. Only once skeletons came; a frame that does not come marks the skeletons
        silent (no more waits until the next frame: the skeleton then ages into a fault)."""
        lag_s, timeout_s = self._lockstep
        if (
            lag_s <= 0.0
            or self._skeletons_silent
            or self._sk_stamp is None
            and not self._pending[topics.SKELETONS]
        ):
            return
        wanted_s = t0_s - lag_s - SAME_INSTANT_S
        deadline = time.monotonic() + timeout_s
        while self._newest_skeleton_stamp_s() < wanted_s:
            if time.monotonic() > deadline:
                self._skeletons_silent = True
                self._warn(
                    "lockstep",
                    f"lockstep: no skeleton frame of t >= {wanted_s:.3f} s within {timeout_s:.1f} s",
                )
                return
            time.sleep(LOCKSTEP_POLL_S)
            self._take_queued(topics.SKELETONS)

    def _on_cycle(self) -> None:
        wall_start = time.perf_counter()
        try:
            t0 = self.get_clock().now().nanoseconds * 1e-9
            self._take_newest_inputs(t0)
            out = self.supervisor.step(self._inputs(t0), clock=self._budget_clock)
            reaction_ms = float("nan")
            if out.stop_requested and out.result.stop_trajectory is not None:
                self.stop_pub.publish(stop_trajectory_message(out.result, t0))
                if self._sk_stamp is not None:
                    reaction_ms = (self.get_clock().now().nanoseconds * 1e-9 - self._sk_stamp) * 1e3
            cycle_ms = (time.perf_counter() - wall_start) * 1e3
            self.status_pub.publish(self._status(out, t0, reaction_ms, cycle_ms))
            if self.params.approach == "speed_scaling":  # every cycle (20 Hz); Approaches 1-3 send none
                self.override_pub.publish(Float64(data=float(out.speed_override)))
            self.marker_pub.publish(self._markers(out, t0))
            if self._js[3]:
                self._warn("joint_state", self._js[3])
            if out.state_name == "fault":
                self._warn("fault", f"fault: {out.result.reason}")
        except Exception as exc:
            if self.context.ok():  # not the end of a shutdown (Ctrl-C while a cycle ran)
                self.get_logger().error(f"supervisor cycle failed: {type(exc).__name__}: {exc}")

    def _status(self, out: StepOutput, t0_s: float, reaction_ms: float, cycle_ms: float) -> SafetyStatus:
        r, p = out.result, self.params
        budget_ms = p.timing.reaction_time_s * 1e3
        exceeded = bool(np.isfinite(reaction_ms) and reaction_ms > budget_ms)
        if exceeded:
            self._warn(
                "reaction", f"stop published {reaction_ms:.1f} ms after the skeleton (t_r {budget_ms:.0f} ms)"
            )
        reason = r.reason
        if out.hold_reason:
            reason = f"{out.hold_reason}; {reason}"
        if self._js[3]:
            reason = f"{self._js[3]}; {reason}"
        status = SafetyStatus(
            approach=p.approach,
            solver=r.solver,
            state=out.state_code,
            state_name=out.state_name,
            stop_requested=out.stop_requested,
            clear_to_resume=out.clear_to_resume,
            stops_requested=out.stops_requested,
            stop_time_s=float(r.stop_time_s),
            reaction_time_s=p.timing.reaction_time_s,
            capsule_names=list(r.capsule_names),
            zone_radius_m=[float(x) for x in r.zone_radius_m],
            separation_m=[float(x) for x in r.separation_m],
            people=int(r.people),
            min_distance_m=float(r.min_distance_m),
            min_clearance_m=float(r.min_clearance_m),
            min_zone_margin_m=float(r.min_zone_margin_m),
            solve_time_ms=float(r.solve_time_s * 1e3),
            cycle_time_ms=cycle_ms,
            skeleton_age_ms=float(r.skeleton_age_s * 1e3),
            joint_state_age_ms=float(r.joint_state_age_s * 1e3),
            reaction_ms=reaction_ms,
            reaction_budget_exceeded=exceeded,
            binding_limit=r.binding_limit,
            reason=reason,
            speed_override=float(out.speed_override),
        )
        status.header.stamp = s_to_stamp(t0_s)
        status.header.frame_id = topics.BASE_FRAME
        if r.closest is not None:
            c = r.closest
            status.closest_robot_capsule, status.closest_human_capsule = c.robot_capsule, c.human_capsule
            status.closest_person_id = c.person_id
            status.closest_point_robot = Point(x=float(c.point_robot_m[0]), y=float(c.point_robot_m[1]),
                                               z=float(c.point_robot_m[2]))  # fmt: skip
            status.closest_point_human = Point(x=float(c.point_human_m[0]), y=float(c.point_human_m[1]),
                                               z=float(c.point_human_m[2]))  # fmt: skip
        return status

    # ----- markers ------------------------------------------------------------------------------------
    def _markers(self, out: StepOutput, t0_s: float) -> MarkerArray:
        r = out.result
        stamp = s_to_stamp(t0_s)
        markers: list[Marker] = []
        zone_colour = _STATE_COLOURS[out.state_code]
        for k, name in enumerate(r.capsule_names):
            a, b = r.robot_segments_m[k]
            if not (np.isfinite(a).all() and np.isfinite(b).all()):
                continue
            markers += _capsule(stamp, "robot", k, a, b, float(r.robot_radius_m[k]), (0.2, 0.4, 0.9, 0.8))
            if np.isfinite(r.zone_radius_m[k]):
                markers += _capsule(stamp, f"zone_{name}", k, a, b, float(r.zone_radius_m[k]), zone_colour)
        humans = r.humans
        for j in range(humans.count):
            a, b = humans.segments_m[j]
            markers += _capsule(stamp, "human", j, a, b, float(humans.radii_m[j]), (0.95, 0.5, 0.1, 0.8))
        line = Marker(ns="closest_pair", id=0, type=Marker.LINE_LIST, action=Marker.DELETE)
        line.header.stamp, line.header.frame_id = stamp, topics.BASE_FRAME
        if r.closest is not None:
            line.action = Marker.ADD
            line.scale.x = 0.01
            line.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
            line.points = [Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))
                           for v in (r.closest.point_robot_m, r.closest.point_human_m)]  # fmt: skip
        markers.append(line)
        clear_old = Marker(ns="human", action=Marker.DELETEALL)
        return (
            MarkerArray(markers=[clear_old, *markers]) if humans.count == 0 else MarkerArray(markers=markers)
        )

    def _warn(self, key: str, text: str) -> None:
        """A warning at most every WARN_THROTTLE_S per key (wall time)."""
        now = time.monotonic()
        if now - self._last_warn.get(key, -math.inf) >= WARN_THROTTLE_S:
            self._last_warn[key] = now
            self.get_logger().warning(text)


def _capsule(stamp: Time, ns: str, index: int, a, b, radius_m: float, rgba) -> list[Marker]:
    """A capsule as a cylinder and two spheres (ids 3 index .. 3 index + 2 in namespace ``ns``)."""
    centre, quat, length = capsule_cylinder(a, b)
    colour = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    out = []
    shapes = ((Marker.CYLINDER, centre, length), (Marker.SPHERE, a, 0.0), (Marker.SPHERE, b, 0.0))
    for i, (kind, position, height) in enumerate(shapes):
        m = Marker(ns=ns, id=3 * index + i, type=kind, action=Marker.ADD, color=colour)
        m.header.stamp, m.header.frame_id = stamp, topics.BASE_FRAME
        m.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
        if kind == Marker.CYLINDER:
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = (
                float(x) for x in quat
            )
        else:
            m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = 2.0 * radius_m
        m.scale.z = height if kind == Marker.CYLINDER else 2.0 * radius_m
        out.append(m)
    return out


HELP = """usage: supervisor [--help] --ros-args --params-file FILE [-p name:=value ...]

The 20 Hz SSM supervisory controller (ssm_supervisor). Every parameter below is required and typed;
the parameter files of ssm_bringup/config (optimal.yaml, linear_search.yaml, static.yaml) give them all.

topics: subscribes {js}, {ref}, {sk}; publishes {st}, {stop}, {mk}

parameters:
{params}
"""


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    user_args = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in user_args or "--help" in user_args:
        print(
            HELP.format(
                js=topics.JOINT_STATES,
                ref=topics.REFERENCE,
                sk=topics.SKELETONS,
                st=topics.SAFETY_STATUS,
                stop=topics.STOP_TRAJECTORY,
                mk=topics.SSM_MARKERS,
                params="\n".join(f"  {s.name:34s} {s.kind}" for s in parameter_specs()),
            )  # fmt: skip
        )
        return 0
    rclpy.init(args=argv)
    node = None
    try:
        node = SupervisorNode()
        rclpy.spin(node)
    except ParameterError as exc:
        print(f"supervisor: invalid parameters: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():
            raise
        # SIGINT shut the context down while the executor was taking a message: a normal end
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
