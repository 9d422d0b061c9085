"""Shared test data of the geometry tests: parameter files from the source tree, a standing person, fakes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ssm_supervisor.keypoints import KEYPOINT_INDEX, NUM_KEYPOINTS

CONFIG_DIR = Path(__file__).resolve().parents[2] / "ssm_bringup" / "config"
PAPER_TEST_A_WAYPOINTS = np.array(
    [  # paper Table III (src/ssm_bringup/ssm_bringup/data/paper_results.json)
        [-1.846, 0.632, -0.290, -1.626, 0.126, 2.268, -0.036],
        [-1.553, 0.689, 0.497, -1.473, 0.566, 2.746, 0.128],
        [-0.485, 0.763, 0.846, -2.340, 0.512, 2.565, 0.287],
        [-0.974, 0.0174, -0.509, -1.851, -1.591, 1.019, 0.226],
    ]
)
SEGMENT_TIME_S = 2.5  # paper Tables III and IV


def config_path(approach: str) -> Path:
    return CONFIG_DIR / f"{approach}.yaml"


def load(approach: str = "optimal"):
    from ssm_supervisor.params import load_params

    return load_params(config_path(approach))


def standing_person(x_m: float = 1.2, y_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Keypoints (18, 3) and confidences (18,) of an adult standing at (x, y), facing the robot (-x).

    Segment lengths: head 0.18, trunk 0.50, upper arms 0.30, forearms 0.245 m (within the sanity limits).
    """
    p = {
        "nose": (-0.09, 0.0, 1.60),
        "neck": (0.0, 0.0, 1.45),
        "right_shoulder": (0.0, 0.19, 1.42),
        "right_elbow": (0.0, 0.21, 1.12),
        "right_wrist": (-0.05, 0.22, 0.88),
        "left_shoulder": (0.0, -0.19, 1.42),
        "left_elbow": (0.0, -0.21, 1.12),
        "left_wrist": (-0.05, -0.22, 0.88),
        "right_hip": (0.0, 0.10, 0.95),
        "right_knee": (0.0, 0.10, 0.50),
        "right_ankle": (0.0, 0.10, 0.08),
        "left_hip": (0.0, -0.10, 0.95),
        "left_knee": (0.0, -0.10, 0.50),
        "left_ankle": (0.0, -0.10, 0.08),
        "right_eye": (-0.06, 0.035, 1.64),
        "left_eye": (-0.06, -0.035, 1.64),
        "right_ear": (0.0, 0.075, 1.63),
        "left_ear": (0.0, -0.075, 1.63),
    }
    kp = np.zeros((NUM_KEYPOINTS, 3))
    for name, xyz in p.items():
        kp[KEYPOINT_INDEX[name]] = xyz
    kp += [x_m, y_m, 0.0]
    return kp, np.ones(NUM_KEYPOINTS)


class FakeCapsuleModel:
    """A robot whose four capsules translate rigidly with Cartesian velocity v(q, dq) = dq[:3] (m/s).

    End points: capsule k from (0, 0, 0.3 k) to (0.2, 0, 0.3 k) plus q[:3]; every end point moves with
    dq[:3], except that end b of capsule k moves with (1 + k) dq[:3] (so end-point speeds differ).
    """

    capsule_names = ("base", "upper_arm", "forearm", "hand")
    calls = 0

    def capsule_points(self, q):
        q = np.asarray(q, dtype=float)
        pts = np.zeros((4, 2, 3))
        for k in range(4):
            pts[k, 0] = [0.0, 0.0, 0.3 * k]
            pts[k, 1] = [0.2, 0.0, 0.3 * k]
        return pts + q[:3]

    def capsule_points_and_velocities(self, q, dq):
        self.calls += 1
        dq = np.asarray(dq, dtype=float)
        vel = np.zeros((4, 2, 3))
        for k in range(4):
            vel[k, 0] = dq[:3]
            vel[k, 1] = (1 + k) * dq[:3]
        return self.capsule_points(q), vel
