"""ROS 2 times without ROS: ``builtin_interfaces`` Time and Duration to and from seconds and nanoseconds.

A ROS 2 time is ``int32 sec`` plus ``uint32 nanosec`` (0 <= nanosec < 1e9). These functions are the one
home of that arithmetic for the whole project: the nodes (supervisor, simulated robot, tracker, recorder,
replay), the tracker's MCAP recordings and the bag tools. The message class is the caller's: pass
``builtin_interfaces.msg.Time`` or ``Duration`` as ``stamp_type`` (the default, ``dict``, gives the
``{"sec": ..., "nanosec": ...}`` form that ``mcap_ros2`` serialises), so this module imports nothing of ROS.

Reading the stamp of a *serialized* message without deserialising it is ``ssm_common.cdr.stamp_ns``;
the ``ros2msg`` schema text of a type is ``ssm_common.message_definitions``.

Bad input: a non-finite time in seconds raises ValueError (``math.floor``); negative times are represented
as ROS does (sec < 0, 0 <= nanosec < 1e9). ``stamp_to_s`` and ``stamp_to_ns`` read any object with ``sec``
and ``nanosec`` attributes and do not validate them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

NS_PER_S = 1_000_000_000
NANOSEC_MAX = NS_PER_S - 1

T = TypeVar("T")


def s_to_sec_nanosec(t_s: float) -> tuple[int, int]:
    """(sec, nanosec) of a time in seconds: whole seconds rounded down, nanoseconds rounded to the nearest
    and capped at 999 999 999 (so 1.9999999999 s is (1, 999999999), never (1, 1e9)); ValueError if not
    finite."""
    sec = math.floor(t_s)
    return int(sec), min(int(round((t_s - sec) * 1e9)), NANOSEC_MAX)


def ns_to_sec_nanosec(t_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of an integer time in nanoseconds (exact)."""
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    return sec, nanosec


def s_to_stamp(t_s: float, stamp_type: Callable[..., T] = dict) -> T:
    """``stamp_type(sec=..., nanosec=...)`` of a time in seconds (``s_to_sec_nanosec``)."""
    sec, nanosec = s_to_sec_nanosec(t_s)
    return stamp_type(sec=sec, nanosec=nanosec)


def ns_to_stamp(t_ns: int, stamp_type: Callable[..., T] = dict) -> T:
    """``stamp_type(sec=..., nanosec=...)`` of an integer time in nanoseconds (``ns_to_sec_nanosec``)."""
    sec, nanosec = ns_to_sec_nanosec(t_ns)
    return stamp_type(sec=sec, nanosec=nanosec)


def stamp_to_s(stamp: Any) -> float:
    """A Time or Duration (``.sec``, ``.nanosec``) in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_to_ns(stamp: Any) -> int:
    """A Time or Duration (``.sec``, ``.nanosec``) in integer nanoseconds (exact)."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)
