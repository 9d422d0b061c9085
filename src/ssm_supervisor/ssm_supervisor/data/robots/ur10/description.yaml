# Universal Robots UR10 (CB3): the robot description of ssm_supervisor.robot_description (docs/robots.md).
name: ur10
# example-robot-data's UR10 (ur_description URDF, Universal Robots' kinematics and inertials).
urdf: {example_robot_data: ur10}
base_frame: base_link
flange_frame: tool0

joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]

# Units: rad, rad/s, rad/s^2, rad/s^3, Nm, Nm/s. Sources:
# - q: the URDF (ur_description: +-2 pi, the elbow +-pi); UR10 datasheet: "+-360 deg on all joints".
# - dq: the URDF = UR10 (CB3) datasheet: base and shoulder 120 deg/s (2.16 rad/s as in ur_description),
#   elbow 180 deg/s (3.15), wrists 180 deg/s in the URDF (3.2 rad/s; the datasheet's 360 deg/s, not used).
# - tau: the URDF = Universal Robots, "Max. joint torques" (CB3 UR10: size 4 joints 330 Nm, size 3 150 Nm,
#   size 1 54 Nm).
# - ddq: Universal Robots publishes no joint acceleration limit (the robot limits torques only);
#   ur_moveit_config's joint_limits.yaml chooses 10 rad/s^2 "conservatively" for the shoulder joints. Used
#   for all six joints.
# - dddq, dtau: not published; proposed: the Panda's ratios of Table II, dddq = 500 /s x ddq and
#   dtau = (1000 / 87) /s x tau (docs/robots.md "UR10").
limits:
  q_min: [-6.2832, -6.2832, -3.1416, -6.2832, -6.2832, -6.2832]
  q_max: [6.2832, 6.2832, 3.1416, 6.2832, 6.2832, 6.2832]
  dq_max: [2.16, 2.16, 3.15, 3.2, 3.2, 3.2]
  ddq_max: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
  dddq_max: [5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0]
  tau_max: [330.0, 330.0, 150.0, 54.0, 54.0, 54.0]
  dtau_max: [3793.1, 3793.1, 1724.1, 620.7, 620.7, 620.7]

# Capsules enclosing the URDF's collision meshes (ssm_supervisor.capsule_fit, docs/robots.md "Choosing the
# capsules"); radius_m = the fitted radius rounded up to 5 mm.
capsules:
  - {name: base, radius_m: 0.115, a: {frame: base_link, translation: [0.0, 0.0, 0.04]}, b: {frame: base_link, translation: [0.0, 0.0, 0.13]}}
  - {name: upper_arm, radius_m: 0.12, a: {frame: upper_arm_link, translation: [0.0, -0.045, 0.0]}, b: {frame: upper_arm_link, translation: [0.0, -0.045, 0.612]}}
  - {name: forearm, radius_m: 0.09, a: {frame: forearm_link, translation: [0.0, 0.0, 0.0]}, b: {frame: forearm_link, translation: [0.0, 0.0, 0.5723]}}
  - {name: wrist_1, radius_m: 0.08, a: {frame: wrist_1_link, translation: [0.0, 0.06, 0.0]}, b: {frame: wrist_1_link, translation: [0.0, 0.16, 0.0]}}
  - {name: wrist_2, radius_m: 0.08, a: {frame: wrist_2_link, translation: [0.0, 0.0, 0.06]}, b: {frame: wrist_2_link, translation: [0.0, 0.0, 0.12]}}
  - {name: wrist_3, radius_m: 0.05, a: {frame: wrist_3_link, translation: [0.0, 0.06, 0.0]}, b: {frame: tool0, translation: [0.0, 0.0, 0.0]}}

gravity_m_s2: 9.81
