"""Benchmarks of the whole cell over DDS: reaction latency, sim-time speed, and the supervisor node at 20 Hz.

Writes build/bench/cell.json and build/bench/supervisor_node.json, each with an ``idle`` and a ``loaded``
half (two busy loops; ``bench/load.py``).

1. Reaction latency (real time): the simulated robot and the supervisor (Approach 1) run as nodes; this
   script is the tracker: it publishes a person far away at 30 Hz, and at random instants while the robot
   moves puts the person next to the robot's base (a certain violation) and publishes at once. It listens to
   /ssm/stop_trajectory (a Python subscriber, same machine, same DDS path) and to /ssm/status:
   - ``reaction_latency_*``: from the start t0 of the supervisor cycle that first saw the violating skeleton
     to the stop trajectory's arrival at the simulated robot (its stop callback, on the robot's SCHED_FIFO
     ROS thread; the robot's loop statistics give stop stamp - t_r -> arrival, wall clock, for each stop);
   - ``probe_reaction_latency_*``: the same cycle start (SafetyStatus stamp) to the stop received by this
     script's own subscriber (a Python executor without realtime priority: an upper bound);
   - ``skeleton_to_stop_*``: from the skeleton published to the stop received; this includes the wait for the
     next 20 Hz cycle (up to one period, 50 ms) and is bounded by t_r + one period by design;
   - ``stop_cycle_*``: the stopping cycle's own time until its stop and status were published (SafetyStatus
     ``cycle_time_ms``); reaction latency minus this is the delivery to the robot.
2. Sim-time speed: ``ssm-cell run --rate 0`` (Test A, Approach 1, a synthetic participant): task time over
   wall time (``simtime_speedup``, start-up and shutdown included) and over the wall time of the robot's
   loop alone (``simtime_running_speedup``).
3. The supervisor node (issue 6): a real-time cell with a participant walking Test A near the robot,
   Approach 1, the Test A task repeated to last ``--node-seconds`` (default 60 s): status rate, callback time
   p99, overruns, from the bag over the first ``--node-seconds`` of statuses.

    python bench/cell.py [--trials 30] [--node-seconds 60] [--no-node]
"""

from __future__ import annotations

import argparse
import json
import random
import time
from pathlib import Path

import numpy as np
from load import idle_and_loaded

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "bench"


def person_keypoints(x_m: float, y_m: float) -> np.ndarray:
    """(18, 3) keypoints of a standing person at (x, y) in panda_link0 (base on the table, floor at -0.85)."""
    from ssm_supervisor.keypoints import KEYPOINT_INDEX

    z0 = -0.85
    offsets = {
        "nose": (0.0, 0.0, 1.62), "neck": (0.0, 0.0, 1.45), "right_shoulder": (0.0, -0.2, 1.42),
        "right_elbow": (0.0, -0.22, 1.14), "right_wrist": (0.0, -0.22, 0.9), "left_shoulder": (0.0, 0.2, 1.42),
        "left_elbow": (0.0, 0.22, 1.14), "left_wrist": (0.0, 0.22, 0.9), "right_hip": (0.0, -0.1, 0.95),
        "right_knee": (0.0, -0.1, 0.5), "right_ankle": (0.0, -0.1, 0.08), "left_hip": (0.0, 0.1, 0.95),
        "left_knee": (0.0, 0.1, 0.5), "left_ankle": (0.0, 0.1, 0.08), "right_eye": (0.05, -0.03, 1.66),
        "left_eye": (0.05, 0.03, 1.66), "right_ear": (0.0, -0.07, 1.64), "left_ear": (0.0, 0.07, 1.64),
    }  # fmt: skip
    out = np.zeros((18, 3))
    for name, (dx, dy, dz) in offsets.items():
        out[KEYPOINT_INDEX[name]] = (x_m + dx, y_m + dy, z0 + dz)
    return out


class LatencyProbe:
    """Plays the tracker and the executor's ear (module docstring, part 1)."""

    FAR = (2.5, -2.5)
    NEAR = (0.15, -0.2)

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from ssm_interfaces.msg import SafetyStatus, Skeletons, TaskStatus
        from trajectory_msgs.msg import JointTrajectory

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("bench_latency", context=self.context)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.node.create_publisher(Skeletons, "/human/skeletons", qos)
        self.statuses: list = []
        self.stops: list[tuple[float, object]] = []
        self.task = None
        self.node.create_subscription(SafetyStatus, "/ssm/status", self.statuses.append, 100)
        self.node.create_subscription(
            JointTrajectory, "/ssm/stop_trajectory", lambda m: self.stops.append((time.time(), m)), qos
        )
        self.node.create_subscription(TaskStatus, "/panda/task_status", self._on_task, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.person = self.FAR
        self.next_frame = time.monotonic()

    def _on_task(self, msg) -> None:
        self.task = msg

    def publish(self) -> float:
        """Publish the person now; return the wall time of publication."""
        from geometry_msgs.msg import Point
        from ssm_interfaces.msg import Skeleton, Skeletons

        from ssm_supervisor.keypoints import KEYPOINT_NAMES

        msg = Skeletons()
        now = self.node.get_clock().now()
        msg.header.stamp, msg.header.frame_id = now.to_msg(), "panda_link0"
        kp = person_keypoints(*self.person)
        msg.skeletons = [Skeleton(person_id=0, keypoint_names=list(KEYPOINT_NAMES), confidence=[1.0] * 18,
                                  keypoints=[Point(x=p[0], y=p[1], z=p[2]) for p in kp])]  # fmt: skip
        t = time.time()
        self.pub.publish(msg)
        return t

    def spin(self, duration_s: float) -> None:
        end = time.monotonic() + duration_s
        while time.monotonic() < end:
            if time.monotonic() >= self.next_frame:
                self.publish()
                self.next_frame += 1.0 / 30.0
            self.executor.spin_once(timeout_sec=0.001)

    def moving_and_clear(self) -> bool:
        s = self.statuses[-1] if self.statuses else None
        return (
            self.task is not None
            and self.task.state_name == "running"
            and s is not None
            and s.clear_to_resume
        )

    def trial(self, rng: random.Random) -> tuple[float, float] | None:
        """One violation: (cycle -> stop received, skeleton -> stop received) [s], or None on timeout."""
        deadline = time.monotonic() + 20.0
        while not self.moving_and_clear():
            self.spin(0.05)
            if time.monotonic() > deadline:
                return None
        self.spin(rng.uniform(0.3, 1.0))
        if not self.moving_and_clear():
            return None
        n_stops, n_status = len(self.stops), len(self.statuses)
        self.person = self.NEAR
        t_pub = self.publish()
        while len(self.stops) == n_stops and time.monotonic() < deadline:
            self.spin(0.001)
        self.spin(0.05)
        self.person = self.FAR
        if len(self.stops) == n_stops:
            return None
        t_recv = self.stops[n_stops][0]
        cycle = next((s for s in self.statuses[n_status:] if s.stop_requested), None)
        if cycle is None:
            return None
        t0 = cycle.header.stamp.sec + cycle.header.stamp.nanosec * 1e-9
        return t_recv - t0, t_recv - t_pub, cycle.cycle_time_ms * 1e-3

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def percentiles_ms(values: list[float]) -> dict:
    a = np.asarray(values) * 1e3
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


def reaction_latency(trials: int) -> dict:
    from ssm_bringup.cell import CellOptions, cell_nodes
    from ssm_bringup.config import config_dir
    from ssm_bringup.launcher import cell_environment, executable
    from ssm_bringup.processes import ProcessSet

    domain = random.SystemRandom().randint(101, 200)
    log_dir = ROOT / "build" / "bench" / "cell_latency_logs"
    procs = ProcessSet(log_dir, cell_environment(domain, log_dir))
    stats_file = log_dir / "sim_loop_stats.json"
    stats_file.unlink(missing_ok=True)
    sim_extra = {"task": str(repeated_task(3.0 * trials + 30.0)), "loop_stats_file": str(stats_file)}
    for spec in cell_nodes(CellOptions(approach="optimal", rate=1.0, extra={"sim": sim_extra})):
        if spec.name in ("sim", "supervisor"):
            procs.start(spec.name, [executable(spec.executable), *spec.ros_args(config_dir())])
    probe = LatencyProbe(domain)
    rng = random.Random(1)
    pipeline, total, stop_cycle = [], [], []
    try:
        probe.spin(3.0)
        while len(pipeline) < trials:
            dead = procs.first_dead()
            if dead is not None:
                raise RuntimeError(f"{dead.name} died: {dead.log_tail()}")
            if probe.task is not None and probe.task.done:
                break
            result = probe.trial(rng)
            if result is not None:
                pipeline.append(result[0])
                total.append(result[1])
                stop_cycle.append(result[2])
                print(f"  trial {len(pipeline):2d}: cycle -> stop {result[0] * 1e3:5.2f} ms, "
                      f"skeleton -> stop {result[1] * 1e3:5.1f} ms", flush=True)  # fmt: skip
    finally:
        probe.close()
        procs.stop_in_order(["supervisor", "sim"])
    if not pipeline:
        raise RuntimeError("no latency trial succeeded")
    at_robot = json.loads(stats_file.read_text()).get("stop_delays_ms", []) if stats_file.exists() else []
    if not at_robot:
        raise RuntimeError(f"the simulated robot reported no stop delays ({stats_file})")
    r, p, t = percentiles_ms(np.asarray(at_robot) * 1e-3), percentiles_ms(pipeline), percentiles_ms(total)
    c = percentiles_ms(stop_cycle)
    return {
        "reaction_latency_p50_ms": r["p50"],
        "reaction_latency_p99_ms": r["p99"],
        "reaction_latency_max_ms": r["max"],
        "reaction_latency_stops": len(at_robot),
        "probe_reaction_latency_p50_ms": p["p50"],
        "probe_reaction_latency_p99_ms": p["p99"],
        "probe_reaction_latency_max_ms": p["max"],
        "skeleton_to_stop_p50_ms": t["p50"],
        "skeleton_to_stop_p99_ms": t["p99"],
        "skeleton_to_stop_max_ms": t["max"],
        "stop_cycle_p50_ms": c["p50"],
        "stop_cycle_p99_ms": c["p99"],
        "stop_cycle_max_ms": c["max"],
        "latency_trials": len(pipeline),
    }


def cell_run(rate: float, tag: str, time_limit_s: float, extra: dict | None = None) -> tuple[object, float]:
    import shutil

    from ssm_bringup.cell import CellOptions
    from ssm_bringup.launcher import run_cell

    out = ROOT / "build" / "bench" / tag
    shutil.rmtree(out, ignore_errors=True)  # the launcher refuses to overwrite a bag
    start = time.monotonic()
    report = run_cell(CellOptions(approach="optimal", rate=rate, extra=extra or {}), out,
                      time_limit_s=time_limit_s, progress=False)  # fmt: skip
    return report, time.monotonic() - start


def repeated_task(seconds: float) -> Path:
    """The Test A task (Table III) with enough cycles to last at least ``seconds`` of nominal time."""
    import yaml

    from panda_sim_bridge.tasks import load_task, task_path

    raw = yaml.safe_load(task_path("test_A").read_text())
    per_cycle_s = load_task("test_A").duration_s / raw["cycles"]
    raw.update(name="test_A_long", cycles=int(np.ceil(seconds / per_cycle_s)))
    path = OUT / "test_A_long.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def simtime_speedup() -> dict:
    """Task time over the run's wall time (start-up and shutdown of the nodes included: a lower bound), and
    over the wall time the robot's loop ran (``simtime_running_speedup``: its loop statistics, joint states
    per wall second over the cell's joint-state rate in task time; the first second of ticks is left out)."""
    import yaml

    from fluency_logger.bag_reader import read_bag
    from ssm_bringup.config import config_dir

    stats_file = OUT / "cell_simtime_loop_stats.json"
    stats_file.unlink(missing_ok=True)
    report, wall = cell_run(0.0, "cell_simtime", 600.0, extra={"sim": {"loop_stats_file": str(stats_file)}})
    task = read_bag(report.bag_dir).task
    sim_s = float(task.elapsed_s[-1]) if task is not None and len(task) else float("nan")
    loop = json.loads(stats_file.read_text()) if stats_file.exists() else {}
    sim_params = yaml.safe_load((config_dir() / "cell.yaml").read_text())["sim"]["ros__parameters"]
    running = loop.get("rate_hz", float("nan")) / sim_params["joint_state_rate_hz"]
    return {"simtime_speedup": sim_s / wall, "simtime_task_s": sim_s, "simtime_wall_s": wall,
            "simtime_running_speedup": running, "simtime_done": bool(report.done)}  # fmt: skip


def supervisor_node(seconds: float) -> dict:
    from fluency_logger.bag_reader import read_bag

    task = repeated_task(seconds)
    report, _ = cell_run(1.0, "cell_realtime", seconds + 60.0, extra={"sim": {"task": str(task)}})
    safety = read_bag(report.bag_dir).safety
    t = np.asarray(safety.t_s)
    window = t <= t[0] + seconds
    cycle_ms = np.asarray(safety.cycle_time_ms)[window]
    budget_ms = 25.0
    periods = np.diff(t[window])
    return {
        "status_rate_hz": float(len(periods) / (t[window][-1] - t[window][0])),
        "cycle_p50_ms": float(np.percentile(cycle_ms, 50)),
        "cycle_p99_ms": float(np.percentile(cycle_ms, 99)),
        "overruns": int((cycle_ms > budget_ms).sum()),
        "cycles": int(window.sum()),
        "period_p99_ms": float(np.percentile(periods, 99) * 1e3),
        "seconds": float(t[window][-1] - t[window][0]),
        "approach": "optimal",
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--node-seconds", type=float, default=60.0)
    p.add_argument("--no-node", action="store_true", help="cell.json only (not supervisor_node.json)")
    args = p.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)

    def cell_figures() -> dict:
        print("cell bench: reaction latency over DDS (real time)", flush=True)
        cell = reaction_latency(args.trials)
        print("cell bench: sim-time cell at --rate 0", flush=True)
        cell.update(simtime_speedup())
        return cell

    cell = idle_and_loaded(cell_figures)
    (OUT / "cell.json").write_text(json.dumps(cell, indent=2))
    print(json.dumps(cell, indent=2))
    if args.no_node:
        return 0
    print(f"cell bench: supervisor node in a real-time cell for {args.node_seconds:.0f} s", flush=True)
    node = idle_and_loaded(lambda: supervisor_node(args.node_seconds))
    (OUT / "supervisor_node.json").write_text(json.dumps(node, indent=2))
    print(json.dumps(node, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
