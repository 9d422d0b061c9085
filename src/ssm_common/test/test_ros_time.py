"""ROS 2 times without ROS (``ros_time``) and the one reader of a raw stamp (``cdr.stamp_ns``) on bad input."""

from __future__ import annotations

import struct
from dataclasses import dataclass

import pytest

from ssm_common.cdr import set_stamp, stamp_ns
from ssm_common.ros_time import (
    ns_to_sec_nanosec,
    ns_to_stamp,
    s_to_sec_nanosec,
    s_to_stamp,
    stamp_to_ns,
    stamp_to_s,
)


@dataclass
class Time:
    """Stands in for builtin_interfaces/Time (keyword constructor, ``sec`` and ``nanosec`` fields)."""

    sec: int = 0
    nanosec: int = 0


def test_seconds_round_to_the_nearest_nanosecond_and_never_overflow_nanosec() -> None:
    assert s_to_sec_nanosec(12.5) == (12, 500_000_000)
    assert s_to_sec_nanosec(0.0) == (0, 0)
    assert s_to_sec_nanosec(1.2) == (1, 200_000_000)  # 0.2 is not exact in binary: rounded, not truncated
    assert s_to_sec_nanosec(1.9999999999) == (1, 999_999_999)  # capped, so the stamp stays valid
    assert s_to_sec_nanosec(-0.25) == (-1, 750_000_000)  # ROS form of a negative time: sec < 0, nanosec >= 0
    with pytest.raises(ValueError):
        s_to_sec_nanosec(float("nan"))
    with pytest.raises(OverflowError):
        s_to_sec_nanosec(float("inf"))


def test_nanoseconds_are_split_exactly() -> None:
    assert ns_to_sec_nanosec(1_700_000_000_123_456_789) == (1_700_000_000, 123_456_789)
    assert ns_to_sec_nanosec(-1) == (-1, 999_999_999)


def test_stamps_of_any_message_class_round_trip() -> None:
    stamp = s_to_stamp(3.25, Time)
    assert stamp == Time(sec=3, nanosec=250_000_000)
    assert stamp_to_s(stamp) == 3.25 and stamp_to_ns(stamp) == 3_250_000_000
    assert s_to_stamp(3.25) == {"sec": 3, "nanosec": 250_000_000}  # the dict form mcap_ros2 serialises
    assert ns_to_stamp(7_000_000_001, Time) == Time(7, 1)
    assert stamp_to_ns(ns_to_stamp(123_456_789_012, Time)) == 123_456_789_012


def _raw(sec: int, nanosec: int, encapsulation: bytes = b"\x00\x01\x00\x00", endian: str = "<") -> bytes:
    """A serialized message whose first field is a stamp, followed by a frame id."""
    return encapsulation + struct.pack(endian + "iI", sec, nanosec) + b"\x01\x00\x00\x00\x00"


def test_raw_stamp_reader_returns_none_on_every_bad_input() -> None:
    assert stamp_ns(_raw(5, 7)) == 5_000_000_007
    assert stamp_ns(_raw(5, 7, b"\x00\x00\x00\x00", ">")) == 5_000_000_007  # big-endian
    assert stamp_ns(set_stamp(_raw(5, 7), 9_000_000_001)) == 9_000_000_001
    for bad in (
        b"",
        b"\x00\x01",  # shorter than encapsulation + stamp
        _raw(0, 0),  # unset stamp
        _raw(-1, 0),  # before the epoch
        _raw(1, 1_000_000_000),  # nanosec out of range
        _raw(1, 0, b"\x00\x05\x00\x00"),  # unknown encapsulation
        _raw(1, 0, b"\x01\x01\x00\x00"),  # not a CDR encapsulation header
    ):
        assert stamp_ns(bad) is None, bad
