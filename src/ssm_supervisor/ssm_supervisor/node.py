"""The ``supervisor`` node: the 20 Hz supervisory controller on live topics (a thin shell over ``cycle``).

Subscribes to ``/joint_states``, ``/panda/reference`` and ``/human/skeletons`` (and, for Approach 4,
``/panda/scaling_preview``: ``path_preview_msg``); every cycle (timer on the
node clock, so sim time works) installs the newest sample of each stamped before the cycle's t0 (the
1 kHz joint states are polled, not spun: see ``PolledCallbackGroup``), runs
``ssm_supervisor.supervisor.Supervisor.step`` and publishes ``/ssm/status`` (SafetyStatus), the stop trajectory
on ``/ssm/stop_trajectory`` when one is requested, and ``/ssm/markers``. What the cycle takes of the inputs
(the newest usable sample of each, the sim-time skeleton wait) is ``input_buffer`` (pure); this module
declares the parameters, converts messages, calls the core and publishes. Parameters are declared typed
from ``ssm_supervisor.params.parameter_specs()``; without a parameter file the packaged ``optimal.yaml`` of
ssm_bringup gives them (``params.packaged_params_file``), a parameter file given must hold them all:

    ros2 run ssm_supervisor supervisor                      # Approach 1 with the packaged optimal.yaml
    ros2 run ssm_supervisor supervisor --ros-args --params-file .../ssm_bringup/config/static.yaml
    supervisor --ros-args --params-file src/ssm_bringup/config/optimal.yaml        # the venv

With ``timing.trigger: frame`` (``cycle_trigger``; real time only) a skeleton frame newer than the last
cycle's runs the cycle, and the timer, re-armed by every cycle, runs one without a frame T after the last.

A missing or invalid parameter makes the node exit with status 2 and a one-line message naming the
parameter. No callback raises: a message that cannot be converted becomes an input fault (the robot stops,
the reason is in SafetyStatus.reason).
"""

from __future__ import annotations

import gc
import math
import os
import sys
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from ssm_interfaces.msg import SafetyStatus, ScalingPreview, Skeletons
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from ssm_common.cdr import CdrError
from ssm_common.cdr_arrays import TrajectoryEncoder
from ssm_common.node_main import run_node
from ssm_common.realtime import raise_dds_threads_logged
from ssm_common.ros_time import stamp_to_s
from ssm_supervisor import input_checks, path_preview_msg, topics
from ssm_supervisor.body_regions import capsule_limits
from ssm_supervisor.capsules import SkeletonError
from ssm_supervisor.cycle_trigger import frame_trigger
from ssm_supervisor.input_buffer import (
    GIVE_UP,
    JOINT_STATES,
    PREVIEW,
    REFERENCE,
    SKELETONS,
    TAKE,
    InputBuffer,
    JointStateSample,
    ReferenceSample,
    SkeletonLockstep,
    SkeletonSample,
    preview_wait,
    usable_sample,  # noqa: F401  (re-exported: tests/test_supervisor_node.py)
)
from ssm_supervisor.node_declarations import input_limits, lockstep_parameters
from ssm_supervisor.node_inputs import (
    checked_message,
    header_stamp_s,
    joint_state_arrays,
    reference_window,
    skeleton_arrays,
    stop_trajectory_bytes,
)
from ssm_supervisor.node_outputs import cycle_markers, safety_status
from ssm_supervisor.params import (
    NODE_NAME,
    ParameterError,
    from_ros_parameters,
    packaged_params_file,
    parameter_notes,
    parameter_specs,
    params_file_given,
    read_params_section,
)
from ssm_supervisor.params_node import declare_parameters
from ssm_supervisor.reference import ReferenceWindow, window_from_cdr
from ssm_supervisor.robot_description import DescriptionError
from ssm_supervisor.supervisor import StepOutput, Supervisor

WARN_THROTTLE_S = 2.0
INPUT_QUEUE_DEPTH = 4  # keep-last depth of the inputs: the cycle uses the newest before t0
MAX_TAKEN = 2 * INPUT_QUEUE_DEPTH  # taken per input and cycle: the queue and as many again (a flood waits)
LOCKSTEP_POLL_S = 0.0002  # sim time: poll period of the wait for an awaited skeleton frame (wall)
# Real time: SCHED_FIFO priority of the executor thread, which runs the cycle (issue 16, "stops on time
# under load"): 19, one below the simulated robot's 1 kHz thread (cell.yaml sim realtime_priority 20) so the
# robot's loop comes first; 0 = the normal scheduler. Not in sim time (the lockstep waits for every cycle).
REALTIME_PRIORITY_PARAMETER = (
    "realtime_priority",
    19,
    "real time: SCHED_FIFO priority of the cycle; 0 = none",
)
# /ssm/markers every this many cycles (issue 16): visualization only (Foxglove and RViz draw at display
# rate; 10 Hz at the 20 Hz cycle is smooth), and building and publishing about 90 markers was a quarter of
# the node's time in a sim-time cell. Every cycle that publishes a stop sends them too.
MARKER_EVERY_PARAMETER = (
    "marker_every_cycles",
    2,
    "cycles between two /ssm/markers (visualization; 1 = every cycle)",
)


def _take_raw(sub) -> list[bytes]:
    """At most ``MAX_TAKEN`` serialized samples queued on the raw subscription ``sub``: a flood of
    messages arriving while the cycle takes them must not hold the cycle."""
    out: list[bytes] = []
    with sub.handle:
        while len(out) < MAX_TAKEN and (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
            out.append(taken[0])
    return out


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
    """Thin ROS shell of ``ssm_supervisor.supervisor.Supervisor`` (module docstring)."""

    def __init__(self, file_given: bool = True) -> None:
        super().__init__(NODE_NAME)
        self.params = self._declare_and_read_parameters(file_given)
        self._frame_trigger = frame_trigger(self.params.timing, self.get_parameter("use_sim_time").value)
        self.supervisor = Supervisor(self.params)
        self._joints = self.supervisor.model.joint_names  # the robot description's order
        self._warn_unmapped_capsules()
        t_r = self.params.timing.reaction_time_s
        self.get_logger().info(
            f"approach {self.params.approach} (strategy {self.params.strategy_name}), "
            f"t_r {t_r:.3f} s, rate {self.params.timing.rate_hz:.1f} Hz"
        )
        # the newest usable sample of each input and the samples waiting for a cycle (``input_buffer``)
        self.inputs = InputBuffer(self.params.timing.period_s)
        self._last_warn = {}
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # Inputs keep their latest few samples; the cycle uses the newest one stamped before its t0. The 1 kHz
        # joint states and the 100 Hz reference are polled (PolledCallbackGroup, taken serialized by the cycle,
        # which converts only the sample it uses); the skeletons (and Approach 4's preview) are converted in
        # their callbacks, off the cycle's critical path.
        latest = QoSProfile(depth=INPUT_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._polled_subs = {  # input name -> (topic, subscription, convert of the sample used)
            name: (topic, self.create_subscription(msg_type, topic, lambda _: None, latest,
                                                   callback_group=PolledCallbackGroup(), raw=True), convert)
            for name, msg_type, topic, convert in (
                (JOINT_STATES, JointState, topics.JOINT_STATES, self._joint_state_sample),
                (REFERENCE, JointTrajectory, topics.REFERENCE, self._reference_sample),
            )
        }  # fmt: skip
        # Every input is taken serialized (raw) and checked (``input_checks``) before it is deserialized: a
        # message over the limits costs the callback a few length words, and an undecodable one is this
        # node's error on its own topic (a take that deserializes drops it silently in the DDS layer and
        # leaves its error text behind for the next unrelated rclpy error: the old "sample of
        # /joint_states dropped: ... Skeletons_").
        self._limits = input_limits(self)
        self.scaling = self.params.speed_override
        self._spun_subs = {  # input name (``input_buffer``) -> (topic, subscription, convert)
            name: (topic, self.create_subscription(msg_type, topic,
                                                   lambda m, n=name: self._on_spun(n, m), latest, raw=True),
                   convert)
            for name, msg_type, topic, convert in (
                (SKELETONS, Skeletons, topics.SKELETONS, self._skeleton_sample),
                # Approach 4 only: the executor's plan for the candidates (``path_preview_msg``)
                (PREVIEW, ScalingPreview, topics.SCALING_PREVIEW, self._preview_sample),
            )
            if name != PREVIEW or self.scaling
        }  # fmt: skip
        self._last_status_t0: float | None = None  # t0 of the last status published (Approach 4's preview)
        self._preview_gave_up_at = -math.inf  # newest preview status when the sim-time wait last gave up
        self.status_pub = self.create_publisher(SafetyStatus, topics.SAFETY_STATUS, reliable)
        self.stop_pub = self.create_publisher(JointTrajectory, topics.STOP_TRAJECTORY, reliable)
        self._stop_encoder = TrajectoryEncoder(self.supervisor.model.joint_names, topics.BASE_FRAME)
        self.marker_pub = self.create_publisher(MarkerArray, topics.SSM_MARKERS, 10)
        latched = QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )  # issue 14: the override is latched, so a late subscriber has the current value at once
        self.override_pub = self.create_publisher(Float64, topics.SPEED_OVERRIDE, latched)
        self._cycle_timer = self.create_timer(self.params.timing.period_s, self._on_cycle)
        # The cycle budget is a deadline on the node clock: wall time in real time. In sim time the node clock
        # does not move during a cycle (it follows /clock between callbacks), so the budget is not enforced
        # there: in a lockstep cell the simulated robot waits for every cycle (panda_sim_bridge README).
        sim_time = bool(self.get_parameter("use_sim_time").value)
        self._budget_clock = (
            (lambda: self.get_clock().now().nanoseconds * 1e-9) if sim_time else time.perf_counter
        )
        self._lockstep = SkeletonLockstep(lockstep_parameters(self)) if sim_time else None
        self._marker_every = self._declare_marker_every()
        self._cycles = 0
        if not sim_time:
            self._set_realtime_priority()
        gc.freeze()  # what exists now is never collected: shorter collector pauses inside the cycles

    def _declare_marker_every(self) -> int:
        name, default, text = MARKER_EVERY_PARAMETER
        every = self.declare_parameter(name, default, ParameterDescriptor(description=text)).value
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ParameterError(f"{name}: expected an integer >= 1, got {every!r}")
        return every

    def _set_realtime_priority(self) -> None:
        """SCHED_FIFO for this thread (the executor's, which runs the cycle) where the OS allows it, and one
        step lower for the DDS threads that deliver the inputs and send the stop (``ssm_common.realtime``);
        a log line either way. The cycle sleeps between its 20 Hz timer calls, so it cannot starve the
        machine."""
        name, default, text = REALTIME_PRIORITY_PARAMETER
        priority = self.declare_parameter(name, default, ParameterDescriptor(description=text)).value
        if not isinstance(priority, int) or not 0 <= priority <= 99:
            raise ParameterError(f"{name}: expected an integer in [0, 99], got {priority!r}")
        if priority == 0 or not hasattr(os, "sched_setscheduler"):
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            self.get_logger().info(f"cycle thread: SCHED_FIFO priority {priority}")
        except OSError as exc:
            self.get_logger().warning(f"no realtime priority for the cycle ({exc}): the normal scheduler")
            return
        # the DDS threads below the cycle: they hand it its inputs (ssm_common.realtime)
        dds_priority = max(priority - 1, 1)
        raise_dds_threads_logged(dds_priority, self.get_logger())

    # ----- parameters ---------------------------------------------------------------------------------
    def _declare_and_read_parameters(self, file_given: bool):
        """Declare every supervisor parameter typed (``params_node``): no defaults; without a parameter
        file the packaged optimal.yaml (the one home of the numbers) gives the values not set by -p."""
        packaged = None if file_given else (lambda: read_params_section(packaged_params_file(), NODE_NAME))
        kinds = {spec.name: spec.kind for spec in parameter_specs()}
        return from_ros_parameters(declare_parameters(self, kinds, packaged_notes(), packaged))

    # ----- inputs (never raise) -----------------------------------------------------------------------
    # Each converter turns a serialized message (``_checked_message``) into an ``input_buffer`` sample.
    def _joint_state_sample(self, data: bytes) -> JointStateSample:
        stamp = header_stamp_s(data)
        try:
            q, dq = joint_state_arrays(
                checked_message(data, JointState, input_checks.joint_state_error, self._limits), self._joints
            )
            return JointStateSample(stamp, q, dq)
        except Exception as exc:  # a bad message is an input fault (the core's reason), not a crash
            return JointStateSample(stamp, error=str(exc))

    def _reference_sample(self, data: bytes) -> ReferenceSample:
        try:
            return ReferenceSample(self._reference_window(data))
        except Exception as exc:
            return ReferenceSample(None, f"reference window ignored: {exc}")

    def _reference_window(self, data: bytes) -> ReferenceWindow:
        """The checked window: read in one numpy pass (``reference.window_from_cdr``: the executor's layout,
        a tenth of the cost of deserializing), or deserialized when its layout is another (efforts, ...)."""
        reason = input_checks.reference_error(data, self._limits)
        if reason:
            raise ValueError(reason)
        try:
            return window_from_cdr(data, self._joints)
        except CdrError:
            return reference_window(
                checked_message(data, JointTrajectory, lambda *_: "", self._limits), self._joints
            )

    def _skeleton_sample(self, data: bytes) -> SkeletonSample:
        stamp = header_stamp_s(data)
        try:
            msg = checked_message(data, Skeletons, input_checks.skeletons_error, self._limits)
            wrong_frame = input_checks.frame_error(msg.header.frame_id)
            if wrong_frame:  # keypoints in another frame: not compared with the robot (cycle: a fault)
                raise ValueError(wrong_frame)
            kp, conf, ids, bound = skeleton_arrays(msg)
            return SkeletonSample(stamp, kp, conf, ids, position_uncertainty_m=bound)
        except (SkeletonError, ValueError, TypeError) as exc:
            return SkeletonSample(stamp, error=str(exc))

    def _preview_sample(self, data: bytes) -> path_preview_msg.PreviewSample:
        stamp = header_stamp_s(data)
        try:
            m = checked_message(data, ScalingPreview, input_checks.scaling_preview_error, self._limits)

            def fields(t):
                return (t.t_start_s, t.s_start_s, t.coeffs, t.duration_s, t.target)

            return path_preview_msg.preview_sample(
                stamp, bool(m.running), stamp_to_s(m.status_stamp), fields(m.schedule),
                fields(m.previous) if m.has_previous else None, m.s, m.q, m.dq_ds, m.d2q_ds2, bool(m.path_ends),
                len(self._joints),
            )  # fmt: skip
        except Exception as exc:  # a bad message: no preview (Approach 4 decides as Approach 1), with why
            return path_preview_msg.PreviewSample(stamp, error=f"scaling preview ignored: {exc}")

    def _on_spun(self, name: str, data: bytes) -> None:
        """Subscription callback of a spun input; with the frame trigger, a new skeleton frame runs a cycle."""
        self._spun_sample(name, data)
        newest, used = self.inputs.newest_skeleton_stamp_s(), self.inputs.skeleton_stamp_s
        if name == SKELETONS and self._frame_trigger and self._frame_trigger.new_frame(newest, used):
            self._on_cycle()

    def _spun_sample(self, name: str, data: bytes) -> None:
        """Executor callback of the reference and the skeletons (serialized): convert now, keep for the
        cycle."""
        try:
            if name == SKELETONS and self._lockstep is not None:
                self._lockstep.on_frame()
            self.inputs.add(name, header_stamp_s(data), self._spun_subs[name][2](data))
        except Exception as exc:  # never raise from a callback: the input ages into a fault
            topic = self._spun_subs[name][0]
            self._warn(f"convert {topic}", f"sample of {topic} dropped: {exc}")

    # ----- the cycle ----------------------------------------------------------------------------------
    def _take_newest_inputs(self, t0_s: float) -> None:
        """Install, for each input, the newest sample stamped before t0 (``InputBuffer.select``); one
        stamped at t0 or later waits for the next cycle. The joint states and the reference are taken here
        (serialized; only the one used is converted); the others were converted by their callbacks, or are
        taken here if they arrived after the executor's last pass (it runs a ready timer before ready
        subscriptions).

        In real time every sample is stamped before t0 (it was captured before it was sent). A sample that
        cannot be taken or converted is dropped with a warning: its input then ages into a fault."""
        try:
            for name, (_, sub, _) in self._polled_subs.items():
                self.inputs.extend(name, ((header_stamp_s(d), d) for d in _take_raw(sub)))
            # what arrived for the spun inputs but the executor has not run yet (it runs a ready timer first)
            for name in self._spun_subs:
                self._take_queued(name)
            if self._lockstep is not None:
                self._await_lockstep_skeleton(t0_s)
                if self.scaling:
                    self._await_lockstep_preview()
        except Exception as exc:
            if self.context.ok():
                self._warn("take inputs", f"inputs not taken: {exc}")
        for name, sample in self.inputs.select(t0_s).items():
            try:
                if name in self._polled_subs:  # polled: only the sample used is checked and converted
                    sample = self._polled_subs[name][2](sample)
                self.inputs.install(sample)
                if name == REFERENCE and sample.error:
                    self._warn("reference", sample.error)
            except Exception as exc:
                if self.context.ok():
                    topic = (self._polled_subs.get(name) or self._spun_subs[name])[0]
                    self._warn(f"use {topic}", f"sample of {topic} dropped: {exc}")

    def _take_queued(self, name: str) -> None:
        """Take and convert what the subscription of a spun input has queued (``_spun_sample``)."""
        _, sub, _ = self._spun_subs[name]
        for data in _take_raw(sub):
            self._spun_sample(name, data)

    def _await_lockstep_skeleton(self, t0_s: float) -> None:
        """Sim time, lockstep: poll for the skeleton frame the simulated robot waited for, as
        ``input_buffer.SkeletonLockstep`` decides (wall clock, at most lockstep_timeout_s)."""
        lockstep, start = self._lockstep, time.monotonic()
        while True:
            decision = lockstep.decide(
                t0_s,
                self.inputs.newest_skeleton_stamp_s(),
                self.inputs.has_skeletons(),
                time.monotonic() - start,
            )
            if decision == TAKE:
                return
            if decision == GIVE_UP:
                self._warn(
                    "lockstep",
                    f"lockstep: no skeleton frame of t >= {lockstep.wanted_s(t0_s):.3f} s within"
                    f" {lockstep.params.timeout_s:.1f} s",
                )
                return
            time.sleep(LOCKSTEP_POLL_S)
            self._take_queued(SKELETONS)

    def _await_lockstep_preview(self) -> None:
        """Sim time, lockstep, Approach 4: poll for the scaling preview that includes the last status
        (``input_buffer.preview_wait``; wall clock, at most lockstep_timeout_s). After a wait that gave up, no
        more waits until a preview with a newer status comes (a robot that stopped publishing must not slow
        every cycle down)."""
        if self.inputs.newest_preview_status_s() <= self._preview_gave_up_at:
            return
        start = time.monotonic()
        while True:
            decision = preview_wait(
                self._last_status_t0,
                self.inputs.newest_preview_status_s(),
                self.inputs.preview is not None or bool(self.inputs.pending[PREVIEW]),
                time.monotonic() - start,
                self._lockstep.params.timeout_s,
            )
            if decision == TAKE:
                return
            if decision == GIVE_UP:
                self._preview_gave_up_at = self.inputs.newest_preview_status_s()
                self._warn("lockstep preview", "lockstep: no scaling preview with the last status")
                return
            time.sleep(LOCKSTEP_POLL_S)
            self._take_queued(PREVIEW)

    def _cycle_inputs(self, t0_s: float):
        """The cycle's inputs (``InputBuffer.cycle_inputs``); for Approach 4 with the scaling preview, or
        None with a warning saying why (stale, missing, malformed: Approach 4 decides as Approach 1)."""
        inputs = self.inputs.cycle_inputs(t0_s, preview=self.scaling, last_status_s=self._last_status_t0)
        if self.inputs.preview_problem:
            self._warn("preview", self.inputs.preview_problem)
        return inputs

    def _on_cycle(self) -> None:
        wall_start = time.perf_counter()
        try:
            t0 = self.get_clock().now().nanoseconds * 1e-9
            self._take_newest_inputs(t0)
            out = self.supervisor.step(self._cycle_inputs(t0), clock=self._budget_clock)
            reaction_ms = float("nan")
            if out.stop_requested and out.result.stop_trajectory is not None:
                self.stop_pub.publish(stop_trajectory_bytes(out.result, self._stop_encoder))
                if self.inputs.skeleton_stamp_s is not None:
                    reaction_ms = (
                        self.get_clock().now().nanoseconds * 1e-9 - self.inputs.skeleton_stamp_s
                    ) * 1e3
            cycle_ms = (time.perf_counter() - wall_start) * 1e3
            self.status_pub.publish(self._status(out, t0, reaction_ms, cycle_ms))
            self._last_status_t0 = t0
            if self._frame_trigger is not None:  # the next cycle without a frame: T from this one
                self._cycle_timer.reset()
            if self.params.speed_override:  # every cycle (20 Hz); Approaches 1-3 send none
                self.override_pub.publish(Float64(data=float(out.speed_override)))
            if self._cycles % self._marker_every == 0 or out.stop_requested:
                self.marker_pub.publish(cycle_markers(out, t0, self.params.approach))
            self._cycles += 1
            if self.inputs.joint_state_error:
                self._warn("joint_state", f"malformed joint state: {self.inputs.joint_state_error}")
            if out.state_name == "fault":
                self._warn("fault", f"fault: {out.result.reason}")
        except Exception as exc:
            if self.context.ok():  # not the end of a shutdown (Ctrl-C while a cycle ran)
                self.get_logger().error(f"supervisor cycle failed: {type(exc).__name__}: {exc}")

    def _warn_unmapped_capsules(self) -> None:
        """Approach 5: a human capsule the limits file maps to no body region is held to no contact while the
        robot moves (as the head); said once at start-up (``body_regions``)."""
        if self.params.approach != "pfl_scaling":
            return
        limits = capsule_limits(self.params.contact, float(self.supervisor.model.moving_mass_kg))
        if limits.unmapped:
            self.get_logger().warning(
                f"{self.params.contact.limits_path}: no body region for the human capsule(s) "
                f"{', '.join(limits.unmapped)}: no contact allowed with them while the robot moves (as the head)"
            )
        speeds = ", ".join(f"{n} {v:.3f}" for n, v in zip(limits.names, limits.speed_m_s, strict=True))
        self.get_logger().info(
            f"Approach 5: permissible speeds [m/s] {speeds} (m_R {limits.robot_mass_kg:.2f} kg)"
        )

    def _status(self, out: StepOutput, t0_s: float, reaction_ms: float, cycle_ms: float) -> SafetyStatus:
        p = self.params
        budget_ms = p.timing.reaction_time_s * 1e3
        exceeded = bool(np.isfinite(reaction_ms) and reaction_ms > budget_ms)
        if exceeded:
            self._warn(
                "reaction", f"stop published {reaction_ms:.1f} ms after the skeleton (t_r {budget_ms:.0f} ms)"
            )
        return safety_status(out, p, t0_s, reaction_ms, cycle_ms, exceeded)

    def _warn(self, key: str, text: str) -> None:
        """A warning at most every WARN_THROTTLE_S per key (wall time)."""
        now = time.monotonic()
        if now - self._last_warn.get(key, -math.inf) >= WARN_THROTTLE_S:
            self._last_warn[key] = now
            self.get_logger().warning(text)


HELP = """usage: supervisor [--help] [--ros-args [--params-file FILE] [-p name:=value ...]]

The 20 Hz SSM supervisory controller (ssm_supervisor). Every parameter below is typed; without a
parameter file the packaged {packaged} gives them all (Approach 1); the parameter files given must hold every
one: a complete file of ssm_bringup/config (optimal.yaml, linear_search.yaml, static.yaml, speed_scaling.yaml,
pfl_scaling.yaml, generated by ssm-params), or the layers supervisor_common.yaml then approaches/<name>.yaml
as two --params-file (ROS 2 merges them in order).
Sim time only: lockstep_skeleton_lag_s (default 0.0 = off), lockstep_timeout_s (1.0 s).
Real time only: realtime_priority (SCHED_FIFO of the cycle, default 19; 0 = none). Both:
marker_every_cycles (/ssm/markers every this many cycles and with every stop, default 2).

topics: subscribes {js}, {ref}, {sk} (speed_scaling, pfl_scaling: also {pv}); publishes {st}, {stop}, {mk}

parameters:
{params}
"""


def packaged_notes() -> dict[str, str]:
    """{name: source and meaning} of every parameter: the comments of the packaged optimal.yaml (the help
    text of the ROS parameters and of ``--help``); empty if the file is not found."""
    try:
        return parameter_notes(packaged_params_file())
    except (ParameterError, OSError):
        return {}


def _packaged_name() -> str:
    try:
        return str(packaged_params_file())
    except ParameterError as exc:
        return f"optimal.yaml (not found: {exc})"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    user_args = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in user_args or "--help" in user_args:
        notes = packaged_notes()
        print(
            HELP.format(
                js=topics.JOINT_STATES,
                ref=topics.REFERENCE,
                sk=topics.SKELETONS,
                pv=topics.SCALING_PREVIEW,
                st=topics.SAFETY_STATUS,
                stop=topics.STOP_TRAJECTORY,
                mk=topics.SSM_MARKERS,
                params="\n".join(
                    f"  {s.name:34s} {s.kind:13s} {notes.get(s.name, '')}" for s in parameter_specs()
                ),
                packaged=_packaged_name(),
            )  # fmt: skip
        )
        return 0
    return run_node(
        "supervisor",
        argv,
        lambda: SupervisorNode(file_given=params_file_given(argv)),
        rclpy.spin,
        start_failures=[
            (ParameterError, lambda exc: f"invalid parameters: {exc}"),
            (DescriptionError, lambda exc: f"bad robot description: {exc}"),  # its file and field
        ],
        failures=[(ParameterError, lambda exc: f"invalid parameters: {exc}")],
    )


if __name__ == "__main__":
    raise SystemExit(main())
