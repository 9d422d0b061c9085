# Design of the batch study (ssm_bringup.study_plan): the paper's experiment (Scalera et al., Robotica 42
# (2024), sections 3.3-3.5) re-run in simulation. Change a number here, not in code.

# Approach number (paper section 2.2) -> supervisor parameter file of ssm_bringup/config (ssm_bringup.config).
approaches:
  1: optimal          # optimal scaling of dynamic safety zones (section 2.2.1)
  2: linear_search    # linear search of the stop time (section 2.2.2)
  3: static           # static safety zones, basic ISO/TS 15066 (section 2.2.3)
  4: speed_scaling    # issue 14: slow down instead of stopping (paper section 5's next step; ssm_supervisor README)
  5: pfl_scaling      # issue 23: SSM with power and force limiting, ISO/TS 15066 Annex A (ssm_supervisor README)

# Tests (section 3.3): the robot's task (panda_sim_bridge task name or YAML file), the human's path
# (human_tracker floor-plan path name) and the approaches each participant runs.
tests:
  A:
    task: test_A      # Table III, 3 cycles of 10 s
    path: test_A      # back and forth on a straight line in front of the robot (Fig. 4a)
    approaches: [1, 2, 3, 4, 5]
  B:
    task: test_B      # Table IV
    path: test_B      # counter-clockwise around the robot's table (Fig. 4b)
    approaches: [1, 2, 4, 5]

participants: 27          # section 3.4
cohort_seed: 2024         # human_tracker.participants.DEFAULT_COHORT_SEED: the study's fixed cohort
order_seed: 1             # seed of each participant's random order of the five runs (section 3.4)
start_seed: 7             # seed of where each walker is on its path when the robot starts (per run)
# Where the walker is on its path when the robot starts: "per_run" draws it for every run from
# (start_seed, participant, test, approach) (each trial of the paper starts wherever the participant
# happens to be); "participant" keeps the participant's own value for all runs.
start: per_run

run:
  mode: kinematic           # panda_sim_bridge arm: kinematic (measured = commanded) or dynamic
  max_time_s: 300.0         # a run that has not finished by then is stopped and reported as not completed
  clearance_period_s: 0.01  # the fine contact / clearance check (10 ms, finer than the 20 Hz supervisor)
  camera: true              # skeletons through human_tracker's simulated camera pipeline (issue 13); false: true keypoints
  # Z_d of ISO/TS 15066 (position uncertainty of the sensor, part of xi = C + Z_d + Z_r) for camera runs:
  # the p99 keypoint error of the camera pipeline at Test A distances, 0.28 m (measured, ssm_bringup README)
  camera_position_uncertainty_m: 0.28
  # Cameras of human_tracker's data/cameras.yaml (issue 24): 2 = the paper's camera and the near camera,
  # each calibrated from its own ArUco view, fused, each keypoint with its measured p99 bound (the capsules
  # grow by it; Z_d above is then not added to xi); 1 = the paper's one camera, the same way; 0 = the one
  # camera at its true pose with the global Z_d (the study before issue 24).
  cameras: 2
