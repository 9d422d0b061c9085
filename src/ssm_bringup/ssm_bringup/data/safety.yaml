# The adversarial safety suite (ssm_bringup.safety_*, `make safety`, issue 13 item 6): the human body model,
# the human speed limits, and the scenario families. Change a number here, not in code.
#
# Sources
#  [W]   D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., Wiley 2009, Fig. 4.1:
#        segment lengths, breadths and joint-centre heights as fractions of stature H, after W. T. Dempster
#        and R. Drillis, R. Contini, "Body segment parameters", Report 1166-03, New York University 1966.
#  [TS]  ISO/TS 15066:2016, 5.5.4 and ISO 13855:2010, 6.2.3: human approach speed 1.6 m/s (whole body).
#  [K]   ISO 13855:2010, 5.2: K = 2000 mm/s for hand and arm movements.
#  [I13] issue 13, item 3: the 1st-99th percentile adult statures, about 1.45-2.00 m.
#  [P]   the supervisor's parameter files (ssm_bringup/config/*.yaml).
#  [M]   P. Meyns et al., Gait & Posture 38 (2013) 555-562: shoulder swing 20-40 deg peak to peak.
#  "proposed": a choice of the suite, stated with its reason.

body:                          # joint-centre heights and lengths as fractions of stature H [W]
  shoulder_height: 0.818       # glenohumeral joint centre = COCO shoulder and neck (mid-shoulder) height
  shoulder_width: 0.259        # biacromial breadth: spacing of the two shoulder keypoints
  hip_height: 0.530            # hip joint centre (greater trochanter level)
  hip_width: 0.191             # hip breadth; the hip joint centres are spaced at hip_joint_spacing of it
  hip_joint_spacing: 0.5       # proposed: inter-hip-joint-centre distance about half the hip breadth
  knee_height: 0.285
  ankle_height: 0.039
  eye_height: 0.936            # the ears are placed at eye height (tragion about level with the eyes)
  chin_height: 0.870
  upper_arm: 0.186             # shoulder -> elbow
  forearm: 0.146               # elbow -> wrist
  hand: 0.108                  # wrist -> fingertip
  head_breadth: 0.087          # proposed: 0.155 m head breadth of a 1.78 m man (Pheasant, Bodyspace 2006)
  eye_forward: 0.050           # proposed: eyes this far (x H) in front of the ears
  nose_below_eye: 0.020        # proposed: nose tip below the eyes (x H)
  hand_radius_m: 0.05          # the hand capsule's radius when the supervisor has no capsules.hand_radius_m
                               # (issue 13 item 2 brief: 0.05 m until the parameter exists)

limits:
  body_speed_max_m_s: 1.6      # [TS] trunk, head, hips
  hand_speed_max_m_s: 2.0      # [K] elbows, wrists, hands
  stature_min_m: 1.45          # [I13]
  stature_max_m: 2.00          # [I13]

check:
  period_s: 0.005              # the contact check: every 5 ms of cell time (brief: 5 ms or finer)
  contact_speed_rad_s: 1.0e-3  # contact = overlap while any joint moves faster (issue 13, fluency_logger)
  governor_step_s: 0.002       # speed limits of the scripted motions are verified on this grid

camera:                        # the scripted bodies as the depth camera sees them (family "camera")
  # surface radii of the eight true capsules: head = half a head breadth (body.head_breadth x H), trunk =
  # half the mean adult chest depth 0.250 m (human_tracker data/participants.yaml), limbs and hands as
  # human_tracker data/body.yaml "surface"
  trunk_surface_radius_m: 0.125
  # the seed of the camera's noise is the episode's seed; the camera pose the tracker uses: "truth", as the
  # study's camera runs (human_tracker SyntheticSource's default; the ArUco calibration is studied apart)
  calibration: truth
  # cameras of human_tracker's data/cameras.yaml (issue 24): 2 = the paper's camera and the near camera,
  # each calibrated from its own ArUco view, fused, with per-keypoint bounds (the capsules grow by them,
  # Z_d is not added to xi); 0 = the one camera of camera.yaml at the pose above, Z_d in xi
  cameras: 2

cell:
  tasks: [test_A, test_B]      # panda_sim_bridge tasks (paper Tables III and IV)
  cycle_s: 10.0                # one task cycle (4 segments of 2.5 s): phases repeat every 10 s
  floor_z_m: -0.85             # human_tracker data/paths.yaml: floor 0.85 m below panda_link0
  table_xy_m: [-0.60, 0.60, -0.80, 0.20]  # x_min, x_max, y_min, y_max: human_tracker data/paths.yaml

motion:
  walk_speed_m_s: [0.8, 1.6]   # proposed: slow walk to the ISO/TS 15066 worst case [TS]
  stop_deceleration_m_s2: [1.5, 3.0]  # proposed: gait termination within about two steps from 1.6 m/s
  standing_clearance_m: 0.05  # proposed: a person standing at the table at t = 0 is at least this far from
                               # the robot (body axes vs capsule axes less r_v + 0.16 m): no start inside it
  stand_off_m: [0.12, 0.30]    # proposed: trunk axis to the table edge where a walker stops (a trunk
                               # radius 0.15 m, leaning on the edge, to a step back)
  start_distance_m: [2.2, 3.2] # proposed: where an approach starts, from the aim point (outside the
                               # static zone of 1.745 m plus a body)
  step_length: 0.415           # step length = 0.415 H (human_tracker participants.yaml)
  arm_swing_rad: [0.17, 0.35]  # shoulder swing half-amplitude at walking speed [M], 10-20 deg
  elbow_flexion_rad: [0.26, 0.52]  # mean elbow flexion while walking (human_tracker participants.yaml)
  reach_wrist_speed_m_s: [1.0, 2.0]  # peak wrist speed of a reach (min-jerk), up to [K]
  reach_lean_rad: [0.0, 0.6]   # proposed: forward trunk lean over the table (up to about 35 deg)
  reach_hold_s: [0.3, 1.2]     # proposed: how long the hand stays out before the episode ends
  reach_overshoot_m: [0.0, 0.25]  # proposed: the wrist aims this far beyond the robot point (adversarial)

families:                      # each episode: a few seconds of cell time from a sampled task phase
  walk_at_capsule:
    duration_s: 3.0            # approach (2.2-3.2 m at 1.6 m/s) plus about a second at the table
    speed_m_s: 1.6             # issue 13: straight at every capsule from all bearings at 1.6 m/s
  reach_over_table:
    duration_s: 3.6
    both_arms_probability: 0.4 # proposed
    standing_probability: 0.5  # proposed: half the people already stand at the table (outside the zones of
                               # a robot moving away) and reach suddenly; the others walk up first
    reach_after_s: [0.2, 2.5]  # proposed: when a standing person reaches, after the episode start
  arrive_at_phase:
    duration_s: 3.4
    phase_bins: 20             # every 0.5 s of the 10 s cycle of both tasks, in turn
    reach_probability: 0.5
  inside_at_resume:
    duration_s: 3.5
    move_after_s: [0.3, 2.0]   # proposed: when the standing person starts to reach, after the episode start
    reach_probability: 0.7
  walk_past:
    duration_s: 3.5
    pass_offset_m: [0.15, 1.0] # closest approach of the trunk axis to the table edge
  stature:
    duration_s: 3.6
    standing_probability: 0.5  # as reach_over_table
    reach_after_s: [0.2, 2.5]
    extremes_m: [[1.45, 1.55], [1.90, 2.00]]  # half the episodes at each end of [I13]
  occlusion:
    duration_s: 3.6
    standing_probability: 0.5  # as reach_over_table
    reach_after_s: [0.2, 2.5]
    bursts: [1, 4]             # bursts per episode
    burst_s: [0.05, 0.30]      # brief: a part hidden for 50-300 ms
    # what a burst hides (COCO-18 keypoint names, or "person": the whole skeleton is not detected)
    parts: &burst_parts
      trunk: [neck, right_hip, left_hip]
      hips: [right_hip, left_hip]
      right_arm: [right_shoulder, right_elbow, right_wrist]
      left_arm: [left_shoulder, left_elbow, left_wrist]
      right_forearm: [right_elbow, right_wrist]
      head: [nose, right_eye, left_eye, right_ear, left_ear]
      person: [person]
  camera:                      # issue 13: occlusion bursts through the camera pipeline (human_tracker's camera
    duration_s: 3.6            # model: detector noise and misses, depth noise and holes, the table and the
    standing_probability: 0.5  # body's own occlusions, the ArUco-calibrated pose); the supervisor adds the
    reach_after_s: [0.2, 2.5]  # camera's position uncertainty Z_d to xi, as the study's camera runs do
    bursts: [0, 3]             # drop-out bursts on top of the camera's own occlusions
    burst_s: [0.05, 0.30]
    parts: *burst_parts        # as occlusion
    view_tries: 50             # people are drawn until the camera sees them (safety_scenarios._camera)
  two_people:
    duration_s: 3.6
    standing_probability: 0.5  # the first person, as reach_over_table
    reach_after_s: [0.2, 2.5]
