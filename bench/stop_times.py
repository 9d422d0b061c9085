"""The longest optimal stop along a robot's tasks: the source of its t_s,wc (docs/robots.md, "Stop times").

For every 10 ms of one cycle of Tests A and B at full speed (the tasks of the robot's description), the
stop that Approach 1's exact solver plans from the nominal state (q, dq, ddq), with the packaged
``optimal.yaml`` stop-time parameters of that robot (0.8 x its limits, sampled feasibility) but with the
upper bound lifted (t_s_max = t_s,wc = ``--bound``), so that the true shortest feasible stop is found. Also
the largest capsule end-point speed along the tasks (what the v_r of Approaches 2 and 3 must cover).

The rule of ``config/robots/<robot>.yaml``: t_s,wc = that longest stop rounded up to 0.05 s.

Writes build/bench/stop_times.json (``--out``): per robot, the longest stop [s] (per task and overall),
where it occurs, the rule's t_s,wc, the packaged t_s,wc and the largest end-point speed [m/s].
Run: ``.venv/bin/python bench/stop_times.py --robots panda ur10`` (about a minute per robot).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "bench" / "stop_times.json"
STEP_S = 0.01
ROUND_S = 0.05


def robot_stop_times(robot: str, bound_s: float) -> dict:
    """The longest stop along each task of ``robot`` (module docstring)."""
    from panda_sim_bridge.tasks import load_task
    from ssm_bringup.config import cell_robots, config_path, robot_config_name
    from ssm_supervisor.params import load_params
    from ssm_supervisor.robot_model import RobotModel
    from ssm_supervisor.stop_time import make_strategy

    layer = robot if robot in cell_robots() else "panda"  # a description without a layer: the common file's
    packaged = load_params(config_path(robot_config_name("optimal", layer))).stop_time
    params = dataclasses.replace(packaged, t_s_max_s=bound_s, t_s_wc_s=bound_s, t_s_extend_max_s=bound_s)
    model = RobotModel(robot, friction=params.friction)
    strategy = make_strategy("optimal_exact", model, params)
    out = {"tasks": {}, "packaged_t_s_wc_s": packaged.t_s_wc_s}
    speed = 0.0
    for name in ("test_A", "test_B"):
        task = load_task(name, robot=robot)
        s = np.arange(0.0, task.duration_s / task.cycles, STEP_S)
        q, dq, ddq = task.evaluate(s, 2)[:3]
        stops = np.array(
            [strategy.solve(q[i], dq[i], ddq[i], params.t_s_min_s).stop_time_s for i in range(len(s))]
        )
        for i in range(len(s)):
            speed = max(
                speed,
                float(np.linalg.norm(model.capsule_points_and_velocities(q[i], dq[i])[1], axis=-1).max()),
            )
        worst = int(np.argmax(stops))
        out["tasks"][name] = {"longest_stop_s": float(stops[worst]), "at_nominal_time_s": float(s[worst])}
    longest = max(t["longest_stop_s"] for t in out["tasks"].values())
    out["longest_stop_s"] = longest
    out["rule_t_s_wc_s"] = math.ceil(longest / ROUND_S - 1e-9) * ROUND_S
    out["max_endpoint_speed_m_s"] = speed
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["panda", "ur10"])
    ap.add_argument("--bound", type=float, default=2.0, help="upper bound of the search [s]")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    result = {"load_average": {"before": list(os.getloadavg())}, "robots": {}}
    for robot in args.robots:
        r = robot_stop_times(robot, args.bound)
        result["robots"][robot] = r
        print(
            f"{robot}: longest stop {r['longest_stop_s']:.3f} s -> t_s,wc {r['rule_t_s_wc_s']:.2f} s by the rule "
            f"(packaged {r['packaged_t_s_wc_s']:.2f} s); end points up to {r['max_endpoint_speed_m_s']:.2f} m/s"
        )
    result["load_average"]["after"] = list(os.getloadavg())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
