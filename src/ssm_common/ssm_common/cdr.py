"""Just enough CDR (OMG XCDR1, as ROS 2 serializes messages) to read stamps and fixed layouts fast.

A serialized ROS 2 message starts with a 4-byte encapsulation header: ``00 01 00 00`` for little-endian
plain CDR (what Fast DDS and Cyclone write on x86/ARM), ``00 00 00 00`` for big-endian. The payload follows;
every primitive is aligned to its own size (at most 8) relative to the start of the payload (byte 4).

Stamps: a message whose first field is ``std_msgs/Header`` (or a bare ``builtin_interfaces/Time``, as in
``rosgraph_msgs/Clock``) has ``int32 sec`` at payload offset 0 and ``uint32 nanosec`` at offset 4, so the
publish stamp is bytes 4..12 of the serialized message and can be read without deserialising anything
(:func:`stamp_ns`). ``stamp_ns`` is the project's one reader of a raw stamp (the recorder, the replay, the
supervisor's polled joint states, the simulated robot's lockstep): on bad input (too short, an unknown
encapsulation, a negative ``sec``, ``nanosec >= 1e9``) and on an unset stamp (0) it returns None, never 0,
so a caller cannot mistake a missing stamp for the epoch; each caller says what None means for it.

:class:`CdrCursor` walks a payload field by field (strings, sequences of float64, ...) for the fast readers
of fixed-layout messages in ``bag_reader``.
"""

from __future__ import annotations

import struct

import numpy as np

from .ros_time import NS_PER_S, ns_to_sec_nanosec

ENCAPSULATION_SIZE = 4
_LITTLE_ENDIAN_IDS = (0x01, 0x07)  # CDR_LE, CDR2_LE
_BIG_ENDIAN_IDS = (0x00, 0x06)  # CDR_BE, CDR2_BE
_STAMP_LE = struct.Struct("<iI")
_STAMP_BE = struct.Struct(">iI")


class CdrError(ValueError):
    """Serialized bytes do not match the expected CDR layout (truncated, wrong type, big-endian, ...)."""


def stamp_ns(data: bytes) -> int | None:
    """Stamp [ns] of a message that starts with a Header or Time, or None if absent, zero or invalid.

    Reads only bytes 4..12 (``int32 sec``, ``uint32 nanosec``); a zero stamp (never set), a negative
    ``sec`` or ``nanosec >= 1e9`` give None so that the caller falls back to the receive time.
    """
    if len(data) < ENCAPSULATION_SIZE + 8 or data[0] != 0:
        return None
    kind = data[1]
    if kind in _LITTLE_ENDIAN_IDS:
        sec, nanosec = _STAMP_LE.unpack_from(data, ENCAPSULATION_SIZE)
    elif kind in _BIG_ENDIAN_IDS:
        sec, nanosec = _STAMP_BE.unpack_from(data, ENCAPSULATION_SIZE)
    else:
        return None
    if sec < 0 or nanosec >= NS_PER_S or (sec == 0 and nanosec == 0):
        return None
    return sec * NS_PER_S + nanosec


def set_stamp(data: bytes, stamp_ns_: int) -> bytes:
    """A copy of a little-endian message with its leading Header/Time stamp replaced (no deserialisation)."""
    if len(data) < ENCAPSULATION_SIZE + 8 or data[0] != 0 or data[1] not in _LITTLE_ENDIAN_IDS:
        raise CdrError("set_stamp needs a little-endian CDR message that starts with a stamp")
    sec, nanosec = ns_to_sec_nanosec(stamp_ns_)
    out = bytearray(data)
    _STAMP_LE.pack_into(out, ENCAPSULATION_SIZE, sec, nanosec)
    return bytes(out)


class CdrCursor:
    """Little-endian XCDR1 reader of one serialized message (offsets include the 4-byte header)."""

    __slots__ = ("data", "pos", "end", "_origin")

    def __init__(self, data: bytes | memoryview, start: int = 0, end: int | None = None):
        self.data = data
        self.end = len(data) if end is None else end
        if self.end - start < ENCAPSULATION_SIZE:
            raise CdrError("message shorter than the CDR encapsulation header")
        if data[start] != 0 or data[start + 1] not in _LITTLE_ENDIAN_IDS:
            raise CdrError(f"unsupported CDR encapsulation {bytes(data[start : start + 2]).hex()}")
        self.pos = start + ENCAPSULATION_SIZE
        self._origin = start + ENCAPSULATION_SIZE

    def align(self, size: int) -> None:
        rel = (self.pos - self._origin) % size
        if rel:
            self.pos += size - rel

    def _need(self, size: int) -> None:
        if self.pos + size > self.end:
            raise CdrError(f"message truncated: need {size} bytes at offset {self.pos}, size {self.end}")

    def u32(self) -> int:
        self.align(4)
        self._need(4)
        value = int.from_bytes(self.data[self.pos : self.pos + 4], "little")
        self.pos += 4
        return value

    def i32(self) -> int:
        value = self.u32()
        return value - (1 << 32) if value >= (1 << 31) else value

    def u8(self) -> int:
        self._need(1)
        value = self.data[self.pos]
        self.pos += 1
        return int(value)

    def boolean(self) -> bool:
        return self.u8() != 0

    def f64(self) -> float:
        self.align(8)
        self._need(8)
        (value,) = struct.unpack_from("<d", self.data, self.pos)
        self.pos += 8
        return value

    def string(self) -> str:
        length = self.u32()  # includes the terminating NUL
        self._need(length)
        raw = bytes(self.data[self.pos : self.pos + max(length - 1, 0)])
        self.pos += length
        return raw.decode("utf-8", errors="replace")

    def skip_string(self) -> None:
        length = self.u32()
        self._need(length)
        self.pos += length

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def skip_strings(self) -> None:
        for _ in range(self.u32()):
            self.skip_string()

    def f64_array(self, count: int) -> np.ndarray:
        if count == 0:
            return np.zeros(0)
        self.align(8)
        self._need(8 * count)
        out = np.frombuffer(self.data, dtype="<f8", count=count, offset=self.pos).astype(np.float64)
        self.pos += 8 * count
        return out

    def f32_array(self, count: int) -> np.ndarray:
        if count == 0:
            return np.zeros(0, dtype=np.float32)
        self.align(4)
        self._need(4 * count)
        out = np.frombuffer(self.data, dtype="<f4", count=count, offset=self.pos).astype(np.float32)
        self.pos += 4 * count
        return out

    def f64_sequence(self) -> np.ndarray:
        return self.f64_array(self.u32())

    def f32_sequence(self) -> np.ndarray:
        return self.f32_array(self.u32())

    def stamp(self) -> tuple[int, int]:
        sec = self.i32()
        nanosec = self.u32()
        return sec, nanosec
