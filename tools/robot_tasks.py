"""Writes a robot's Test A- and Test B-like tasks from the Panda's (issue 25; docs/robots.md "Tasks").

The table fixes the cell's workspace, so another arm does the Panda's work: its flange visits the Panda's
flange positions of Tables III and IV (the Panda's forward kinematics at each waypoint), with the tool
pointing down, in the same order, with the same quintic segments (2.5 s each, back to the first point,
3 cycles). The joint positions come from damped least-squares inverse kinematics (position and
orientation), each waypoint seeded with the previous one (the first with ``--seed``) so that consecutive
waypoints stay close in joint space. The loader's checks (positions, peak velocity, acceleration and jerk
against the description's limits) run on the result before it is written.

    python tools/robot_tasks.py ur10 --seed -1.5708 -1.5708 1.5708 -1.5708 -1.5708 0
    python tools/robot_tasks.py xarm7 --scale 0.8 --seed -1.8 0.3 0.0 1.2 0.0 0.9 0.0

Scaling the Panda's points by the ratio of the reaches (1.30 m / 0.855 m for the UR10) would put the flange
up to 0.27 m beyond the table's front edge (y = -0.80 m), into Test A's walking path: the points are kept. An arm with a shorter reach (the xArm 7's 0.70 m) takes them
closer with ``--scale``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pinocchio as pin
import yaml
from scipy.optimize import least_squares

from panda_sim_bridge.tasks import TaskError, build_task, load_task
from ssm_supervisor.robot_description import DescriptionError, load_description
from ssm_supervisor.robot_model import PandaModel, RobotModel

DOWN = np.diag([1.0, -1.0, -1.0])  # tool z along -z of the base, tool x along x
RESTARTS = 40  # IK starts around the seed when the seed's own fails (the nearest solution is kept)


def inverse_kinematics(model: RobotModel, target: pin.SE3, seed: np.ndarray) -> np.ndarray:
    """q with the flange at ``target``: bounded least squares (scipy) on the flange's pose error
    log6(T(q)^-1 T_target), 1 rad of orientation weighted as 0.1 m, from ``seed``."""
    pm, data = model.model, model.data
    fid = pm.getFrameId(model.description.flange_frame)  # the public frame name, not the model's private id
    weight = np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])

    def error(q):
        pin.framesForwardKinematics(pm, data, q)
        return weight * pin.log6(data.oMf[fid].actInv(target)).vector

    lim = model.limits
    rng = np.random.default_rng(0)
    starts = [np.clip(seed, lim.q_min, lim.q_max)] + [
        np.clip(seed + rng.normal(0.0, 0.5, model.nq), lim.q_min, lim.q_max) for _ in range(RESTARTS)
    ]
    found = []
    for start in starts:
        fit = least_squares(error, start, bounds=(lim.q_min, lim.q_max), xtol=1e-12)
        if np.linalg.norm(fit.fun) < 1e-6:
            found.append(fit.x)
            if len(found) == 1 and start is starts[0]:
                return fit.x  # the seed's own solution: the closest in joint space
    if not found:
        raise RuntimeError(
            f"no joint configuration puts the flange at {target.translation.round(3)} (tool down)"
        )
    return min(found, key=lambda q: float(np.abs(q - seed).max()))


def robot_task(robot: str, test: str, seed: np.ndarray, scale: float = 1.0) -> dict:
    """The task document of ``robot`` for the Panda's task ``test`` (module docstring); ``scale`` multiplies
    the flange points' horizontal distance from the base (for an arm that does not reach them)."""
    panda, model = PandaModel(), RobotModel(robot)
    source = load_task(test, robot="panda")
    raw = yaml.safe_load((load_description("panda").tasks_dir / f"{test}.yaml").read_text())
    waypoints, q = [], seed
    for w in source.waypoints:
        point = panda.flange_pose(w)[:3, 3] * np.array([scale, scale, 1.0])
        target = pin.SE3(DOWN, point)
        q = inverse_kinematics(model, target, q)
        waypoints.append([round(float(x), 4) for x in q])
    build_task(test, waypoints, raw["segment_time_s"], raw["cycles"], raw["return_to_start"], model.limits)
    return {
        "name": test,
        "description": f"{raw['description']}; the {robot}'s flange on the Panda's flange positions"
        + (f", {scale:g} x their horizontal distance" if scale != 1.0 else ""),
        "source": f"tools/robot_tasks.py from the Panda's {test} ({raw['source'].split(';')[0]})",
        "joint_names": list(model.joint_names),
        "waypoints": waypoints,
        "segment_time_s": raw["segment_time_s"],
        "cycles": raw["cycles"],
        "return_to_start": raw["return_to_start"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("robot", help="a packaged robot description (ssm_supervisor/data/robots/<robot>)")
    ap.add_argument(
        "--seed", type=float, nargs="+", required=True, help="joint positions to start the IK [rad]"
    )
    ap.add_argument("--tests", nargs="+", default=["test_A", "test_B"])
    ap.add_argument("--scale", type=float, default=1.0, help="horizontal scale of the Panda's flange points")
    args = ap.parse_args(argv)
    try:
        d = load_description(args.robot)
        if len(args.seed) != d.nq:
            ap.error(f"--seed needs {d.nq} joint positions for {d.name}")
        d.tasks_dir.mkdir(exist_ok=True)
        for test in args.tests:
            doc = robot_task(args.robot, test, np.array(args.seed), args.scale)
            path = d.tasks_dir / f"{test}.yaml"
            header = (
                "# Written by tools/robot_tasks.py (see its docstring); format: the Panda's test_A.yaml.\n"
            )
            path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120))
            print(f"wrote {path}")
    except (DescriptionError, TaskError, RuntimeError) as exc:
        print(f"robot_tasks: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
