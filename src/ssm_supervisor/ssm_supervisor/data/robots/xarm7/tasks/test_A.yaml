# Written by tools/robot_tasks.py (see its docstring); format: the Panda's test_A.yaml.
name: test_A
description: Test A, human walking back and forth on a straight line in front of the robot (paper Fig. 3a); the xarm7's flange
  on the Panda's flange positions, 0.8 x their horizontal distance
source: tools/robot_tasks.py from the Panda's test_A (Scalera et al., Robotica 42 (2024) 1386-1402, Table III)
joint_names: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
waypoints:
- [-1.9526, 0.4023, -0.1577, 1.2992, 0.0784, 0.9028, -2.1465]
- [-1.0861, 0.4793, -0.1541, 1.724, 0.0747, 1.2504, -1.2466]
- [0.4988, 0.3714, -0.0169, 0.5798, 0.0296, 0.2086, 0.4541]
- [-1.1194, -0.1441, -0.549, 1.6576, -0.0767, 1.7802, -1.6798]
segment_time_s: 2.5
cycles: 3
return_to_start: true
