"""Reading a serialized (CDR) ROS 2 message without deserialising it: its header stamp.

A serialized message starts with a 4-byte encapsulation header (byte 1: 0x01 little-endian, 0x00 big-endian);
a message whose first field is a std_msgs/Header then has ``int32 sec`` and ``uint32 nanosec`` at bytes 4..12.
Used where only the stamp of a raw sample matters (the supervisor's polled joint states, the simulated
robot's lockstep on skeletons and recorder progress).
"""

from __future__ import annotations

import struct


def header_stamp_ns(data: bytes) -> int:
    """header.stamp [ns] of a serialized message whose first field is a std_msgs/Header; 0 when the bytes
    are too short to hold one."""
    if len(data) < 12:
        return 0
    sec, nanosec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nanosec
