"""realtime: which threads get a realtime priority, and what a refusal does (no privilege needed)."""

from __future__ import annotations

import os

import pytest

from ssm_common.realtime import dds_threads, process_threads, raise_dds_threads_logged, raise_to_fifo


def test_the_message_threads_of_fast_dds_are_chosen(tmp_path) -> None:
    names = {101: "python", 102: "dds.shm.wdog", 103: "dds.ev.0", 104: "dds.udp.7411", 105: "dds.shm.7411",
             106: "dds.asyn.0.0", 107: "dds.udp.52160"}  # fmt: skip
    for tid, name in names.items():
        (tmp_path / str(tid)).mkdir()
        (tmp_path / str(tid) / "comm").write_text(name + "\n")
    (tmp_path / "gone").mkdir()  # not a thread id
    assert process_threads(tmp_path) == sorted(names.items())
    assert dds_threads(process_threads(tmp_path)) == [103, 104, 105, 107]
    assert process_threads(tmp_path / "missing") == []


def test_this_process_lists_its_own_threads() -> None:
    assert os.getpid() in [tid for tid, _ in process_threads()]


def test_a_refusal_is_an_error_and_an_ended_thread_is_skipped() -> None:
    calls = []

    def setter(tid, policy, param):
        calls.append((tid, policy, param.sched_priority))
        if tid == 2:
            raise ProcessLookupError(tid)

    assert raise_to_fifo([1, 2, 3], 18, setter) == 2
    assert calls == [(1, os.SCHED_FIFO, 18), (2, os.SCHED_FIFO, 18), (3, os.SCHED_FIFO, 18)]

    def refuse(tid, policy, param):
        raise PermissionError(1, "Operation not permitted")

    with pytest.raises(OSError):
        raise_to_fifo([1], 18, refuse)


def test_the_logged_raise_says_what_happened(monkeypatch) -> None:
    import ssm_common.realtime as rt

    lines = []

    class Logger:
        def info(self, text):
            lines.append(("info", text))

        def warning(self, text):
            lines.append(("warning", text))

    monkeypatch.setattr(rt, "raise_dds_threads", lambda priority: 6)
    raise_dds_threads_logged(18, Logger())

    def refuse(priority):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(rt, "raise_dds_threads", refuse)
    raise_dds_threads_logged(18, Logger())
    assert lines == [
        ("info", "6 Fast DDS message threads: SCHED_FIFO priority 18"),
        (
            "warning",
            "no realtime priority for the DDS threads ([Errno 1] Operation not permitted): the normal scheduler",
        ),
    ]
