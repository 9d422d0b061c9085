"""What the recorder reports as recorded (its ``~/progress``), which a sim-time lockstep robot waits for.

The progress is the header stamp of the newest message written on ``progress_topic`` (the cell's densest
topic, the robot's own ``/joint_states``), at most every ``period_ns`` of it. Not the receive time: a
recorder's receive time is its node clock, and rclpy's ``/clock`` subscription (keep-last 1) takes the
newest clock at once, so when the executor falls behind the clock runs ahead of the messages still queued.
A ``make test-load`` cell showed it: the robot, told "recorded up to now", ran on while the recorder took
its messages up to 1.0 s late, which is the whole 1 s queue of /joint_states, and 91 of them were lost.
With the EventsExecutor every topic is taken in arrival order, so the densest one is as late as any.

``progress_topic`` = "" keeps the receive time of the newest message written (a recorder with no stamped
topic of its own to follow; it overstates the progress when the recorder falls behind). Pure: no rclpy.
"""

from __future__ import annotations

from ssm_common.cdr import stamp_ns


class RecorderProgress:
    """The progress to publish after each batch written (module docstring)."""

    def __init__(self, period_ns: int, progress_topic: str):
        self.period_ns = int(period_ns)
        self.topic = progress_topic
        self.channel_id: int | None = None
        self.recorded_ns: int | None = None  # newest stamp written on the topic
        self._next_ns = 0

    def subscribed(self, topic: str, channel_id: int) -> None:
        """A channel of the bag: the progress follows it if it is ``progress_topic``."""
        if self.topic and topic == self.topic:
            self.channel_id = channel_id

    def wrote(self, channel_id: int, data: bytes) -> None:
        """One message written (serialized bytes): its stamp if it is on the progress topic."""
        if channel_id == self.channel_id and (stamp := stamp_ns(data)) is not None:
            self.recorded_ns = stamp if self.recorded_ns is None else max(self.recorded_ns, stamp)

    def due(self, newest_receive_ns: int) -> int | None:
        """After a batch whose newest message was received at ``newest_receive_ns``: the instant to report
        as recorded, or None (nothing to report yet, or less than ``period_ns`` since the last report)."""
        recorded_ns = self.recorded_ns if self.topic else newest_receive_ns
        if recorded_ns is None or recorded_ns < self._next_ns:
            return None
        self._next_ns = recorded_ns + self.period_ns
        return recorded_ns
