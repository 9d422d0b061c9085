"""Per-person tracking (person_tracking): held parts, jumps, teleports, occlusions, bad input."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import load, standing_person

from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES, body_parts
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K
from ssm_supervisor.person_tracking import PeopleTracks, update_tracks
from ssm_supervisor.zones import capsule_speed_m_s

FRAME_S = 1.0 / 30.0


@pytest.fixture(scope="module")
def params():
    return load("optimal")


def step(params, tracks, kp, conf, stamp, t0=None, ids=None):
    """One tracker update with the frame (kp (n, 18, 3), conf (n, 18)) stamped ``stamp``."""
    c = params.capsules
    kp, conf = np.atleast_3d(kp), np.atleast_2d(conf)
    if kp.ndim == 2:
        kp = kp[None]
    parts = body_parts(kp, conf, c, ids)
    speed = capsule_speed_m_s(params.zones, HUMAN_CAPSULE_NAMES[: c.count])
    return update_tracks(tracks, parts, stamp, stamp if t0 is None else t0, c, params.tracking, speed)


def walk(params, frames, start=None):
    """Feed frames [(kp, conf, stamp)] and return every update."""
    tracks, out = start if start is not None else PeopleTracks(), []
    for kp, conf, stamp in frames:
        res = step(params, tracks, kp[None], conf[None], stamp)
        tracks = res.tracks
        out.append(res)
    return out


def person(x, y=0.0):
    return standing_person(x, y)


def test_a_person_is_one_track_across_frames(params):
    frames = [(*person(2.0 - 0.05 * k), k * FRAME_S) for k in range(10)]
    out = walk(params, frames)
    assert all(len(r.tracks.tracks) == 1 and not r.faults for r in out)
    assert out[-1].humans.count == 8 and np.all(out[-1].humans.seen_s == frames[-1][2])


def test_hidden_trunk_is_bounded_while_the_head_is_seen(params):
    kp, conf = person(2.0)
    hidden = conf.copy()
    hidden[[K["left_hip"], K["right_hip"]]] = 0.0
    frames = [(kp, conf, 0.0)] + [(kp, hidden, k * FRAME_S) for k in range(1, 25)]
    out = walk(params, frames)
    c = params.capsules
    head_bound = c.reach_m()[1] + c.trunk_radius_m  # a sphere around the neck (bottom of the head)
    for r, (_, _, stamp) in zip(out[1:], frames[1:], strict=True):
        assert not r.faults
        i = r.humans.names.index("trunk")
        held = c.trunk_radius_m + 1.6 * stamp  # the trunk as seen at 0, grown
        assert r.humans.radii_m[i] in (pytest.approx(c.trunk_radius_m), pytest.approx(head_bound))
        if stamp > params.tracking.hold_time_s + 1e-9:
            assert r.humans.radii_m[i] == pytest.approx(head_bound)
        else:  # the smaller bound: the trunk as last seen, grown, or the sphere
            assert min(held, head_bound) == pytest.approx(
                r.humans.radii_m[i] + 1.6 * (stamp - r.humans.seen_s[i])
            )


def test_trunk_and_head_hidden_are_bounded_from_a_seen_shoulder(params):
    kp, conf = person(2.0)
    hidden = conf.copy()
    hidden[[K["left_hip"], K["right_hip"], K["neck"], K["nose"], K["left_eye"], K["right_eye"]]] = 0.0
    hidden[[K["left_ear"], K["right_ear"], K["right_shoulder"], K["right_elbow"], K["right_wrist"]]] = 0.0
    frames = [(kp, conf, 0.0)] + [(kp, hidden, k * FRAME_S) for k in range(1, 25)]
    out = walk(params, frames)  # only the left arm is seen: the neck is within half the shoulders of it
    c = params.capsules
    late = out[-1].humans
    assert not any(r.faults for r in out)
    i = late.names.index("trunk")
    np.testing.assert_allclose(late.segments_m[i, 0], kp[K["left_shoulder"]])
    assert late.radii_m[i] == pytest.approx(c.reach_m()[1] + c.neck_offset_m()[2] + c.trunk_radius_m)


def test_a_skeleton_with_nothing_valid_is_unknown(params):
    kp, conf = person(2.0)
    r = step(params, PeopleTracks(), kp[None], np.zeros((1, 18)), 0.0)
    assert r.faults and "no capsule valid" in r.faults[0] and not r.tracks.tracks


def test_an_occluded_arm_is_held_then_bounded_by_its_reach(params):
    kp, conf = person(2.0)
    hidden = conf.copy()
    hidden[[K["left_elbow"], K["left_wrist"]]] = 0.0
    frames = [(kp, conf, 0.0)] + [(kp, hidden, k * FRAME_S) for k in range(1, 40)]
    out = walk(params, frames)
    assert not any(r.faults for r in out)
    early, late = out[2].humans, out[-1].humans
    i = early.names.index("left_forearm")
    assert early.seen_s[i] == 0.0 and early.radii_m[i] == params.capsules.forearm_radius_m
    i = late.names.index("left_forearm")
    reach = params.capsules.reach_m()[HUMAN_CAPSULE_NAMES.index("left_forearm")]
    assert late.radii_m[i] == pytest.approx(reach + params.capsules.forearm_radius_m)
    np.testing.assert_allclose(late.segments_m[i, 0], late.segments_m[i, 1])  # a sphere at the neck
    np.testing.assert_allclose(late.segments_m[i, 0], kp[K["neck"]])


def test_a_hidden_forearm_hangs_from_its_seen_elbow(params):
    kp, conf = person(2.0)
    hidden = conf.copy()
    hidden[K["left_wrist"]] = 0.0  # the upper arm (and so the elbow) stays seen
    out = walk(params, [(kp, conf, 0.0)] + [(kp, hidden, k * FRAME_S) for k in range(1, 30)])
    late = out[-1].humans
    c = params.capsules
    i = late.names.index("left_forearm")
    assert late.radii_m[i] == pytest.approx(c.elbow_reach_m()[4] + c.forearm_radius_m)
    np.testing.assert_allclose(late.segments_m[i, 0], kp[K["left_elbow"]])


def test_a_teleporting_person_is_a_new_track_and_the_old_place_is_held(params):
    out = walk(params, [(*person(2.0), 0.0), (*person(2.0), FRAME_S), (*person(4.0), 2 * FRAME_S)])
    last = out[-1]
    assert len(last.tracks.tracks) == 2  # the new person and the old one (held)
    old = [i for i, s in enumerate(last.humans.seen_s) if s == FRAME_S]
    assert len(old) == 8 and np.allclose(last.humans.segments_m[old][:, :, 0].mean(), 2.0, atol=0.1)


def test_a_part_that_jumps_leaves_its_old_place_held(params):
    kp, conf = person(2.0)
    jumped = kp.copy()
    for name in ("left_shoulder", "left_elbow", "left_wrist"):
        jumped[K[name]] += [0.0, -1.0, 0.5]  # the left arm 1.1 m away one frame later
    out = walk(params, [(kp, conf, 0.0), (jumped, conf, FRAME_S)])
    last = out[-1]
    assert any("jumped" in n for n in last.notes)
    ghosts = last.tracks.ghosts
    assert {HUMAN_CAPSULE_NAMES[g.part] for g in ghosts} == {"left_upper_arm", "left_forearm", "left_hand"}
    assert last.humans.count == 8 + 3  # the ghosts are checked too
    later = walk(params, [(jumped, conf, k * FRAME_S) for k in range(2, 20)], last.tracks)
    assert not later[-1].tracks.ghosts  # gone after the hold time


def test_swapped_left_and_right_keep_both_places(params):
    kp, conf = person(2.0)
    swapped = kp.copy()
    for a, b in (("left_elbow", "right_elbow"), ("left_wrist", "right_wrist")):
        swapped[[K[a], K[b]]] = swapped[[K[b], K[a]]]
    out = walk(params, [(kp, conf, 0.0), (swapped, conf, FRAME_S)])
    h = out[-1].humans
    for name in ("left_forearm", "right_forearm"):  # the old places are still checked
        old = [i for i, n in enumerate(h.names) if n == name and h.seen_s[i] == 0.0]
        assert old and np.allclose(
            h.segments_m[old[0]], out[0].humans.segments_m[out[0].humans.names.index(name)]
        )


def test_person_ids_that_jump_change_nothing(params):
    tracks = PeopleTracks()
    for k in range(5):
        kp, conf = person(2.0 - 0.04 * k)
        tracks = step(params, tracks, kp[None], conf[None], k * FRAME_S, ids=np.array([k * 17])).tracks
    assert len(tracks.tracks) == 1


def test_nan_keypoints_are_missing_and_held(params):
    kp, conf = person(2.0)
    bad = kp.copy()
    bad[K["right_elbow"]] = np.nan
    out = walk(params, [(kp, conf, 0.0), (bad, conf, FRAME_S)])
    r = out[-1]
    assert not r.faults and r.humans.count == 8 and np.isfinite(r.humans.segments_m).all()


def test_frames_out_of_order_are_ignored(params):
    out = walk(params, [(*person(2.0), 0.1), (*person(1.0), 0.05)])
    r = out[-1]
    assert any("out of order" in n for n in r.notes)
    assert r.tracks.frame_stamp_s == 0.1 and len(r.tracks.tracks) == 1


def test_a_person_who_left_the_view_is_dropped_after_the_hold_time(params):
    kp, conf = person(3.0)
    empty = (np.zeros((0, 18, 3)), np.zeros((0, 18)))
    tracks = step(params, PeopleTracks(), kp[None], conf[None], 0.0).tracks
    r = step(params, tracks, *empty, 0.3)
    assert r.humans.count == 8 and not r.faults  # held
    r = step(params, r.tracks, *empty, 0.6)
    assert r.humans.count == 0 and not r.tracks.tracks and any("no longer tracked" in n for n in r.notes)
