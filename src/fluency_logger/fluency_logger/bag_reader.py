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
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .bag_metadata import METADATA_FILE
from .cdr import CdrError
from .cdr_decoder import compile_decoder
from .fixed_layout_decoders import (
    JOINT_STATE_TYPE,
    SKELETONS_TYPE,
    JointStateBlock,
    SkeletonsDecoder,
    decode_joint_states,
)
from .mcap_scan import BagError, McapScanner
from .traces import HumanTrace, JointTrace, RunArrays, SafetyTrace, StopTrace, TaskTrace

__all__ = [
    "BagError",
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
RUN_METADATA_NAME = "ssm_run"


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


def _open(path: str | Path, allow_truncated: bool, validate_crcs: bool) -> McapScanner:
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
    scanner = _open(path, allow_truncated, validate_crcs=True)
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
    return _message_counts(_open(path, allow_truncated, validate_crcs=False))


def topic_qos_profiles(path: str | Path, *, allow_truncated: bool = False) -> dict[str, list[dict]]:
    """Topic name -> offered QoS profiles recorded for it (rosbag2 version-9 dicts; [] if unknown)."""
    scanner = _open(path, allow_truncated, validate_crcs=False)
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
    scanner = _open(path, allow_truncated, validate_crcs=False)
    if not scanner.indexed:
        for _ in scanner.chunks([]):
            pass
    return {
        channel.topic: (
            scanner.schemas[channel.schema_id].name if channel.schema_id in scanner.schemas else ""
        )
        for channel in scanner.channels.values()
    }


# -- decoding -----------------------------------------------------------------------------------------------
class _Collected:
    """Per-topic payloads gathered over the chunks."""

    def __init__(self) -> None:
        self.log_ns: list[np.ndarray] = []
        self.payloads: list[bytes] = []
        self.js_blocks: list = []
        self.js_log: list[np.ndarray] = []
        self.undecodable = 0  # messages skipped because they do not decode

    def log_of(self, kept: list[int]) -> np.ndarray:
        """Log times [ns] (int64) of the payloads ``kept`` (indices into ``payloads``)."""
        log = np.concatenate(self.log_ns).astype(np.int64) if self.log_ns else np.zeros(0, np.int64)
        return log[np.asarray(kept, dtype=np.int64)]


def _stamp_or_log(stamp_ns: np.ndarray, log_ns: np.ndarray) -> np.ndarray:
    stamp = np.asarray(stamp_ns, dtype=np.int64)
    return np.where(stamp > 0, stamp, np.asarray(log_ns, dtype=np.int64)) * 1e-9


def _flatten(obj, prefix: str = "") -> dict:
    """An mcap_ros2 decoded message as the flat dict of ``cdr_decoder`` (dotted keys)."""
    out: dict = {}
    for name in getattr(obj, "__slots__", ()):
        value = getattr(obj, name)
        if hasattr(value, "__slots__"):
            out.update(_flatten(value, prefix + name + "."))
        elif isinstance(value, list) and value and hasattr(value[0], "__slots__"):
            out[prefix + name] = [_flatten(v) for v in value]
        else:
            out[prefix + name] = value
    return out


def _generic_decoder(schema):
    """mcap_ros2's interpreted decoder (big-endian messages, wstring fields), returning flat dicts."""
    from mcap_ros2._dynamic import generate_dynamic

    decode = generate_dynamic(schema.name, schema.data.decode("utf-8"))[schema.name]
    return lambda data: _flatten(decode(data))


def _decoder(schema):
    """Compiled decoder for a schema of the bag (``cdr_decoder``); messages become flat dicts."""
    try:
        return compile_decoder(schema.name, schema.data.decode("utf-8"))
    except CdrError:
        return _generic_decoder(schema)
    except Exception as err:
        raise BagError(f"cannot build a decoder for {schema.name} from the bag's schema ({err})") from err


def _decode_all(schema, payloads: list[bytes]) -> tuple[list[dict], list[int]]:
    """The payloads that decode (compiled decoder, else mcap_ros2's) and their indices; the others are
    skipped (the caller counts them: ``len(payloads) - len(kept)``)."""
    if schema is None:
        raise BagError("messages without a schema cannot be decoded")
    decode = _decoder(schema)
    fallback = None
    out, kept = [], []
    for i, data in enumerate(payloads):
        try:
            out.append(decode(data))
        except Exception:  # CdrError, or what corrupted bytes raise in the compiled decoder
            try:
                fallback = fallback or _generic_decoder(schema)
                out.append(fallback(data))
            except Exception:
                continue  # undecodable: skipped and counted
        kept.append(i)
    return out, kept


def _decode_collected(schema, collected: _Collected) -> tuple[list[dict], np.ndarray]:
    """The decodable messages of a topic and their log times [ns]; counts the others in ``collected``."""
    msgs, kept = _decode_all(schema, collected.payloads)
    collected.undecodable += len(collected.payloads) - len(kept)
    return msgs, collected.log_of(kept)


def _stamp(msg: dict, prefix: str = "header.stamp.") -> int:
    sec = msg.get(prefix + "sec")
    if sec is None:
        return 0
    return int(sec) * 1_000_000_000 + int(msg.get(prefix + "nanosec", 0))


def _joint_blocks_generic(schema, payloads: list[bytes]) -> list[JointStateBlock]:
    """JointStates decoded one by one (other encodings than the fast layout, or a corrupted message among
    them), one block each; ``rows`` index ``payloads`` (the undecodable ones have none)."""
    blocks = []
    msgs, kept = _decode_all(schema, payloads)
    for row, msg in zip(kept, msgs, strict=True):
        values = [
            np.asarray(msg.get(k, ()), dtype=float).reshape(1, -1) for k in ("position", "velocity", "effort")
        ]
        blocks.append(
            JointStateBlock(
                np.array([row]), np.array([_stamp(msg)], dtype=np.int64), *values, tuple(msg.get("name", ()))
            )
        )
    return blocks


def _joints(collected: _Collected) -> JointTrace | None:
    blocks = collected.js_blocks
    if not blocks:
        return None
    names = blocks[0].names
    n_joints = len(names)
    parts: dict[str, list[np.ndarray]] = {"position": [], "velocity": [], "effort": []}
    for block in blocks:
        index = {name: i for i, name in enumerate(block.names)}
        order = np.array([index.get(name, -1) for name in names], dtype=np.int64)
        for key in parts:
            source = getattr(block, key)
            if block.names == names and source.shape[1] == n_joints:
                parts[key].append(source)
                continue
            values = np.full((len(block.rows), n_joints), np.nan)  # other joint order/set, or no values
            if source.shape[1] == len(block.names):
                ok = order >= 0
                values[:, ok] = source[:, order[ok]]
            parts[key].append(values)
    stamp_ns = np.concatenate([b.stamp_ns for b in blocks])
    log = np.concatenate(collected.js_log).astype(np.int64)
    t_ns = np.where(stamp_ns > 0, stamp_ns, log)
    t = t_ns * 1e-9
    position = np.concatenate(parts["position"])
    velocity = np.concatenate(parts["velocity"])
    effort = np.concatenate(parts["effort"])
    if t.size > 1 and np.any(np.diff(t_ns) < 0):
        order = np.argsort(t_ns, kind="stable")
        t, t_ns, log = t[order], t_ns[order], log[order]
        position, velocity, effort = position[order], velocity[order], effort[order]
    if np.all(np.isnan(velocity)) and len(t) > 1:  # the publisher sent no velocities: differentiate
        velocity = np.gradient(position, (t_ns - t_ns[0]) * 1e-9, axis=0)
    return JointTrace(t, position, velocity, effort, tuple(names), log * 1e-9)


def _skeletons_message(msg: dict):
    """A generically decoded Skeletons (flat dict) as a ``SkeletonsMessage``."""
    from .fixed_layout_decoders import SkeletonsMessage

    people = list(msg.get("skeletons", []))
    return SkeletonsMessage(
        _stamp(msg),
        [int(p.get("person_id", -1)) for p in people],
        [tuple(p.get("keypoint_names", ())) for p in people],
        [np.array([[k["x"], k["y"], k["z"]] for k in p.get("keypoints", [])]).reshape(-1, 3) for p in people],
        [np.asarray(p.get("confidence", ()), dtype=np.float32) for p in people],
        [np.asarray(p.get("position_uncertainty_m", ()), dtype=np.float32) for p in people],
        [tuple(p.get("cameras", ())) for p in people],
    )


def _skeletons_messages(schema, collected: _Collected) -> tuple[list, np.ndarray]:
    """Every decodable Skeletons message (the fast cursor, else the schema's decoder for that message) and
    the log times [ns]; undecodable ones are skipped and counted in ``collected``."""
    messages, kept = [], []
    text = schema.data.decode("utf-8", "replace") if schema is not None else ""
    decode = SkeletonsDecoder(with_bounds="position_uncertainty_m" in text or schema is None)
    for i, data in enumerate(collected.payloads):
        try:
            messages.append(decode(data))
        except Exception:  # not the layout we know, or corrupted: decode generically
            generic, ok = _decode_all(schema, [data])
            if not ok:
                continue
            messages.append(_skeletons_message(generic[0]))
        kept.append(i)
    collected.undecodable += len(collected.payloads) - len(kept)
    return messages, collected.log_of(kept)


def _human(schema, collected: _Collected) -> HumanTrace | None:
    decoded = _decoded(schema, collected, _skeletons_messages)
    if decoded is None:
        return None
    messages, log = decoded
    names: tuple[str, ...] = ()
    for message in messages:
        for person_names in message.names:
            if person_names:
                names = person_names
                break
        if names:
            break
    n_kp = len(names) or max((len(k) for m in messages for k in m.keypoints), default=0)
    n_people = max((len(m.person_ids) for m in messages), default=0)
    n = len(messages)
    keypoints = np.full((n, n_people, n_kp, 3), np.nan)
    confidence = np.zeros((n, n_people, n_kp), dtype=np.float32)
    person_id = np.full((n, n_people), -1, dtype=np.int64)
    index = {name: i for i, name in enumerate(names)}
    bound = np.full((n, n_people, n_kp), np.nan, dtype=np.float32)
    any_bound = False
    for i, message in enumerate(messages):
        bounds = message.uncertainty or [np.zeros(0, np.float32)] * len(message.person_ids)
        for p, (pid, pnames, points, conf, unc) in enumerate(
            zip(message.person_ids, message.names, message.keypoints, message.confidence, bounds, strict=True)
        ):
            person_id[i, p] = pid
            any_bound = any_bound or len(unc) > 0
            if pnames == names or not pnames:
                k = min(len(points), n_kp)
                keypoints[i, p, :k] = points[:k]
                confidence[i, p, : min(len(conf), n_kp)] = conf[:n_kp]
                bound[i, p, : min(len(unc), n_kp)] = unc[:n_kp]
            else:
                for j, name in enumerate(pnames):
                    if name in index and j < len(points):
                        keypoints[i, p, index[name]] = points[j]
                        confidence[i, p, index[name]] = conf[j] if j < len(conf) else 0.0
                        bound[i, p, index[name]] = unc[j] if j < len(unc) else np.nan
    stamps = np.array([m.stamp_ns for m in messages], dtype=np.int64)
    t = _stamp_or_log(stamps, log)
    order = np.argsort(t, kind="stable")
    return HumanTrace(
        t[order],
        keypoints[order],
        confidence[order],
        person_id[order],
        names,
        log[order] * 1e-9,
        bound[order] if any_bound else None,
    )


def _column(messages: list[dict], name: str, default, dtype) -> np.ndarray:
    return np.array([m.get(name, default) for m in messages], dtype=dtype)


def _ragged(messages: list[dict], name: str) -> np.ndarray:
    rows = [list(m.get(name, ()) or ()) for m in messages]
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        out[i, : len(row)] = row
    return out


def _decoded(schema, collected: _Collected, decode=_decode_collected) -> tuple[list, np.ndarray] | None:
    """``decode(schema, collected)``: the decodable messages of a topic and their log times [ns]; None when
    the topic has no message or none decodable."""
    if not collected.payloads:
        return None
    messages, log = decode(schema, collected)
    if not messages:
        return None
    return messages, log


def _time_sorted(schema, collected: _Collected) -> tuple[list[dict], np.ndarray, np.ndarray] | None:
    """The decoded messages in time order (header stamps, else log times), their times [s] and log times
    [s]; None as ``_decoded``."""
    decoded = _decoded(schema, collected)
    if decoded is None:
        return None
    msgs, log = decoded
    stamps = np.array([_stamp(m) for m in msgs], dtype=np.int64)
    t = _stamp_or_log(stamps, log)
    order = np.argsort(t, kind="stable")
    return [msgs[i] for i in order], t[order], log[order] * 1e-9


def _safety(schema, collected: _Collected) -> SafetyTrace | None:
    decoded = _time_sorted(schema, collected)
    if decoded is None:
        return None
    msgs, t, t_log = decoded
    nan = math.nan
    first = msgs[0]
    return SafetyTrace(
        t_s=t,
        state=_column(msgs, "state", 0, np.uint8),
        stop_requested=_column(msgs, "stop_requested", False, bool),
        stop_time_s=_column(msgs, "stop_time_s", nan, float),
        zone_radius_m=_ragged(msgs, "zone_radius_m"),
        min_clearance_m=_column(msgs, "min_clearance_m", nan, float),
        min_zone_margin_m=_column(msgs, "min_zone_margin_m", nan, float),
        min_distance_m=_column(msgs, "min_distance_m", nan, float),
        separation_m=_ragged(msgs, "separation_m"),
        reaction_time_s=_column(msgs, "reaction_time_s", nan, float),
        reaction_budget_exceeded=_column(msgs, "reaction_budget_exceeded", False, bool),
        stops_requested=_column(msgs, "stops_requested", 0, np.int64),
        people=_column(msgs, "people", 0, np.int64),
        solve_time_ms=_column(msgs, "solve_time_ms", nan, float),
        cycle_time_ms=_column(msgs, "cycle_time_ms", nan, float),
        capsule_names=tuple(first.get("capsule_names", ()) or ()),
        approach=str(first.get("approach", "")),
        t_log_s=t_log,
    )


def _task(schema, collected: _Collected) -> TaskTrace | None:
    decoded = _time_sorted(schema, collected)
    if decoded is None:
        return None
    msgs, t, t_log = decoded
    return TaskTrace(
        t_s=t,
        state=_column(msgs, "state", 0, np.uint8),
        elapsed_s=_column(msgs, "elapsed_s", math.nan, float),
        done=_column(msgs, "done", False, bool),
        stops=_column(msgs, "stops", 0, np.int64),
        late_stops=_column(msgs, "late_stops", 0, np.int64),
        watchdog_stops=_column(msgs, "watchdog_stops", 0, np.int64),
        progress=_column(msgs, "progress", math.nan, float),
        nominal_time_s=_column(msgs, "nominal_time_s", math.nan, float),
        task_name=str(msgs[0].get("task_name", "")),
        t_log_s=t_log,
    )


def _stops(schema, collected: _Collected) -> StopTrace | None:
    decoded = _decoded(schema, collected)
    if decoded is None:
        return None
    msgs, log_ns = decoded
    log = log_ns * 1e-9
    start = np.array([_stamp(m) * 1e-9 for m in msgs])
    duration = np.array(
        [_stamp(m["points"][-1], "time_from_start.") * 1e-9 if m.get("points") else 0.0 for m in msgs]
    )
    order = np.argsort(log, kind="stable")
    return StopTrace(t_s=log[order], start_s=start[order], duration_s=duration[order])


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
    scanner = _open(path, allow_truncated, validate_crcs)
    counts = _message_counts(scanner)  # a linear file (no summary) is scanned once here for its channels
    if sum(n for _, n in counts.values()) == 0:
        raise BagError(f"{scanner.path} has no messages")
    selected = _select_topics(scanner, topics)
    roles_by_channel = {cid: role for role, (cid, _) in selected.items()}
    collected = {role: _Collected() for role in selected}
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
                    blocks = _joint_blocks_generic(scanner.schemas.get(scanner.channels[channel_id].schema_id),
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
        arrays.joints = _joints(collected["joints"])
    if "human" in collected:
        arrays.human = _human(schemas["human"], collected["human"])
    if "safety" in collected:
        arrays.safety = _safety(schemas["safety"], collected["safety"])
    if "task" in collected:
        arrays.task = _task(schemas["task"], collected["task"])
    if "stops" in collected:
        arrays.stops = _stops(schemas["stops"], collected["stops"])
    arrays.undecodable = {
        scanner.channels[cid].topic: collected[role].undecodable
        for role, (cid, _) in selected.items()
        if collected[role].undecodable
    }
    return arrays


def _message_counts(scanner: McapScanner) -> dict[str, tuple[str, int]]:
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
