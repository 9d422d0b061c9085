# Nominal task of Test B (Scalera et al., Robotica 2024, Table IV; waypoints copied from the project's
# reference file src/ssm_bringup/ssm_bringup/data/paper_results.json, "nominal_task.test_B_waypoints").
# Format: see test_A.yaml.
name: test_B
description: Test B, human walking counter-clockwise around the robot's table (paper Fig. 3b)
source: Scalera et al., Robotica 42 (2024) 1386-1402, Table IV; 2.5 s per segment, 10 s per cycle, 3 cycles
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
waypoints:
  - [-1.266, 0.937, 0.027, -1.565, -0.033, 2.405, -0.427]
  - [-1.318, 0.376, 0.042, -1.608, 0.003, 1.978, 1.222]
  - [-1.955, 0.256, -0.388, -1.961, 0.090, 2.273, -0.240]
  - [-1.853, 1.092, -0.067, -1.367, 0.109, 2.477, -1.894]
segment_time_s: 2.5
cycles: 3
return_to_start: true
