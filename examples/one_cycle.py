"""One supervisory cycle without ROS: a person standing 1.2 m in front of the Test A robot.

Run it with the project's Python: ``.venv/bin/python examples/one_cycle.py`` (about 5 s, mostly loading the model).
"""

import numpy as np

from panda_sim_bridge.tasks import load_task
from ssm_bringup.config import config_path
from ssm_supervisor.cycle_data import CycleInputs
from ssm_supervisor.keypoints import KEYPOINT_NAMES
from ssm_supervisor.params import load_params
from ssm_supervisor.reference import ReferenceWindow
from ssm_supervisor.supervisor import Supervisor

FLOOR_Z_M = -0.85  # the floor below the robot's base plane (human_tracker/data/paths.yaml)
BODY_M = {  # an adult standing on the floor, facing the robot (+y): x to the right, z up [m]
    "nose": (0, 0.09, 1.60), "neck": (0, 0, 1.45), "right_eye": (0.035, 0.06, 1.64), "left_eye": (-0.035, 0.06, 1.64),
    "right_ear": (0.075, 0, 1.63), "left_ear": (-0.075, 0, 1.63), "right_shoulder": (0.19, 0, 1.42),
    "left_shoulder": (-0.19, 0, 1.42), "right_elbow": (0.21, 0, 1.12), "left_elbow": (-0.21, 0, 1.12),
    "right_wrist": (0.22, 0.05, 0.88), "left_wrist": (-0.22, 0.05, 0.88), "right_hip": (0.10, 0, 0.95),
    "left_hip": (-0.10, 0, 0.95), "right_knee": (0.10, 0, 0.50), "left_knee": (-0.10, 0, 0.50),
    "right_ankle": (0.10, 0, 0.08), "left_ankle": (-0.10, 0, 0.08),
}  # fmt: skip

t0_s = 6.0  # cycle time, on the task clock of Test A (3rd segment, the robot moving)
task = load_task("test_A")
window_s = t0_s - 0.004 + 0.005 * np.arange(51)  # the executor's reference: the next 0.25 s every 5 ms
q_rad, dq_rad_s = (x[0] for x in task.evaluate(np.array([t0_s - 0.001]), order=1))  # joint state 1 ms old
person_m = np.array([BODY_M[name] for name in KEYPOINT_NAMES]) + (0.0, -1.2, FLOOR_Z_M)
inputs = CycleInputs(
    t0_s=t0_s, q_rad=q_rad, dq_rad_s=dq_rad_s, joint_state_stamp_s=t0_s - 0.001,
    keypoints_m=person_m[None], confidence=np.ones((1, len(KEYPOINT_NAMES))), person_ids=[0],
    skeleton_stamp_s=t0_s - 0.02, reference=ReferenceWindow(window_s, *task.evaluate(window_s, order=2)),
)  # fmt: skip
out = Supervisor(load_params(config_path("optimal"))).step(inputs)
r = out.result
print(f"decision: {r.decision} (state {out.state_name}; {r.reason or 'no reasons'})")
print(
    f"t_s: {r.stop_time_s:.3f} s (approach {r.approach}, solver {r.solver}, binding {r.binding_limit or '-'})"
)
for name, radius_m in zip(r.capsule_names, r.zone_radius_m, strict=True):
    print(f"zone {name}: r_sz = {radius_m:.3f} m")
