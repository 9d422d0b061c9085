"""rosbag2-compatible bag writer: a folder with ``metadata.yaml`` and one zstd-chunked MCAP file.

The layout is what ``ros2 bag record -s mcap`` writes on ROS 2 Jazzy (see ``bag_metadata``):

- ``<folder>/metadata.yaml``: rosbag2 metadata version 9;
- ``<folder>/<folder name>_0.mcap``: MCAP with profile ``ros2``; one ``ros2msg`` schema per message type with
  the full definition (``message_definitions``), named ``pkg/msg/Type``; one ``cdr`` channel per topic with
  the ``offered_qos_profiles`` and ``topic_type_hash`` channel metadata; zstd-compressed chunks with message
  indexes; summary (schemas, channels, statistics, chunk and metadata indexes); a ``rosbag2`` metadata record
  with the serialized bag metadata, and the run metadata (approach, participant, ...) as a metadata record
  named ``ssm_run`` (``RUN_METADATA_NAME``), mirrored in ``custom_data`` of ``metadata.yaml``.

Messages go in as the serialized bytes received from DDS (rclpy ``raw=True`` subscriptions): nothing is
deserialised. Log time = receive time (given by the caller). Publish time = the header stamp for types whose
first field is ``std_msgs/Header`` or ``builtin_interfaces/Time`` (``cdr.stamp_ns``: bytes 4..12 only), else
the receive time.

Crash safety: a chunk is closed and handed to the OS when it reaches ``chunk_size_bytes`` or when
``flush_period_s`` has passed since the last flush (whichever comes first), and ``metadata.yaml`` is then
rewritten atomically with the counts written so far. After a SIGKILL the MCAP file has no summary, but every
complete chunk is readable by a linear scan (``bag_reader.read_bag(..., allow_truncated=True)``), and
``recovery.recover_bag`` rewrites those messages into a new, complete bag. ``fsync=True`` additionally
protects against power loss (the OS page cache is otherwise enough for a killed process).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, IndexType, Writer

from ssm_common.cdr import stamp_ns
from ssm_common.message_definitions import MessageDefinition, load_definition

from .bag_metadata import (
    METADATA_FILE,
    ROS_DISTRO,
    TopicInfo,
    bag_metadata_node,
    dump_metadata_yaml,
    dump_qos_profiles,
    dump_serialized_metadata,
)

DEFAULT_CHUNK_SIZE_BYTES = 1024 * 1024  # uncompressed; ~1 s of the cell's traffic (about 0.5 MB/s)
DEFAULT_FLUSH_PERIOD_S = 1.0  # at most this much data is lost on a SIGKILL
RUN_METADATA_NAME = "ssm_run"
ROSBAG2_METADATA_NAME = "rosbag2"  # read by rosbag2_storage_mcap (``serialized_metadata`` key)
PROFILE = "ros2"
SOFTWARE_NAME = "fluency_logger"
SOFTWARE_VERSION = "0.1.0"


class BagWriteError(RuntimeError):
    """The bag cannot be written: folder not empty (nothing is ever overwritten), unknown topic, closed."""


@dataclass
class _Channel:
    info: TopicInfo
    stamp_kind: str
    channel_id: int
    first_ns: int = -1
    last_ns: int = -1


def mcap_file_name(folder: Path) -> str:
    """Storage file name rosbag2 uses inside a bag folder: ``<folder name>_0.mcap``."""
    return f"{folder.name}_0.mcap"


class BagWriter:
    """Write serialized messages to a new rosbag2 bag folder (see module docstring).

    >>> with BagWriter("run_001", run_metadata={"approach": "optimal"}) as bag:   # doctest: +SKIP
    ...     ch = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    ...     bag.write(ch, raw_bytes, log_time_ns=time.time_ns())
    """

    def __init__(
        self,
        folder: str | os.PathLike,
        *,
        chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
        flush_period_s: float = DEFAULT_FLUSH_PERIOD_S,
        run_metadata: Mapping[str, Any] | None = None,
        fsync: bool = False,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.folder = Path(folder)
        if self.folder.exists() and (not self.folder.is_dir() or any(self.folder.iterdir())):
            raise BagWriteError(f"{self.folder} exists and is not an empty folder: refusing to overwrite")
        if chunk_size_bytes <= 0 or flush_period_s <= 0:
            raise BagWriteError("chunk_size_bytes and flush_period_s must be positive")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.file_name = mcap_file_name(self.folder)
        self.path = self.folder / self.file_name
        self._stream = open(self.path, "xb")  # exclusive: never overwrite
        self._writer = Writer(
            self._stream,
            chunk_size=int(chunk_size_bytes),
            compression=CompressionType.ZSTD,
            index_types=IndexType.ALL,
            repeat_channels=True,
            repeat_schemas=True,
            use_chunking=True,
            use_statistics=True,
            use_summary_offsets=True,
        )
        self._writer.start(profile=PROFILE, library=f"{SOFTWARE_NAME}/{SOFTWARE_VERSION}")
        self._clock = clock
        self._flush_period_s = float(flush_period_s)
        self._last_flush = clock()
        self._fsync = bool(fsync)
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, _Channel] = {}
        self._by_topic: dict[str, int] = {}
        self._closed = False
        self.run_metadata = {str(k): str(v) for k, v in (run_metadata or {}).items()}
        if self.run_metadata:
            self._writer.add_metadata(RUN_METADATA_NAME, dict(self.run_metadata))
        self._write_metadata_yaml()

    # -- topics -------------------------------------------------------------------------------------------
    def add_topic(
        self,
        name: str,
        type_name: str,
        qos_profiles: list[dict] | None = None,
        definition: MessageDefinition | None = None,
    ) -> int:
        """Register a topic (once); returns its channel id. MessageDefinitionError for unknown types."""
        self._check_open()
        if name in self._by_topic:
            return self._by_topic[name]
        definition = definition or load_definition(type_name)
        schema_id = self._schemas.get(definition.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=definition.type_name, encoding="ros2msg", data=definition.text.encode("utf-8")
            )
            self._schemas[definition.type_name] = schema_id
        profiles = [dict(q) for q in (qos_profiles or [])]
        channel_id = self._writer.register_channel(
            topic=name,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={
                "offered_qos_profiles": dump_qos_profiles(profiles),
                "topic_type_hash": definition.type_hash,
            },
        )
        info = TopicInfo(
            name=name, type_name=definition.type_name, qos_profiles=profiles, type_hash=definition.type_hash
        )
        self._channels[channel_id] = _Channel(
            info=info, stamp_kind=definition.stamp_kind, channel_id=channel_id
        )
        self._by_topic[name] = channel_id
        self._write_metadata_yaml()
        return channel_id

    def channel_id(self, topic: str) -> int:
        """Channel id of a registered topic (BagWriteError if it was not added)."""
        try:
            return self._by_topic[topic]
        except KeyError:
            raise BagWriteError(f"topic {topic!r} was not added") from None

    # -- messages -----------------------------------------------------------------------------------------
    def write(
        self, channel_id: int, data: bytes, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Append one serialized message. publish_time_ns defaults to the header stamp, else log_time_ns."""
        channel = self._channels.get(channel_id)
        if channel is None or self._closed:
            self._check_open()
            raise BagWriteError(f"unknown channel id {channel_id}")
        if publish_time_ns is None:
            publish_time_ns = (stamp_ns(data) if channel.stamp_kind else None) or log_time_ns
        info = channel.info
        self._writer.add_message(
            channel_id=channel_id,
            log_time=int(log_time_ns),
            data=data,
            publish_time=int(publish_time_ns),
            sequence=info.message_count,
        )
        info.message_count += 1
        if channel.first_ns < 0 or log_time_ns < channel.first_ns:
            channel.first_ns = int(log_time_ns)
        if log_time_ns > channel.last_ns:
            channel.last_ns = int(log_time_ns)
        if self._clock() - self._last_flush >= self._flush_period_s:
            self.flush()

    def maybe_flush(self) -> None:
        """Flush if the flush period has passed (call from a timer when messages may stop coming)."""
        if not self._closed and self._clock() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the current chunk, hand everything to the OS (fsync if asked), rewrite metadata.yaml."""
        self._check_open()
        self._writer.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        self._last_flush = self._clock()
        self._write_metadata_yaml()

    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Add an MCAP metadata record (string keys and values)."""
        self._check_open()
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    # -- state --------------------------------------------------------------------------------------------
    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {c.info.name: c.info.message_count for c in self._channels.values()}

    @property
    def closed(self) -> bool:
        return self._closed

    def metadata_node(self) -> dict:
        """rosbag2 ``BagMetadata`` of what has been written so far."""
        firsts = [c.first_ns for c in self._channels.values() if c.first_ns >= 0]
        lasts = [c.last_ns for c in self._channels.values() if c.last_ns >= 0]
        start = min(firsts) if firsts else 0
        duration = (max(lasts) - start) if lasts else 0
        return bag_metadata_node(
            file_name=self.file_name,
            topics=[c.info for c in self._channels.values()],
            starting_time_ns=start,
            duration_ns=duration,
            custom_data=self.run_metadata or None,
        )

    def close(self) -> dict[str, int]:
        """Finish the MCAP file (summary, indexes), write the final metadata.yaml; counts per topic."""
        if self._closed:
            return self.message_counts
        node = self.metadata_node()
        self._writer.add_metadata(
            ROSBAG2_METADATA_NAME,
            {"serialized_metadata": dump_serialized_metadata(node), "ROS_DISTRO": ROS_DISTRO},
        )
        self._writer.finish()
        self._stream.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()
        self._closed = True
        self._write_metadata_yaml(node)
        return self.message_counts

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- internals ----------------------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise BagWriteError(f"bag {self.folder} is closed")

    def _write_metadata_yaml(self, node: dict | None = None) -> None:
        text = dump_metadata_yaml(node if node is not None else self.metadata_node())
        tmp = self.folder / (METADATA_FILE + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.folder / METADATA_FILE)
