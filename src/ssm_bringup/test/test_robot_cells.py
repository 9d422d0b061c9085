"""Any arm in the in-process cell (issue 25): the UR10 through its parameter layer, and the xArm 7, a
description written as data only (its folder), through the ``robot`` parameter alone."""

import pytest

from ssm_bringup.batch_run import RunSpec, run_one, shared_model, supervisor_params


@pytest.mark.parametrize(
    "robot, overrides",
    [("ur10", ()), ("panda", (("robot", "xarm7"),))],
    ids=["ur10", "xarm7"],
)
def test_an_arm_runs_its_test_a_in_the_cell_without_a_violation(robot, overrides):
    spec = RunSpec(test="A", approach=1, participant=3, robot=robot, overrides=overrides, max_time_s=20.0)
    params = supervisor_params(spec)
    result = run_one(spec)
    assert not result.error
    assert result.safety["violations"] == 0 and result.safety["contacts"] == 0
    assert result.sim_time_s > 5.0  # the arm moved along its own task (its joints, its limits)
    assert len(result.diagnostics["r_sz_all_cycles_m"]) == shared_model("none", params.robot).capsule_count
    assert params.robot == (overrides[0][1] if overrides else robot)


def test_an_unknown_robot_is_a_clear_error():
    from ssm_bringup.batch_run import RunError

    with pytest.raises((RunError, ValueError), match="robot"):
        supervisor_params(RunSpec(test="A", approach=1, participant=0, overrides=(("robot", "kuka"),)))


def test_a_model_of_another_robot_than_the_parameters_is_refused():
    from ssm_supervisor.supervisor import Supervisor

    params = supervisor_params(RunSpec(test="A", approach=1, participant=0, robot="ur10"))
    with pytest.raises(ValueError, match="panda"):
        Supervisor(params, model=shared_model("none", "panda"))
