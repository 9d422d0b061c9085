"""Load a recorded bag (rosbag2 folder or a single ``.mcap``) into numpy arrays per topic, without ROS.

:func:`read_bag` returns a :class:`~fluency_logger.traces.RunArrays` with one trace per cell topic:

==============  ===============================  =====================================================
trace           topic (default) / type           decoded by
==============  ===============================  =====================================================
``joints``      /joint_states, JointState        vectorised CDR layout (``fixed_layout_decoders``)
``human``       /human/skeletons, Skeletons      CDR cursor (``fixed_layout_decoders``)
``safety``      /ssm/status, SafetyStatus        decoder compiled from the bag's schema (``cdr_decoder``)
``task``        /panda/task_status, TaskStatus   ``cdr_decoder``
``stops``       /ssm/stop_trajectory, JT         ``cdr_decoder``
==============  ===============================  =====================================================

Topics are found by name (``DEFAULT_TOPICS``, overridable) and, when that name is absent, by message type for
the types that occur once. Times ``t_s`` are header stamps [s] (receive time where a stamp is zero), sorted;
``t_log_s`` are the recorder's receive times. Other topics (markers, reference, clock) are listed in
``RunArrays.topics`` but not decoded; :func:`iter_raw_messages` gives their raw bytes.

Errors are :class:`BagError` (missing path, empty folder or file, not MCAP, truncated, corrupt chunk or CRC,
no messages). A message that does not decode (a corrupted JointState or Skeletons from any publisher) is
skipped, not an error: ``RunArrays.undecodable`` counts them per topic and the traces hold the rest. A
truncated bag (recorder killed) is read up to its last complete chunk only with ``allow_truncated=True``;
``recovery.recover_bag`` turns it into a complete bag. Nothing is ever written.

Split by concept: the raw access (locating, opening, iterating, counting) is ``bag_access``, the decoding of
one topic into its trace ``trace_decoding``; this module chooses the topics, gathers their payloads chunk by
chunk and assembles the ``RunArrays``. Its names are the public API (``bag_access``'s are re-exported).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from .bag_access import (
    RUN_METADATA_NAME,
    RawMessage,
    bag_topics,
    channel_message_counts,
    iter_raw_messages,
    message_counts,
    open_bag,
    resolve_mcap_path,
    topic_qos_profiles,
)
from .fixed_layout_decoders import JOINT_STATE_TYPE, SKELETONS_TYPE, decode_joint_states
from .mcap_scan import BagError, McapScanner
from .trace_decoding import (
    Collected,
    human_trace,
    joint_blocks_one_by_one,
    joint_trace,
    safety_trace,
    stop_trace,
    task_trace,
)
from .traces import RunArrays

__all__ = [
    "BagError",
    "RUN_METADATA_NAME",
    "DEFAULT_TOPICS",
    "RawMessage",
    "bag_topics",
    "iter_raw_messages",
    "topic_qos_profiles",
    "message_counts",
    "read_bag",
    "resolve_mcap_path",
]

DEFAULT_TOPICS: dict[str, str] = {  # the cell's names (ssm_supervisor.topics), overridable per call
    "joints": "/joint_states",
    "human": "/human/skeletons",
    "safety": "/ssm/status",
    "task": "/panda/task_status",
    "stops": "/ssm/stop_trajectory",
}
_TYPES = {
    "joints": JOINT_STATE_TYPE,
    "human": SKELETONS_TYPE,
    "safety": "ssm_interfaces/msg/SafetyStatus",
    "task": "ssm_interfaces/msg/TaskStatus",
    "stops": "trajectory_msgs/msg/JointTrajectory",
}
_BY_TYPE_FALLBACK = ("joints", "human", "safety", "task")  # types that occur on one topic only


def _select_topics(scanner: McapScanner, overrides: Mapping[str, str] | None) -> dict[str, tuple[int, str]]:
    """role -> (channel id, type) for the roles present in the bag."""
    chosen = dict(DEFAULT_TOPICS)
    chosen.update(overrides or {})
    by_topic = {c.topic: c for c in scanner.channels.values()}
    types = {
        c.id: (scanner.schemas[c.schema_id].name if c.schema_id in scanner.schemas else "")
        for c in scanner.channels.values()
    }
    selected: dict[str, tuple[int, str]] = {}
    for role, topic in chosen.items():
        channel = by_topic.get(topic)
        if channel is not None:
            selected[role] = (channel.id, types[channel.id])
        elif role in _BY_TYPE_FALLBACK and (overrides is None or role not in overrides):
            matches = [cid for cid, type_name in types.items() if type_name == _TYPES[role]]
            if len(matches) == 1:
                selected[role] = (matches[0], types[matches[0]])
    return selected


def read_bag(
    path: str | Path,
    *,
    topics: Mapping[str, str] | None = None,
    allow_truncated: bool = False,
    validate_crcs: bool = True,
) -> RunArrays:
    """Read a bag into arrays (see module docstring). ``topics`` overrides role -> topic name."""
    scanner = open_bag(path, allow_truncated, validate_crcs)
    counts = channel_message_counts(
        scanner
    )  # a linear file (no summary) is scanned once here for its channels
    if sum(n for _, n in counts.values()) == 0:
        raise BagError(f"{scanner.path} has no messages")
    selected = _select_topics(scanner, topics)
    roles_by_channel = {cid: role for role, (cid, _) in selected.items()}
    collected = {role: Collected() for role in selected}
    wanted = [scanner.channels[cid].topic for cid in roles_by_channel]
    for chunk in scanner.chunks(wanted):
        buffer = None
        for channel_id in chunk.offsets:
            role = roles_by_channel.get(channel_id)
            if role is None:
                continue
            bucket = collected[role]
            log = chunk.log_times[channel_id]
            if role == "joints" and selected[role][1] == JOINT_STATE_TYPE:
                buffer = chunk.array() if buffer is None else buffer
                starts, sizes = chunk.payload_bounds(channel_id)
                try:
                    blocks = decode_joint_states(buffer, starts, sizes)
                except Exception:  # not the little-endian layout, or a corrupted one: one by one
                    blocks = joint_blocks_one_by_one(scanner.schemas.get(scanner.channels[channel_id].schema_id),
                                                   chunk.payloads(channel_id))  # fmt: skip
                    bucket.undecodable += len(starts) - sum(len(block.rows) for block in blocks)
                for block in blocks:
                    bucket.js_blocks.append(block)
                    bucket.js_log.append(log[block.rows])
            else:
                bucket.log_ns.append(log)
                bucket.payloads.extend(chunk.payloads(channel_id))
    arrays = RunArrays(
        run_metadata=scanner.metadata_dict(RUN_METADATA_NAME),
        topics=counts,
        source=str(scanner.path),
        truncated=scanner.truncated,
    )
    schemas = {
        role: scanner.schemas.get(scanner.channels[cid].schema_id) for role, (cid, _) in selected.items()
    }
    if "joints" in collected:
        arrays.joints = joint_trace(collected["joints"])
    if "human" in collected:
        arrays.human = human_trace(schemas["human"], collected["human"])
    if "safety" in collected:
        arrays.safety = safety_trace(schemas["safety"], collected["safety"])
    if "task" in collected:
        arrays.task = task_trace(schemas["task"], collected["task"])
    if "stops" in collected:
        arrays.stops = stop_trace(schemas["stops"], collected["stops"])
    arrays.undecodable = {
        scanner.channels[cid].topic: collected[role].undecodable
        for role, (cid, _) in selected.items()
        if collected[role].undecodable
    }
    return arrays
