# Per-keypoint position bound of the fused camera pipeline (human_tracker.keypoint_bound), measured
# by bench/keypoint_bounds.py (provenance below). Regenerate after changing the camera model.
format: human_tracker.keypoint_bounds
version: 1
provenance:
  tool: bench/keypoint_bounds.py
  date: '2026-12-23'
  participants: 0..11 of the cohort (seed 2024)
  paths: [test_A, test_B]
  seconds_per_path: 30.0
  camera_rigs: data/cameras.yaml with 1 and with 2 cameras, calibrated (synthetic ArUco), fused
  camera_seed: the participant index
  samples: 737405
  statistic: 99th percentile of |x_fused - x_true| per situation, cells with < 200 samples empty
margin: 0.15
index: 'p99_m[cameras - 1][status: ok, occluded][confidence band][distance band]'
distance_edges_m: [0.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, null]
confidence_edges: [0.0, 0.5, 1.0001]
p99_m:
- - - [.nan, .nan, .nan, .nan, .nan, .nan, .nan, .nan]
    - [.nan, .nan, 0.144, 0.2022, 0.2589, 0.3197, 0.5471, 0.5811]
  - - [.nan, .nan, 1.2601, 1.259, 0.7032, 2.1047, 2.1526, 1.0256]
    - [.nan, .nan, 0.3103, 0.338, 0.3681, 0.3911, 0.6292, 0.6246]
- - - [.nan, .nan, .nan, .nan, .nan, .nan, .nan, .nan]
    - [0.0452, 0.074, 0.1082, 0.1445, 0.1714, 0.2591, 0.5604, 0.3789]
  - - [.nan, .nan, .nan, .nan, .nan, .nan, .nan, .nan]
    - [0.2101, 0.167, 0.1534, 0.1586, 0.1648, 0.2546, .nan, .nan]
samples:
- - - [0, 0, 0, 0, 0, 0, 0, 0]
    - [197, 103, 27351, 42195, 47679, 50690, 63005, 66171]
  - - [18, 12, 4438, 8958, 6244, 6700, 15959, 11456]
    - [165, 85, 10780, 22784, 19294, 19511, 21762, 28844]
- - - [0, 0, 0, 0, 0, 0, 0, 0]
    - [4500, 4869, 53276, 76370, 61927, 15019, 3866, 282]
  - - [0, 0, 101, 10, 15, 9, 70, 0]
    - [6408, 4010, 11890, 13660, 5966, 561, 195, 0]
