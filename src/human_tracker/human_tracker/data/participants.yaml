# Ranges of the synthetic adult participants (human_tracker.participants).
# Lengths in metres, angles in degrees (converted to radians by the loader), speeds in m/s.
#
# Sources
#  [B]  S. Pheasant, C. M. Haslegrave, Bodyspace: Anthropometry, Ergonomics and the Design of Work,
#       3rd ed., CRC Press 2006, table of British adults aged 19-65 (the paper's ref. [41], used there for
#       the capsule radii). Values are mean and standard deviation (SD), in metres.
#  [W]  D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., Wiley 2009, Fig. 4.1:
#       segment lengths and joint-centre heights as fractions of stature H (after Drillis and Contini).
#  [Bo] R. W. Bohannon, "Comfortable and maximum walking speed of adults aged 20-79 years",
#       Age and Ageing 26 (1997) 15-19: comfortable gait speed 1.39-1.46 m/s for ages 20-39.
#  [M]  P. Meyns, S. M. Bruijn, J. Duysens, "The how and why of arm swing during human walking",
#       Gait & Posture 38 (2013) 555-562: shoulder excursion about 20-40 deg peak to peak at comfortable speed.
#  [G]  S. A. Gard, S. C. Miff, A. D. Kuo, "Comparison of kinematic and kinetic methods for computing the
#       vertical motion of the body center of mass during walking", Human Movement Science 22 (2004)
#       597-610: vertical excursion of the centre of mass about 4 cm peak to peak.
#  [P]  Paper section 3.4: 27 participants aged 22-40, mean 27.3, SD 4.8 years; sex not reported.

# Sex is not reported by the paper [P]: assumed balanced.
female_probability: 0.5

# Age [P]: only recorded with the participant (it drives nothing).
age_years: {mean: 27.3, sd: 4.8, min: 22, max: 40}

# Stature [B]: men 1.740 m (SD 0.070), women 1.610 m (SD 0.062); truncated to the 5th-95th percentile
# (+-1.645 SD), the usual design range of [B].
stature_m:
  male: {mean: 1.740, sd: 0.070}
  female: {mean: 1.610, sd: 0.062}
  truncate_sd: 1.645

# Joint-centre heights and segment lengths as fractions of stature [W].
ratios_of_stature:
  shoulder_height: 0.818     # glenohumeral joint centre (the COCO shoulder keypoint)
  hip_height: 0.530          # hip joint centre (greater trochanter level)
  knee_height: 0.285
  ankle_height: 0.039
  eye_height: 0.936
  chin_height: 0.870
  upper_arm: 0.186           # shoulder -> elbow joint centres
  forearm: 0.146             # elbow -> wrist joint centres
  hand: 0.108
  foot: 0.152
# Individual proportions: the arm ratios vary with this relative SD, truncated at +-1.5 SD. The trunk and
# head ratios are kept as [W]: then the 95th-percentile man (1.855 m) has a trunk (neck -> mid-hip) of
# 0.534 m and an upper arm of at most 0.353 m, inside the supervisor's segment sanity limits 0.535 / 0.355 m
# (docs/parameters.md "Capsules"), which would otherwise drop a real, tall participant's capsules.
proportion_sd: 0.015
proportion_truncate_sd: 1.5

# Breadths and depths [B] (surface dimensions, used for keypoint spacing and the body's surface):
shoulder_breadth_m:          # biacromial breadth = spacing of the shoulder keypoints
  male: {mean: 0.400, sd: 0.020}
  female: {mean: 0.355, sd: 0.018}
hip_breadth_m:               # hip breadth; hip joint centres are spaced at hip_joint_spacing_ratio of it
  male: {mean: 0.360, sd: 0.029}
  female: {mean: 0.370, sd: 0.038}
hip_joint_spacing_ratio: 0.5 # inter-hip-joint-centre distance about 0.17-0.19 m on adults
chest_depth_m:               # chest (bust) depth: the trunk's front-back thickness
  male: {mean: 0.250, sd: 0.022}
  female: {mean: 0.250, sd: 0.027}
head_breadth_m:
  male: {mean: 0.155, sd: 0.006}
  female: {mean: 0.145, sd: 0.006}
breadth_truncate_sd: 2.0

# Gait
walking_speed_mps:           # [Bo] 1.39-1.46 m/s comfortable on a straight walkway; a taped path with
  mean: 1.25                 # turns and a robot nearby is walked slower: 1.0-1.5 m/s (the supervisor
  sd: 0.12                   # itself assumes the ISO/TS 15066 worst case 1.6 m/s, paper section 3.3)
  min: 1.0
  max: 1.5
step_length_ratio: 0.415     # step length = 0.415 H at comfortable speed (pedometer rule of thumb);
                             # cadence = speed / step length (1.7-1.9 steps/s here)
step_length_speed_exponent: 0.5  # step length scales as (v / 1.3 m/s)^0.5 around the comfortable speed
arm_swing_deg:               # shoulder flexion/extension half-amplitude [M] (peak to peak 2x this)
  min: 10.0
  max: 20.0
elbow_flexion_deg:           # mean elbow flexion while walking, and its half-amplitude in phase with the arm
  mean_min: 15.0
  mean_max: 30.0
  swing_min: 5.0
  swing_max: 12.0
vertical_bob_m:              # half-amplitude of the pelvis' vertical motion (twice per stride) [G]
  min: 0.015
  max: 0.025
lateral_sway_m:              # half-amplitude of the pelvis' side-to-side motion (once per stride)
  min: 0.015
  max: 0.030
lateral_deviation_m:         # slow deviation of the walker from the taped line (amplitude)
  min: 0.02
  max: 0.06
lateral_deviation_wavelength_m:  # along the path
  min: 2.0
  max: 5.0
turn_steps: 2                # a 180 deg turn at the ends of Test A takes two steps, in place
