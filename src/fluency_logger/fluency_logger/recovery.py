"""Recover a bag whose recorder was killed (SIGKILL, power loss, crash) into a new, complete bag.

A killed recorder leaves an MCAP file without summary and footer, and possibly a last chunk that was
being written. The recorder closes a chunk at least every ``flush_period_s`` (1 s), so everything up to
the last complete chunk is on disk. :func:`recover_bag` scans the file linearly (``mcap_scan``: the scan stops
at the first incomplete record), and writes every readable message, with its original log and publish
times, schemas, channels (QoS, type hash) and metadata records, into a *new* bag folder with a complete
MCAP file (summary, indexes) and ``metadata.yaml``. The source is only read.

The MCAP project's Go CLI offers the same (``mcap recover``), but it is not installed here; this is the
Python equivalent for rosbag2 folders. Command line: ``fluency-metrics --recover BROKEN_BAG NEW_BAG``.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ssm_common.message_definitions import (
    STAMP_HEADER,
    STAMP_NONE,
    STAMP_TIME,
    MessageDefinition,
    first_field_type,
)

from .bag_reader import RUN_METADATA_NAME, resolve_mcap_path
from .bag_writer import ROSBAG2_METADATA_NAME, BagWriter
from .mcap_scan import BagError, McapScanner


def _stamp_kind(type_name: str, text: str) -> str:
    package = type_name.split("/")[0]
    first = first_field_type(text.split("\n" + "=" * 80 + "\n", 1)[0], package)
    if first in ("std_msgs/Header", "Header"):
        return STAMP_HEADER
    if first == "builtin_interfaces/Time":
        return STAMP_TIME
    return STAMP_NONE


def _qos_profiles(text: str) -> list[dict]:
    if not text:
        return []
    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return [dict(p) for p in loaded] if isinstance(loaded, list) else []


def recover_bag(source: str | Path, destination: str | Path) -> dict[str, int]:
    """Copy every readable message of ``source`` into the new bag ``destination``; counts per topic.

    Raises BagError if the source is not a readable MCAP at all, BagWriteError if the destination exists
    and is not empty.
    """
    scanner = McapScanner(resolve_mcap_path(source))
    if not scanner.indexed:
        for _ in scanner.chunks([]):  # learn channels, schemas and metadata records first
            pass
    run_metadata = scanner.metadata_dict(RUN_METADATA_NAME)
    writer = BagWriter(destination, run_metadata=run_metadata)
    try:
        for record in scanner.metadata:
            if record.name not in (RUN_METADATA_NAME, ROSBAG2_METADATA_NAME):
                writer.add_metadata(record.name, record.metadata)
        new_ids: dict[int, int] = {}
        for channel_id, channel in sorted(scanner.channels.items()):
            schema = scanner.schemas.get(channel.schema_id)
            if schema is None:
                continue
            text = schema.data.decode("utf-8", errors="replace")
            definition = MessageDefinition(
                type_name=schema.name,
                text=text,
                type_hash=channel.metadata.get("topic_type_hash", ""),
                stamp_kind=_stamp_kind(schema.name, text),
            )
            new_ids[channel_id] = writer.add_topic(
                channel.topic,
                schema.name,
                _qos_profiles(channel.metadata.get("offered_qos_profiles", "")),
                definition,
            )
        for chunk in scanner.chunks():
            for channel_id in chunk.offsets:
                if channel_id not in new_ids:
                    continue
                starts, sizes = chunk.payload_bounds(channel_id)
                log_times = chunk.log_times[channel_id].tolist()
                data = chunk.data
                for log_ns, start, size in zip(log_times, starts.tolist(), sizes.tolist(), strict=True):
                    publish_ns = int.from_bytes(data[start - 8 : start], "little")
                    writer.write(new_ids[channel_id], data[start : start + size], int(log_ns), publish_ns)
    except BagError:
        writer.close()
        raise
    return writer.close()
