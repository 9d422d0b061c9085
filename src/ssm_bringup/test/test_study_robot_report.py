"""The study's report for another robot than the paper's (issue 25): the note, and Approach 3's own t_s,wc."""

from ssm_bringup.study_report import _robot_note
from ssm_bringup.study_results import targets


def test_the_report_says_the_papers_tables_are_the_pandas():
    assert _robot_note({"design": {"robot": "panda"}}) == []
    assert "Tables V and VI are the Panda's" in _robot_note({"design": {"robot": "ur10"}})[0]


def test_approach_3_is_held_to_the_robots_own_stop_time():
    def approach(mean):
        return {"approaches": {"3": {"mean": mean, "std": 0.0, "n": 2}}}

    metrics = {"t_s_s": approach(0.80), **{f"r_sz{k}_m": approach(3.36) for k in range(1, 5)}}
    tests = {"A": {"statistics": {"metrics": metrics}, "safety": {}, "comparison": {}}}
    exact = targets(tests, 3.36, 0.80)["approach3_exact"]
    assert exact["A:t_s_s"]["expected"] == 0.80


def test_results_of_an_older_version_are_still_reported():
    """A results file written before the robot descriptions and the frame trigger: the removed
    ``capsules.robot_radius_m`` is dropped, the new parameters take the packaged defaults."""
    from ssm_bringup.config import config_path
    from ssm_bringup.study_results import recorded_parameters, static_radius_m
    from ssm_supervisor.params import load_params

    flat = load_params(config_path("static")).to_ros_parameters()
    old = {k: v for k, v in flat.items() if k not in ("robot", "timing.trigger", "timing.frame_rate_hz")}
    old["capsules.robot_radius_m"] = [0.125] * 4
    assert recorded_parameters(old) == load_params(config_path("static"))
    assert static_radius_m(old) == static_radius_m(flat)
