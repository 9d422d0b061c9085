# Nominal task of Test A (Scalera et al., Robotica 2024, Table III; waypoints copied from the project's
# reference file src/ssm_bringup/ssm_bringup/data/paper_results.json, "nominal_task.test_A_waypoints").
#
# Task file format (panda_sim_bridge.tasks.load_task), for users adding their own tasks:
#   name:            task name (string); tasks in this folder are found by name, others by file path
#   description:     free text (optional)
#   source:          where the numbers come from (optional)
#   joint_names:     the 7 joints, in the order of every waypoint row (panda_joint1..7)
#   waypoints:       list of joint positions [rad], at least 2 rows of 7 numbers, inside Table II
#   segment_time_s:  duration of each point-to-point quintic [s]: one number, or one per segment
#   cycles:          how many times the waypoint sequence is repeated (>= 1)
#   return_to_start: true = each cycle ends with a segment from the last waypoint back to the first
# Each segment is a rest-to-rest quintic (zero velocity and acceleration at every waypoint, paper sec. 3.3).
# The loader checks positions, and the segments' peak velocity, acceleration and jerk, against Table II.
name: test_A
description: Test A, human walking back and forth on a straight line in front of the robot (paper Fig. 3a)
source: Scalera et al., Robotica 42 (2024) 1386-1402, Table III; 2.5 s per segment, 10 s per cycle, 3 cycles
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
waypoints:
  - [-1.846, 0.632, -0.290, -1.626, 0.126, 2.268, -0.036]
  - [-1.553, 0.689, 0.497, -1.473, 0.566, 2.746, 0.128]
  - [-0.485, 0.763, 0.846, -2.340, 0.512, 2.565, 0.287]
  - [-0.974, 0.0174, -0.509, -1.851, -1.591, 1.019, 0.226]
segment_time_s: 2.5
cycles: 3
return_to_start: true
