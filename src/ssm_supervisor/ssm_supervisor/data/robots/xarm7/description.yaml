# UFACTORY xArm 7: the robot description of ssm_supervisor.robot_description (docs/robots.md). The third
# robot of issue 25: written as data only (this folder, with tools/robot_tasks.py for its tasks).
name: xarm7
# example-robot-data's xArm 7 (xarm_ros URDF, UFACTORY's kinematics and inertials).
urdf: {example_robot_data: xarm7}
base_frame: link_base
flange_frame: link_eef

joint_names: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]

# Units: rad, rad/s, rad/s^2, rad/s^3, Nm, Nm/s. Sources:
# - q, dq, tau: the URDF (xarm_description: dq 3.14 rad/s = the datasheet's 180 deg/s; tau 50/30/20 Nm).
# - ddq, dddq, dtau: not in the URDF; proposed as for the UR10 (docs/robots.md "UR10"): ddq 10 rad/s^2,
#   dddq = 500 /s x ddq, dtau = (1000 / 87) /s x tau (the Panda's Table II ratios).
limits:
  q_min: [-6.2832, -2.059, -6.2832, -0.19198, -6.2832, -1.69297, -6.2832]
  q_max: [6.2832, 2.0944, 6.2832, 3.927, 6.2832, 3.1416, 6.2832]
  dq_max: [3.14, 3.14, 3.14, 3.14, 3.14, 3.14, 3.14]
  ddq_max: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
  dddq_max: [5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0]
  tau_max: [50.0, 50.0, 30.0, 30.0, 30.0, 20.0, 20.0]
  dtau_max: [574.7, 574.7, 344.8, 344.8, 344.8, 229.9, 229.9]

# Capsules enclosing the URDF's collision meshes (ssm_supervisor.capsule_fit, docs/robots.md "Choosing the
# capsules"): one per link (the base with its fixed mesh), end points of the smallest-volume
# capsule of that link's mesh; radius_m = the fitted radius rounded up to 5 mm.
capsules:
  - {name: base, radius_m: 0.085, a: {frame: link_base, translation: [-0.011, 0.007, 0.032]}, b: {frame: link_base, translation: [-0.001, -0.008, 0.094]}}
  - {name: link1, radius_m: 0.08, a: {frame: link1, translation: [-0.001, 0.018, 0.004]}, b: {frame: link1, translation: [-0.004, 0.006, -0.06]}}
  - {name: upper_arm, radius_m: 0.08, a: {frame: link2, translation: [0.0, -0.003, 0.134]}, b: {frame: link2, translation: [-0.002, -0.136, 0.011]}}
  - {name: elbow, radius_m: 0.08, a: {frame: link3, translation: [0.071, -0.007, 0.028]}, b: {frame: link3, translation: [0.007, -0.006, -0.043]}}
  - {name: forearm, radius_m: 0.075, a: {frame: link4, translation: [0.092, -0.124, -0.002]}, b: {frame: link4, translation: [0.008, -0.005, 0.117]}}
  - {name: wrist_5, radius_m: 0.06, a: {frame: link5, translation: [0.0, 0.044, -0.003]}, b: {frame: link5, translation: [0.003, 0.01, -0.151]}}
  - {name: wrist_6, radius_m: 0.065, a: {frame: link6, translation: [0.08, 0.022, -0.001]}, b: {frame: link6, translation: [0.019, -0.002, 0.019]}}
  - {name: flange, radius_m: 0.045, a: {frame: link7, translation: [0.0, 0.0, -0.016]}, b: {frame: link7, translation: [0.0, -0.012, -0.016]}}

gravity_m_s2: 9.81
