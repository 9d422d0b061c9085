"""Robot descriptions as data (issue 25): the packaged Panda, UR10 and xArm 7, and bad descriptions."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ssm_supervisor.capsule_fit import enclosure, fit_radius
from ssm_supervisor.casadi_dynamics import rnea_function
from ssm_supervisor.robot_description import (
    DescriptionError,
    available_robots,
    description_path,
    load_description,
)
from ssm_supervisor.robot_model import PandaModel, RobotModel

ROBOTS = ("panda", "ur10", "xarm7")


def test_the_packaged_robots():
    assert set(ROBOTS) <= set(available_robots())
    ur10 = load_description("ur10")
    assert ur10.nq == 6 and len(ur10.capsules) == 6
    assert load_description("xarm7").nq == 7
    assert load_description("panda").capsule_radius_m.tolist() == [0.125] * 4  # the lab code's r_v


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_description_builds_a_model_of_its_own_size(robot):
    """No joint count, joint name or limit in the code: all of it comes from the folder."""
    m = RobotModel(robot)
    d = load_description(robot)
    assert m.nq == d.nq == m.model.nq and m.joint_names == d.joint_names
    assert m.capsule_count == len(d.capsules)
    q = (m.limits.q_min + m.limits.q_max) / 2
    pts, vel = m.capsule_points_and_velocities(q, np.full(m.nq, 0.1))
    assert pts.shape == vel.shape == (m.capsule_count, 2, 3)
    assert m.rnea(q, np.zeros(m.nq), np.zeros(m.nq)).shape == (m.nq,)
    assert m.moving_mass_kg > 0.0


@pytest.mark.parametrize("robot", ("ur10", "xarm7"))
def test_the_fitted_capsules_enclose_the_urdf_meshes(robot):
    """docs/robots.md "Choosing the capsules": every vertex of every collision mesh inside the capsules at
    random configurations (the UR10's and the xArm's are fitted; the Panda's are the paper's)."""
    result = enclosure(RobotModel(robot), samples=20, seed=1)
    name, worst = result.worst
    assert worst <= 0.0, f"{robot}: {name} sticks out of the capsules by {worst * 1e3:.1f} mm"


def test_the_ur10_radii_are_the_fit_rounded_up_to_5_mm():
    m = RobotModel("ur10")
    fitted = fit_radius(m, "upper_arm", ("upper_arm_link_0",))
    assert fitted <= m.capsule_radius_m[m.capsule_names.index("upper_arm")] < fitted + 0.005


def test_casadi_rnea_handles_y_axis_joints_of_the_ur10():
    m = RobotModel("ur10")
    f = rnea_function(m)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, dq, ddq = (rng.uniform(-1, 1, m.nq) for _ in range(3))
        assert np.allclose(
            np.asarray(f(q, dq, ddq)).ravel(), pin.rnea(m.model, m.data, q, dq, ddq), atol=1e-9
        )


def test_panda_model_is_the_pandas_description():
    assert PandaModel().name == "panda" and PandaModel().description is load_description("panda")


def test_friction_a_description_lacks_is_refused():
    with pytest.raises(ValueError, match="offers"):
        RobotModel("ur10", friction="gaz")


# ----- bad descriptions: one message naming the file and the field -----------------------------------------
def _write(tmp_path: Path, change) -> Path:
    doc = yaml.safe_load(description_path("ur10").read_text())
    change(doc)
    folder = tmp_path / "robot"
    folder.mkdir()
    (folder / "description.yaml").write_text(yaml.safe_dump(doc))
    return folder


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda d: d.update(urdf={"file": "missing.urdf"}), "urdf.file"),
        (lambda d: d.update(urdf={"example_robot_data": "no_such_robot"}), "urdf.example_robot_data"),
        (lambda d: d["capsules"][1]["a"].update(frame="no_such_link"), "capsules[1].a.frame"),
        (lambda d: d["limits"].update(dq_max=[2.0] * 5), "limits.dq_max"),
        (lambda d: d["limits"].update(tau_max=[330.0, 0.0, 150.0, 54.0, 54.0, 54.0]), "limits.tau_max"),
        (lambda d: d["capsules"][0].update(radius_m=-0.1), "capsules[0].radius_m"),
        (lambda d: d.update(joint_names=d["joint_names"][::-1]), "joint_names"),
        (lambda d: d.update(flange_frame="no_flange"), "flange_frame"),
    ],
)
def test_a_bad_description_names_the_file_and_the_field(tmp_path, change, field):
    folder = _write(tmp_path, change)
    with pytest.raises(DescriptionError) as err:
        RobotModel(str(folder))
    assert field in str(err.value) and "description.yaml" in str(err.value)
    assert "\n" not in str(err.value)


def test_an_unknown_robot_lists_the_packaged_ones():
    with pytest.raises(DescriptionError, match="ur10"):
        load_description("kuka")
