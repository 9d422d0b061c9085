# Supervisor parameters shared by every approach: the one home of each number (issue 25).
# An approach file (approaches/<approach>.yaml) holds only what is its own (approach, anything it changes);
# ssm-params merges this file and one approach file, the later layer overriding, into the complete ROS 2
# parameter file config/<approach>.yaml (generated: `make params`; tested equal to the merge). The header
# below the next line is copied into every complete file.
#
# Loaded through ssm_supervisor.params (strict types: doubles are written 0.0 and 1.0e+6).
# Sources: docs/parameters.md is the project's reference parameter table, "lab code" the authors'
# public code cited there (mecRobLabUniud/franka_emika_ws), "proposed" a choice of this project
# (reasons in src/ssm_supervisor/README.md, "Parameters").
supervisor:
  ros__parameters:
    robot: panda                  # the robot description: ssm_supervisor/data/robots/<robot> (docs/robots.md: capsules and r_v, limits); the paper's Panda
    solver: exact                 # Approaches 1, 4, 5: exact (fast, same optimum; 4 and 5 require it) | ipopt (paper's CasADi/IPOPT); unused by 2, 3
    timing:
      reaction_time_s: 0.05       # t_r: lab code flag_stop_server.py (docs/parameters.md "Supervisory controller")
      rate_hz: 20.0               # supervisor rate: paper section 3.1; lab code stop_trajectory.py
      cycle_budget_s: 0.025       # proposed: t_r / 2, leaves t_r / 2 to deliver the stop before t0 + t_r
      skeleton_timeout_cycles: 2  # docs/design.md "Timing model": no skeleton for two cycles -> stop
      joint_state_max_age_s: 0.005  # proposed: 5 periods of the 1 kHz joint states (DESIGN: "a few ms")
      reference_max_age_s: 0.03   # proposed: 3 periods of /panda/reference (published every 10 ms)
      trigger: timer              # a cycle every 1 / rate_hz (paper section 3.1); frame: a cycle on every skeleton frame (issue 24, ssm_supervisor README "Cycle on every frame")
      frame_rate_hz: 30.0         # trigger frame: the camera's frame rate, RealSense D435 at 1280x720 (human_tracker data/camera.yaml fps)
      frame_jitter_s: 0.002       # proposed, trigger frame: a frame this much later than T_f after the last cycle gets a cycle without it; covers the 1 ms tick of the in-process study and DDS delivery on one host
    zones:
      v_h_m_s: 1.6                # human speed: paper section 2.1 (ISO/TS 15066, ISO 13855)
      v_r_m_s: 2.0                # robot max speed (Approaches 2, 3): lab code max_robot_speed = 2
      xi_m: 0.0                   # xi = C + Z_d + Z_r: lab code csi = 0
      quadrature_nodes: 8         # proposed: Gauss-Legendre nodes of the S_s integrals, 4 + 4 split at t_s / 3 (README)
      v_h_arm_m_s: 3.2            # proposed (safety): arms and hands: the walkers' hand tips reach 3.2 m/s in arm swing (measured, README); ISO 13855 K = 2.0
      arm_speed_allowance: true   # proposed (safety): arms and hands approach at v_h_arm_m_s (README); false: the paper's v_h for every part
      skeleton_age_allowance: true  # proposed (safety): the human may have moved for the skeleton age (README)
      valid_until_next_cycle: true  # proposed (safety): zones hold until the next cycle can stop the robot, ISO 13855 T (README); false: Table I
    capsules:
      head_radius_m: 0.16         # docs/parameters.md "Capsules" (lab code, 2024 radius mapping)
      trunk_radius_m: 0.15        # docs/parameters.md "Capsules"
      upper_arm_radius_m: 0.05    # docs/parameters.md "Capsules"
      forearm_radius_m: 0.06      # docs/parameters.md "Capsules"
      hand_radius_m: 0.05         # proposed: half a hand breadth of about 0.1 m (99th percentile adult men, ANSUR II: Gordon et al. 2014)
      hands: true                 # proposed (safety): hand capsules beyond the wrists, 0.108 H long (README); false: the paper's six capsules
      stature_min_m: 1.45         # 1st percentile adult stature (women), e.g. NCD-RisC 2016 / ANSUR II (README)
      stature_max_m: 2.00         # 99th percentile adult stature (men): segment sanity limits = Drillis-Contini ratio x this + noise (README)
      length_noise_m: 0.05        # proposed: keypoint error on both ends of a segment (camera pipeline: 3.3 cm median at 2 m, human_tracker README)
      min_confidence: 0.5         # proposed: keypoints below this confidence are missing
      min_valid_capsules: 3       # proposed: a skeleton with fewer valid capsules is unknown (unsafe)
      require_trunk: true         # proposed: a skeleton without its trunk is unknown (unsafe)
    resume:
      hold_time_s: 0.5            # proposed: check passed for 10 cycles before resuming (hysteresis)
      rest_speed_rad_s: 0.01      # proposed: |dq| below this is at rest (R-IDLE uses 0.05, paper section 3.5)
      keep_stop_zones: true       # proposed: resume only once the person is outside the zones of the stopped motion (README)
    stop_time:
      t_s_min_s: 0.01             # lower bound of t_s: lab code lbx = 0.01
      t_s_max_s: 0.40             # upper bound of t_s: lab code ubx (2024)
      t_s_wc_s: 0.40              # worst-case stop time: paper Table V (Approach 3)
      w0: 1.0e+6                  # cost weight of t_s: lab code p1
      w1: 1.0e+5                  # cost weight of |t_s - t_s,prev|: lab code p2
      ipopt_max_iter: 7           # lab code 2023
      linear_set_s: [0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40]  # Approach 2 set: docs/parameters.md (inferred)
      n_intervals: 10             # constraint samples along the stop: lab code n = 10
      safety_factor: 0.8          # on every Table II limit: lab code toll = 0.8
      friction: none              # torque model: none (lab code) | viscous_coulomb (paper eq. 3) | gaz
      feasibility_mode: sampled   # sampled (as the paper) | exact (polynomial extrema of kinematic limits)
      tolerance_s: 1.0e-4         # optimal_exact bisection tolerance: issue 3
      t_s_extend_max_s: 1.0       # proposed: no feasible t_s <= t_s_max_s -> smallest feasible up to this (README)
      exempt_initial_state: true  # proposed (safety): re-plan from a state beyond the scaled limits (mid-stop, mid-resume) (README)
      plan_fault_stops: true      # proposed (safety): a fault stop is the strategy's feasible stop when the robot state is valid; false: t_s,wc
    tracking:
      enabled: true               # proposed (safety): per-person tracking, held parts through occlusions (README); false: each frame on its own
      hold_time_s: 0.5            # a missing part is held this long: the authors' code held keypoints 0.5 s (issue 13)
      association_noise_m: 0.30   # proposed: keypoint error allowed between frames: p99 of the camera pipeline at Test A distances, 0.28 m (README)
    speed_scaling:                # Approach 4 (issue 14, src/ssm_supervisor/README.md "Speed scaling"); read by approaches speed_scaling and pfl_scaling only
      alpha_min: 0.0              # lowest override searched: 0 = at rest on the path (issue 14: "alpha in [0, 1]")
      alpha_max: 1.0              # highest override: 1 = the nominal trajectory (issue 14)
      rate_max_1_s: 6.0           # |d alpha/dt| of the executor: panda_sim_bridge.scaled.DEFAULT_LIMITS, from 0.8 x Table II (test_scaling.py)
      accel_max_1_s2: 100.0       # |d2 alpha/dt2| of the executor: panda_sim_bridge.scaled.DEFAULT_LIMITS (tested equal)
      raise_step: 0.2             # proposed: rise per 20 Hz cycle after the hold, 4 /s, below rate_max_1_s (study tuning, README)
      raise_hold_time_s: 0.25     # proposed: a higher override must pass this long (5 cycles) first; half the resume hysteresis (README)
      bisection_steps: 4          # proposed: alpha within (a - alpha_min) / 16 below the largest passing one (README)
    contact:                      # Approach 5 (issue 23, src/ssm_supervisor/README.md "Approach 5"); read by approach pfl_scaling only
      limits_file: ""             # body-region limits of ISO/TS 15066 Annex A ("" = ssm_supervisor/data/body_regions.yaml, sources there)
      payload_kg: 0.0             # m_L of ISO/TS 15066 A.4 (m_R = M / 2 + m_L, M the moving mass of the URDF): the cell's task carries nothing
      transient_contact: false    # ISO/TS 15066 5.5.5.4: quasi-static limits where a body part can be clamped (the table); true: transient
      transient_factor: 2.0       # transient / quasi-static limit: ISO/TS 15066 Table A.2 (transient at least twice the quasi-static)
      contact_area_cm2: 1.0       # A of the pressure criterion: ISO/TS 15066 Annex A's K is for a 1 cm^2 contact (the smallest, conservative)
      speed_margin: 0.1           # v_perm checked as (1 - margin) v_perm: the speed between the quadrature nodes (measured, README)
