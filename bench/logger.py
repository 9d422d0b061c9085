"""Benchmark of the recorder and the bag reader (fluency_logger).

What it does (about 2 minutes on 2 cores):

1. **real time**: a publisher process sends the cell's traffic for ``--realtime-s`` (default 20 s) at 1x:
   /joint_states 1 kHz, /panda/reference 100 Hz (JointTrajectory, 50 points), /panda/task_status 50 Hz,
   /human/skeletons 30 Hz, /human/markers 30 Hz, /ssm/status 20 Hz, /ssm/markers 20 Hz (MarkerArray, 14
   markers), /ssm/stop_trajectory 0.5 Hz. The ``recorder`` node (separate process) records it; its CPU time
   (``/proc/<pid>/stat``, whole process tree) over the publishing interval gives
   ``recorder_cpu_fraction_of_core`` at the cell's real rates.
2. **10 minutes of sim time**: the same traffic for ``--sim-s`` (600 s) of header time, published ``--speed``
   (8x) faster than real time in 1 ms steps paced against the wall clock; a fresh recorder records it.
   ``published`` / ``recorded`` / ``lost`` are the totals of this run (recorded = messages in the closed
   bag). Its CPU fraction is reported too (it handles 8x the real message rate). The subscription queue
   depth scales with the speed (recorder default 1000 = 1 s of /joint_states at 1x; 8000 at 8x), so both
   runs buffer the same 1 s of traffic against scheduling stalls. The machine's load average is recorded:
   on a shared 2-core machine a recorder starved of CPU for more than that second loses messages.
3. ``read_10min_s``: wall time of ``bag_reader.read_bag`` on the 10-minute bag (600 000 joint states and
   everything else into arrays).

Writes build/bench/logger.json, with an ``idle`` and a ``loaded`` half (two busy loops; ``bench/load.py``). Run from the repository root: ``.venv/bin/python bench/logger.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from load import idle_and_loaded

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "bench" / "logger.json"
STEP_NS = 1_000_000  # 1 ms
# topic, type, period in 1 ms steps
TRAFFIC = (
    ("/joint_states", "sensor_msgs/msg/JointState", 1),
    ("/panda/reference", "trajectory_msgs/msg/JointTrajectory", 10),
    ("/panda/task_status", "ssm_interfaces/msg/TaskStatus", 20),
    ("/human/skeletons", "ssm_interfaces/msg/Skeletons", 33),
    ("/human/markers", "visualization_msgs/msg/MarkerArray", 33),
    ("/ssm/status", "ssm_interfaces/msg/SafetyStatus", 50),
    ("/ssm/markers", "visualization_msgs/msg/MarkerArray", 50),
    ("/ssm/stop_trajectory", "trajectory_msgs/msg/JointTrajectory", 2000),
)


# -- publisher process ---------------------------------------------------------------------------------------
def sample_messages() -> dict[str, bytes]:
    """One realistic serialized message per topic (stamps patched per publish)."""
    from geometry_msgs.msg import Point
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from ssm_interfaces.msg import SafetyStatus, Skeleton, Skeletons, TaskStatus
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from visualization_msgs.msg import Marker, MarkerArray

    names = [f"panda_joint{i}" for i in range(1, 8)]
    js = JointState(name=names, position=[0.1] * 7, velocity=[0.2] * 7, effort=[0.3] * 7)
    ref = JointTrajectory(joint_names=names)
    ref.points = [
        JointTrajectoryPoint(positions=[0.1] * 7, velocities=[0.2] * 7, accelerations=[0.3] * 7)
        for _ in range(50)
    ]
    stop = JointTrajectory(joint_names=names)
    stop.points = [JointTrajectoryPoint(positions=[0.1] * 7, velocities=[0.0] * 7) for _ in range(41)]
    task = TaskStatus(task_name="test_A", state_name="running", progress=0.5)
    person = Skeleton(
        person_id=0,
        keypoint_names=[f"kp{i}" for i in range(18)],
        keypoints=[Point(x=1.0, y=0.2, z=0.1 * i) for i in range(18)],
        confidence=[0.9] * 18,
    )
    skeletons = Skeletons(skeletons=[person])
    status = SafetyStatus(
        approach="optimal",
        solver="exact",
        state_name="clear",
        capsule_names=["base", "upper_arm", "forearm", "hand"],
        zone_radius_m=[0.46, 0.47, 0.47, 0.47],
        separation_m=[0.3] * 4,
        reason="clear",
    )
    markers = MarkerArray(markers=[Marker(ns="capsules", id=i, type=Marker.CYLINDER) for i in range(14)])
    human_markers = MarkerArray(markers=[Marker(ns="skeleton", id=i, type=Marker.SPHERE) for i in range(18)])
    for m in (js, ref, stop, task, skeletons, status):
        m.header.frame_id = "panda_link0"
    return {
        "/joint_states": serialize_message(js),
        "/panda/reference": serialize_message(ref),
        "/panda/task_status": serialize_message(task),
        "/human/skeletons": serialize_message(skeletons),
        "/human/markers": serialize_message(human_markers),
        "/ssm/status": serialize_message(status),
        "/ssm/markers": serialize_message(markers),
        "/ssm/stop_trajectory": serialize_message(stop),
    }


def run_publisher(sim_s: float, speed: float) -> None:
    import importlib

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from ssm_common.cdr import set_stamp

    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    qos = QoSProfile(depth=int(1000 * max(speed, 1.0)), reliability=ReliabilityPolicy.RELIABLE)
    samples = sample_messages()
    pubs = {}
    for topic, type_name, _ in TRAFFIC:
        package, _, name = type_name.split("/")
        pubs[topic] = node.create_publisher(
            getattr(importlib.import_module(f"{package}.msg"), name), topic, qos
        )
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs.values()) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # let the recorder's subscriptions match every publisher
    counts = {topic: 0 for topic, _, _ in TRAFFIC}
    steps = int(round(sim_s * 1000))
    stamp0 = time.time_ns()
    wall0 = time.monotonic()
    print(json.dumps({"event": "start"}), flush=True)
    for step in range(steps):
        stamp = stamp0 + step * STEP_NS
        for topic, _, period in TRAFFIC:
            if step % period == 0:
                pubs[topic].publish(set_stamp(samples[topic], stamp))
                counts[topic] += 1
        target = wall0 + (step + 1) * 1e-3 / speed
        ahead = target - time.monotonic()
        if ahead > 0.002:
            time.sleep(ahead)
    wall = time.monotonic() - wall0
    print(json.dumps({"event": "done", "counts": counts, "wall_s": wall}), flush=True)
    time.sleep(2.0)  # keep the publishers alive while reliable samples drain
    node.destroy_node()
    rclpy.try_shutdown()


# -- measurement ---------------------------------------------------------------------------------------------
def tree_cpu_s(pid: int) -> float:
    """utime + stime [s] of a process and all its descendants (from /proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    children: dict[int, list[int]] = {}
    stats: dict[int, float] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            text = (entry / "stat").read_text()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2 :].split()
        children.setdefault(int(fields[1]), []).append(int(entry.name))
        stats[int(entry.name)] = (int(fields[11]) + int(fields[12])) / ticks
    total, todo = 0.0, [pid]
    while todo:
        current = todo.pop()
        total += stats.get(current, 0.0)
        todo.extend(children.get(current, []))
    return total


def ros_env(log_dir: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(random.randint(100, 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_LOG_DIR"] = str(log_dir)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return env


def record_run(bag: Path, sim_s: float, speed: float, env: dict[str, str]) -> dict:
    topics = "[" + ",".join(t for t, _, _ in TRAFFIC) + "]"
    depth = int(1000 * max(speed, 1.0))  # the recorder's default: 1 s of /joint_states, at the run's rate
    recorder = subprocess.Popen(
        [sys.executable, "-m", "fluency_logger.recorder_node", "--ros-args", "-p", f"output:={bag}",
         "-p", f"topics:={topics}", "-p", "approach:=bench", "-p", f"qos_depth:={depth}"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    publisher = subprocess.Popen(
        [sys.executable, __file__, "--role", "publisher", "--sim-s", str(sim_s), "--speed", str(speed)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        line = publisher.stdout.readline()
        if '"start"' not in line:
            raise RuntimeError(f"publisher did not start: {line}{publisher.stderr.read()}")
        cpu0, wall0 = tree_cpu_s(recorder.pid), time.monotonic()
        done = json.loads(publisher.stdout.readline())
        cpu1, wall1 = tree_cpu_s(recorder.pid), time.monotonic()
        publisher.wait(timeout=30)
        time.sleep(1.0)
        recorder.send_signal(signal.SIGINT)
        log, _ = recorder.communicate(timeout=60)
    finally:
        for proc in (publisher, recorder):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    from fluency_logger.bag_reader import message_counts

    recorded = {topic: n for topic, (_, n) in message_counts(bag).items()}
    published = done["counts"]
    lost = {t: published[t] - recorded.get(t, 0) for t in published}
    return {
        "sim_s": sim_s,
        "speed_requested": speed,
        "speed_achieved": sim_s / done["wall_s"],
        "wall_s": done["wall_s"],
        "published": sum(published.values()),
        "recorded": sum(recorded.get(t, 0) for t in published),
        "lost": sum(max(v, 0) for v in lost.values()),
        "lost_per_topic": lost,
        "recorder_cpu_s": cpu1 - cpu0,
        "recorder_cpu_fraction_of_core": (cpu1 - cpu0) / (wall1 - wall0),
        "bag_bytes": sum(f.stat().st_size for f in bag.iterdir()),
        "recorder_log_tail": log.strip().splitlines()[-3:],
    }


def measure(work: Path, args, env: dict) -> dict:
    """The real-time run, the 10-minute sim-time run and the bag read (module docstring)."""
    from fluency_logger.bag_reader import read_bag

    realtime = record_run(work / f"realtime_{time.monotonic_ns()}", args.realtime_s, 1.0, env)
    print(f"real time {args.realtime_s:.0f} s: {realtime['published']} published, "
          f"{realtime['lost']} lost, "
          f"recorder {100 * realtime['recorder_cpu_fraction_of_core']:.1f} % of a core")  # fmt: skip
    sim_dir = work / f"sim10min_{time.monotonic_ns()}"
    accelerated = record_run(sim_dir, args.sim_s, args.speed, env)
    print(f"{args.sim_s:.0f} s sim at {accelerated['speed_achieved']:.1f}x: "
          f"{accelerated['published']} published, "
          f"{accelerated['recorded']} recorded, {accelerated['lost']} lost, recorder "
          f"{100 * accelerated['recorder_cpu_fraction_of_core']:.1f} % of a core")  # fmt: skip
    t0 = time.perf_counter()
    arrays = read_bag(sim_dir)
    read_s = time.perf_counter() - t0
    print(
        f"read the {args.sim_s:.0f} s bag ({len(arrays.joints)} joint states) into arrays in {read_s:.2f} s"
    )
    result = {
        "published": accelerated["published"],
        "recorded": accelerated["recorded"],
        "lost": accelerated["lost"],
        "lost_1x": realtime["lost"],
        "lost_8x": accelerated["lost"],
        "recorder_cpu_fraction_of_core": realtime["recorder_cpu_fraction_of_core"],
        "read_10min_s": read_s,
        "joint_states_read": len(arrays.joints),
        "realtime_run": realtime,
        "sim_10min_run": accelerated,
        "note": "CPU fraction at the cell's real rates (1x run); the 10-minute run is published faster "
        "than "
        "real time (speed_achieved), so its CPU fraction is for that higher message rate.",
    }
    shutil.rmtree(sim_dir, ignore_errors=True)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", default="bench", choices=("bench", "publisher"))
    parser.add_argument("--sim-s", type=float, default=600.0)
    parser.add_argument("--speed", type=float, default=8.0)
    parser.add_argument("--realtime-s", type=float, default=20.0)
    args = parser.parse_args()
    if args.role == "publisher":
        run_publisher(args.sim_s, args.speed)
        return
    work = Path(tempfile.mkdtemp(prefix="logger_bench_", dir=ROOT / "build"))
    try:
        env = ros_env(ROOT / "build" / "ros_log")
        result = idle_and_loaded(lambda: measure(work, args, env))
        OUT.parent.mkdir(parents=True, exist_ok=True)
        OUT.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {OUT.relative_to(ROOT)}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
