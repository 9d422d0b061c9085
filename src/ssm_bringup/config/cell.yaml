# Settings of the cell's other nodes (the supervisor's parameters are in <approach>.yaml, generated from
# supervisor_common.yaml and approaches/<approach>.yaml). The launcher (ssm-cell) and launch/cell.launch.py pass this file to the tracker, the
# simulated robot and the recorder; the options of a run (test, participant, rate, ...) come on top as -p.
# The tracker, recorder and replay get their packaged defaults first (human_tracker/data/tracker.yaml,
# fluency_logger/data/recorder.yaml, replay.yaml: every parameter, each with its source); their sections
# here hold only what the cell changes.
# (No "/**" section: a wildcard section in a params file makes the -p options of a run lose to this file.)
tracker:
  ros__parameters:
    publish_markers: false       # the skeleton MarkerArray (on in the node; off in the cell: CPU for the others)
sim:
  ros__parameters:               # every parameter of the simulated robot: run alone without a file, `sim` takes these
    task: test_A                 # robot task: paper Table III (test_A) or IV (test_B)
    mode: kinematic              # kinematic (ideal tracking) or dynamic (Pinocchio forward dynamics)
    rate: 1.0                    # 1.0 = real time (the cell's rate option comes on top)
    sim_time: false              # /clock only when the rate is not 1.0
    sim_start_time_s: 1.0        # /clock at task time 0: 1 s, so that no stamp of the run is 0 (unset)
    joint_state_rate_hz: 1000.0  # libfranka's 1 kHz joint states (docs/parameters.md "Franka Emika Panda")
    reference_period_s: 0.01     # /panda/reference at 100 Hz: 5 reference periods per supervisor cycle (COMMON topics)
    status_period_s: 0.02        # /panda/task_status at 50 Hz (COMMON topics)
    supervisor_params_file: ""   # "": the packaged optimal.yaml: its rate_hz, t_s_wc_s and reaction_time_s (one home)
    watchdog_timeout_cycles: 2   # two supervisor periods without a status -> stop (docs/design.md, "Timing model")
    missing_stop_timeout_s: 0.10 # "not clear" for this long without a stop trajectory -> stop by itself
    wait_for_clear: true         # the robot moves only once the supervisor has cleared it
    speed_override: false        # Approach 4 only (the cell sets it for approach speed_scaling)
    plant_friction: none         # dynamic mode: as the supervisor's stop_time.friction (lab code: none)
    controller_friction: none    # dynamic mode: the controller compensates what the plant has (none)
    publisher_history_s: 1.0     # a reliable keep-last writer drops what a stalled reader has not taken: keep 1 s
                                 # of each topic, as the recorder's own queue (recorder.yaml qos_depth) (issue 16)
    clock_period_s: 0.005        # sim time: /clock every 5 ms (each /clock costs every sim-time node a callback)
    # sim-time lockstep (panda_sim_bridge README). The launcher gives the supervisor the lag and half the
    # timeout: it waits, before its cycle at t, for the frame stamped at or after t - lag that the robot
    # waited for, and gives up on it before the robot gives up on the supervisor's status
    lockstep_period_s: 0.0       # off; the cell gives the approach file's period (timing.rate_hz) in sim time
    lockstep_skeletons: false    # the cell sets it in sim time
    lockstep_skeleton_lag_s: 0.04  # the newest skeleton frame may lag the robot by this (camera + /clock period)
    lockstep_timeout_s: 1.0      # longest wall-clock wait for a node in the lockstep (then it is left out)
    lockstep_start_timeout_s: 30.0  # proposed: the slowest start of a node measured on 2 shared cores, with margin
    lockstep_recorders: [""]     # none; the cell gives ["recorder"] in sim time
    lockstep_recorder_lag_s: 0.25  # a recorder may lag by this: its queues hold 1 s of /joint_states
    lockstep_start_settle_s: 1.0 # proposed: DDS discovery between the nodes once all are up (wall)
    clock_subscriber_timeout_s: 5.0  # proposed: nodes following /clock subscribe within this
    exit_on_done: false          # keep publishing at rest when the task is done
    max_duration_s: 0.0          # never stop by task time
    loop_stats_file: ""          # no timing statistics file
    executor: events             # EventsExecutor: the cheapest for the subscriptions (bench/sim.py)
    realtime_priority: 20        # real time: SCHED_FIFO priority of the 1 kHz thread, as libfranka asks for
