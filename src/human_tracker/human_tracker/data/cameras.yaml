# The cell's cameras (human_tracker.cameras): every camera has the model of camera.yaml (D435-like color +
# aligned depth, noise, detector, back-projection) and its own pose and ArUco calibration view.
# count: how many of the list are used by default (the first `count`): 1 = the paper's one camera
# (section 3.2), 2 = the paper's camera and a near camera on the other side of the table (issue 24).
count: 2                     # cameras used by default: the first 2 of the list (1 = the paper's setup)
cameras:
  # The paper's camera (camera.yaml's pose): on a stand 2.25 m above the floor, 2.5 m right of and 4.0 m in
  # front of the robot base; sees the whole of Tests A and B (walker 2.3-5.4 m away).
  - name: front_right
    frame_id: camera_color_optical_frame
    pose:
      position_m: [2.50, -4.00, 1.40]
      look_at_m: [0.00, -2.00, 0.10]
    # Its ArUco view: calibration.yaml's 0.20 m marker covers 25 x 25 px from 4.6 m (under the 30 px
    # minimum: refused). A 0.25 m marker (A2 print) turned 45 deg, its centre 0.45 m from the base along
    # the diagonal, so that every corner stays in the tip-down reach of the Panda (0.30-0.62 m): 31 px.
    marker:
      size_m: 0.25
      position_m: [0.318, -0.318, -0.10]
      yaw_deg: 45.0
  # The near camera: 2.25 m above the floor, 2.0 m left of the base and 0.25 m in front of it, looking at
  # the floor 1.3 m in front of the robot: the nearest stand position of the coverage search
  # (human_tracker.camera_placement, README "Cameras") whose view holds the whole upper body of the walker
  # in >= 90 % of the frames in which the walker is within 1.3 m of the table's front edge (Tests A and B),
  # 2.4 m away (median), with the marker at >= 30 px. Calibrated from calibration.yaml's marker (54 px).
  - name: left
    frame_id: camera2_color_optical_frame
    pose:
      position_m: [-2.00, -0.25, 1.40]
      look_at_m: [0.00, -1.30, 0.00]
