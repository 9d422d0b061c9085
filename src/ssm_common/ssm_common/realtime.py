"""Real-time priorities for the DDS threads on the path of the cell's messages (issue 16, "stops on time
under load"); pure: no rclpy.

The supervisor's cycle thread and the simulated robot's 1 kHz and ROS threads run SCHED_FIFO where the OS
allows it. A message between them also passes through the middleware's own threads, which run under the
normal scheduler: Fast DDS receives shared-memory and UDP traffic in ``dds.shm.<port>`` and
``dds.udp.<port>`` threads and runs the reliable protocol (heartbeats, acknowledgements, retransmissions)
in ``dds.ev.<n>``. Under the normal scheduler a busy machine delays them by milliseconds, and a stop or a
joint state waits with them. Measured with ``bench/cell.py``'s latency part on this 2-vCPU virtual machine
(30 violations per run, several runs on one day): cycle start -> stop at the robot p99 9.3-15.3 ms idle and
9.3-11.6 ms under two busy loops with those threads under the normal scheduler (and once a 56 ms stop,
when they were starved), 6.2-11.8 ms and 5.3-9.0 ms with them at SCHED_FIFO; the stop then reaches the
robot about 0.3 ms after it left the cycle (ssm_bringup README, "Cell benchmark").

The threads block on their sockets and shared-memory ports between messages, so a realtime priority
cannot starve the machine (and the kernel's RT throttling caps RT threads in any case).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

DDS_THREAD_PREFIXES = ("dds.shm.", "dds.udp.", "dds.ev.")  # Fast DDS receive (shared memory, UDP) and events
DDS_THREADS_LEFT = ("dds.shm.wdog",)  # Fast DDS's shared-memory watchdog: housekeeping, not on a message path


def process_threads(task_dir: Path = Path("/proc/self/task")) -> list[tuple[int, str]]:
    """(thread id, name) of every thread of this process (Linux ``/proc``); empty where there is none."""
    threads = []
    for entry in sorted(task_dir.iterdir()) if task_dir.is_dir() else ():
        try:
            threads.append((int(entry.name), (entry / "comm").read_text().strip()))
        except (OSError, ValueError):  # the thread ended meanwhile
            continue
    return threads


def dds_threads(threads: Iterable[tuple[int, str]]) -> list[int]:
    """The ids of the Fast DDS threads that carry messages (module docstring) among (id, name) pairs."""
    return [
        tid
        for tid, name in threads
        if name.startswith(DDS_THREAD_PREFIXES) and not name.startswith(DDS_THREADS_LEFT)
    ]


def raise_to_fifo(tids: Iterable[int], priority: int, setter: Callable | None = None) -> int:
    """SCHED_FIFO ``priority`` for each thread id; how many were raised. OSError when the OS refuses
    (no privilege): the caller logs it and the threads keep the normal scheduler."""
    setter = setter or os.sched_setscheduler
    raised = 0
    for tid in tids:
        try:
            setter(tid, os.SCHED_FIFO, os.sched_param(priority))
        except ProcessLookupError:  # the thread ended meanwhile
            continue
        raised += 1
    return raised


def raise_dds_threads(priority: int, task_dir: Path = Path("/proc/self/task")) -> int:
    """SCHED_FIFO ``priority`` for this process's Fast DDS message threads (``dds_threads``); how many."""
    return raise_to_fifo(dds_threads(process_threads(task_dir)), priority)


def raise_dds_threads_logged(priority: int, logger) -> None:
    """``raise_dds_threads`` with one line on ``logger`` (a node's: ``info``, ``warning``) either way; a
    refusal leaves the threads under the normal scheduler."""
    try:
        n = raise_dds_threads(priority)
        logger.info(f"{n} Fast DDS message threads: SCHED_FIFO priority {priority}")
    except OSError as exc:
        logger.warning(f"no realtime priority for the DDS threads ({exc}): the normal scheduler")
