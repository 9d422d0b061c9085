"""The recorder's hand-over from its subscriptions to one writer thread (issue 16, "a recorder that loses
nothing").

The subscription callbacks only append ``(channel, serialized bytes, receive time)`` to a queue and return,
so a slow write (a chunk compressed and handed to the OS, a disk that stalls) never holds the executor that
takes the messages off the DDS queues. One writer thread takes them in arrival order and writes them; after
each batch it reports the receive time of the newest message written (``on_written``: the recorder's
``~/progress``, which a sim-time lockstep waits for). When the oldest waiting message has waited longer than
``lag_warning_s`` (monotonic clock), ``warn`` says so, at most once per ``lag_warning_s``: the recorder
cannot keep up, and a real-time cell will lose what its DDS queues cannot hold.

Pure Python (a thread and a deque), no rclpy: the node passes its functions in.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

IDLE_WAIT_S = 0.1  # the writer's longest sleep with nothing to write: a close is noticed within this


class WriteQueue:
    """Messages from the callbacks (``put``) to the writer thread (``start`` ... ``close``); module docstring.

    ``write(channel_id, data, receive_ns)`` writes one message (it may raise: the error is counted, passed
    to ``on_error`` and the writer goes on); ``on_written(receive_ns)`` after each batch written.
    """

    def __init__(
        self,
        write: Callable[[int, bytes, int], None],
        on_written: Callable[[int], None],
        warn: Callable[[str], None],
        lag_warning_s: float,
        on_error: Callable[[Exception], None] = lambda exc: None,
        clock: Callable[[], float] = time.monotonic,
    ):
        self._write, self._on_written, self._warn, self._on_error = write, on_written, warn, on_error
        self._lag_warning_s = float(lag_warning_s)
        self._clock = clock
        self._queue: collections.deque = collections.deque()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_warning = -float("inf")
        self.written = 0
        self.errors = 0
        self.max_lag_s = 0.0

    def put(self, channel_id: int, data: bytes, receive_ns: int) -> None:
        """Queue one message (from a callback: never blocks on the bag)."""
        self._queue.append((channel_id, data, receive_ns, self._clock()))
        self._wake.set()

    @property
    def backlog(self) -> int:
        """Messages waiting to be written."""
        return len(self._queue)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="recorder-writer", daemon=True)
        self._thread.start()

    def close(self, timeout_s: float | None = None) -> bool:
        """Write what is queued, then stop the thread; True if it ended within ``timeout_s``."""
        self._stop.set()
        self._wake.set()
        if self._thread is None:
            self.drain()
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def drain(self) -> int:
        """Write everything queued now (in the calling thread); the messages written."""
        n, newest = 0, None
        while self._queue:
            channel_id, data, receive_ns, queued_at = self._queue.popleft()
            self._check_lag(queued_at)
            try:
                self._write(channel_id, data, receive_ns)
                newest = receive_ns
                n += 1
            except Exception as exc:  # a failed write must not stop the writer: count and report
                self.errors += 1
                self._on_error(exc)
        self.written += n
        if newest is not None:
            self._on_written(newest)
        return n

    def _check_lag(self, queued_at: float) -> None:
        now = self._clock()
        lag = now - queued_at
        self.max_lag_s = max(self.max_lag_s, lag)
        if lag > self._lag_warning_s and now >= self._next_warning:
            self._next_warning = now + self._lag_warning_s
            self._warn(
                f"falling behind: a message waited {lag:.2f} s to be written ({len(self._queue)} more queued);"
                " a real-time cell may lose what its queues cannot hold"
            )

    def _run(self) -> None:
        while True:
            self.drain()
            if self._stop.is_set() and not self._queue:
                return
            self._wake.wait(IDLE_WAIT_S)
            self._wake.clear()
