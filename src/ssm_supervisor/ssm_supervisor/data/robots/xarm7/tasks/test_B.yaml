# Written by tools/robot_tasks.py (see its docstring); format: the Panda's test_A.yaml.
name: test_B
description: Test B, human walking counter-clockwise around the robot's table (paper Fig. 3b); the xarm7's flange on the Panda's
  flange positions, 0.8 x their horizontal distance
source: tools/robot_tasks.py from the Panda's test_B (Scalera et al., Robotica 42 (2024) 1386-1402, Table IV)
joint_names: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
waypoints:
- [-1.8328, 0.9016, 0.6156, 1.2851, -0.8294, 0.6612, -0.708]
- [-2.3206, 0.4707, 1.2763, 1.452, -0.463, 1.3322, -0.9605]
- [-2.6052, 0.0776, 0.2895, 1.1433, -0.0252, 1.0691, -2.3044]
- [-1.8953, 0.8844, -0.0126, 1.3994, 0.0198, 0.5151, -1.9205]
segment_time_s: 2.5
cycles: 3
return_to_start: true
