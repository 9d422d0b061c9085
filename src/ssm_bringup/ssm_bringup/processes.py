"""Child processes of a cell: start each in its own process group, watch them, stop them in order.

The launcher starts every node as a separate process (as ``ros2 launch`` would), with stdout/stderr to a
log file per node. A node that dies is reported with its exit code and the last lines of its log.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class ChildProcess:
    """One running node: its name, the process and the log file it writes."""

    name: str
    args: list[str]
    log_path: Path
    popen: subprocess.Popen = field(repr=False)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def log_tail(self, lines: int = 15) -> str:
        """The last ``lines`` lines of the node's output."""
        try:
            with open(self.log_path, errors="replace") as handle:
                return "".join(deque(handle, maxlen=lines))
        except OSError:
            return ""


class ProcessSet:
    """The processes of one cell, stopped by their process-group ids."""

    def __init__(self, log_dir: Path, env: dict[str, str]) -> None:
        self.log_dir = log_dir
        self.env = env
        self.children: list[ChildProcess] = []
        log_dir.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, args: list[str]) -> ChildProcess:
        """Start ``args`` as node ``name`` in a new session (its own process group)."""
        log_path = self.log_dir / f"{name}.log"
        with open(log_path, "wb") as log:
            popen = subprocess.Popen(
                args, env=self.env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                start_new_session=True,
            )  # fmt: skip
        child = ChildProcess(name, args, log_path, popen)
        self.children.append(child)
        return child

    def first_dead(self, may_finish: tuple[str, ...] = ()) -> ChildProcess | None:
        """The first child that has exited, if any; children named in ``may_finish`` may exit with 0."""
        for child in self.children:
            if not child.alive() and not (child.name in may_finish and child.popen.returncode == 0):
                return child
        return None

    def finished(self, names: tuple[str, ...]) -> list[ChildProcess]:
        """The children named in ``names`` that have exited with 0."""
        return [c for c in self.children if c.name in names and not c.alive() and c.popen.returncode == 0]

    def stop(self, child: ChildProcess, timeout_s: float = 10.0) -> int | None:
        """SIGINT the child's group, wait ``timeout_s``, then SIGTERM, then SIGKILL; return its exit code."""
        for sig, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if not child.alive():
                break
            try:
                os.killpg(child.pid, sig)
            except ProcessLookupError:
                break
            deadline = time.monotonic() + wait_s
            while child.alive() and time.monotonic() < deadline:
                time.sleep(0.02)
        return child.popen.poll()

    def stop_in_order(self, names: list[str]) -> dict[str, int | None]:
        """Stop the named children in that order (the recorder last), then any other left."""
        codes: dict[str, int | None] = {}
        ordered = [c for n in names for c in self.children if c.name == n]
        ordered += [c for c in self.children if c not in ordered]
        for child in ordered:
            codes[child.name] = self.stop(child)
        return codes
