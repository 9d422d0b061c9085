"""ROS 2 node ``replay``: plays a recorded bag back on its topics, with its timing.

Messages are published as the serialized bytes stored in the bag (rclpy ``Publisher.publish`` accepts
``bytes`` and sends them with ``publish_raw``), in log-time order, at the recorded spacing divided by
``rate``. A topic filter and remappings select what is played, so a supervisor can be re-run on recorded human
data: ``replay --ros-args -p bag:=BAG -p topics:=[/human/skeletons]`` feeds a live cell with the recorded
skeletons only.

Stamps: a live cell rejects stale inputs, so by default (``restamp: all`` unless ``publish_clock``) every
``std_msgs/Header`` stamp in a replayed message is set to the node's current time (deserialise, set,
serialise; cheap at camera rate); ``restamp: header`` only patches the leading header's 8 stamp bytes (no
deserialisation); ``restamp: none`` keeps the recorded stamps, which is right when ``publish_clock`` replays
the recorded time on ``/clock`` for nodes with ``use_sim_time``.

Parameters: ``logger_params.ReplayParams`` (``replay --help``), their values in the packaged
``data/replay.yaml`` unless a params file is given, which must then give every one (``node_params``):
``bag`` (folder or .mcap, required: without it the node exits 2 naming it), ``rate`` (1.0), ``topics``
([] = all), ``remap`` (["/from:/to", ...]), ``publish_clock`` (false), ``clock_rate_hz`` (100), ``restamp``
(``all``, ``header``, ``none``, or ``auto``, the default: ``none`` with ``publish_clock``, else ``all``),
``loop`` (false), ``start_delay_s`` (0.5 s for subscribers to match), ``follow_clock`` (false: with
``use_sim_time``, publish each message when the node's clock, driven by a live cell's /clock, reaches the
message's publish time (its header stamp), stamps kept: a recorded sim-time run's skeletons replayed into a
fresh sim-time cell arrive at the same cell times), ``wait_subscribers`` (0: also wait, up to
``wait_timeout_s`` = 10 s, until every publisher has that many subscribers), ``qos_depth`` (100). Remap
topics with the usual ``--ros-args -r /from:=/to`` (it applies to the replay's publishers) or the ``remap``
parameter (``["/from:/to"]``; ``:=`` does not parse inside a parameter value). A missing or invalid
parameter, or a bag that cannot be read: one line, exit status 2. Errors while publishing are logged and
counted, never raised. At the end the node stays until the subscribers of the reliable topics have
acknowledged every sample (at most ``wait_timeout_s``): exiting at once lost the last samples of a subscriber
on a loaded machine (``make test-load``).
"""

from __future__ import annotations

import sys
import threading
import time

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from ssm_common.cdr import set_stamp, stamp_ns
from ssm_common.node_main import one_line, run_node_until_signal
from ssm_common.node_params import ParameterError, declare_parameters, help_lines, load, wants_help
from ssm_common.ros_time import ns_to_sec_nanosec

from .bag_reader import BagError, RawMessage, iter_raw_messages, topic_qos_profiles
from .logger_params import REPLAY_NODE, ReplayParams, listed, parse_remaps, replay_file
from .recorder_node import message_class


def replay_qos(profiles: list[dict], depth: int) -> QoSProfile:
    """QoS offered to subscribers: the recorded reliability/durability when all publishers agreed."""
    reliabilities = {p.get("reliability") for p in profiles}
    durabilities = {p.get("durability") for p in profiles}
    best_effort = reliabilities == {"best_effort"}
    transient = durabilities == {"transient_local"}
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
    )


def _restamp_all(message, stamp) -> None:
    """Set the stamp of every std_msgs/Header inside a message (recursively, sequences included)."""
    for name, type_name in message.get_fields_and_field_types().items():
        if "/" not in type_name:
            continue  # primitives, strings, sequences of primitives
        value = getattr(message, name)
        if type_name == "std_msgs/Header":
            value.stamp = stamp
        elif type_name.startswith("sequence<") or type_name.endswith("]"):
            for item in value:
                _restamp_all(item, stamp)
        else:
            _restamp_all(value, stamp)


class ReplayNode(Node):
    """Publishes the messages of a bag (see module docstring)."""

    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__(REPLAY_NODE)
        self.params = p = declare_parameters(self, ReplayParams, replay_file(), REPLAY_NODE, argv)
        self.bag = p.bag
        self.rate = p.rate
        self.topics = listed(p.topics)
        self.remaps = parse_remaps(listed(p.remap))
        self.publish_clock = p.publish_clock
        self.clock_rate_hz = p.clock_rate_hz
        self.restamp = p.restamp_mode
        self.loop = p.loop
        self.start_delay_s = p.start_delay_s
        self.wait_subscribers = p.wait_subscribers
        self.wait_timeout_s = p.wait_timeout_s
        self.qos_depth = p.qos_depth
        self.follow_clock = p.follow_clock
        self.messages: list[RawMessage] = list(iter_raw_messages(self.bag, self.topics or None))
        if not self.messages:
            raise BagError(f"{self.bag}: nothing to replay for topics {self.topics or 'all'}")
        qos = topic_qos_profiles(self.bag)
        self.publishers_by_topic = {}
        self.classes = {}
        for message in self.messages:
            if message.topic in self.publishers_by_topic:
                continue
            msg_type = message_class(message.type_name)
            self.classes[message.topic] = msg_type
            self.publishers_by_topic[message.topic] = self.create_publisher(
                msg_type,
                self.remaps.get(message.topic, message.topic),
                replay_qos(qos.get(message.topic, []), self.qos_depth),
            )
        self.clock_publisher = None
        if self.publish_clock:
            from rosgraph_msgs.msg import Clock

            self.clock_publisher = self.create_publisher(Clock, "/clock", 10)
            self.clock_type = Clock
        self.published = {topic: 0 for topic in self.publishers_by_topic}
        self.errors = 0
        self.get_logger().info(
            f"replaying {len(self.messages)} messages of {sorted(self.publishers_by_topic)} from {self.bag} "
            f"at {self.rate}x (restamp={self.restamp}, clock={self.publish_clock})"
        )

    def payload(self, message: RawMessage) -> bytes:
        if self.restamp == "none":
            return message.data
        now = self.get_clock().now()
        if self.restamp == "header":
            return (
                set_stamp(message.data, now.nanoseconds)
                if stamp_ns(message.data) is not None
                else message.data
            )
        decoded = deserialize_message(message.data, self.classes[message.topic])
        _restamp_all(decoded, now.to_msg())
        return serialize_message(decoded)

    def publish(self, message: RawMessage) -> None:
        try:
            self.publishers_by_topic[message.topic].publish(self.payload(message))
            self.published[message.topic] += 1
        except Exception as err:  # never let one message stop the replay
            self.errors += 1
            if self.errors <= 5:
                self.get_logger().error(f"publishing {message.topic} failed: {err}")

    def wait_for_acks(self, timeout_s: float) -> None:
        """Stay until the subscribers of the reliable topics acknowledged every sample published (at most
        ``timeout_s`` in all): a replay that exits at once takes its unacknowledged samples with it, and a
        subscriber on a loaded machine then misses the last ones."""
        deadline = time.monotonic() + timeout_s
        pending = []
        for topic, publisher in self.publishers_by_topic.items():
            remaining_ns = max(int((deadline - time.monotonic()) * 1e9), 0)
            if not publisher.wait_for_all_acked(Duration(nanoseconds=remaining_ns)):
                pending.append(topic)
        if pending:
            self.get_logger().warning(f"not acknowledged within {timeout_s:.1f} s: {pending}")

    def publish_clock_at(self, t_ns: int) -> None:
        msg = self.clock_type()
        msg.clock.sec, msg.clock.nanosec = ns_to_sec_nanosec(t_ns)
        self.clock_publisher.publish(msg)

    def play_on_clock(self, stop: threading.Event, spin) -> None:
        """``follow_clock``: publish each message once the node clock reaches its publish time. Woken by
        each /clock message (``spin`` blocks until a callback ran), not by polling: a busy replay node is
        the first one the scheduler of a loaded machine holds back."""
        index = 0
        while index < len(self.messages) and not stop.is_set():
            now_ns = self.get_clock().now().nanoseconds
            while index < len(self.messages) and self.messages[index].publish_time_ns <= now_ns:
                self.publish(self.messages[index])
                index += 1
            spin(0.05)
        self.get_logger().info(f"replay finished: {self.published} published, {self.errors} errors")

    def play(self, stop: threading.Event, spin) -> None:
        """Publish every message at its time (wall clock, scaled by rate) until done or stopped."""
        if self.follow_clock:
            self.play_on_clock(stop, spin)
            return
        t_bag0 = self.messages[0].log_time_ns
        while not stop.is_set():
            wall0 = time.monotonic()
            next_clock = wall0
            index = 0
            while index < len(self.messages) and not stop.is_set():
                playback_ns = t_bag0 + int((time.monotonic() - wall0) * self.rate * 1e9)
                while index < len(self.messages) and self.messages[index].log_time_ns <= playback_ns:
                    self.publish(self.messages[index])
                    index += 1
                now = time.monotonic()
                if self.clock_publisher is not None and now >= next_clock:
                    self.publish_clock_at(playback_ns)
                    next_clock = now + 1.0 / self.clock_rate_hz
                spin(0.0)
                if index < len(self.messages):
                    due = wall0 + (self.messages[index].log_time_ns - t_bag0) / (self.rate * 1e9)
                    wake = min(due, next_clock) if self.clock_publisher is not None else due
                    time.sleep(min(max(wake - time.monotonic(), 0.0), 0.05))
            if not self.loop:
                break
        self.get_logger().info(f"replay finished: {self.published} published, {self.errors} errors")


HELP = """usage: replay [--help] --ros-args -p bag:=BAG [--params-file FILE] [-p name:=value ...]

Plays a recorded bag back on its topics, with its timing (fluency_logger). Without a params file the
defaults below are used (data/replay.yaml) and only bag is needed; a params file must give them all.

parameters (name, type, default, meaning):
{params}
"""


def main(args=None) -> int:
    """Entry point ``replay``: 0 once the bag is played (or on SIGINT/SIGTERM); 2 on a missing or invalid
    parameter or a bag that cannot be read."""
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        defaults = load(ReplayParams, replay_file(), REPLAY_NODE, check=False)
        print(HELP.format(params="\n".join(help_lines(ReplayParams, defaults))))
        return 0

    def play(node: ReplayNode, stop: threading.Event) -> None:
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor()
        executor.add_node(node)
        deadline = time.monotonic() + node.start_delay_s
        wait_until = time.monotonic() + node.wait_timeout_s
        while not stop.is_set():
            now = time.monotonic()
            matched = all(
                p.get_subscription_count() >= node.wait_subscribers for p in node.publishers_by_topic.values()
            )
            if now >= deadline and (matched or now >= wait_until):
                break
            executor.spin_once(timeout_sec=0.05)
        node.play(stop, lambda timeout_s: executor.spin_once(timeout_sec=timeout_s))
        if not stop.is_set():
            node.wait_for_acks(node.wait_timeout_s)

    return run_node_until_signal(
        "replay",
        argv,
        lambda: ReplayNode(argv),
        play,
        failures=[
            (ParameterError, lambda err: f"invalid parameters: {err}"),
            ((BagError, ValueError, ImportError, AttributeError), one_line),
        ],
    )


if __name__ == "__main__":
    raise SystemExit(main())
