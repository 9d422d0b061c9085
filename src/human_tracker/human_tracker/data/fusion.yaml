# Fusion of the cameras' skeletons into one skeleton per person (human_tracker.fusion), in panda_link0.
association:
  # Two cameras' skeletons are the same person when the median distance of the keypoints both see is at
  # most this: twice the p99 keypoint error of one camera at Test A distances (0.28 m, issue 24), so that
  # two noisy views of one person pair up, two people 0.6 m apart do not.
  gate_m: 0.60
expected_error:
  # Expected error of one observation (m): sigma^2 = (c z^2)^2 + (s_px z / f)^2 + s0^2 + g^2: c from
  # camera.yaml's depth model (2 % RMS at 2 m), s_px its 2D detector noise (1.5 px), g the occlusion gap its
  # detector score tells (occluded keypoints only), s0 the floor of the pipeline at any distance (body model
  # vs nominal surface depth, calibration): 1.3 cm residual + 1.5 cm calibration at 2 m (README "Measured").
  floor_m: 0.02
consistency:
  # Two observations of a keypoint agree when they are within k sqrt(s_a^2 + s_b^2) + band of each other
  # (k = 3: 3 SD of their difference; band: the surface-to-joint model error of an occluded keypoint).
  sigmas: 3.0
  band_m: 0.10
  # A keypoint cannot move faster than this between two frames (a swinging wrist of a walker reaches about
  # 2.5 m/s, ssm_supervisor zones.v_h_arm_m_s; 3.0 m/s leaves a margin): an observation farther from the
  # person's last fused keypoint than max_speed dt + k s + band is rejected.
  max_speed_m_s: 3.0
