"""Nominal tasks: files, piecewise quintics, and the loader's checks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from panda_sim_bridge.tasks import TaskError, available_tasks, build_task, load_task, task_path
from ssm_supervisor.quintic import Quintic

# The paper's reference numbers, shipped with the study (src/ssm_bringup/ssm_bringup/data/); read as a file of
# the repository, not imported: panda_sim_bridge does not depend on ssm_bringup.
REFERENCE = (
    Path(__file__).resolve().parents[2] / "ssm_bringup" / "ssm_bringup" / "data" / "paper_results.json"
)


@pytest.mark.parametrize("name", ["test_A", "test_B"])
def test_packaged_task_is_the_paper_task(name: str) -> None:
    task = load_task(name)
    assert task.duration_s == pytest.approx(30.0)
    assert len(task.segments) == 12  # 4 segments per cycle (back to the first point), 3 cycles
    np.testing.assert_allclose(np.diff(task.knots_s), 2.5)
    wp = task.waypoints
    expected = np.vstack([wp, wp, wp, wp[:1]])  # visited in order, three times, ending at the first point
    np.testing.assert_allclose(task.path_points, expected, atol=1e-12)
    q, dq, ddq = task.evaluate(task.knots_s, order=2)
    np.testing.assert_allclose(q, expected, atol=1e-12)
    assert np.abs(dq).max() < 1e-12 and np.abs(ddq).max() < 1e-12  # at rest at every waypoint


@pytest.mark.parametrize("name", ["test_A", "test_B"])
def test_task_files_match_the_reference_waypoints(name: str) -> None:
    ref = json.loads(REFERENCE.read_text())["nominal_task"]
    np.testing.assert_allclose(load_task(name).waypoints, ref[f"{name}_waypoints"])


def test_evaluation_matches_the_shared_quintic() -> None:
    task = load_task("test_A")
    s = np.array([0.3, 3.7, 11.2, 29.9])
    q, dq, ddq, dddq = task.evaluate(s)
    for i, si in enumerate(s):
        k = int(si // 2.5)
        seg = task.segments[k]
        t = si - task.knots_s[k]
        ref = seg.state(t)
        np.testing.assert_allclose(q[i], ref[0], atol=1e-12)
        np.testing.assert_allclose(dq[i], ref[1], atol=1e-12)
        np.testing.assert_allclose(ddq[i], ref[2], atol=1e-12)
        np.testing.assert_allclose(dddq[i], seg.jerk(t), atol=1e-9)


def test_outside_the_task_it_rests_at_the_end_points() -> None:
    task = load_task("test_B")
    q, dq, ddq, dddq = task.evaluate(np.array([-1.0, 31.0]))
    np.testing.assert_allclose(q[0], task.q_start)
    np.testing.assert_allclose(q[1], task.q_end)
    assert not dq.any() and not ddq.any() and not dddq.any()


def test_available_tasks_lists_the_packaged_files() -> None:
    assert {"test_A", "test_B"} <= set(available_tasks())


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path


def test_user_task_file_loads(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "name: mine\nwaypoints: [[0, 0, 0, -1.5, 0, 1.5, 0], [0.5, 0, 0, -1.5, 0, 1.5, 0]]\n"
        "segment_time_s: [1.0, 2.0]\ncycles: 2\n",
    )
    task = load_task(path)
    assert task.name == "mine" and task.duration_s == pytest.approx(6.0)
    assert Quintic.rest_to_rest(task.waypoints[0], task.waypoints[1], 1.0).coeffs == pytest.approx(
        task.segments[0].coeffs
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "waypoints: [[0, 0, 0, -1.5, 0, 1.5, 0], [3.0, 0, 0, -1.5, 0, 1.5, 0]]\nsegment_time_s: 2.5\n",
            "outside",
        ),
        (
            "waypoints: [[0, 0, 0, -1.5, 0, 1.5, 0], [2.8, 0, 0, -1.5, 0, 1.5, 0]]\nsegment_time_s: 0.5\n",
            "velocity",
        ),
        ("waypoints: [[0, 0, 0], [1, 1, 1]]\nsegment_time_s: 2.5\n", "7 joint"),
        (
            "waypoints: [[0, 0, 0, -1.5, 0, 1.5, 0], [0, 0, 0, -1.5, 0, 1.5, 0]]\nsegment_time_s: -1\n",
            "positive",
        ),
        (
            "waypoints: [[0, 0, 0, -1.5, 0, 1.5, 0], [0, 0, 0, -1.5, 0, 1.5, .nan]]\nsegment_time_s: 1\n",
            "NaN",
        ),
        ("segment_time_s: 2.5\n", "lacks waypoints"),
        ("waypoints: [oops\n", "not valid YAML"),
        ("- just a list\n", "mapping"),
    ],
)
def test_loader_rejects_bad_files(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(TaskError, match=message):
        load_task(_write(tmp_path, text))


def test_unknown_task_names_the_packaged_ones() -> None:
    with pytest.raises(TaskError, match="test_A"):
        load_task("no_such_task")


def test_build_task_checks_cycles() -> None:
    with pytest.raises(TaskError, match="cycles"):
        build_task("x", [[0, 0, 0, -1.5, 0, 1.5, 0], [0.1, 0, 0, -1.5, 0, 1.5, 0]], 1.0, cycles=0)


@pytest.mark.parametrize("robot", ["ur10", "xarm7"])
def test_every_robot_has_its_test_a_and_b_tasks_in_its_limits(robot: str) -> None:
    """Issue 25: 4 waypoints, quintic segments, 3 cycles, checked against the robot's own limits."""
    from ssm_supervisor.robot_description import load_description

    for name in ("test_A", "test_B"):
        task = load_task(name, robot=robot)
        assert task.waypoints.shape == (4, load_description(robot).nq)
        assert task.cycles == 3 and task.duration_s == pytest.approx(30.0)


def test_a_waypoint_outside_the_robots_limits_names_the_file(tmp_path: Path) -> None:
    """The UR10's elbow is limited to +-pi: a waypoint at 3.5 rad is refused, with the file and the field."""
    path = _write(
        tmp_path,
        "waypoints: [[0, -1.5, 1.5, -1.5, -1.5, 0], [0, -1.5, 3.5, -1.5, -1.5, 0]]\nsegment_time_s: 2.5\n",
    )
    with pytest.raises(TaskError, match=r"task\.yaml.*waypoint 2 joint 3"):
        load_task(path, robot="ur10")
    with pytest.raises(TaskError, match="joint_names must be ur10's"):  # the Panda's task on the UR10
        load_task(task_path("test_A"), robot="ur10")
