"""The one ``main()`` shell of the project's ROS nodes (tracker, supervisor, sim, recorder, replay).

Each node's ``main`` handles ``--help`` and then hands over: ``run_node`` (rclpy's signal handlers: SIGINT
ends the spin by ``KeyboardInterrupt`` or ``ExternalShutdownException``, a normal end with status 0) or
``run_node_until_signal`` (the node's own SIGINT/SIGTERM handlers set a stop event that ``run`` watches).
Both build the node with ``make()``, run it with ``run(node)`` (its return value, or 0, is the exit status),
print ``<prog>: <message>`` on stderr and return 2 for the failures the node names, and always end with
``finish(node)``, ``node.destroy_node()`` and the context's shutdown. Failures are ``(types, message)``
pairs, tried in order; ``start_failures`` only while the node is built, ``failures`` while it is built or
runs. Anything else is raised.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

N = TypeVar("N")
Failure = tuple[type[BaseException] | tuple[type[BaseException], ...], Callable[[Any], str]]
INTERRUPTS = (KeyboardInterrupt, ExternalShutdownException)
# rclpy's SIGINT handler shuts the context down from the signal, possibly while the executor is inside rcl
# (building a wait set, taking a message): rcl then raises RCLError, a RuntimeError ("the given context is
# not valid"). Once the context is shut down that is the normal end of any node (seen: the tracker exited 1).
ENDED_BY_SHUTDOWN: tuple[type[BaseException], ...] = (RuntimeError,)


def one_line(exc: BaseException) -> str:
    """The text of ``exc`` with its white space (new lines of a long message) folded to single spaces."""
    return " ".join(str(exc).split())


def run_node(
    prog: str,
    argv: list[str],
    make: Callable[[], N],
    run: Callable[[N], int | None],
    *,
    start_failures: Sequence[Failure] = (),
    failures: Sequence[Failure] = (),
    ended_by_shutdown: tuple[type[BaseException], ...] = ENDED_BY_SHUTDOWN,
    finish: Callable[[N], None] | None = None,
) -> int:
    """``rclpy.init(args=argv)`` with rclpy's signal handlers, then the node's life (see the module).
    ``ended_by_shutdown``: exceptions that are a normal end once the context is shut down (raised else;
    default ``ENDED_BY_SHUTDOWN``)."""
    rclpy.init(args=argv)
    return _life(prog, make, run, start_failures, failures, INTERRUPTS, ended_by_shutdown, finish, _shutdown)


def run_node_until_signal(
    prog: str,
    argv: list[str],
    make: Callable[[], N],
    run: Callable[[N, threading.Event], int | None],
    *,
    failures: Sequence[Failure] = (),
    finish: Callable[[N], None] | None = None,
) -> int:
    """``rclpy.init`` without rclpy's signal handlers; SIGINT and SIGTERM set the event ``run(node, stop)``
    watches, so the node ends its work (closes its bag) in the main thread."""
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def request_stop(signum, frame) -> None:
        stop.set()

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    return _life(prog, make, lambda node: run(node, stop), (), failures, (), (), finish, rclpy.try_shutdown)


def _shutdown() -> None:
    if rclpy.ok():
        rclpy.shutdown()


def _message(table: Sequence[Failure], exc: BaseException) -> str | None:
    for types, message in table:
        if isinstance(exc, types):
            return message(exc)
    return None


def _life(prog, make, run, start_failures, failures, interrupts, ended_by_shutdown, finish, shutdown) -> int:
    node = None
    try:
        try:
            node = make()
        except Exception as exc:
            text = _message(start_failures, exc)
            if text is None:
                raise
            print(f"{prog}: {text}", file=sys.stderr)
            return 2
        code = run(node)
        return 0 if code is None else code
    except interrupts:
        return 0
    except Exception as exc:
        text = _message(failures, exc)
        if text is None:
            if isinstance(exc, ended_by_shutdown) and not rclpy.ok():
                return 0
            raise
        print(f"{prog}: {text}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            if finish is not None:
                finish(node)
            node.destroy_node()
        shutdown()
