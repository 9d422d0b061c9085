"""ROS 2 node ``recorder``: records the cell's topics, as serialized bytes, into a rosbag2-compatible bag.

Thin shell around :class:`fluency_logger.bag_writer.BagWriter`: every topic in ``topics`` (or, if that list is
empty, every topic it discovers, polling the graph every ``discovery_period_s``) gets a ``raw=True``
subscription whose QoS matches the publishers (reliable if all of them are, transient-local if all of them
are; keep-last ``qos_depth`` deep so that a 1 kHz topic survives a slow write). The callbacks only queue
each message with its receive time; one writer thread writes them in order (``write_queue``), so a slow
write never holds the executor, and logs a warning when a message waited more than ``lag_warning_s``.
Bytes go to the bag as they are, with the receive time as log time (the node clock when ``use_sim_time`` is set, else the system
clock). SIGINT and SIGTERM only set a flag; the main thread then stops the executor and closes the bag, so
the file always gets its summary. Run metadata (approach, participant, test, seed, parameters file, version)
is stored as an MCAP metadata record. At exit, messages per topic are logged.

Progress: every ``progress_period_s`` the recorder publishes ``~/progress`` (std_msgs/Header, stamp = the
header stamp of the newest message written on ``progress_topic``; not recorded; ``recorder_progress``). A
sim-time cell's robot waits for it (panda_sim_bridge ``lockstep_recorders``), so that a recorder on a loaded
machine falls behind by a bounded amount and its queues never overflow: nothing is lost however slow the
machine.

Parameters: ``logger_params.RecorderParams`` (name, type, meaning; ``recorder --help``), their values in the
packaged ``data/recorder.yaml`` (with the source of each) unless a params file is given, which must then give
every one (``node_params``): ``output`` (bag folder; '' = ``rosbag2_<date>-<time>``), ``topics`` ([] = all
discovered, minus ``exclude``), ``discovery_period_s``, ``qos_depth``, ``chunk_size_bytes``,
``flush_period_s``, ``progress_period_s``, ``progress_topic``, ``fsync``, ``executor`` (``events`` or
``single``), and the run metadata ``approach``, ``participant``, ``test``, ``seed``, ``software_version``,
``parameters_file`` (its text is stored). A missing or invalid parameter: one line naming it, exit status 2.
"""

from __future__ import annotations

import importlib
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from ssm_common.message_definitions import (
    STAMP_NONE,
    MessageDefinition,
    MessageDefinitionError,
    load_definition,
)
from ssm_common.node_main import run_node_until_signal
from ssm_common.node_params import ParameterError, declare_parameters, help_lines, load, wants_help
from ssm_common.ros_time import ns_to_sec_nanosec

from .bag_metadata import qos_profile
from .bag_writer import SOFTWARE_VERSION, BagWriteError, BagWriter
from .logger_params import RECORDER_NODE, RecorderParams, listed, recorder_file
from .recorder_progress import RecorderProgress
from .write_queue import WriteQueue

FINISH_TIMEOUT_S = 30.0  # proposed: the longest the queued messages may take to be written at the end
RUN_METADATA_KEYS = ("approach", "participant", "test", "seed", "software_version")


def message_class(type_name: str):
    """Python class of ``pkg/msg/Type`` (ImportError/AttributeError if the package is not installed)."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _duration_ns(value) -> int | None:
    try:
        return int(value.nanoseconds)
    except AttributeError:
        return None


def offered_profile(qos) -> dict:
    """A publisher's rclpy QoSProfile as a rosbag2 version-9 profile dict."""
    return qos_profile(
        history=qos.history.name.lower(),
        depth=qos.depth,
        reliability=qos.reliability.name.lower(),
        durability=qos.durability.name.lower(),
        deadline_ns=_duration_ns(qos.deadline),
        lifespan_ns=_duration_ns(qos.lifespan),
        liveliness=qos.liveliness.name.lower(),
        liveliness_lease_duration_ns=_duration_ns(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions,
    )


def subscription_qos(publisher_qos: list, depth: int) -> QoSProfile:
    """Requested QoS compatible with every publisher (rosbag2's rule: reliable/transient only if all are)."""
    reliable = bool(publisher_qos) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)
    transient = bool(publisher_qos) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in publisher_qos
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
    )


class RecorderNode(Node):
    """Subscribes raw and writes to a :class:`BagWriter` (see module docstring)."""

    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__(RECORDER_NODE)
        self.params = p = declare_parameters(self, RecorderParams, recorder_file(), RECORDER_NODE, argv)
        stamp = datetime.now().strftime("%Y_%m_%d-%H_%M_%S")
        self.output = p.output or f"rosbag2_{stamp}"
        self.topics = listed(p.topics)
        self.exclude = set(listed(p.exclude))
        self.discovery_period_s = p.discovery_period_s
        self.qos_depth = p.qos_depth
        self.executor_kind = p.executor
        self.progress = RecorderProgress(int(p.progress_period_s * 1e9), p.progress_topic)
        metadata = {key: getattr(p, key) for key in RUN_METADATA_KEYS}
        metadata["software_version"] = metadata["software_version"] or f"fluency_logger {SOFTWARE_VERSION}"
        if p.parameters_file:
            try:
                metadata["parameters"] = Path(p.parameters_file).read_text(encoding="utf-8")
                metadata["parameters_file"] = p.parameters_file
            except OSError as err:
                self.get_logger().warning(f"cannot read parameters_file {p.parameters_file}: {err}")
        metadata["start_time_ns"] = str(time.time_ns())
        self.use_sim_time = bool(self.get_parameter("use_sim_time").value)
        self.bag = BagWriter(
            self.output,
            chunk_size_bytes=p.chunk_size_bytes,
            flush_period_s=p.flush_period_s,
            run_metadata={k: v for k, v in metadata.items() if v},
            fsync=p.fsync,
        )
        self.lock = threading.Lock()
        self.subscriptions_by_topic: dict[str, object] = {}
        self.failed_topics: set[str] = set()
        self.received: dict[str, int] = {}
        self.errors = 0
        self.closed = False
        self.progress_pub = None
        # the callbacks only queue; one writer thread writes (write_queue: a slow write never holds the takes)
        self.writes = WriteQueue(
            self.write_one, self.written, self.get_logger().warning, p.lag_warning_s, self.write_failed
        )
        if self.progress.period_ns > 0:
            self.progress_pub = self.create_publisher(
                Header, "~/progress", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            )
            self.exclude.add(self.progress_pub.topic_name)
            if p.progress_topic and not self.wanted(p.progress_topic):
                self.get_logger().warning(f"progress_topic {p.progress_topic} not recorded: no ~/progress")
        self.discover()
        # discovery and flushing on the steady clock: in sim time /clock may stand still (a lockstep cell holds
        # it at its start until every node is up), and new topics must be subscribed meanwhile
        self.timer = self.create_timer(
            self.discovery_period_s, self.on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.writes.start()
        self.get_logger().info(
            f"recording {'all topics' if not self.topics else self.topics} to {self.bag.folder}"
        )

    # -- discovery ----------------------------------------------------------------------------------------
    def wanted(self, topic: str) -> bool:
        if topic in self.exclude:
            return False
        return topic in self.topics if self.topics else True

    def discover(self) -> None:
        """Subscribe to every wanted topic that has appeared in the graph since the last call."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or topic in self.failed_topics or not self.wanted(topic):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"{topic} has {len(types)} types {types}: not recorded")
                self.failed_topics.add(topic)
                continue
            if not self.get_publishers_info_by_topic(topic):
                continue  # only subscribers so far: wait for a publisher, whose QoS the subscription matches
            self.subscribe(topic, types[0])

    def subscribe(self, topic: str, type_name: str) -> None:
        try:
            msg_type = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as err:
            self.get_logger().warning(f"{topic}: type {type_name} not importable ({err}); not recorded")
            self.failed_topics.add(topic)
            return
        try:
            definition = load_definition(type_name)
        except MessageDefinitionError as err:  # rosbag2 does the same: record with an empty definition
            self.get_logger().warning(f"{topic}: {err}; recording with an empty schema")
            definition = MessageDefinition(type_name, "", "", STAMP_NONE)
        publishers = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        with self.lock:
            if self.closed:
                return
            channel_id = self.bag.add_topic(
                topic, type_name, [offered_profile(q) for q in publishers], definition
            )
        self.received[topic] = 0
        self.progress.subscribed(topic, channel_id)
        qos = subscription_qos(publishers, self.qos_depth)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_type,
            topic,
            lambda data, ch=channel_id, name=topic: self.on_message(ch, name, data),
            qos,
            raw=True,
        )
        self.get_logger().info(f"recording {topic} [{type_name}] ({qos.reliability.name.lower()})")

    # -- callbacks (never raise) --------------------------------------------------------------------------
    def now_ns(self) -> int:
        return self.get_clock().now().nanoseconds if self.use_sim_time else time.time_ns()

    def on_message(self, channel_id: int, topic: str, data: bytes) -> None:
        """A subscription's raw message: stamped with its receive time and queued for the writer thread."""
        try:
            self.writes.put(channel_id, data, self.now_ns())
            self.received[topic] += 1
        except Exception as err:  # a callback must never raise: count and report
            self.write_failed(err)

    # -- the writer thread (write_queue) -------------------------------------------------------------------
    def write_one(self, channel_id: int, data: bytes, receive_ns: int) -> None:
        with self.lock:
            if not self.closed:
                self.bag.write(channel_id, data, receive_ns)
                self.progress.wrote(channel_id, data)

    def written(self, receive_ns: int) -> None:
        """After a batch: ``~/progress``, when one is due (``recorder_progress``)."""
        if self.progress_pub is not None and (recorded_ns := self.progress.due(receive_ns)) is not None:
            self.publish_progress(recorded_ns)

    def write_failed(self, err: Exception) -> None:
        self.errors += 1
        if self.errors <= 5:
            self.get_logger().error(f"write failed: {err}")

    def publish_progress(self, recorded_ns: int) -> None:
        msg = Header()
        msg.stamp.sec, msg.stamp.nanosec = ns_to_sec_nanosec(recorded_ns)
        self.progress_pub.publish(msg)

    def on_timer(self) -> None:
        try:
            self.discover()
            with self.lock:
                if not self.closed:
                    self.bag.maybe_flush()
        except Exception as err:
            self.errors += 1
            self.get_logger().error(f"discovery/flush failed: {err}")

    # -- shutdown -----------------------------------------------------------------------------------------
    def finish(self) -> dict[str, int]:
        """Write what is queued, close the bag (summary, metadata.yaml) and log the message counts;
        idempotent."""
        if not self.writes.close(timeout_s=FINISH_TIMEOUT_S):
            self.get_logger().error(f"the writer did not finish within {FINISH_TIMEOUT_S:.0f} s")
        with self.lock:
            if self.closed:
                return self.bag.message_counts
            self.closed = True
            try:
                counts = self.bag.close()
            except (BagWriteError, OSError) as err:
                self.get_logger().error(f"closing the bag failed: {err}")
                counts = self.bag.message_counts
        total = sum(counts.values())
        lines = [f"  {topic}: {n}" for topic, n in sorted(counts.items())]
        self.get_logger().info(
            f"bag {self.bag.folder} closed: {total} messages on {len(counts)} topics, {self.errors} errors\n"
            + "\n".join(lines)
        )
        return counts


def _make_executor(kind: str):
    if kind == "events":
        try:
            from rclpy.experimental.events_executor import EventsExecutor

            return EventsExecutor()
        except ImportError:
            pass
    from rclpy.executors import SingleThreadedExecutor

    return SingleThreadedExecutor()


HELP = """usage: recorder [--help] [--ros-args [--params-file FILE] [-p name:=value ...]]

Records the cell's topics into a rosbag2-compatible MCAP bag until SIGINT/SIGTERM (fluency_logger).
Without a params file the defaults below are used (data/recorder.yaml); a params file must give them all.

parameters (name, type, default, meaning):
{params}
"""


def main(args=None) -> int:
    """Entry point ``recorder``: record until SIGINT/SIGTERM, then close the bag cleanly; exit status 2
    on a missing or invalid parameter or when the bag cannot be written (e.g. its folder is not empty)."""
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        defaults = load(RecorderParams, recorder_file(), RECORDER_NODE)
        print(HELP.format(params="\n".join(help_lines(RecorderParams, defaults))))
        return 0

    def record(node: RecorderNode, stop: threading.Event) -> None:
        executor = _make_executor(node.executor_kind)
        executor.add_node(node)
        # spin_once in the main thread: the signal handler runs between callbacks, and no cross-thread
        # executor shutdown is needed (EventsExecutor.shutdown from another thread can deadlock).
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)

    return run_node_until_signal(
        "recorder",
        argv,
        lambda: RecorderNode(argv),
        record,
        failures=[
            (ParameterError, lambda err: f"invalid parameters: {err}"),
            (BagWriteError, str),
        ],
        finish=RecorderNode.finish,
    )


if __name__ == "__main__":
    raise SystemExit(main())
