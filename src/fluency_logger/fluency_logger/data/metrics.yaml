# Defaults of the fluency metrics (fluency_logger.metrics.MetricParams). Sources in the comments.

# R-IDLE: the robot is idle while the norm of its joint velocity vector is below this [rad/s]
# (paper section 3.5, "below 0.05"; docs/parameters.md "Fluency metrics"). The robot "moves" otherwise
# (C-ACT-WS, and the means of stop time and zone radii "while the robot moves").
idle_speed_rad_s: 0.05

# Contacts: a human capsule and a robot capsule overlap (clearance < 0) while any joint speed exceeds this
# [rad/s] (study issue, definition of a contact).
contact_speed_rad_s: 0.001

# T-TIME without a TaskStatus topic: the task runs from the first to the last joint-state sample whose largest
# joint speed exceeds this [rad/s] (the nominal task starts and ends at rest).
motion_speed_rad_s: 0.001

# A skeleton sample stands for the human until it is older than this [s]; afterwards the human is unknown and
# counts as outside the workspace (camera rate 30 Hz, so a few frames).
human_max_age_s: 0.2

# Keypoints with a confidence at or below this are missing (ssm_interfaces/Skeleton: 0 = missing).
keypoint_min_confidence: 0.0

# Points sampled along each human capsule axis (end points included) for the workspace test.
capsule_samples: 5

# Robot workspace for C-ACT-WS: a vertical cylinder about the z axis of panda_link0.
# radius = Panda maximum reach 0.855 m (Franka datasheet) + robot capsule radius r_v 0.125 m (lab code, see
# docs/parameters.md "Supervisory controller") = 0.98 m; from the mounting plane z = 0 (the robot cannot reach below its table)
# to z = 1.5 m (shoulder 0.333 m + reach 0.855 m + r_v 0.125 m = 1.31 m, rounded up).
# A human is "at least partly inside" when any point of a human capsule (axis point inflated by the capsule
# radius) is inside the cylinder.
workspace:
  center_xy_m: [0.0, 0.0]
  radius_m: 0.98
  z_min_m: 0.0
  z_max_m: 1.5

# Human capsules (docs/parameters.md "Capsules", lab code 2024 revision): end points are means of the listed
# keypoints (COCO-18 names, ssm_supervisor.keypoints); radii in metres.
human_capsules:
  - {name: head, a: [right_ear, left_ear], b: [right_shoulder, left_shoulder], radius_m: 0.16}
  - {name: trunk, a: [right_shoulder, left_shoulder], b: [right_hip, left_hip], radius_m: 0.15}
  - {name: upper_arm_left, a: [left_shoulder], b: [left_elbow], radius_m: 0.05}
  - {name: upper_arm_right, a: [right_shoulder], b: [right_elbow], radius_m: 0.05}
  - {name: forearm_left, a: [left_elbow], b: [left_wrist], radius_m: 0.06}
  - {name: forearm_right, a: [right_elbow], b: [right_wrist], radius_m: 0.06}

# Keypoint order assumed when a trace carries no names (COCO-18, as ssm_supervisor.keypoints.KEYPOINT_NAMES).
default_keypoint_names: [nose, neck, right_shoulder, right_elbow, right_wrist, left_shoulder, left_elbow,
  left_wrist, right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle, right_eye, left_eye,
  right_ear, left_ear]
