"""``ssm-cell``: start the SSM cell as separate processes, watch it, stop it, and report its metrics.

There is no ``ros2 launch`` in this environment (launch is not on PyPI), so this launcher does what the
launch file ``launch/cell.launch.py`` does on a ROS 2 install, from the same node list
(:func:`ssm_bringup.cell.cell_nodes`), and what a user then does by hand:

1. picks a ROS domain (``--domain-id``, else ``$ROS_DOMAIN_ID``, else a random one) and keeps DDS on
   localhost;
2. starts the recorder, the simulated robot, the supervisor and the tracker, each a process with its log;
3. waits until every node is up and its topics flow (task status, safety status, skeletons);
4. runs until the robot reports its task done (or ``--time-limit``), with a progress line;
5. stops the nodes in order (tracker, supervisor, sim, recorder last) with SIGINT;
6. computes the fluency metrics of the bag and prints them with the bag's path (``demo`` also plots).

A node that dies makes the launcher stop the others, print which one and the end of its log, and exit
with status 1; the bag is kept. A replayed human (``--human replay``) whose bag ends before the task does
ends the cell ``HUMAN_END_GRACE_S`` later with status 4 (without skeletons the supervisor holds the robot
stopped, so the task would never end); the bag and the metrics of the part run are kept.

    ssm-cell run --approach optimal --test A --participant 7 --rate 1
    ssm-cell demo                      # make demo: Test A, Approach 1, real time, metrics + PNG
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import sys
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from ssm_bringup.cell import APPROACHES, HUMANS, STOP_ORDER, TESTS, CellOptionError, CellOptions, cell_nodes
from ssm_bringup.config import config_dir
from ssm_bringup.processes import ChildProcess, ProcessSet

EXIT_OK, EXIT_NODE_DIED, EXIT_TIMEOUT, EXIT_USAGE, EXIT_HUMAN_ENDED = 0, 1, 3, 2, 4
HUMAN_END_GRACE_S = 5.0  # wall time the task may still take once the replayed skeletons ended
_STOP_REQUEST = threading.Event()  # set by Ctrl-C / SIGTERM / SIGHUP once main() installed the handlers
STARTUP_TIMEOUT_S = 60.0
WATCHED_TOPICS = ("/panda/task_status", "/ssm/status", "/human/skeletons")
FINITE_NODES = ("replay",)  # exit 0 once their bag is played: not a failure


@dataclass
class CellReport:
    """How a cell run ended."""

    exit_code: int
    out_dir: Path
    bag_dir: Path
    message: str
    done: bool = False
    metrics: dict | None = None
    plot: Path | None = None


def default_out_dir(options: CellOptions) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    root = Path(os.environ.get("SSM_ROOT", Path.cwd()))
    return root / "build" / "cells" / f"{stamp}_{options.approach}_test{options.test}_p{options.participant}"


def cell_environment(domain_id: int, log_dir: Path) -> dict[str, str]:
    """The environment of every node: this one, plus the cell's domain, localhost DDS and log folder."""
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        ROS_LOG_DIR=str(log_dir / "ros"),
        PYTHONUNBUFFERED="1",
        MPLBACKEND="Agg",
    )
    return env


def pick_domain_id(requested: int | None) -> int:
    if requested is not None:
        return requested
    if os.environ.get("ROS_DOMAIN_ID", "").isdigit():
        return int(os.environ["ROS_DOMAIN_ID"])
    return random.SystemRandom().randint(1, 100)


def executable(name: str) -> str:
    """A node executable: the one next to this interpreter (venv) if present, else from PATH."""
    local = Path(sys.executable).parent / name
    return str(local) if local.exists() else name


class Watcher:
    """The launcher's own node: counts messages on the watched topics and keeps the latest statuses.

    Its subscriptions are polled (``ssm_supervisor.node.PolledCallbackGroup``): ``spin_for`` takes what
    arrived every 20 ms instead of running an executor callback per message (at several times real time
    the cell publishes hundreds of watched messages a second)."""

    POLL_PERIOD_S = 0.02

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from ssm_interfaces.msg import SafetyStatus, Skeletons, TaskStatus

        from ssm_supervisor.node import PolledCallbackGroup

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=_no_signal_handlers())
        self.node = rclpy.create_node("ssm_cell_launcher", context=self.context)
        self.counts = dict.fromkeys(WATCHED_TOPICS, 0)
        self.task = None
        self.safety = None
        polled = PolledCallbackGroup()
        self._subs = [
            self.node.create_subscription(msg_type, topic, lambda _: None, 10, callback_group=polled,
                                          raw=topic == "/human/skeletons")  # only counted: not converted
            for topic, msg_type in zip(WATCHED_TOPICS, (TaskStatus, SafetyStatus, Skeletons), strict=True)
        ]  # fmt: skip

    def _poll(self) -> None:
        for sub in self._subs:
            latest = None
            with sub.handle:
                while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                    self.counts[sub.topic_name] += 1
                    latest = taken[0]
            if latest is None:
                continue
            if sub.topic_name == "/panda/task_status":
                self.task = latest
            elif sub.topic_name == "/ssm/status":
                self.safety = latest

    def spin_for(self, duration_s: float) -> None:
        end = time.monotonic() + duration_s
        while True:
            self._poll()
            remaining = end - time.monotonic()
            if remaining <= 0.0:
                return
            time.sleep(min(self.POLL_PERIOD_S, remaining))

    def silent_topics(self) -> list[str]:
        return [t for t, n in self.counts.items() if n == 0]

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _no_signal_handlers():
    from rclpy.signals import SignalHandlerOptions

    return SignalHandlerOptions.NO


def progress_line(watcher: Watcher, wall_s: float) -> str:
    task, safety = watcher.task, watcher.safety
    if task is None:
        return f"[{wall_s:6.1f} s] waiting for the robot"
    sup = safety.state_name if safety is not None else "?"
    return (
        f"[{wall_s:6.1f} s] task {task.progress * 100:5.1f} %  t {task.elapsed_s:6.2f} s  robot {task.state_name:8s}"
        f"  supervisor {sup:5s}  stops {task.stops}"
    )


def dead_node_message(child: ChildProcess) -> str:
    code = child.popen.returncode
    how = f"exit status {code}" if code is not None and code >= 0 else f"signal {-code}"
    return f"node '{child.name}' died ({how}); last lines of {child.log_path}:\n{child.log_tail()}"


def run_cell(
    options: CellOptions,
    out_dir: Path | None = None,
    domain_id: int | None = None,
    time_limit_s: float = 300.0,
    progress: bool = True,
) -> CellReport:
    """Start, watch and stop one cell (module docstring); never raises for a node failure."""
    out_dir = out_dir or default_out_dir(options)
    out_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = out_dir / "bag"
    options = CellOptions(**{**options.__dict__, "bag_dir": bag_dir})
    if bag_dir.exists() and any(bag_dir.iterdir()):
        return CellReport(EXIT_USAGE, out_dir, bag_dir, f"{bag_dir} holds a bag already: give another --out")
    domain = pick_domain_id(domain_id)
    procs = ProcessSet(out_dir / "logs", cell_environment(domain, out_dir / "logs"))
    config = config_dir()
    say = print if progress else (lambda *a, **k: None)
    say(f"ssm-cell: domain {domain}, {options.robot} / {options.approach} / test {options.test} / participant {options.participant},"
        f" rate {options.rate:g}; logs in {out_dir / 'logs'}")  # fmt: skip
    watcher = Watcher(domain)
    report = CellReport(EXIT_OK, out_dir, bag_dir, "")
    try:
        for spec in cell_nodes(options):
            procs.start(spec.name, [executable(spec.executable), *spec.ros_args(config)])
        report = _watch(watcher, procs, time_limit_s, say, report)
    except KeyboardInterrupt:
        report.exit_code, report.message = EXIT_NODE_DIED, "interrupted (Ctrl-C or a termination signal)"
    finally:
        codes = procs.stop_in_order(list(STOP_ORDER))
        watcher.close()
    bad_exit = {n: c for n, c in codes.items() if c not in (0, None, -2) and n == "recorder"}
    if bad_exit and report.exit_code == EXIT_OK:
        report.exit_code, report.message = EXIT_NODE_DIED, f"recorder exited with {bad_exit['recorder']}"
    return report


def _check_stop_request() -> None:
    if _STOP_REQUEST.is_set():
        raise KeyboardInterrupt("stop requested by a signal")


def _watch(watcher: Watcher, procs: ProcessSet, time_limit_s: float, say, report: CellReport) -> CellReport:
    """Wait for the topics, then for the task to finish; report a dead node at once."""
    start = time.monotonic()
    while watcher.silent_topics():
        watcher.spin_for(0.2)
        _check_stop_request()
        dead = procs.first_dead(FINITE_NODES)
        if dead is not None:
            report.exit_code, report.message = EXIT_NODE_DIED, dead_node_message(dead)
            return report
        if time.monotonic() - start > STARTUP_TIMEOUT_S:
            report.exit_code = EXIT_NODE_DIED
            report.message = f"no messages on {watcher.silent_topics()} after {STARTUP_TIMEOUT_S:.0f} s"
            return report
    say(f"ssm-cell: all nodes up, topics flowing ({time.monotonic() - start:.1f} s)")
    last_print = 0.0
    human_ended_s = None  # wall time at which a replay (FINITE_NODES) had played its bag
    tty = sys.stdout.isatty()
    while True:
        watcher.spin_for(0.1)
        _check_stop_request()
        wall = time.monotonic() - start
        dead = procs.first_dead(FINITE_NODES)
        if dead is not None:
            report.exit_code, report.message = EXIT_NODE_DIED, dead_node_message(dead)
            break
        task = watcher.task
        if task is not None and task.state_name == "error":
            report.exit_code, report.message = EXIT_NODE_DIED, f"robot in error: {task.error}"
            break
        if task is not None and task.done:
            report.done = True
            report.message = f"task done in {task.elapsed_s:.2f} s with {task.stops} stop(s)"
            break
        if human_ended_s is None and procs.finished(FINITE_NODES):
            human_ended_s = wall
        if human_ended_s is not None and wall - human_ended_s > HUMAN_END_GRACE_S:
            report.exit_code = EXIT_HUMAN_ENDED
            report.message = "the replayed skeletons ended before the task: " + progress_line(watcher, wall)
            break
        if wall > time_limit_s:
            report.exit_code, report.message = EXIT_TIMEOUT, f"time limit of {time_limit_s:.0f} s reached"
            break
        if wall - last_print >= (0.5 if tty else 5.0):
            last_print = wall
            say(progress_line(watcher, wall), end="\r" if tty else "\n", flush=True)
    say("")
    return report


def bag_metrics(bag_dir: Path, plot_path: Path | None = None) -> tuple[dict, Path | None]:
    """The fluency metrics of a recorded cell (fluency_logger) as a dict, and the PNG of the run if asked."""
    from fluency_logger.bag_reader import read_bag
    from fluency_logger.metrics import compute_metrics

    arrays = read_bag(bag_dir)
    metrics = compute_metrics(arrays).as_dict()
    if plot_path is None:
        return metrics, None
    try:
        from fluency_logger.plots import plot_run

        return metrics, plot_run(arrays, plot_path, title=bag_dir.parent.name)
    except Exception as exc:
        print(f"ssm-cell: no plot: {exc}", file=sys.stderr)
        return metrics, None


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ssm-cell", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = p.add_subparsers(dest="command", required=True)
    for name, text in (("run", "run one cell"), ("demo", "the README's demo: Test A, Approach 1, real time")):
        s = sub.add_parser(name, help=text, description=text)
        s.add_argument("--approach", choices=APPROACHES, default="optimal")
        s.add_argument("--solver", choices=("exact", "ipopt"), default="exact", help="Approach 1's solver")
        s.add_argument("--robot", default="panda", help="panda, or a robot of config/robots (ur10)")
        s.add_argument("--test", choices=tuple(TESTS), default="A")
        s.add_argument("--participant", type=int, default=7, help="index in the 27-participant cohort")
        s.add_argument("--seed", type=int, default=0)
        s.add_argument(
            "--rate", type=float, default=1.0, help="1 = real time; 5, ...; 0 = as fast as possible"
        )
        s.add_argument("--mode", choices=("kinematic", "dynamic"), default="kinematic", help="arm simulation")
        s.add_argument("--human", choices=HUMANS, default="synthetic", help="who is in front of the robot")
        s.add_argument(
            "--human-file", default="", help="--human recorded: a skeleton recording; replay: a bag"
        )
        s.add_argument("--out", type=Path, default=None, help="output folder (default build/cells/<run>)")
        s.add_argument(
            "--domain-id", type=int, default=None, help="ROS domain (default: $ROS_DOMAIN_ID or random)"
        )
        s.add_argument("--time-limit", type=float, default=300.0, help="wall-clock limit [s]")
        s.add_argument("--no-plot", action="store_true", help="do not write the PNG of the run")
    return p


def _stop_on_signals() -> None:
    """Ctrl-C, SIGTERM and SIGHUP stop the cell (every node stopped, the bag kept), not the launcher alone
    (which would leave its nodes running). The handler only sets a flag that the watch loop checks: an
    exception raised by the handler inside an rclpy call would surface as an unrelated error."""

    def request_stop(signum, _frame):
        _STOP_REQUEST.set()

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, request_stop)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    _stop_on_signals()
    try:
        options = CellOptions(
            approach=args.approach, solver=args.solver, robot=args.robot, test=args.test,
            participant=args.participant, seed=args.seed, rate=args.rate, mode=args.mode, human=args.human,
            human_file=args.human_file,
        )  # fmt: skip
    except CellOptionError as exc:
        print(f"ssm-cell: {exc}", file=sys.stderr)
        return EXIT_USAGE
    report = run_cell(options, args.out, args.domain_id, args.time_limit)
    print(f"ssm-cell: {report.message}")
    if report.exit_code == EXIT_USAGE:
        return report.exit_code
    if report.bag_dir.exists():
        try:
            png = None if args.no_plot else report.out_dir / "run.png"
            report.metrics, report.plot = bag_metrics(report.bag_dir, png)
            _print_metrics(report.metrics)
            (report.out_dir / "metrics.json").write_text(json.dumps(report.metrics, indent=2, default=str))
        except Exception as exc:  # the run's outcome is reported even if its bag is unreadable
            print(f"ssm-cell: could not compute the metrics of {report.bag_dir}: {exc}", file=sys.stderr)
            report.exit_code = report.exit_code or EXIT_NODE_DIED
    print(f"ssm-cell: bag {report.bag_dir}")
    if report.plot is not None:
        print(f"ssm-cell: plot {report.plot}")
    return report.exit_code


def _print_metrics(metrics: dict) -> None:
    from fluency_logger.metrics import metric_lines

    print("ssm-cell: fluency metrics of the run (fluency_logger):")
    for line in metric_lines(metrics):
        print(f"  {line}")


if __name__ == "__main__":
    raise SystemExit(main())
