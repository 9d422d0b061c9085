"""Several cameras (cameras.yaml, ArUco per camera), the coverage search, and the fusion of their skeletons."""

from __future__ import annotations

import numpy as np
import pytest

from human_tracker import camera as cam
from human_tracker.camera_placement import search
from human_tracker.cameras import RigError, calibration_errors, load_rig, resolve_rig_calibration
from human_tracker.fusion import View, associate, expected_sigma_m, fuse_frame, load_fusion_params
from human_tracker.participants import participant
from human_tracker.sources import SourceError, SyntheticSource
from ssm_supervisor.keypoints import KEYPOINT_INDEX, NUM_KEYPOINTS

PARAMS = load_fusion_params()


def test_rig_default_two_cameras_paper_camera_first() -> None:
    rig = load_rig()
    assert rig.count == 2 and [c.name for c in rig.select()] == ["front_right", "left"]
    _, paper_pose = cam.load_camera()
    np.testing.assert_allclose(rig.cameras[0].t_base_cam, paper_pose)
    assert len(rig.select(1)) == 1
    with pytest.raises(RigError, match="camera count"):
        rig.select(3)


def test_every_camera_calibrates_from_its_own_marker_view() -> None:
    for spec in load_rig().cameras:
        pos_m, rot_rad = calibration_errors(spec, seed=1)
        assert np.isfinite(pos_m) and pos_m < 0.12 and np.rad2deg(rot_rad) < 1.5, spec.name
    near = load_rig().cameras[1]
    pos_m, rot_rad = calibration_errors(near, seed=1)
    assert pos_m < 0.010 and np.rad2deg(rot_rad) < 1.0


def test_calibration_file_that_fails_names_the_camera(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: nonsense\n")
    specs = load_rig().select(2)
    with pytest.raises(RigError, match="camera left"):
        resolve_rig_calibration(specs, ["truth", str(bad)])
    with pytest.raises(SourceError, match="camera left"):
        SyntheticSource(participant(0), camera_pipeline=True, cameras=2, calibration=["truth", str(bad)])


def test_coverage_search_prefers_the_near_camera_pose() -> None:
    res = search([-2.0, -3.0], [-0.25], 1.4, (0.0, -1.3, 0.0), [participant(0)], duration_s=8.0)
    by_x = {c.position_m[0]: c for c in res}
    assert by_x[-2.0].median_distance_m < by_x[-3.0].median_distance_m
    assert by_x[-2.0].marker_px > 30


def _view(camera: int, kp, conf=0.9, depth=2.0, status=0, pid=0) -> View:
    kp = np.asarray(kp, float).reshape(1, NUM_KEYPOINTS, 3)
    shape = (1, NUM_KEYPOINTS)
    return View(
        camera,
        kp,
        np.full(shape, conf, np.float32),
        np.full(shape, status, np.uint8),
        np.full(shape, depth),
        np.array([pid]),
    )


def _body(offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.linspace([0, -1.5, 0], [0.3, -1.5, 0.8], NUM_KEYPOINTS) + np.asarray(offset)


def test_expected_error_grows_with_depth_and_falls_with_score() -> None:
    s = expected_sigma_m([1.0, 2.0, 4.0], [0.9, 0.9, 0.9], PARAMS)
    assert s[0] < s[1] < s[2] and s[1] == pytest.approx(np.sqrt(0.04**2 + (1.5 * 2 / 915) ** 2 + 0.02**2))
    assert expected_sigma_m(2.0, 0.6, PARAMS, status=0) == pytest.approx(s[1])  # a visible one: its depth
    occluded = expected_sigma_m(2.0, 0.6, PARAMS, status=cam.STATUS["occluded"])  # gap 0.15 m
    assert occluded == pytest.approx(np.sqrt(s[1] ** 2 + 0.15**2))
    assert np.isinf(expected_sigma_m(2.0, 0.0, PARAMS))


def test_fusion_weights_the_nearer_camera() -> None:
    near, far = _view(0, _body(), depth=1.5), _view(1, _body((0.05, 0, 0)), depth=4.0, pid=7)
    (person,), _ = fuse_frame([near, far], 0.0, PARAMS)
    x = person.keypoints_m[:, 0] - _body()[:, 0]
    assert np.all((x > 0) & (x < 0.01)), x  # almost the near camera's
    assert person.cameras == (0, 1) and np.all(person.n_cameras == 2)
    assert np.all(person.disagreement_m == 0)


def test_people_are_associated_in_the_base_frame() -> None:
    v0 = View(
        0,
        np.stack([_body(), _body((2, 0, 0))]),
        np.full((2, 18), 0.9),
        np.zeros((2, 18), np.uint8),
        np.full((2, 18), 2.0),
        np.array([0, 1]),
    )
    v1 = View(
        1,
        np.stack([_body((2.05, 0, 0)), _body((0.05, 0, 0))]),
        np.full((2, 18), 0.9),
        np.zeros((2, 18), np.uint8),
        np.full((2, 18), 2.0),
        np.array([5, 6]),
    )
    groups = associate([v0, v1], PARAMS.gate_m)
    assert sorted(groups) == [[(0, 0), (1, 1)], [(0, 1), (1, 0)]]
    far = View(
        1,
        _body((1.0, 0, 0))[None],
        np.full((1, 18), 0.9),
        np.zeros((1, 18), np.uint8),
        np.full((1, 18), 2.0),
        np.array([9]),
    )
    people, _ = fuse_frame([_view(0, _body()), far], 0.0, PARAMS)
    assert len(people) == 2  # 1 m apart: two people, both checked


def test_disagreeing_cameras_give_a_bound_that_covers_both() -> None:
    a, b = _view(0, _body()), _view(1, _body((0.4, 0, 0)), pid=0)
    (person,), state = fuse_frame([a, b], 0.0, PARAMS, shared_ids=True)
    np.testing.assert_allclose(person.keypoints_m, _body((0.2, 0, 0)))
    np.testing.assert_allclose(person.disagreement_m, 0.2)
    assert any("disagree" in n for n in state.notes)


def test_an_observation_faster_than_a_body_part_is_rejected() -> None:
    (_, state) = fuse_frame([_view(0, _body()), _view(1, _body(), pid=0)], 0.0, PARAMS, shared_ids=True)
    jump = _body()
    jump[KEYPOINT_INDEX["left_wrist"]] += (1.5, 0, 0)  # 1.5 m in 33 ms
    (person,), state = fuse_frame([_view(0, _body()), _view(1, jump, pid=0)], 1 / 30, PARAMS, state, True)
    w = KEYPOINT_INDEX["left_wrist"]
    np.testing.assert_allclose(person.keypoints_m[w], _body()[w])
    assert person.n_cameras[w] == 1 and any("rejected" in n for n in state.notes)
    # one camera only, and it jumps: the keypoint is missing (inconsistent), the rest goes on
    (person,), state = fuse_frame([_view(1, jump, pid=0)], 2 / 30, PARAMS, state)
    assert person.confidence[w] == 0 and cam.KEYPOINT_STATUS[person.status[w]] == "inconsistent"
    assert person.confidence[KEYPOINT_INDEX["neck"]] > 0 and person.cameras == (1,)


def test_a_camera_whose_frames_stop_leaves_the_other() -> None:
    (person,), _ = fuse_frame([_view(1, _body(), pid=0)], 0.0, PARAMS)
    assert person.cameras == (1,) and np.all(person.n_cameras == 1)
    people, _ = fuse_frame([], 0.0, PARAMS)
    assert people == []


def test_two_camera_source_sees_more_and_says_which_cameras() -> None:
    one = SyntheticSource(participant(0), "test_A", camera_pipeline=True, cameras=1)
    two = SyntheticSource(participant(0), "test_A", camera_pipeline=True, cameras=2)
    a1, a2 = one.arrays(0, 120), two.arrays(0, 120)
    assert (a2.confidence >= 0.5).mean() > (a1.confidence >= 0.5).mean()
    f = two.frame(3)
    assert set(f.people[0].cameras) <= {"front_right", "left"} and f.people[0].cameras
    assert a2.camera_used.shape == (120, 1, 2)


def test_a_camera_that_stops_in_the_source_leaves_the_other_with_a_reason() -> None:
    src = SyntheticSource(participant(0), "test_A", camera_pipeline=True, cameras=2, camera_stop_s=(1.0,))
    before, after = src.frame(15), src.frame(45)
    assert set(before.people[0].cameras) == {"front_right", "left"}
    assert after.people[0].cameras == ("left",)
    assert any("front_right: no frames since 1.00 s" in d for d in after.diagnostics)
    assert (after.people[0].confidence > 0).sum() >= 10


def test_tracker_parameters_build_the_rig_and_name_a_bad_calibration(tmp_path) -> None:
    from human_tracker.tracker_params import build_source, default_params

    src = build_source(default_params(camera_pipeline=True, cameras=2))
    assert [c.name for c in src.rig] == ["front_right", "left"]
    bad = tmp_path / "left.yaml"
    bad.write_text("not: a calibration\n")
    with pytest.raises(SourceError, match="camera left"):
        build_source(default_params(camera_pipeline=True, cameras=2, calibration_file=f"truth,{bad}"))
