"""A bag's stored messages as they are, without decoding: the MCAP file of a bag folder, the bag opened
(complete, or up to its last complete chunk), its messages in log-time order, counts, topics and QoS.

``bag_reader`` builds the decoded traces on top of this; the replay node and the recovery use it directly
(through ``bag_reader``'s names, which stay the public ones). Errors are ``BagError``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

from .bag_metadata import METADATA_FILE
from .mcap_scan import BagError, McapScanner

RUN_METADATA_NAME = "ssm_run"  # the MCAP metadata record of the run (approach, participant, ...)


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, ``pkg/msg/Type``, log and publish time [ns], serialized bytes."""

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


# -- locating the file --------------------------------------------------------------------------------------
def resolve_mcap_path(path: str | Path) -> Path:
    """The MCAP file of a bag given as a folder (rosbag2 layout) or as the ``.mcap`` itself."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"no bag at {path}")
    if path.is_file():
        if path.stat().st_size == 0:
            raise BagError(f"{path} is empty (0 bytes)")
        return path
    listed: list[str] = []
    meta = path / METADATA_FILE
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text(encoding="utf-8")) or {}
            listed = list(info.get("rosbag2_bagfile_information", {}).get("relative_file_paths", []) or [])
        except (yaml.YAMLError, AttributeError, OSError):
            listed = []  # unreadable metadata: fall back to the folder's content
    candidates = [path / name for name in listed if (path / name).is_file()]
    if not candidates:
        candidates = sorted(path.glob("*.mcap"))
    if not candidates:
        raise BagError(f"{path} holds no .mcap file (empty or not a bag folder)")
    if len(candidates) > 1:
        raise BagError(f"{path} holds {len(candidates)} storage files; split bags are not supported")
    if candidates[0].stat().st_size == 0:
        raise BagError(f"{candidates[0]} is empty (0 bytes)")
    return candidates[0]


def open_bag(path: str | Path, allow_truncated: bool, validate_crcs: bool) -> McapScanner:
    """The bag's MCAP file opened for scanning; BagError when truncated unless ``allow_truncated``."""
    mcap_path = resolve_mcap_path(path)
    scanner = McapScanner(mcap_path, validate_crcs=validate_crcs)
    if scanner.truncated and not allow_truncated:
        raise BagError(
            f"{mcap_path} is truncated (the recorder did not close it). Read what is complete with "
            "allow_truncated=True, or write a complete copy with `fluency-metrics --recover BAG OUT`."
        )
    return scanner


# -- raw access ---------------------------------------------------------------------------------------------
def iter_raw_messages(
    path: str | Path, topics: Iterable[str] | None = None, *, allow_truncated: bool = False
) -> Iterator[RawMessage]:
    """All messages (or those of some topics) in log-time order, as stored (no decoding)."""
    scanner = open_bag(path, allow_truncated, validate_crcs=True)
    batch: list[tuple[int, int, RawMessage]] = []
    for chunk in scanner.chunks(topics):
        for channel_id in chunk.offsets:
            channel = scanner.channels[channel_id]
            schema = scanner.schemas.get(channel.schema_id)
            type_name = schema.name if schema is not None else ""
            log_times = chunk.log_times[channel_id]
            starts, sizes = chunk.payload_bounds(channel_id)
            buf = chunk.data
            for log_ns, start, size in zip(log_times.tolist(), starts.tolist(), sizes.tolist(), strict=True):
                publish_ns = int.from_bytes(buf[start - 8 : start], "little")
                message = RawMessage(
                    channel.topic, type_name, int(log_ns), publish_ns, buf[start : start + size]
                )
                batch.append((int(log_ns), len(batch), message))
    batch.sort(key=lambda item: (item[0], item[1]))
    for _, _, message in batch:
        yield message


def message_counts(path: str | Path, *, allow_truncated: bool = False) -> dict[str, tuple[str, int]]:
    """Topic name -> (``pkg/msg/Type``, number of messages) of a bag, without decoding anything."""
    return channel_message_counts(open_bag(path, allow_truncated, validate_crcs=False))


def topic_qos_profiles(path: str | Path, *, allow_truncated: bool = False) -> dict[str, list[dict]]:
    """Topic name -> offered QoS profiles recorded for it (rosbag2 version-9 dicts; [] if unknown)."""
    scanner = open_bag(path, allow_truncated, validate_crcs=False)
    if not scanner.indexed:
        for _ in scanner.chunks([]):
            pass
    out: dict[str, list[dict]] = {}
    for channel in scanner.channels.values():
        try:
            loaded = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]")
        except yaml.YAMLError:
            loaded = []
        out[channel.topic] = [dict(p) for p in loaded] if isinstance(loaded, list) else []
    return out


def bag_topics(path: str | Path, *, allow_truncated: bool = False) -> dict[str, str]:
    """Topic name -> ``pkg/msg/Type`` of a bag (from its channels)."""
    scanner = open_bag(path, allow_truncated, validate_crcs=False)
    if not scanner.indexed:
        for _ in scanner.chunks([]):
            pass
    return {
        channel.topic: (
            scanner.schemas[channel.schema_id].name if channel.schema_id in scanner.schemas else ""
        )
        for channel in scanner.channels.values()
    }


def channel_message_counts(scanner: McapScanner) -> dict[str, tuple[str, int]]:
    """topic -> (type, messages) from the chunk message indexes (indexed) or a scan (linear)."""
    counts: dict[int, int] = {}
    if scanner.indexed:
        counts = scanner.message_counts()
    else:
        for chunk in scanner.chunks():
            for channel_id, offsets in chunk.offsets.items():
                counts[channel_id] = counts.get(channel_id, 0) + int(offsets.size)
    out = {}
    for channel_id, n in counts.items():
        channel = scanner.channels[channel_id]
        schema = scanner.schemas.get(channel.schema_id)
        out[channel.topic] = (schema.name if schema else "", int(n))
    return out
