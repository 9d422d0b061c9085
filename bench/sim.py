"""Benchmark of the simulated robot (panda_sim_bridge).

1. **offline**: ``RobotSim`` in one process, the 30 s Test A task with a synthetic 20 Hz supervisor (a status
   every 50 ms, the reference window read every cycle as the supervisor does, five stops of 0.3 s planned
   from the window's state at t0 + t_r, each cleared 0.6 s later). Speed-up = task time / wall time, in the
   kinematic and the dynamic arm modes (``offline_speedup_kinematic``, ``offline_speedup_dynamic``).
2. **real time**: the ``sim`` node as a separate process at 1x for ``--realtime-s`` seconds (default 60, or
   the environment variable ``SIM_BENCH_REALTIME_S``), with a 20 Hz clear status from this process, and a
   /joint_states subscriber here. The node's own loop statistics (publication instants of /joint_states,
   monotonic clock, written at exit) give ``realtime_rate_hz`` and ``realtime_fraction_within_0p5ms`` (share
   of periods within 1 ms +- 0.5 ms); the arrival times at the subscriber give the ``receiver_*`` figures
   (they add DDS and this Python subscriber's own scheduling).

Writes build/bench/sim.json. Run: ``.venv/bin/python bench/sim.py [--realtime-s 20]``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from load import idle_and_loaded

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "bench" / "sim.json"
T_R = 0.05
STOPS_AT_S = (3.0, 8.2, 13.4, 19.1, 24.7)  # cycle times t0 of the synthetic supervisor's stops


def offline_run(mode: str, model=None) -> dict:
    """One full task with stops; returns the speed-up and the task's outcome."""
    from panda_sim_bridge.sim_step import RobotSim
    from ssm_supervisor.quintic import Quintic

    sim = RobotSim("test_A", mode, model=model)
    stop_ticks = {int(round(t / 0.001)) for t in STOPS_AT_S}
    clear_after = {k + 600 for k in stop_ticks}
    clear = True
    zero = np.zeros(7)
    t_wall = time.perf_counter()
    while not (sim.done or sim.in_error) and sim.tick < 60_000:
        k = sim.tick
        if k % 50 == 0:
            if k in stop_ticks:
                w = sim.reference_window()
                j = int(round(T_R / 0.005))
                sim.push_stop(
                    Quintic.between((w.q[j], w.dq[j], w.ddq[j]), (w.q[j], zero, zero), 0.3), w.times_s[j]
                )
                clear = False
            elif k in clear_after:
                clear = True
            else:
                sim.reference_window()  # what the supervisor reads every cycle
            sim.push_status(clear, sim.time_s)
        sim.step()
    wall = time.perf_counter() - t_wall
    status = sim.status()
    return {
        "task_time_s": sim.time_s,
        "wall_s": wall,
        "speedup": sim.time_s / wall,
        "us_per_step": 1e6 * wall / sim.tick,
        "t_time_s": status.elapsed_s,
        "stops": status.stops,
        "late_stops": status.late_stops,
        "state": status.state_name,
        "error": status.error,
        "max_tracking_error_rad": status.max_tracking_error_rad,
    }


def ros_environment() -> dict[str, str]:
    env = dict(os.environ)
    venv = Path(sys.executable).parent.parent
    env.setdefault("AMENT_PREFIX_PATH", str(venv))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(101, 200)))
    env.setdefault("ROS_LOG_DIR", str(ROOT / "build" / "ros_log"))
    env["PYTHONUNBUFFERED"] = "1"
    Path(env["ROS_LOG_DIR"]).mkdir(parents=True, exist_ok=True)
    return env


def realtime_run(duration_s: float) -> dict:
    """The node at 1x for ``duration_s``: in-node loop statistics and receiver-side arrival statistics."""
    env = ros_environment()
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOG_DIR")})
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import SafetyStatus

    stats_file = Path(tempfile.mkdtemp(prefix="sim_bench_")) / "loop.json"
    warmup_s = 3.0
    args = [str(Path(sys.executable).parent / "sim"), "--ros-args", "-p", f"loop_stats_file:={stats_file}"]
    args += ["-p", f"max_duration_s:={duration_s + warmup_s + 1.0}"]
    log = open(stats_file.parent / "sim.log", "wb")
    proc = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node("sim_bench_receiver")
    arrivals = np.zeros(int((duration_s + warmup_s + 10) * 1100), dtype=np.int64)
    count = [0]
    recording = [False]

    def on_js(msg) -> None:
        if recording[0] and count[0] < arrivals.shape[0]:
            arrivals[count[0]] = time.monotonic_ns()
            count[0] += 1

    pub = node.create_publisher(SafetyStatus, "/ssm/status", 10)

    def publish_status() -> None:
        msg = SafetyStatus(state=SafetyStatus.STATE_CLEAR, state_name="clear", clear_to_resume=True)
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)

    node.create_subscription(JointState, "/joint_states", on_js, 10)
    node.create_timer(0.05, publish_status)
    executor = EventsExecutor()
    executor.add_node(node)
    load_before = os.getloadavg()
    try:
        t_end = time.monotonic() + warmup_s
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
        recording[0] = True
        t_end = time.monotonic() + duration_s
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
        recording[0] = False
        t_end = time.monotonic() + 30.0
        while proc.poll() is None and time.monotonic() < t_end:  # statuses go on until the node exits
            executor.spin_once(timeout_sec=0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=10)
        log.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    loop = json.loads(stats_file.read_text()) if stats_file.is_file() else {}
    t = arrivals[: count[0]].astype(float) * 1e-9
    periods = np.diff(t)
    receiver = {}
    if periods.size > 10:
        receiver = {
            "receiver_rate_hz": float(periods.size / (t[-1] - t[0])),
            "receiver_fraction_within_0p5ms": float(np.mean(np.abs(periods - 1e-3) <= 0.5e-3)),
            "receiver_period_ms_p99": float(1e3 * np.percentile(periods, 99)),
            "receiver_period_ms_max": float(1e3 * periods.max()),
            "receiver_messages": int(count[0]),
        }
    return {
        "realtime_duration_s": duration_s,
        "realtime_rate_hz": loop.get("rate_hz"),
        "realtime_fraction_within_0p5ms": loop.get("fraction_within_0p5ms"),
        "realtime_period_ms_p50": loop.get("period_ms_p50"),
        "realtime_period_ms_p99": loop.get("period_ms_p99"),
        "realtime_period_ms_max": loop.get("period_ms_max"),
        "realtime_catch_up_ticks": loop.get("catch_up_ticks"),
        "realtime_task_state": loop.get("state"),
        "realtime_t_time_s": loop.get("elapsed_s"),
        "load_average_1min_before": load_before[0],
        "load_average_1min_after": os.getloadavg()[0],
        "sim_exit_code": proc.returncode,
        **receiver,
    }


def measure(realtime_s: float) -> dict:
    """The offline runs and the real-time run (module docstring), printed and returned."""
    from ssm_supervisor.robot_model import PandaModel

    result: dict = {}
    kin = offline_run("kinematic")
    dyn = offline_run("dynamic", PandaModel())
    result.update(
        offline_speedup_kinematic=kin["speedup"],
        offline_speedup_dynamic=dyn["speedup"],
        offline_us_per_step_kinematic=kin["us_per_step"],
        offline_us_per_step_dynamic=dyn["us_per_step"],
        offline_t_time_s=kin["t_time_s"],
        offline_stops=kin["stops"],
        offline_kinematic=kin,
        offline_dynamic=dyn,
    )
    print(
        f"offline kinematic: {kin['speedup']:.0f}x real time ({kin['us_per_step']:.1f} us/step), "
        f"{kin['state']}"
    )
    print(
        f"offline dynamic:   {dyn['speedup']:.0f}x real time ({dyn['us_per_step']:.1f} us/step), "
        f"{dyn['state']}"
    )
    if realtime_s > 0:
        try:
            rt = realtime_run(realtime_s)
        except ImportError as exc:
            rt = {"realtime_skipped": f"ROS not importable: {exc}"}
        result.update(rt)
        if rt.get("realtime_rate_hz") is not None:
            print(
                f"real time ({realtime_s:.0f} s): {rt['realtime_rate_hz']:.1f} Hz, "
                f"{100 * rt['realtime_fraction_within_0p5ms']:.2f} % of periods within 1 +- 0.5 ms "
                "in the node, "
                f"p99 {rt['realtime_period_ms_p99']:.2f} ms; at the receiver "
                f"{100 * rt.get('receiver_fraction_within_0p5ms', float('nan')):.2f} %"
            )
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_s = float(os.environ.get("SIM_BENCH_REALTIME_S", "60"))
    parser.add_argument(
        "--realtime-s", type=float, default=default_s, help="real-time run length [s] (0 = skip)"
    )
    args = parser.parse_args()
    result: dict = {"cpu_count": os.cpu_count()}
    result.update(idle_and_loaded(lambda: measure(args.realtime_s)))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2))
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
