"""write_queue: the recorder's callbacks hand messages to one writer thread; nothing is lost or reordered."""

from __future__ import annotations

import threading

from fluency_logger.write_queue import WriteQueue


def test_every_message_is_written_in_order_and_close_drains_the_queue() -> None:
    written, progress = [], []
    q = WriteQueue(lambda c, d, t: written.append((c, d, t)), progress.append, print, lag_warning_s=1.0)
    q.start()
    for i in range(5000):
        q.put(i % 3, bytes([i % 256]), i)
    assert q.close(timeout_s=10.0)
    assert written == [(i % 3, bytes([i % 256]), i) for i in range(5000)]
    assert progress[-1] == 4999 and progress == sorted(progress)  # newest written, never backwards
    assert q.written == 5000 and q.backlog == 0


def test_a_stalled_write_does_not_block_the_callbacks_and_is_reported() -> None:
    now = [0.0]
    release = threading.Event()
    warnings, written = [], []

    def slow_write(c, d, t):
        release.wait(10.0)
        written.append(t)

    q = WriteQueue(slow_write, lambda t: None, warnings.append, lag_warning_s=0.5, clock=lambda: now[0])
    q.start()
    for i in range(1000):  # the writer is stuck on the first one: the callbacks still return at once
        q.put(0, b"x", i)
    assert q.backlog >= 999
    now[0] = 2.0  # the driven clock: the waiting messages are now 2 s old
    release.set()
    assert q.close(timeout_s=10.0)
    assert written == list(range(1000))
    assert len(warnings) == 1 and "falling behind" in warnings[0]  # once per lag_warning_s, not per message
    assert q.max_lag_s == 2.0


def test_a_failed_write_is_counted_and_the_others_are_written() -> None:
    written, errors = [], []

    def write(c, d, t):
        if t == 3:
            raise OSError("disk full")
        written.append(t)

    q = WriteQueue(write, lambda t: None, print, lag_warning_s=1.0, on_error=errors.append)
    for i in range(6):
        q.put(0, b"x", i)
    assert q.close()  # never started: close writes in the calling thread
    assert written == [0, 1, 2, 4, 5] and q.errors == 1 and isinstance(errors[0], OSError)
