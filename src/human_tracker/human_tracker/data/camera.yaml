# RealSense-D435-like camera of the paper's perception system (section 3.2): the color stream at
# 1280 x 720, 30 fps (as in the authors' lab code, docs/parameters.md "Human sensing"), with the depth stream
# aligned to it (frame camera_color_optical_frame: x right, y down, z forward).
frame_id: camera_color_optical_frame
width_px: 1280
height_px: 720
fps: 30.0
# Pinhole intrinsics of the color sensor at 1280 x 720: horizontal FOV 69.4 deg (D400 datasheet, RGB
# sensor) -> fx = 640 / tan(34.7 deg) = 923 px; factory calibrations of D435 units read 905-925 px.
fx_px: 915.0
fy_px: 915.0
cx_px: 640.0
cy_px: 360.0

depth:
  unit_m: 0.001              # 16UC1 millimetres, as realsense-ros publishes aligned depth
  min_m: 0.28                # D435 minimum depth at 1280 x 720 (datasheet min-Z)
  max_m: 10.0                # beyond this: no return (0)
  # RMS depth error sigma_z = c z^2 (stereo: dz = z^2 dd / (f B)); c from "RMS error <= 2 % at 2 m"
  # (Intel RealSense D400 Series datasheet, rev. 2019+; A. Grunnet-Jepsen et al., "Tuning depth cameras
  # for best performance", Intel white paper, 2018): c = 0.02 / 2 m = 0.01 1/m -> 4 cm at 2 m.
  rms_fraction_at_2m: 0.02
  # Stereo error is not white: a share of the variance is common to a patch of pixels (the "plane-fit"
  # error), which a median window cannot average out.
  correlated_fraction: 0.5
  correlated_cell_px: 16
  hole_fraction: 0.02        # isolated invalid (zero) pixels
  hole_cell_fraction: 0.01   # share of 24 x 24 px patches with no depth at all (dark hair, glare, edges)
  hole_cell_px: 24

detector:                    # the 2D skeleton detector (the SDK's keypoints in pixels)
  noise_px: 1.5              # 2D keypoint localisation noise (per axis, SD)
  visible_score: 0.9         # confidence reported for a visible keypoint
  occluded_score: 0.3        # for a keypoint hidden deep behind another surface (the detector guesses it)
  occlusion_margin_m: 0.03   # hidden: the first surface on its ray is this much in front of its own
  occlusion_full_m: 0.30     # the score falls linearly from visible_score to occluded_score with that gap
                             # (= the depth error of the back-projected keypoint): 0.5 at 0.2 m
  miss_probability: 0.01     # keypoints the detector drops (score 0)

backprojection:              # the tracker: pixel + depth -> 3D in the camera frame
  window_px: 5               # median of the valid depths in a 5 x 5 window around the keypoint
  min_valid_fraction: 0.3    # fewer valid pixels in the window -> confidence 0 (zero depth)
  surface_compensation: true # add the nominal surface-to-joint depth (body.yaml) along the ray

# Default pose of the camera in panda_link0 (the ground truth of synthetic runs; the tracker uses the
# calibration file). On a stand 2.25 m above the floor (1.4 m above the base plane), 2.5 m to the right of
# and 4.0 m in front of the robot base, looking at a point 2 m in front of the robot: the smallest distance
# (median 3.7 m to the walker's neck) from which the upper body (arms, head, chest, hips) of every walker
# is inside the image on the whole of Test A (out to 3.6 m in front of the robot) and of Test B's loop
# around the table (searched over a grid of stand positions; see README). The robot base is in view.
pose:
  position_m: [2.50, -4.00, 1.40]
  look_at_m: [0.00, -2.00, 0.10]
