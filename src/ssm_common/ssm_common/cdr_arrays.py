"""The cell's numeric hot messages to and from CDR bytes in one numpy pass (issue 16: a faster sim-time cell).

The simulated robot publishes a JointState every 1 ms and a 51-point JointTrajectory (its reference window)
every 10 ms, and the supervisor reads every reference. Built as Python messages and serialized by rclpy, a
reference costs about 0.2 ms to publish and 0.4 ms to read (deserialize and convert); here its layout is
computed once (``_Layout``: the offset of every field, with XCDR1's alignment of each primitive to its size
relative to the payload start, ``ssm_common.cdr``) and a message is a copy of a template with its stamp
and its float64 values written or read through index arrays: tens of microseconds. What rclpy deserializes
from these bytes is the message built field by field (the tests compare them; only the padding bytes, which
rclpy leaves uninitialised, and its trailing slack differ from ``serialize_message``'s).

- ``JointStateEncoder(names, frame_id).encode(stamp_ns, position, velocity, effort)``: sensor_msgs/JointState.
- ``TrajectoryEncoder(names, frame_id).encode(stamp_ns, times_from_start_ns, q, dq, ddq)``: a
  trajectory_msgs/JointTrajectory (positions, velocities, accelerations; no effort): the reference window
  and the supervisor's stop trajectory.
- ``decode_trajectory(data)``: (stamp, joint names, times from start, q, dq, ddq (n, k)) of any little-endian
  JointTrajectory whose points all carry k positions, velocities and accelerations and no effort;
  ``CdrError`` for anything else (the caller then deserializes the general way).
"""

from __future__ import annotations

import functools
import struct

import numpy as np

from .cdr import ENCAPSULATION_SIZE, CdrCursor, CdrError
from .ros_time import NANOSEC_MAX, ns_to_sec_nanosec

_HEADER = b"\x00\x01\x00\x00"  # little-endian plain CDR
_STAMP = struct.Struct("<iI")
_F64 = np.dtype("<f8")


class _Layout:
    """A little-endian XCDR1 payload being laid out: bytes so far and the payload offset of each float64
    written (so values can later be written or read in place)."""

    def __init__(self) -> None:
        self.buf = bytearray(_HEADER)

    @property
    def offset(self) -> int:
        return len(self.buf) - ENCAPSULATION_SIZE

    def align(self, size: int) -> None:
        self.buf += b"\x00" * (-self.offset % size)

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += struct.pack("<I", value)

    def stamp(self, sec: int, nanosec: int) -> None:
        self.align(4)
        self.buf += _STAMP.pack(sec, nanosec)

    def string(self, text: str) -> None:
        raw = text.encode() + b"\x00"
        self.u32(len(raw))
        self.buf += raw

    def header(self, frame_id: str) -> None:
        self.stamp(0, 0)
        self.string(frame_id)

    def strings(self, texts) -> None:
        self.u32(len(texts))
        for t in texts:
            self.string(t)

    def f64_sequence(self, n: int) -> np.ndarray:
        """A sequence of n zeros; the float64 indices (payload offset / 8) of its elements."""
        self.u32(n)
        if n:
            self.align(8)
        first = self.offset // 8
        self.buf += b"\x00" * (8 * n)
        return first + np.arange(n)


class _Template:
    """A laid-out message: its bytes, the float64 indices where its arrays go and the uint32 indices
    (payload offset / 4) of the words written at each encoding."""

    def __init__(self, layout: _Layout, f64_indices: list[np.ndarray], u32_indices: np.ndarray | None = None):
        self.template = bytes(layout.buf)
        self.f64_indices, self.u32_indices = f64_indices, u32_indices
        self.n_f64 = (len(self.template) - ENCAPSULATION_SIZE) // 8
        self.n_u32 = (len(self.template) - ENCAPSULATION_SIZE) // 4

    def encode(self, stamp_ns: int, arrays, words=None) -> bytes:
        buf = bytearray(self.template)
        _STAMP.pack_into(buf, ENCAPSULATION_SIZE, *ns_to_sec_nanosec(int(stamp_ns)))
        view = np.frombuffer(buf, dtype=_F64, count=self.n_f64, offset=ENCAPSULATION_SIZE)
        for index, values in zip(self.f64_indices, arrays, strict=True):
            view[index] = values
        if words is not None:
            np.frombuffer(buf, dtype="<u4", count=self.n_u32, offset=ENCAPSULATION_SIZE)[self.u32_indices] = (
                words
            )
        return bytes(buf)


class JointStateEncoder:
    """sensor_msgs/JointState of fixed joint ``names`` (module docstring)."""

    def __init__(self, names, frame_id: str = "") -> None:
        lay = _Layout()
        lay.header(frame_id)
        lay.strings(list(names))
        n = len(names)
        self._t = _Template(lay, [lay.f64_sequence(n), lay.f64_sequence(n), lay.f64_sequence(n)])

    def encode(self, stamp_ns: int, position, velocity, effort) -> bytes:
        """The serialized message stamped ``stamp_ns`` with these (n,) arrays."""
        return self._t.encode(stamp_ns, (position, velocity, effort))


class TrajectoryEncoder:
    """trajectory_msgs/JointTrajectory of fixed joint ``names``, each point with positions, velocities and
    accelerations (no effort). The layout of each number of points is made once and kept."""

    def __init__(self, names, frame_id: str = "") -> None:
        self.names, self.frame_id = list(names), frame_id
        self._templates: dict[int, _Template] = {}

    def encode(self, stamp_ns: int, times_from_start_ns, q, dq, ddq) -> bytes:
        """The serialized message stamped ``stamp_ns``: point i at ``times_from_start_ns[i]`` (integer ns,
        >= 0) with the rows i of the (points, joints) arrays."""
        t_ns = np.asarray(times_from_start_ns, dtype=np.int64)
        words = np.stack([t_ns // 1_000_000_000, t_ns % 1_000_000_000], axis=1)
        return self._template(len(t_ns)).encode(stamp_ns, (q, dq, ddq), words)

    def _template(self, n: int) -> _Template:
        """The layout of n points, made once. When a point repeats with the same alignment (``_point_layout``:
        always with the float64 arrays of 8-byte multiples, e.g. 7 joints), the header and the names are
        followed by n copies of one point: a stop of a new length costs tens of microseconds on its path,
        not a millisecond of field-by-field layout."""
        t = self._templates.get(n)
        if t is None:
            lay = _Layout()
            lay.header(self.frame_id)
            lay.strings(self.names)
            lay.u32(n)
            k, first = len(self.names), lay.offset  # payload offset of point 0
            size, counts, floats, duration = _point_layout(first % 8, k)
            if size % 8:
                return self._field_by_field(lay, n)
            point = bytearray(size)
            for offset, length in zip(counts, (k, k, k, 0), strict=True):  # q, dq, ddq; no effort
                struct.pack_into("<I", point, int(offset), length)
            lay.buf += bytes(point) * n
            starts = first + size * np.arange(n)
            idx = (starts[None, :, None] + floats[:, None, :]) // 8  # (3, n, k) float64 indices
            durations = (starts[:, None] + duration[None, :]) // 4  # (n, 2) uint32 indices: sec, nanosec
            t = self._templates[n] = _Template(lay, list(idx), durations)
        return t

    def _field_by_field(self, lay: _Layout, n: int) -> _Template:
        """``_template`` for points whose alignment changes from one to the next: each laid out in turn."""
        k = len(self.names)
        idx = np.empty((3, n, k), dtype=np.int64)
        durations = np.empty((n, 2), dtype=np.int64)
        for i in range(n):
            for a in range(3):
                idx[a, i] = lay.f64_sequence(k)
            lay.f64_sequence(0)  # effort
            lay.stamp(0, 0)
            durations[i] = (lay.offset // 4 - 2, lay.offset // 4 - 1)
        t = self._templates[n] = _Template(lay, list(idx), durations)
        return t


def durations_ns(times_s) -> np.ndarray:
    """Times [s] >= 0 as integer ns, each as ``ros_time.s_to_sec_nanosec`` rounds it (whole seconds down,
    nanoseconds to the nearest, capped at 999 999 999): the durations a message built field by field had."""
    t = np.asarray(times_s, dtype=float)
    sec = np.floor(t)
    nanosec = np.minimum(np.round((t - sec) * 1e9), NANOSEC_MAX)
    return sec.astype(np.int64) * 1_000_000_000 + nanosec.astype(np.int64)


def decode_trajectory(data: bytes) -> tuple:
    """(stamp (sec, nanosec), joint names, times from start (n, 2) int64 (sec, nanosec), q, dq, ddq (n, k))
    of a serialized JointTrajectory whose n points all hold k positions, velocities and accelerations (k =
    the joint names) and no effort; ``CdrError`` if it is not one (truncated, other lengths, big-endian).

    The points are laid out once (``_point_layout``) and read through index arrays after one vectorised
    check of their length words."""
    cur = CdrCursor(data)
    sec, nanosec = cur.stamp()
    cur.skip_string()
    names = cur.strings()
    k, n = len(names), cur.u32()
    first = cur.pos - ENCAPSULATION_SIZE  # payload offset of point 0
    size, counts, floats, duration = _point_layout(first % 8, k)
    if size % 8:  # the points do not repeat with the same alignment: never with float64 arrays
        raise CdrError("unexpected JointTrajectoryPoint layout")
    if ENCAPSULATION_SIZE + first + size * n > len(data):  # before anything is sized by n
        raise CdrError(f"message truncated: {n} points of {k} joints need {first + size * n} payload bytes")
    starts = first + size * np.arange(n)
    words = np.frombuffer(data, dtype="<u4", count=(len(data) - ENCAPSULATION_SIZE) // 4,
                          offset=ENCAPSULATION_SIZE)  # fmt: skip
    found = words[(starts[:, None] + counts[None, :]) // 4]
    if n and not (np.all(found[:, :3] == k) and np.all(found[:, 3] == 0)):
        raise CdrError(f"points not all of {k} positions, velocities, accelerations and no effort")
    f64 = np.frombuffer(
        data, dtype=_F64, count=(len(data) - ENCAPSULATION_SIZE) // 8, offset=ENCAPSULATION_SIZE
    )
    values = f64[(starts[:, None, None] + floats[None, :, :]) // 8]  # (n, 3, k)
    d = words[(starts[:, None] + duration[None, :]) // 4].astype(np.int64)
    d[:, 0] = d[:, 0].astype(np.uint32).astype(np.int32)  # Duration.sec is an int32
    return (sec, nanosec), names, d, values[:, 0], values[:, 1], values[:, 2]


@functools.lru_cache(maxsize=64)
def _point_layout(phase: int, k: int) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """A JointTrajectoryPoint of k positions, velocities, accelerations and no effort that starts at a
    payload offset = ``phase`` (mod 8): (size, offsets of its 4 length words, (3, k) offsets of its float64
    values, offsets of the Duration's sec and nanosec), relative to its start. Kept per (phase, k): the
    arrays are shared, never written."""
    lay = _Layout()
    lay.buf += b"\x00" * phase
    counts, floats = [], []
    for a in range(4):
        lay.align(4)
        counts.append(lay.offset - phase)
        floats.append(8 * lay.f64_sequence(k if a < 3 else 0) - phase)
    lay.stamp(0, 0)
    end = lay.offset - phase
    return end, np.array(counts), np.array(floats[:3]), np.array([end - 8, end - 4])
