"""The adversarial safety suite: its body model, its scenarios, and a small fixed sample of the cell episodes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ssm_bringup.safety_body import TRUE_CAPSULE_NAMES, Body, BodyError, true_capsules
from ssm_bringup.safety_cli import main, plan
from ssm_bringup.safety_scenarios import FAMILIES, load_safety_config, peak_speeds, scenario
from ssm_bringup.safety_suite import APPROACHES, EpisodeSpec, aggregate, run_episode
from ssm_supervisor.keypoints import KEYPOINT_INDEX as K

CFG = load_safety_config()
# ~30 episodes over every family and approach (the regression sample of `make test`)
SAMPLE = plan(10, 0, APPROACHES, FAMILIES)


def _limb(kp, a, b):
    return np.linalg.norm(kp[..., K[a], :] - kp[..., K[b], :], axis=-1)


@pytest.mark.parametrize("stature_m", [1.45, 1.75, 2.00])
def test_segment_lengths_follow_the_proportions(stature_m: float) -> None:
    family = scenario("reach_over_table", 3)
    person = family.people[0].__class__(0, stature_m, (0.0, -3.0), 0.5, speed_m_s=1.2, distance_m=1.0)
    kp, tips = person.keypoints(np.linspace(0.0, 2.0, 50), CFG)
    b = CFG["body"]
    for a, c, ratio in (
        ("right_shoulder", "right_elbow", b["upper_arm"]),
        ("left_elbow", "left_wrist", b["forearm"]),
        ("right_shoulder", "left_shoulder", b["shoulder_width"]),
    ):
        assert np.allclose(_limb(kp, a, c), ratio * stature_m, atol=1e-9)
    hand = np.linalg.norm(tips[:, 0] - kp[:, K["right_wrist"]], axis=-1)
    assert np.allclose(hand, b["hand"] * stature_m, atol=1e-9)
    trunk = np.linalg.norm(kp[:, K["neck"]] - 0.5 * (kp[:, K["left_hip"]] + kp[:, K["right_hip"]]), axis=-1)
    assert np.allclose(trunk, (b["shoulder_height"] - b["hip_height"]) * stature_m, atol=1e-9)
    assert np.allclose(kp[:, K["neck"], 2] - CFG["cell"]["floor_z_m"], b["shoulder_height"] * stature_m)


def test_statures_accepted_range() -> None:
    for h in (1.45, 2.00):
        Body.from_stature(h, CFG["body"], CFG["limits"])
    for h in (1.40, 2.05, float("nan")):
        with pytest.raises(BodyError):
            Body.from_stature(h, CFG["body"], CFG["limits"])


@pytest.mark.parametrize("family", ["reach_over_table", "stature", "inside_at_resume", "two_people"])
@pytest.mark.parametrize("seed", range(6))
def test_scripted_motions_respect_the_human_speed_limits(family: str, seed: int) -> None:
    """Wrists, elbows and hands <= 2.0 m/s (ISO 13855 K), trunk and head <= 1.6 m/s, reaches included."""
    sc = scenario(family, seed)
    for p in sc.people:
        body, arm = peak_speeds(p, sc.duration_s, CFG)
        assert body <= CFG["limits"]["body_speed_max_m_s"] * (1 + 1e-6)
        assert arm <= CFG["limits"]["hand_speed_max_m_s"] * (1 + 1e-6)
    reaches = [r for p in sc.people for r in p.reaches]
    if family != "inside_at_resume":
        assert reaches, "these families reach"


def test_reach_moves_the_wrist_toward_its_target() -> None:
    sc = next(
        scenario("reach_over_table", s)
        for s in range(50)
        if scenario("reach_over_table", s).people[0].reaches
    )
    p, r = sc.people[0], sc.people[0].reaches[0]
    kp, _ = p.keypoints(np.array([r.t_start_s, r.t_start_s + r.duration_s]), CFG)
    wrist = K[("right_wrist", "left_wrist")[r.arm]]
    before, after = (np.linalg.norm(kp[i, wrist] - np.asarray(r.target_m)) for i in (0, 1))
    assert after < before


def test_true_body_has_six_capsules_and_two_hands() -> None:
    p = scenario("walk_past", 1).people[0]
    seg = true_capsules(*p.keypoints(np.array([0.0, 1.0]), CFG))
    assert seg.shape == (2, 8, 2, 3) and np.isfinite(seg).all()
    assert TRUE_CAPSULE_NAMES[6:] == ("left_hand", "right_hand")


def test_scenarios_are_reproducible_from_family_and_seed() -> None:
    for family in FAMILIES:
        assert scenario(family, 5) == scenario(family, 5)
    assert scenario("walk_at_capsule", 5) != scenario("walk_at_capsule", 6)


@pytest.fixture(scope="module")
def sample_results() -> list[dict]:
    return [run_episode(s) for s in SAMPLE]


def test_sample_covers_every_family_and_approach() -> None:
    assert {s.family for s in SAMPLE} == set(FAMILIES)
    assert {s.approach for s in SAMPLE} == set(APPROACHES)


def test_sample_runs_without_crash_and_without_contact(sample_results: list[dict]) -> None:
    crashes = [r["crash"] for r in sample_results if r["crash"]]
    assert not crashes, crashes[0]
    figures = aggregate(sample_results)
    contacts = sum(f["all"]["contacts"] for f in figures.values())
    print(f"safety sample: {len(sample_results)} episodes, {contacts} with contact")
    assert contacts == 0  # the guarantee (issue 13): no contact of the true body with the moving robot
    for r in sample_results:
        assert r["cycles"] > 0 and 0 <= r["fault_cycles"] <= r["cycles"]


def test_sample_is_deterministic(sample_results: list[dict]) -> None:
    again = [run_episode(s) for s in SAMPLE[:8]]
    for a, b in zip(sample_results[:8], again, strict=True):
        a, b = dict(a), dict(b)
        for r in (a, b):
            r.pop("wall_s"), r.pop("cpu_s")
        assert a == b


def test_cli_writes_the_documented_json(tmp_path, capsys) -> None:
    out = tmp_path / "safety.json"
    args = [
        "--episodes",
        "2",
        "--jobs",
        "1",
        "--quiet",
        "--families",
        "walk_past",
        "occlusion",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    doc = json.loads(out.read_text())
    assert {"wall_s", "seed", "load_average", "results", "worst_cases"} <= set(doc)
    fig = doc["results"]["optimal"]["occlusion"]
    assert {"episodes", "contacts", "worst_depth_m", "min_clearance_moving_m", "fault_cycle_fraction"} <= set(
        fig
    )
    assert {"stops", "crashes"} <= set(fig) and set(fig["min_clearance_moving_m"]) == {"p0", "p1", "p50"}


def test_cli_replay_prints_a_timeline(capsys) -> None:
    assert main(["--replay", "walk_at_capsule:static:1"]) == 0
    out = capsys.readouterr().out
    assert "walk_at_capsule:static:1" in out and "true_clear" in out


@pytest.mark.parametrize(
    "args",
    [
        ["--episodes", "0"],
        ["--families", "nope"],
        ["--approaches", "nope"],
        ["--replay", "x:y"],
        ["--jobs", "0"],
        ["--robot", "kuka"],
    ],
)
def test_cli_bad_options_exit_2(args) -> None:
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2


def test_episode_spec_label() -> None:
    assert EpisodeSpec("occlusion", "optimal", 7).label == "occlusion:optimal:7"
    assert EpisodeSpec("occlusion", "optimal", 7, "ur10").label == "occlusion:optimal:7@ur10"


@pytest.mark.parametrize("family", ["walk_at_capsule", "reach_over_table"])
def test_the_suite_runs_on_the_ur10_around_its_own_tasks(family: str) -> None:
    """Issue 25: ``--robot ur10``: the scenario is placed around the UR10's capsules along its tasks, the
    episode runs its parameter files, and the guarantee holds."""
    r = run_episode(EpisodeSpec(family, "optimal", 3, "ur10"))
    assert r["crash"] is None and r["robot"] == "ur10"
    assert not r["contact"] and not r["violation"] and r["cycles"] > 0


def test_cli_resumes_from_its_runs_file(tmp_path) -> None:
    """The suite runs on the batch runner: a second run with --resume reruns nothing and gives the same
    figures (each episode is a pure function of its spec)."""
    out = tmp_path / "safety.json"
    argv = ["--episodes", "2", "--approaches", "static", "--families", "walk_past", "--jobs", "1", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    first = json.loads(out.read_text())
    lines = (tmp_path / "safety.runs.jsonl").read_text().splitlines()
    assert len(lines) == 2
    assert main([*argv, "--out", str(out), "--resume"]) == 0
    again = json.loads(out.read_text())
    assert again["results"] == first["results"]
    assert (tmp_path / "safety.runs.jsonl").read_text().splitlines() == lines


def test_camera_family_sees_the_people_through_the_camera_pipeline() -> None:
    from ssm_bringup.safety_scenarios import in_camera_view
    from ssm_bringup.safety_suite import ScriptedSource

    cfg = load_safety_config()
    sc = scenario("camera", 2, cfg)
    assert sc.camera and in_camera_view(sc.people[0], (0.0, sc.duration_s), cfg)
    source = ScriptedSource(sc, cfg)
    frames = [source.frame(k) for k in range(0, 90, 3)]
    truth, _ = sc.people[0].keypoints(np.array([f.t_s for f in frames]), cfg)
    seen = np.stack([f.people[0].keypoints_m for f in frames if f.people])
    conf = np.stack([f.people[0].confidence for f in frames if f.people])
    err = np.linalg.norm(seen - truth[: len(seen)], axis=-1)[conf > 0.5]
    assert 0.0 < np.median(err) < 0.2  # the camera's noise, not the true keypoints
    assert (conf < 1.0).all()  # the detector's scores, not the true keypoints' confidence 1
