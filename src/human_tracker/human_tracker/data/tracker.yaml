# Parameters of the tracker node (human_tracker.tracker_params.TrackerParams): the defaults when no params
# file is given. A params file of your own must give every one (copy this file); -p on top.
tracker:
  ros__parameters:
    source: synthetic            # a synthetic participant walking a path of data/paths.yaml (the study's human)
    participant: 0               # the cohort's first participant (data/participants.yaml)
    cohort_seed: 2024            # the study's 27-participant cohort (human_tracker.participants.DEFAULT_COHORT_SEED)
    path: test_A                 # back and forth in front of the robot (paper Test A)
    seed: 0                      # camera noise seed
    camera_pipeline: false       # true keypoints; true: through the camera model (2D detection, depth, back-projection)
    camera_file: ""              # "" = the package's data/camera.yaml
    cameras: 0                   # 0: the one camera of camera_file (the paper's); 2: both cameras of data/cameras.yaml, fused, with keypoint bounds (issue 24)
    calibration_file: ""         # synthetic: "" = the camera's true pose; required for recorded_depth
    file: ""                     # recorded sources only
    loop: true                   # a recording starts again at its end
    rate_hz: 30.0                # camera frame rate: RealSense D435 at 1280x720 (lab code)
    publish_markers: true        # the skeleton MarkerArray for RViz (the cell turns it off)
    stop_publishing_after_s: -1.0  # fault injection off
