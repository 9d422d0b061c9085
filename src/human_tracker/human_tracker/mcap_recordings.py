"""MCAP recordings of the tracker: skeletons, and depth streams with 2D keypoints (ROS 2 messages, CDR).

Files are rosbag2-compatible MCAP (profile ros2, ``ros2msg`` schemas with the full concatenated message
definitions from the installed ``share/<pkg>/msg`` files, CDR messages, zstd chunks), written with
``mcap_ros2`` and read with the schema stored in the file (no ROS needed).

Skeleton recordings: topic ``/human/skeletons``, ``ssm_interfaces/msg/Skeletons`` (positions in
``header.frame_id``; NaN where confidence is 0).

Depth recordings (what a RealSense D435 driver and a 2D skeleton detector publish):

- ``/camera/aligned_depth_to_color/image_raw`` (sensor_msgs/msg/Image): 16UC1 [mm] (or 32FC1 [m]),
  aligned to the color image; 0 = no depth;
- ``/camera/color/camera_info`` (sensor_msgs/msg/CameraInfo): K, size and distortion of the color stream;
- ``/human/keypoints_2d`` (ssm_interfaces/msg/Skeletons): the 2D keypoints of the color image in *pixels*:
  keypoints[i].x = u, .y = v, .z = 0, confidence = the detector's score (frame_id
  camera_color_optical_frame; NaN where not detected).

Depth image and keypoints of one frame share ``header.stamp``. Readers stop at the first unreadable record
of a truncated or corrupt file and keep what came before (with a note); a file with nothing usable, a
topic with the wrong schema, or a message that does not decode raises ``RecordingError``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from mcap.reader import NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer

from human_tracker.frames import Person, SkeletonFrame
from human_tracker.skeleton_files import RecordingError, SkeletonRecording
from ssm_common.message_definitions import MessageDefinitionError, full_definition_text
from ssm_common.ros_time import ns_to_stamp, stamp_to_ns
from ssm_supervisor.keypoints import KEYPOINT_INDEX, KEYPOINT_NAMES, NUM_KEYPOINTS
from ssm_supervisor.topics import SKELETONS

DEPTH_TOPIC = "/camera/aligned_depth_to_color/image_raw"
CAMERA_INFO_TOPIC = "/camera/color/camera_info"
KEYPOINTS_2D_TOPIC = "/human/keypoints_2d"
SKELETONS_TYPE = "ssm_interfaces/msg/Skeletons"
IMAGE_TYPE = "sensor_msgs/msg/Image"
CAMERA_INFO_TYPE = "sensor_msgs/msg/CameraInfo"
MAX_RECORD_BYTES = 256 * 2**20


# ----- message definitions ------------------------------------------------------------------------------
def message_definition(type_name: str) -> str:
    """Concatenated ros2msg definition of ``pkg/msg/Name`` and all its dependencies, in rosbag2's layout
    (``ssm_common.message_definitions``); RecordingError when a .msg file is not installed."""
    try:
        return full_definition_text(type_name)
    except MessageDefinitionError as exc:
        raise RecordingError(f"message definition of {type_name!r}: {exc}") from exc


# ----- helpers -----------------------------------------------------------------------------------------
def _point(p) -> dict:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def skeletons_message(stamp_ns: int, frame_id: str, people) -> dict:
    """A Skeletons message (dict for mcap_ros2) from ``Person`` objects."""
    header = {"stamp": ns_to_stamp(stamp_ns), "frame_id": frame_id}
    return {
        "header": header,
        "skeletons": [
            {
                "header": header,
                "person_id": int(p.person_id),
                "keypoint_names": list(KEYPOINT_NAMES),
                "keypoints": [_point(k) for k in p.keypoints_m],
                "confidence": [float(c) for c in p.confidence],
                "position_uncertainty_m": []
                if getattr(p, "position_uncertainty_m", None) is None
                else [float(u) for u in p.position_uncertainty_m],
                "cameras": list(getattr(p, "cameras", ())),
            }
            for p in people
        ],
    }


def _scan(path, topics: dict[str, tuple[str, ...]], on_message) -> list[str]:
    """Pass every message of ``topics`` (topic -> accepted schema names) to ``on_message(topic, decoded)``
    until the end of the file or its first unreadable record; returns the notes (truncation)."""
    src = str(path)
    try:
        f = open(path, "rb")
    except OSError as e:
        raise RecordingError(f"cannot open {src}: {e}") from e
    factory = DecoderFactory()
    decoders: dict[int, object] = {}
    count, notes = 0, []
    try:
        reader = NonSeekingReader(f, validate_crcs=True, record_size_limit=MAX_RECORD_BYTES)
        for schema, channel, message in reader.iter_messages(topics=list(topics), log_time_order=False):
            name = schema.name if schema is not None else ""
            if name not in topics[channel.topic]:
                expected = " or ".join(topics[channel.topic])
                raise RecordingError(f"{src}: topic {channel.topic} has type {name!r}, expected {expected}")
            dec = decoders.get(channel.id)
            if dec is None:
                dec = factory.decoder_for(channel.message_encoding, schema)
                if dec is None:
                    raise RecordingError(
                        f"{src}: topic {channel.topic}: cannot decode encoding {channel.message_encoding!r}"
                    )
                decoders[channel.id] = dec
            try:
                msg = dec(message.data)
            except Exception as e:  # any decoding failure is a corrupt message
                raise RecordingError(
                    f"{src}: a {name} message on {channel.topic} does not decode: {e}"
                ) from e
            on_message(channel.topic, msg)
            count += 1
    except RecordingError:
        raise
    except Exception as e:  # the mcap reader raises many types on damaged files
        notes.append(
            f"{src}: unreadable after {count} messages (truncated or corrupt): {type(e).__name__}: {e}"
        )
    finally:
        f.close()
    return notes


# ----- skeleton recordings -----------------------------------------------------------------------------
def write_skeletons_mcap(
    path, frames, start_ns: int = 1_700_000_000_000_000_000, topic: str = SKELETONS
) -> None:
    """Write ``SkeletonFrame`` objects as Skeletons messages; stamp = start_ns + t_s."""
    with open(path, "wb") as f, Writer(f) as w:
        schema = w.register_msgdef(SKELETONS_TYPE, message_definition(SKELETONS_TYPE))
        for fr in frames:
            ns = start_ns + int(round(fr.t_s * 1e9))
            w.write_message(
                topic, schema, skeletons_message(ns, fr.frame_id, fr.people), log_time=ns, publish_time=ns
            )


def _person_from_msg(sk, src: str) -> tuple[Person, list[str]]:
    notes = []
    names = list(sk.keypoint_names) if len(sk.keypoint_names) else list(KEYPOINT_NAMES)
    if len(names) != len(sk.keypoints) or len(sk.confidence) != len(sk.keypoints):
        raise RecordingError(
            f"{src}: person {sk.person_id}: {len(names)} names, {len(sk.keypoints)} keypoints,"
            f" {len(sk.confidence)} confidences"
        )
    kp = np.full((NUM_KEYPOINTS, 3), np.nan)
    conf = np.zeros(NUM_KEYPOINTS)
    for name, p, c in zip(names, sk.keypoints, sk.confidence, strict=True):
        k = KEYPOINT_INDEX.get(name)
        if k is None:
            notes.append(f"unknown keypoint name {name!r} ignored")
            continue
        kp[k] = (p.x, p.y, p.z)
        conf[k] = c
    person = Person.checked(int(sk.person_id), kp, conf)
    bounds = list(getattr(sk, "position_uncertainty_m", ()) or ())  # absent in older recordings
    if len(bounds) == len(names):
        unc = np.full(NUM_KEYPOINTS, np.nan)
        for name, u in zip(names, bounds, strict=True):
            if name in KEYPOINT_INDEX:
                unc[KEYPOINT_INDEX[name]] = u
        person = replace(person, position_uncertainty_m=unc)
    cams = tuple(getattr(sk, "cameras", ()) or ())
    return (replace(person, cameras=cams) if cams else person), notes


def read_skeletons_mcap(path, topic: str = SKELETONS) -> SkeletonRecording:
    """Read the Skeletons of ``topic`` (times from header.stamp, relative to the first)."""
    src = str(path)
    messages: list = []
    scan_notes = _scan(
        path, {topic: (SKELETONS_TYPE, "ssm_interfaces/Skeletons")}, lambda _, m: messages.append(m)
    )
    if not messages:
        raise RecordingError(
            f"{src}: no {SKELETONS_TYPE} messages on {topic}" + ("; " + scan_notes[0] if scan_notes else "")
        )
    items = []
    notes = list(scan_notes)
    frame_ids = set()
    for msg in messages:
        people = []
        for sk in msg.skeletons:
            person, n = _person_from_msg(sk, src)
            people.append(person)
            notes += [f"{src}: {x}" for x in n if f"{src}: {x}" not in notes]
        frame_ids.add(msg.header.frame_id or "panda_link0")
        items.append((stamp_to_ns(msg.header.stamp), tuple(people)))
    if len(frame_ids) > 1:
        raise RecordingError(f"{src}: messages use several frame_id values {sorted(frame_ids)}")
    items.sort(key=lambda x: x[0])
    t0 = items[0][0]
    frame_id = frame_ids.pop()
    frames = tuple(
        SkeletonFrame(i, (ns - t0) * 1e-9, people, frame_id) for i, (ns, people) in enumerate(items)
    )
    return SkeletonRecording(frames, frame_id, t0 * 1e-9, tuple(notes))


# ----- depth recordings --------------------------------------------------------------------------------
@dataclass(frozen=True)
class DepthRecordFrame:
    """One frame of a depth recording: stamp [ns], depth (H, W) in metres-per-unit units, 2D keypoints."""

    stamp_ns: int
    depth: np.ndarray  # (H, W) uint16 in units of depth_unit_m (0.001: millimetres); 0 = no depth
    depth_unit_m: float
    person_ids: tuple[int, ...]
    uv_px: np.ndarray  # (P, 18, 2), NaN = missing
    score: np.ndarray  # (P, 18)


@dataclass(frozen=True)
class CameraInfo:
    width_px: int
    height_px: int
    k: np.ndarray  # (3, 3)
    d: np.ndarray  # distortion coefficients (plumb_bob), may be empty
    distortion_model: str


def write_depth_mcap(
    path,
    frames,
    camera_info: CameraInfo,
    frame_id: str = "camera_color_optical_frame",
    topics: tuple[str, str, str] = (DEPTH_TOPIC, CAMERA_INFO_TOPIC, KEYPOINTS_2D_TOPIC),
) -> None:
    """Write ``DepthRecordFrame`` objects (uint16 mm depth) with one CameraInfo per frame."""
    depth_topic, info_topic, kp_topic = topics
    with open(path, "wb") as f, Writer(f) as w:
        s_img = w.register_msgdef(IMAGE_TYPE, message_definition(IMAGE_TYPE))
        s_info = w.register_msgdef(CAMERA_INFO_TYPE, message_definition(CAMERA_INFO_TYPE))
        s_kp = w.register_msgdef(SKELETONS_TYPE, message_definition(SKELETONS_TYPE))
        for fr in frames:
            header = {"stamp": ns_to_stamp(fr.stamp_ns), "frame_id": frame_id}
            img = np.ascontiguousarray(fr.depth, dtype="<u2")
            h, wd = img.shape
            info = {
                "header": header,
                "height": camera_info.height_px,
                "width": camera_info.width_px,
                "distortion_model": camera_info.distortion_model,
                "d": [float(x) for x in camera_info.d],
                "k": [float(x) for x in np.asarray(camera_info.k).ravel()],
                "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "p": [float(x) for x in np.column_stack([camera_info.k, np.zeros(3)]).ravel()],
                "binning_x": 0,
                "binning_y": 0,
                "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
            }
            w.write_message(info_topic, s_info, info, log_time=fr.stamp_ns, publish_time=fr.stamp_ns)
            image = {"header": header, "height": h, "width": wd, "encoding": "16UC1", "is_bigendian": 0,
                     "step": 2 * wd, "data": img.tobytes()}  # fmt: skip
            w.write_message(depth_topic, s_img, image, log_time=fr.stamp_ns, publish_time=fr.stamp_ns)
            people = [
                Person(pid, np.column_stack([fr.uv_px[i], np.zeros(NUM_KEYPOINTS)]), np.asarray(fr.score[i]))
                for i, pid in enumerate(fr.person_ids)
            ]
            w.write_message(kp_topic, s_kp, skeletons_message(fr.stamp_ns, frame_id, people),
                            log_time=fr.stamp_ns, publish_time=fr.stamp_ns)  # fmt: skip


def _image_array(msg, src: str) -> tuple[np.ndarray, float]:
    h, w, step, enc = int(msg.height), int(msg.width), int(msg.step), str(msg.encoding)
    data = bytes(msg.data) if not isinstance(msg.data, bytes | bytearray) else msg.data
    if enc in ("16UC1", "mono16"):
        dtype, unit, size = (">u2" if msg.is_bigendian else "<u2"), 0.001, 2
    elif enc == "32FC1":
        dtype, unit, size = (">f4" if msg.is_bigendian else "<f4"), 1.0, 4
    else:
        raise RecordingError(
            f"{src}: depth encoding {enc!r} not supported (16UC1 / mono16 in mm, 32FC1 in m)"
        )
    if h <= 0 or w <= 0 or step < w * size or len(data) < h * step:
        raise RecordingError(f"{src}: depth image {w}x{h} step {step} with {len(data)} bytes is inconsistent")
    rows = np.frombuffer(data[: h * step], dtype=np.uint8).reshape(h, step)[:, : w * size]
    arr = rows.copy().view(dtype).reshape(h, w)
    if enc == "32FC1":  # metres -> millimetres (0 = invalid), like the 16UC1 streams
        mm = np.where(np.isfinite(arr) & (arr > 0), np.round(arr.astype(np.float64) / 0.001), 0.0)
        return np.clip(mm, 0, 65535).astype(np.uint16), 0.001
    return arr.astype(np.uint16), unit


def _keypoints_2d(msg, src: str) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    ids, uvs, scores = [], [], []
    for sk in msg.skeletons:
        person, _ = _person_from_msg(sk, src)
        ids.append(person.person_id)
        uvs.append(person.keypoints_m[:, :2])
        scores.append(person.confidence)
    return (
        tuple(ids),
        np.array(uvs).reshape(-1, NUM_KEYPOINTS, 2),
        np.array(scores, dtype=float).reshape(-1, NUM_KEYPOINTS),
    )


def read_depth_mcap(
    path,
    topics: tuple[str, str, str] = (DEPTH_TOPIC, CAMERA_INFO_TOPIC, KEYPOINTS_2D_TOPIC),
    on_frame=None,
) -> tuple[list[DepthRecordFrame], CameraInfo, list[str]]:
    """Depth frames paired with their 2D keypoints by stamp, the camera info, and notes.

    Streams the file: a frame is formed as soon as its image, its keypoints (same header.stamp) and a
    camera info are known, and handed to ``on_frame(frame, info)`` if given (then not kept: a long
    recording never sits in memory), else collected and returned.
    """
    src = str(path)
    depth_topic, info_topic, kp_topic = topics
    state = {"info": None, "count": 0}
    depth: dict[int, tuple[np.ndarray, float]] = {}
    kps: dict[int, tuple[tuple[int, ...], np.ndarray, np.ndarray]] = {}
    waiting: list[int] = []  # complete pairs that came before the first camera info
    frames: list[DepthRecordFrame] = []
    notes: list[str] = []

    def emit(ns: int) -> None:
        info = state["info"]
        img, unit = depth.pop(ns)
        ids, uv, score = kps.pop(ns)
        if img.shape != (info.height_px, info.width_px):
            size = f"{info.height_px}x{info.width_px}"
            notes.append(f"{src}: depth image at {ns} is {img.shape}, camera info {size}: skipped")
            return
        fr = DepthRecordFrame(ns, img, unit, ids, uv, score)
        state["count"] += 1
        if on_frame is None:
            frames.append(fr)
        else:
            on_frame(fr, info)

    def handle(topic: str, msg) -> None:
        if topic == info_topic:
            if state["info"] is None:
                k = np.asarray(msg.k, dtype=float).reshape(3, 3)
                d = np.asarray(msg.d, dtype=float)
                state["info"] = CameraInfo(int(msg.width), int(msg.height), k, d, str(msg.distortion_model))
                for ns in waiting:
                    emit(ns)
                waiting.clear()
            return
        ns = stamp_to_ns(msg.header.stamp)
        if topic == depth_topic:
            depth[ns] = _image_array(msg, src)
        else:
            kps[ns] = _keypoints_2d(msg, src)
        if ns in depth and ns in kps:
            if state["info"] is None:
                waiting.append(ns)
            else:
                emit(ns)

    types = {
        depth_topic: (IMAGE_TYPE, "sensor_msgs/Image"),
        info_topic: (CAMERA_INFO_TYPE, "sensor_msgs/CameraInfo"),
        kp_topic: (SKELETONS_TYPE, "ssm_interfaces/Skeletons"),
    }
    notes[:0] = _scan(path, types, handle)
    if state["info"] is None:
        raise RecordingError(f"{src}: no CameraInfo on {info_topic}" + ("; " + notes[0] if notes else ""))
    unpaired = len(depth) + len(kps)
    if unpaired:
        notes.append(
            f"{src}: {unpaired} depth images or keypoint messages without a partner (same stamp) skipped"
        )
    if state["count"] == 0:
        raise RecordingError(f"{src}: no depth image with 2D keypoints of the same stamp and size" +
                             ("; " + "; ".join(notes) if notes else ""))  # fmt: skip
    frames.sort(key=lambda f: f.stamp_ns)
    return frames, state["info"], notes
