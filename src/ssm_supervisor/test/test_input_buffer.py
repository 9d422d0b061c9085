"""The supervisor's input buffer and its sim-time skeleton wait (``ssm_supervisor.input_buffer``), no DDS."""

from __future__ import annotations

import numpy as np
import pytest

from ssm_supervisor import input_buffer as ib
from ssm_supervisor.params import ParameterError, load_params, packaged_params_file
from ssm_supervisor.supervisor import Supervisor


def test_usable_sample_takes_the_newest_before_t0_and_holds_the_one_of_t0() -> None:
    early, late, now, soon, future = (1.048, "e"), (1.049, "l"), (1.05, "n"), (1.06, "s"), (2.0, "f")
    assert ib.usable_sample([early, late, now, soon], 1.05, 0.05) == (late, soon)
    assert ib.usable_sample([late, early], 1.05, 0.05) == (late, None)
    assert ib.usable_sample([late, future], 1.05, 0.05) == (future, None)  # the cycle reports the mismatch
    assert ib.usable_sample([], 1.05, 0.05) == (None, None)
    assert ib.usable_sample([now, soon], 1.05, 0.05) == (soon, None)  # nothing older: used at once
    t0_s = 1_200_000_000 * 1e-9  # 1.2000000000000002: a stamp of 1.2 is of t0, held
    assert ib.usable_sample([(1.2, "a"), (1.19, "b")], t0_s, 0.05) == ((1.19, "b"), (1.2, "a"))


def test_buffer_selects_installs_and_bounds_its_queues() -> None:
    buf = ib.InputBuffer(period_s=0.05, max_pending=3)
    for k in range(5):
        buf.add(ib.JOINT_STATES, 1.0 + k * 0.001, f"raw{k}")
    assert len(buf.pending[ib.JOINT_STATES]) == 3  # a cycle that does not come must not pile them up
    buf.add(ib.SKELETONS, 1.02, ib.SkeletonSample(1.02))
    buf.add(ib.SKELETONS, 1.05, ib.SkeletonSample(1.05))  # of t0: held for the next cycle
    assert buf.has_skeletons() and buf.newest_skeleton_stamp_s() == 1.05
    taken = buf.select(1.05)
    assert taken[ib.JOINT_STATES] == "raw4" and taken[ib.SKELETONS].stamp_s == 1.02
    assert ib.REFERENCE not in taken
    assert buf.pending[ib.JOINT_STATES] == [] and [t for t, _ in buf.pending[ib.SKELETONS]] == [1.05]
    buf.install(taken[ib.SKELETONS])
    assert buf.skeleton_stamp_s == 1.02
    with pytest.raises(TypeError):
        buf.install("raw4")


def test_cycle_inputs_carry_the_installed_samples_and_their_errors() -> None:
    buf = ib.InputBuffer(period_s=0.05)
    empty = buf.cycle_inputs(1.0)
    assert empty.joint_state_stamp_s is None and empty.skeleton_stamp_s is None and empty.reference is None
    assert np.isnan(empty.q_rad).all() and empty.keypoints_m.shape == (0, 18, 3)
    q = np.arange(7.0) * 0.1
    buf.install(ib.JointStateSample(0.999, q, np.zeros(7)))
    buf.install(ib.SkeletonSample(0.98, error="17 keypoint names, 18 points"))
    buf.install(ib.ReferenceSample(None, "reference window ignored: bad"))
    inp = buf.cycle_inputs(1.0)
    assert inp.joint_state_stamp_s == 0.999 and np.array_equal(inp.q_rad, q) and inp.joint_state_error == ""
    assert inp.skeleton_stamp_s == 0.98 and inp.skeleton_error.startswith("17 keypoint")
    assert inp.reference is None
    buf.install(ib.JointStateSample(1.0, error="joint state lacks ['panda_joint7']"))
    inp = buf.cycle_inputs(1.0)
    assert inp.joint_state_stamp_s is None and np.isnan(inp.q_rad).all()
    assert inp.joint_state_error == "joint state lacks ['panda_joint7']" == buf.joint_state_error


def test_a_malformed_joint_state_is_the_cores_fault_with_its_reason() -> None:
    """The core words the fault of a joint state the node could not convert (as for skeletons)."""
    params = load_params(packaged_params_file())
    buf = ib.InputBuffer(params.timing.period_s)
    buf.install(ib.JointStateSample(1.0, error="joint state lacks ['panda_joint7']"))
    buf.install(ib.SkeletonSample(0.99))
    out = Supervisor(params).step(buf.cycle_inputs(1.0), clock=lambda: 0.0)
    assert out.state_name == "fault" and out.stop_requested is not None
    assert out.result.reason.startswith("malformed joint state: joint state lacks ['panda_joint7']")
    assert np.isnan(out.result.joint_state_age_s)


def test_skeleton_lockstep_waits_takes_or_gives_up() -> None:
    lk = ib.SkeletonLockstep(ib.LockstepParams(skeleton_lag_s=0.04, timeout_s=0.5))
    t0 = 2.0
    assert lk.decide(t0, newest_stamp_s=-np.inf, have_skeletons=False, waited_s=0.0) == ib.TAKE  # none yet
    assert lk.decide(t0, 1.96, True, 0.0) == ib.TAKE  # the frame the robot waited for is in
    assert lk.decide(t0, 1.93, True, 0.1) == ib.WAIT
    assert lk.decide(t0, 1.93, True, 0.6) == ib.GIVE_UP and lk.silent
    assert lk.decide(t0 + 0.05, 1.93, True, 0.0) == ib.TAKE  # silent: no more waits ...
    lk.on_frame()
    assert not lk.silent and lk.decide(t0 + 0.05, 1.93, True, 0.0) == ib.WAIT  # ... until the next frame
    off = ib.SkeletonLockstep(ib.LockstepParams())  # the defaults: lag 0 = off
    assert off.decide(t0, 0.0, True, 10.0) == ib.TAKE
    assert lk.wanted_s(2.0) == pytest.approx(1.96 - ib.SAME_INSTANT_S)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), True, "0.04"])
def test_lockstep_params_are_validated_naming_the_parameter(bad) -> None:
    with pytest.raises(ParameterError, match="lockstep_skeleton_lag_s must be a number >= 0"):
        ib.LockstepParams(skeleton_lag_s=bad)
