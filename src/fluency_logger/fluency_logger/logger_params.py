"""Parameters of the ``recorder`` and ``replay`` nodes (pure: no rclpy, testable).

The pattern of every node (``node_params``): typed dataclasses without defaults, each field with its help
text; the values in the packaged files ``data/recorder.yaml`` and ``data/replay.yaml``, each with its source;
``validate()`` names the offending parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ssm_common.node_params import ParameterError, packaged_file, param

RECORDER_NODE = "recorder"
REPLAY_NODE = "replay"
EXECUTORS = ("events", "single")
RESTAMP_MODES = ("auto", "all", "header", "none")


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be > 0 and finite, got {value!r}")


def _at_least(name: str, value: float, low: float) -> None:
    if not (math.isfinite(value) and value >= low):
        raise ParameterError(f"{name} must be >= {low} and finite, got {value!r}")


def listed(values: tuple[str, ...]) -> list[str]:
    """A string-array parameter without its empty entries (a params file writes an empty list as [""])."""
    return [v for v in values if v]


@dataclass(frozen=True)
class RecorderParams:
    """The ``recorder`` node (``recorder_node``)."""

    output: str = param("bag folder to create (must not exist or be empty); '' = rosbag2_<date>-<time>")
    topics: tuple[str, ...] = param("topics to record; empty = every topic discovered (minus exclude)")
    exclude: tuple[str, ...] = param("topics never recorded")
    discovery_period_s: float = param("graph polling period for new topics [s]")
    qos_depth: int = param("subscription queue depth (messages)")
    chunk_size_bytes: int = param("MCAP chunk size, uncompressed [bytes]")
    flush_period_s: float = param("at most this much is lost on a crash [s]")
    lag_warning_s: float = param(
        "warn (log) when a message waited longer than this to be written: the recorder cannot keep up [s]"
    )
    progress_period_s: float = param("~/progress period, on the stamps of progress_topic [s]; 0 = none")
    progress_topic: str = param(
        "~/progress = the header stamp of the newest message written on this topic ('' = the receive time of"
        " the newest message written, which runs ahead when the recorder falls behind)"
    )
    fsync: bool = param("fsync after every flush (power-loss safety)")
    executor: str = param(f"rclpy executor: {' or '.join(EXECUTORS)}")
    approach: str = param("run metadata: approach", any_scalar=True)
    participant: str = param("run metadata: participant", any_scalar=True)
    test: str = param("run metadata: test", any_scalar=True)
    seed: str = param("run metadata: seed", any_scalar=True)
    software_version: str = param("run metadata: software version ('' = fluency_logger's)", any_scalar=True)
    parameters_file: str = param("a parameter file whose text is stored in the bag's metadata ('' = none)")

    def validate(self) -> None:
        _positive("discovery_period_s", self.discovery_period_s)
        if self.qos_depth < 1:
            raise ParameterError(f"qos_depth must be >= 1, got {self.qos_depth}")
        if self.chunk_size_bytes < 1:
            raise ParameterError(f"chunk_size_bytes must be >= 1, got {self.chunk_size_bytes}")
        _at_least("flush_period_s", self.flush_period_s, 0.0)
        _at_least("progress_period_s", self.progress_period_s, 0.0)
        _at_least("lag_warning_s", self.lag_warning_s, 0.0)
        if self.executor not in EXECUTORS:
            raise ParameterError(f"executor must be one of {EXECUTORS}, got {self.executor!r}")


@dataclass(frozen=True)
class ReplayParams:
    """The ``replay`` node (``replay_node``)."""

    bag: str = param("the bag to play: a folder or an .mcap file (required)")
    rate: float = param("playback speed: recorded spacing divided by this")
    topics: tuple[str, ...] = param("topics to play; empty = all")
    remap: tuple[str, ...] = param("topic remappings 'from:to' (':=' does not parse inside a parameter)")
    publish_clock: bool = param("publish the recorded time on /clock")
    clock_rate_hz: float = param("/clock rate with publish_clock [Hz]")
    restamp: str = param(
        "header stamps: all (every Header to now), header (the leading one), none (recorded); "
        "auto = none with publish_clock or follow_clock, else all"
    )
    loop: bool = param("start again at the end")
    start_delay_s: float = param("wait before the first message, for subscribers to match [s]")
    wait_subscribers: int = param("also wait until every publisher has this many subscribers (0 = no wait)")
    wait_timeout_s: float = param(
        "longest wait for wait_subscribers, and at the end for the acknowledgements of the reliable topics [s]"
    )
    qos_depth: int = param("publisher queue depth (messages)")
    follow_clock: bool = param(
        "with use_sim_time: publish each message when the node clock (a live cell's /clock) reaches its "
        "header stamp, stamps kept"
    )

    def validate(self) -> None:
        if not self.bag:
            raise ParameterError("bag: required (a bag folder or .mcap file), e.g. -p bag:=cell_bag")
        _positive("rate", self.rate)
        _positive("clock_rate_hz", self.clock_rate_hz)
        if self.restamp not in RESTAMP_MODES:
            raise ParameterError(f"restamp must be one of {RESTAMP_MODES}, got {self.restamp!r}")
        _at_least("start_delay_s", self.start_delay_s, 0.0)
        _at_least("wait_timeout_s", self.wait_timeout_s, 0.0)
        if self.wait_subscribers < 0:
            raise ParameterError(f"wait_subscribers must be >= 0, got {self.wait_subscribers}")
        if self.qos_depth < 1:
            raise ParameterError(f"qos_depth must be >= 1, got {self.qos_depth}")
        try:
            parse_remaps(listed(self.remap))
        except ValueError as exc:
            raise ParameterError(f"remap: {exc}") from None

    @property
    def restamp_mode(self) -> str:
        """all, header or none (``auto`` resolved)."""
        if self.follow_clock:
            return "none"
        if self.restamp == "auto":
            return "none" if self.publish_clock else "all"
        return self.restamp


def parse_remaps(entries: list[str]) -> dict[str, str]:
    """``["/a:=/b", "/c:/d"]`` -> ``{"/a": "/b", "/c": "/d"}`` (ValueError on a malformed entry)."""
    remaps: dict[str, str] = {}
    for entry in entries:
        source, sep, target = entry.partition(":=") if ":=" in entry else entry.partition(":")
        if not sep or not source or not target:
            raise ValueError(f"remap entry {entry!r} is not 'from:=to'")
        remaps[source] = target
    return remaps


def recorder_file():
    """The packaged ``data/recorder.yaml``."""
    return packaged_file("fluency_logger", RECORDER_NODE)


def replay_file():
    """The packaged ``data/replay.yaml``."""
    return packaged_file("fluency_logger", REPLAY_NODE)
