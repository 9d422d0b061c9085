# Written by tools/robot_tasks.py (see its docstring); format: the Panda's test_A.yaml.
name: test_A
description: Test A, human walking back and forth on a straight line in front of the robot (paper Fig. 3a); the ur10's flange
  on the Panda's flange positions
source: tools/robot_tasks.py from the Panda's test_A (Scalera et al., Robotica 42 (2024) 1386-1402, Table III)
joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
waypoints:
- [-2.3325, -1.3749, 2.0724, -2.2683, -1.5708, 2.3799]
- [-1.4205, -1.3794, 1.8596, -2.051, -1.5708, 3.2919]
- [0.1218, -1.3823, 2.5724, -2.7609, -1.5708, 4.8342]
- [-2.0713, -1.9025, 1.9035, -1.5718, -1.5708, 2.6411]
segment_time_s: 2.5
cycles: 3
return_to_start: true
