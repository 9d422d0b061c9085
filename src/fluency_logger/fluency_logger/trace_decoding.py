"""The payloads of one topic of a bag, gathered over its chunks, decoded into that topic's trace.

One function per trace of ``traces.RunArrays`` (``joint_trace``, ``human_trace``, ``safety_trace``,
``task_trace``, ``stop_trace``): the fast layouts of ``fixed_layout_decoders`` where they apply, else a
decoder compiled from the bag's schema (``cdr_decoder``), else mcap_ros2's interpreted one. A message that
does not decode is skipped and counted in ``Collected.undecodable``. Times are header stamps, else receive
times; every trace is sorted by time. ``bag_reader.read_bag`` gathers the payloads and calls these.
"""

from __future__ import annotations

import math

import numpy as np

from ssm_common.cdr import CdrError

from .cdr_decoder import compile_decoder
from .fixed_layout_decoders import JointStateBlock, SkeletonsDecoder
from .mcap_scan import BagError
from .traces import HumanTrace, JointTrace, SafetyTrace, StopTrace, TaskTrace


class Collected:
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


def flatten_message(obj, prefix: str = "") -> dict:
    """An mcap_ros2 decoded message as the flat dict of ``cdr_decoder`` (dotted keys)."""
    out: dict = {}
    for name in getattr(obj, "__slots__", ()):
        value = getattr(obj, name)
        if hasattr(value, "__slots__"):
            out.update(flatten_message(value, prefix + name + "."))
        elif isinstance(value, list) and value and hasattr(value[0], "__slots__"):
            out[prefix + name] = [flatten_message(v) for v in value]
        else:
            out[prefix + name] = value
    return out


def _generic_decoder(schema):
    """mcap_ros2's interpreted decoder (big-endian messages, wstring fields), returning flat dicts."""
    from mcap_ros2._dynamic import generate_dynamic

    decode = generate_dynamic(schema.name, schema.data.decode("utf-8"))[schema.name]
    return lambda data: flatten_message(decode(data))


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


def _decode_collected(schema, collected: Collected) -> tuple[list[dict], np.ndarray]:
    """The decodable messages of a topic and their log times [ns]; counts the others in ``collected``."""
    msgs, kept = _decode_all(schema, collected.payloads)
    collected.undecodable += len(collected.payloads) - len(kept)
    return msgs, collected.log_of(kept)


def _stamp(msg: dict, prefix: str = "header.stamp.") -> int:
    sec = msg.get(prefix + "sec")
    if sec is None:
        return 0
    return int(sec) * 1_000_000_000 + int(msg.get(prefix + "nanosec", 0))


def joint_blocks_one_by_one(schema, payloads: list[bytes]) -> list[JointStateBlock]:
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


def joint_trace(collected: Collected) -> JointTrace | None:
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


def _skeletons_messages(schema, collected: Collected) -> tuple[list, np.ndarray]:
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


def human_trace(schema, collected: Collected) -> HumanTrace | None:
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


def _decoded(schema, collected: Collected, decode=_decode_collected) -> tuple[list, np.ndarray] | None:
    """``decode(schema, collected)``: the decodable messages of a topic and their log times [ns]; None when
    the topic has no message or none decodable."""
    if not collected.payloads:
        return None
    messages, log = decode(schema, collected)
    if not messages:
        return None
    return messages, log


def _time_sorted(schema, collected: Collected) -> tuple[list[dict], np.ndarray, np.ndarray] | None:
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


def safety_trace(schema, collected: Collected) -> SafetyTrace | None:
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
        closest_permissible_speed_m_s=_column(msgs, "closest_permissible_speed_m_s", 0.0, float),
        closest_robot_speed_m_s=_column(msgs, "closest_robot_speed_m_s", nan, float),
        capsule_names=tuple(first.get("capsule_names", ()) or ()),
        approach=str(first.get("approach", "")),
        t_log_s=t_log,
    )


def task_trace(schema, collected: Collected) -> TaskTrace | None:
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


def stop_trace(schema, collected: Collected) -> StopTrace | None:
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
