# Settings of the cell's other nodes (the supervisor's parameters are in optimal.yaml, linear_search.yaml,
# static.yaml). The launcher (ssm-cell) and launch/cell.launch.py pass this file to the tracker, the
# simulated robot and the recorder; the options of a run (test, participant, rate, ...) come on top as -p.
# (No "/**" section: a wildcard section in a params file makes the -p options of a run lose to this file.)
tracker:
  ros__parameters:
    source: synthetic            # synthetic participant (human_tracker/data/paths.yaml, participants.py)
    cohort_seed: 2024            # the study's 27-participant cohort
    path: test_A                 # human path: test_A (back and forth in front) or test_B (around the table)
    rate_hz: 30.0                # camera frame rate: RealSense D435 at 1280x720 (lab code)
    camera_pipeline: false       # true: keypoints through the camera model, depth and back-projection
    publish_markers: false       # the skeleton MarkerArray (on in the node; off in the cell: CPU for the others)
sim:
  ros__parameters:
    task: test_A                 # robot task: paper Table III (test_A) or IV (test_B)
    mode: kinematic              # kinematic (ideal tracking) or dynamic (Pinocchio forward dynamics)
    watchdog_timeout_s: 0.10     # two supervisor periods (docs/design.md, "Timing model")
    missing_stop_timeout_s: 0.10 # "not clear" for this long without a stop trajectory -> stop by itself
    stop_time_wc_s: 0.40         # t_s,wc of the executor's own stops: paper Table V
    wait_for_clear: true         # the robot moves only once the supervisor has cleared it
    clock_period_s: 0.005        # sim time: /clock every 5 ms (each /clock costs every sim-time node a callback)
    # sim-time lockstep (panda_sim_bridge README). The launcher gives the supervisor the lag and half the
    # timeout: it waits, before its cycle at t, for the frame stamped at or after t - lag that the robot
    # waited for, and gives up on it before the robot gives up on the supervisor's status
    lockstep_skeleton_lag_s: 0.04  # the newest skeleton frame may lag the robot by this (camera + /clock period)
    lockstep_timeout_s: 1.0      # longest wall-clock wait for a node in the lockstep (then it is left out)
recorder:
  ros__parameters:
    topics: [""]                 # empty: every topic the recorder discovers (minus /rosout, /parameter_events)
    flush_period_s: 1.0          # at most this much is lost if the recorder is killed
replay:
  ros__parameters:
    start_delay_s: 0.5           # for subscribers to match before the first message
