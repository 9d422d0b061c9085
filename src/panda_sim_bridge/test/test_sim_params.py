"""The sim node's parameters (``panda_sim_bridge.sim_params``): one home for each number, validation."""

from __future__ import annotations

import dataclasses

import pytest

from panda_sim_bridge import sim_params as sp
from panda_sim_bridge.executor import ExecutorConfig
from panda_sim_bridge.stops import STOP_TIME_WC_S
from ssm_supervisor.params import ParameterError, load_params, packaged_params_file
from ssm_supervisor.stop_time import StopTimeParams


def test_the_packaged_section_holds_every_parameter_and_validates() -> None:
    values = sp.packaged_values()
    assert list(values) == list(sp.parameter_kinds())  # complete, nothing unknown, in the dataclass's order
    p = sp.load_sim_params()
    assert p.task == "test_A" and p.watchdog_timeout_cycles == 2 and not p.uses_sim_time
    assert all(f.metadata["help"] for f in dataclasses.fields(sp.SimParams))
    from ssm_supervisor.params import parameter_notes

    notes = parameter_notes(sp.packaged_file(), "sim")  # each packaged value's source, in its comment
    assert set(notes) == set(values) and all(notes.values()), notes


def test_the_supervisors_numbers_are_derived_from_its_file() -> None:
    """Watchdog = two supervisor periods, t_s,wc and t_r: the supervisor's file is their one home; the
    library defaults of the executor, the stops and the stop-time strategies are checked against it."""
    sup = load_params(packaged_params_file())
    p = sp.load_sim_params()
    timing = sp.supervisor_timing(p)
    assert timing == sp.SupervisorTiming(0.05, 0.40, 0.05, "panda")
    assert timing.period_s == sup.timing.period_s and timing.stop_time_wc_s == sup.stop_time.t_s_wc_s
    assert sp.watchdog_timeout_s(p, timing) == pytest.approx(2 * sup.timing.period_s)
    assert sp.watchdog_timeout_s(dataclasses.replace(p, watchdog_timeout_cycles=0), timing) is None
    assert ExecutorConfig().watchdog_timeout_s == pytest.approx(2 * sup.timing.period_s)
    assert ExecutorConfig().override_timeout_s == pytest.approx(2 * sup.timing.period_s)  # "as the watchdog"
    assert (
        ExecutorConfig().stop_time_wc_s
        == STOP_TIME_WC_S
        == StopTimeParams().t_s_wc_s
        == sup.stop_time.t_s_wc_s
    )


def test_supervisor_params_file_names_the_file(tmp_path) -> None:
    p = dataclasses.replace(sp.load_sim_params(), supervisor_params_file=str(tmp_path / "none.yaml"))
    with pytest.raises(ParameterError, match="none.yaml"):
        sp.supervisor_timing(p)


def test_missing_unknown_and_invalid_parameters_are_named() -> None:
    values = sp.packaged_values()
    with pytest.raises(ParameterError, match=r"missing parameter\(s\): rate"):
        sp.from_ros_parameters({k: v for k, v in values.items() if k != "rate"})
    with pytest.raises(ParameterError, match="unknown parameter.*watchdog_timeout_s"):
        sp.from_ros_parameters({**values, "watchdog_timeout_s": 0.1})
    assert sp.from_ros_parameters({**values, "use_sim_time": True}).rate == 1.0  # ROS's own: ignored
    assert sp.from_ros_parameters({**values, "rate": 5}).rate == 5.0  # doubles accept integers
    for name, bad, words in (
        ("rate", -1.0, "rate must be >= 0"),
        ("rate", "fast", "rate: expected double"),
        ("mode", "rigid", "mode must be one of"),
        ("plant_friction", "dry", "plant_friction must be one of"),
        ("executor", "multi", "executor must be one of"),
        ("joint_state_rate_hz", 2000.0, "joint_state_rate_hz must be in"),
        ("clock_period_s", 0.0, "clock_period_s must be >= 0.001"),
        ("lockstep_timeout_s", float("nan"), "lockstep_timeout_s must be >= 0"),
        ("watchdog_timeout_cycles", -1, "watchdog_timeout_cycles must be >= 0"),
        ("watchdog_timeout_cycles", 2.0, "watchdog_timeout_cycles: expected integer"),
        ("wait_for_clear", 1, "wait_for_clear: expected bool"),
        ("lockstep_recorders", "recorder", "lockstep_recorders: expected string_array"),
        ("realtime_priority", 100, "realtime_priority must be in"),
    ):
        with pytest.raises(ParameterError, match=words):
            sp.from_ros_parameters({**values, name: bad})


def test_recorders_only_in_sim_time() -> None:
    p = dataclasses.replace(sp.load_sim_params(), lockstep_recorders=("recorder", ""))
    assert sp.recorders(p) == ()
    assert sp.recorders(dataclasses.replace(p, rate=0.0)) == ("recorder",)
    assert sp.off_if_zero(0.0) is None and sp.off_if_zero(0.1) == 0.1
