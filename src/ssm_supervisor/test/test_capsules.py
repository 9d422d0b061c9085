"""Human capsules from skeleton keypoints: end points, radii, dropped segments, unknown skeletons."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import load, standing_person

from ssm_supervisor.capsules import (
    HUMAN_CAPSULE_NAMES,
    SkeletonError,
    human_capsules,
    reorder_keypoints,
)
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K
from ssm_supervisor.keypoints import KEYPOINT_NAMES


@pytest.fixture(scope="module")
def cp():
    """The paper's six capsules (hands are tested on their own below)."""
    return replace(load().capsules, hands=False)


@pytest.fixture(scope="module")
def cp_hands():
    return load().capsules


def average_body(stature_m: float, x_m: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """Keypoints (18, 3) of a body of average proportions (Drillis and Contini, heights as fractions of H:
    eyes and ears 0.936, shoulders 0.818, hips 0.530, knees 0.285, ankles 0.039; upper arm 0.186, forearm
    0.146; shoulder width 0.259, hip width 0.191), standing with the arms hanging, facing -x."""
    H = stature_m
    sh, hip = 0.259 * H / 2.0, 0.191 * H / 2.0
    elbow_z, wrist_z = (0.818 - 0.186) * H, (0.818 - 0.186 - 0.146) * H
    p = {"nose": (-0.09, 0.0, 0.90 * H), "neck": (0.0, 0.0, 0.818 * H)}
    for side, y in (("right", 1.0), ("left", -1.0)):
        p |= {
            f"{side}_shoulder": (0.0, y * sh, 0.818 * H),
            f"{side}_elbow": (0.0, y * sh, elbow_z),
            f"{side}_wrist": (0.0, y * sh, wrist_z),
            f"{side}_hip": (0.0, y * hip, 0.530 * H),
            f"{side}_knee": (0.0, y * hip, 0.285 * H),
            f"{side}_ankle": (0.0, y * hip, 0.039 * H),
            f"{side}_eye": (-0.06, y * 0.035, 0.936 * H),
            f"{side}_ear": (0.0, y * 0.075, 0.936 * H),
        }
    kp = np.zeros((len(KEYPOINT_NAMES), 3))
    for name, xyz in p.items():
        kp[K[name]] = xyz
    return kp + [x_m, 0.0, 0.0], np.ones(len(KEYPOINT_NAMES))


def test_full_skeleton_six_capsules(cp):
    kp, conf = standing_person()
    h = human_capsules(kp, conf, cp, [7])
    assert h.names == HUMAN_CAPSULE_NAMES[:6] and h.people == 1 and not h.dropped and not h.unknown
    np.testing.assert_array_equal(h.person_ids, [7] * 6)
    np.testing.assert_allclose(h.radii_m, [0.16, 0.15, 0.05, 0.05, 0.06, 0.06])  # docs/parameters.md
    mid_ears = 0.5 * (kp[K["left_ear"]] + kp[K["right_ear"]])
    mid_hip = 0.5 * (kp[K["left_hip"]] + kp[K["right_hip"]])
    np.testing.assert_allclose(h.segments_m[0], [mid_ears, kp[K["neck"]]])
    np.testing.assert_allclose(h.segments_m[1], [kp[K["neck"]], mid_hip])
    np.testing.assert_allclose(h.segments_m[2], [kp[K["left_shoulder"]], kp[K["left_elbow"]]])
    np.testing.assert_allclose(h.segments_m[3], [kp[K["right_shoulder"]], kp[K["right_elbow"]]])
    np.testing.assert_allclose(h.segments_m[4], [kp[K["left_elbow"]], kp[K["left_wrist"]]])
    np.testing.assert_allclose(h.segments_m[5], [kp[K["right_elbow"]], kp[K["right_wrist"]]])


def test_many_people_at_once(cp):
    people = [standing_person(1.0 + i, 0.3 * i) for i in range(16)]
    kp = np.stack([p[0] for p in people])
    conf = np.stack([p[1] for p in people])
    h = human_capsules(kp, conf, cp, np.arange(100, 116))
    assert h.segments_m.shape == (96, 2, 3) and h.radii_m.shape == (96,) and h.people == 16
    assert list(h.person_ids[::6]) == list(range(100, 116))
    single = human_capsules(kp[5], conf[5], cp, [105])
    np.testing.assert_allclose(h.segments_m[30:36], single.segments_m)


def test_missing_keypoint_drops_capsule_with_reason(cp):
    kp, conf = standing_person()
    conf[K["left_wrist"]] = 0.1
    kp[K["right_elbow"]] = np.nan
    h = human_capsules(kp, conf, cp)
    assert set(h.names) == {"head", "trunk", "left_upper_arm"}
    dropped = {d.capsule: d.reason for d in h.dropped}
    assert set(dropped) == {"left_forearm", "right_upper_arm", "right_forearm"}
    assert "left_wrist" in dropped["left_forearm"] and "0.10" in dropped["left_forearm"]
    assert "right_elbow" in dropped["right_upper_arm"]
    assert h.people == 1 and not h.unknown  # trunk + 2 others = 3 of 6, the minimum


def test_too_long_segment_dropped(cp):
    kp, conf = standing_person()
    kp[K["left_wrist"]] = kp[K["left_elbow"]] + [0.0, 0.0, -0.40]  # 0.40 m > 0.305 m
    h = human_capsules(kp, conf, cp)
    assert "left_forearm" not in h.names
    (d,) = h.dropped
    assert d.capsule == "left_forearm" and "too long" in d.reason and "0.400" in d.reason


def test_head_fallbacks(cp):
    kp, conf = standing_person()
    conf[K["left_ear"]] = 0.0
    h = human_capsules(kp, conf, cp)
    eyes = 0.5 * (kp[K["left_eye"]] + kp[K["right_eye"]])
    np.testing.assert_allclose(h.segments_m[0, 0], eyes)
    conf[[K["left_eye"], K["right_eye"]]] = 0.0
    np.testing.assert_allclose(human_capsules(kp, conf, cp).segments_m[0, 0], kp[K["nose"]])
    conf[K["nose"]] = 0.0
    np.testing.assert_allclose(human_capsules(kp, conf, cp).segments_m[0, 0], kp[K["right_ear"]])
    conf[K["right_ear"]] = 0.0
    h = human_capsules(kp, conf, cp)
    assert "head" not in h.names and "mid-ears" in h.dropped[0].reason


def test_neck_falls_back_to_mid_shoulders(cp):
    kp, conf = standing_person()
    conf[K["neck"]] = 0.0
    h = human_capsules(kp, conf, cp)
    mid_sh = 0.5 * (kp[K["left_shoulder"]] + kp[K["right_shoulder"]])
    np.testing.assert_allclose(h.segments_m[1, 0], mid_sh)


def test_unknown_skeletons(cp):
    kp, conf = standing_person()
    no_hip = conf.copy()
    no_hip[K["left_hip"]] = 0.0
    h = human_capsules(kp, no_hip, cp, [3])
    assert h.people == 0 and h.unknown[0][0] == 3 and "trunk" in h.unknown[0][1]
    assert h.count == 5  # the valid capsules are still checked
    arms_gone = conf.copy()
    arms_gone[[K["left_elbow"], K["right_elbow"], K["right_wrist"]]] = 0.0
    h = human_capsules(kp, arms_gone, cp, [4])  # head, trunk: 2 of 6 < 3
    assert h.people == 0 and "only 2 of 6" in h.unknown[0][1]
    loose = replace(cp, min_valid_capsules=2, require_trunk=False)
    assert human_capsules(kp, arms_gone, loose).people == 1
    empty = np.zeros_like(conf)
    h = human_capsules(kp, empty, cp)
    assert h.count == 0 and h.people == 0 and len(h.dropped) == 6 and h.unknown


def test_no_people(cp):
    h = human_capsules(np.zeros((0, 18, 3)), np.zeros((0, 18)), cp)
    assert h.count == 0 and h.segments_m.shape == (0, 2, 3) and h.people == 0


@pytest.mark.parametrize(
    "kp, conf, ids",
    [
        (np.zeros((17, 3)), np.ones(17), None),
        (np.zeros((2, 18, 3)), np.ones((2, 17)), None),
        (np.zeros((2, 18, 3)), np.ones((2, 18)), [1]),
        (np.zeros((18, 2)), np.ones(18), None),
        (np.zeros((1, 18, 3)), np.ones((1, 18)), [0.5]),
    ],
)
def test_malformed_input(cp, kp, conf, ids):
    with pytest.raises(SkeletonError):
        human_capsules(kp, conf, cp, ids)


def test_reorder_keypoints():
    kp, conf = standing_person()
    names = list(reversed(KEYPOINT_NAMES))[:-1]  # all but "nose", in reverse order
    idx = [K[n] for n in names]
    pts, c = reorder_keypoints(names, kp[idx], conf[idx])
    np.testing.assert_allclose(pts[1:], kp[1:])
    assert c[0] == 0.0 and np.isnan(pts[0]).all() and (c[1:] == 1.0).all()
    with pytest.raises(SkeletonError):
        reorder_keypoints(["neck", "tail"], kp[:2], conf[:2])
    with pytest.raises(SkeletonError):
        reorder_keypoints(["neck", "neck"], kp[:2], conf[:2])
    with pytest.raises(SkeletonError):
        reorder_keypoints(["neck"], kp[:2], conf[:2])
    pts, c = reorder_keypoints([], np.zeros((0, 3)), np.zeros(0))  # an empty Skeleton: all missing
    assert (c == 0).all()


def test_hands_extend_the_forearms_by_0108_stature(cp_hands):
    for H in (1.45, 1.75, 2.0):
        kp, conf = average_body(H)
        h = human_capsules(kp, conf, cp_hands, [1])
        assert h.names == HUMAN_CAPSULE_NAMES and not h.dropped and not h.unknown
        for side in ("left", "right"):
            fore = h.segments_m[h.names.index(f"{side}_forearm")]
            hand = h.segments_m[h.names.index(f"{side}_hand")]
            np.testing.assert_allclose(hand[0], fore[1])  # starts at the wrist
            np.testing.assert_allclose(np.linalg.norm(hand[1] - hand[0]), 0.108 * H, rtol=1e-9)
            along = (hand[1] - hand[0]) @ (fore[1] - fore[0])
            assert along == pytest.approx(
                np.linalg.norm(hand[1] - hand[0]) * np.linalg.norm(fore[1] - fore[0])
            )
        assert h.radii_m[h.names.index("left_hand")] == cp_hands.hand_radius_m
    kp, conf = average_body(1.75)
    conf[K["left_wrist"]] = 0.0
    h = human_capsules(kp, conf, cp_hands)
    assert "left_hand" not in h.names and "right_hand" in h.names  # a hand goes with its forearm


def test_every_adult_body_is_accepted(cp_hands):
    """Statures of the 1st-99th percentile adult range give no dropped capsule (issue 13)."""
    for H in (1.45, 1.60, 1.75, 1.88, 1.95, 2.00):
        kp, conf = average_body(H)
        noisy = kp + np.random.default_rng(int(H * 100)).uniform(-0.02, 0.02, kp.shape)
        for pts in (kp, noisy):
            h = human_capsules(pts, conf, cp_hands)
            assert not h.dropped and not h.unknown and h.people == 1, (H, h.dropped)


def test_implausible_skeletons_are_still_rejected(cp_hands):
    kp, conf = average_body(1.75)
    long_arm = kp.copy()
    long_arm[K["left_elbow"]] = long_arm[K["left_shoulder"]] + [0.0, 0.0, -0.8]  # an upper arm of 0.8 m
    long_arm[K["left_wrist"]] = long_arm[K["left_elbow"]] + [0.0, 0.0, -0.25]
    h = human_capsules(long_arm, conf, cp_hands)
    assert {d.capsule for d in h.dropped} == {"left_upper_arm"} and "too long" in h.dropped[0].reason
    long_trunk = kp.copy()
    for name in ("left_hip", "right_hip"):
        long_trunk[K[name]] = long_trunk[K[name]] + [0.0, 0.0, 1.0 - 0.288 * 1.75]  # neck to hips: 1 m
        long_trunk[K[name], 2] = long_trunk[K["neck"], 2] - 1.0
    h = human_capsules(long_trunk, conf, cp_hands, [2])
    assert "trunk" not in h.names and h.unknown and "trunk" in h.unknown[0][1]
