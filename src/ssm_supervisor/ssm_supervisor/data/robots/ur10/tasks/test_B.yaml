# Written by tools/robot_tasks.py (see its docstring); format: the Panda's test_A.yaml.
name: test_B
description: Test B, human walking counter-clockwise around the robot's table (paper Fig. 3b); the ur10's flange on the Panda's
  flange positions
source: tools/robot_tasks.py from the Panda's test_B (Scalera et al., Robotica 42 (2024) 1386-1402, Table IV)
joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
waypoints:
- [-1.4871, -1.114, 2.1928, -2.6495, -1.5708, 3.2253]
- [-1.5296, -1.5586, 1.9844, -1.9966, -1.5708, 3.1828]
- [-2.5957, -1.6113, 2.1329, -2.0924, -1.5708, 2.1167]
- [-2.1389, -1.0343, 2.1187, -2.6552, -1.5708, 2.5735]
segment_time_s: 2.5
cycles: 3
return_to_start: true
