"""Supervisor parameters: the YAML files of ssm_bringup are the home of the values; strict validation."""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from geometry_fixtures import config_path, load

from ssm_supervisor.params import (
    ParameterError,
    SupervisorParams,
    flatten,
    from_ros_parameters,
    load_params,
    parameter_specs,
)
from ssm_supervisor.stop_time import StopTimeParams

APPROACHES = ("optimal", "linear_search", "static")
PY_TYPES = {"double": float, "integer": int, "bool": bool, "string": str}


@pytest.mark.parametrize("approach", APPROACHES)
def test_files_load(approach):
    p = load(approach)
    assert isinstance(p, SupervisorParams) and p.approach == approach
    assert (
        p.strategy_name
        == {"optimal": "optimal_exact", "linear_search": "linear_search", "static": "static"}[approach]
    )


def test_files_differ_only_in_approach():
    flat = {a: load(a).to_ros_parameters() for a in APPROACHES}
    for a in APPROACHES:
        assert {k: v for k, v in flat[a].items() if k != "approach"} == {
            k: v for k, v in flat["optimal"].items() if k != "approach"
        }


@pytest.mark.parametrize("approach", APPROACHES)
def test_stop_time_section_agrees_with_stop_time_defaults(approach):
    # StopTimeParams (stop_time.py) carries defaults: they must not differ from the parameter files.
    assert load(approach).stop_time == StopTimeParams()


def test_reference_values():
    """Spot checks against docs/parameters.md."""
    p = load()
    assert p.timing.reaction_time_s == 0.05 and p.timing.rate_hz == 20.0
    assert p.zones.v_h_m_s == 1.6 and p.zones.v_r_m_s == 2.0 and p.zones.xi_m == 0.0
    c = p.capsules
    assert p.robot == "panda"
    assert (c.head_radius_m, c.trunk_radius_m, c.upper_arm_radius_m, c.forearm_radius_m) == (
        0.16,
        0.15,
        0.05,
        0.06,
    )
    # sanity limits: Drillis-Contini ratio x 2.00 m + 0.05 m (head, trunk, upper arms, forearms)
    np.testing.assert_allclose(c.max_lengths_m(), [0.286, 0.626, 0.422, 0.422, 0.342, 0.342], atol=1e-12)
    assert (c.hand_radius_m, c.hands, c.stature_min_m, c.stature_max_m) == (0.05, True, 1.45, 2.0)
    assert p.stop_time.t_s_wc_s == 0.40 and p.timing.skeleton_timeout_cycles == 2


def test_file_layout_is_a_ros_params_file():
    doc = yaml.safe_load(config_path("optimal").read_text())
    flat = flatten(doc["supervisor"]["ros__parameters"])
    specs = parameter_specs()
    assert set(flat) == {s.name for s in specs}
    for s in specs:  # ROS 2 declares typed parameters: the YAML scalar types must match exactly
        value = flat[s.name]
        if s.kind.endswith("_array"):
            assert all(type(v) is PY_TYPES[s.kind.removesuffix("_array")] for v in value), s.name
        else:
            assert type(value) is PY_TYPES[s.kind], s.name


def test_ros_round_trip():
    p = load("linear_search")
    flat = p.to_ros_parameters()
    assert [s.name for s in parameter_specs()] == list(flat)
    assert isinstance(flat["stop_time.linear_set_s"], list)
    assert from_ros_parameters(flat) == p
    flat["use_sim_time"] = True  # standard ROS parameter: ignored
    assert from_ros_parameters(flat) == p


def _with(**changes):
    flat = load().to_ros_parameters()
    flat.update(changes)
    return flat


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"zones.v_h_m_s": -1.6}, "zones.v_h_m_s"),
        ({"zones.v_r_m_s": 0.0}, "zones.v_r_m_s"),
        ({"zones.xi_m": -0.1}, "zones.xi_m"),
        ({"stop_time.t_s_min_s": 0.5}, "stop_time.t_s_max_s"),  # inverted limits
        ({"stop_time.t_s_wc_s": 0.3}, "stop_time.t_s_wc_s"),
        ({"stop_time.linear_set_s": [0.2, 0.1]}, "stop_time.linear_set_s"),
        ({"stop_time.friction": "sticky"}, "stop_time.friction"),
        ({"approach": "fast"}, "approach"),
        ({"solver": "newton"}, "solver"),
        ({"zones.v_h_m_s": "fast"}, "zones.v_h_m_s"),
        ({"zones.xi_m": 0}, "zones.xi_m"),  # int for a double: ROS 2 would reject it
        ({"timing.skeleton_timeout_cycles": 2.0}, "timing.skeleton_timeout_cycles"),
        ({"capsules.require_trunk": 1}, "capsules.require_trunk"),
        ({"robot": "kuka"}, "robot"),
        ({"robot": 3}, "robot"),
        ({"capsules.min_valid_capsules": 7}, "capsules.min_valid_capsules"),
        ({"capsules.min_confidence": 1.5}, "capsules.min_confidence"),
        ({"timing.cycle_budget_s": 0.06}, "timing.cycle_budget_s"),
        ({"timing.rate_hz": -20.0}, "timing.rate_hz"),
        ({"resume.hold_time_s": -0.5}, "resume.hold_time_s"),
        ({"zones.v_hh": 1.6}, "zones.v_hh"),  # unknown (typo)
    ],
)
def test_invalid_values_named(changes, name):
    with pytest.raises(ParameterError, match=name.replace(".", r"\.").replace("[", r"\[")):
        from_ros_parameters(_with(**changes))


def test_missing_parameter_named():
    flat = load().to_ros_parameters()
    del flat["timing.reaction_time_s"]
    with pytest.raises(ParameterError, match=r"missing parameter\(s\): timing\.reaction_time_s"):
        from_ros_parameters(flat)


def test_bad_files(tmp_path):
    good = config_path("static").read_text()
    cases = {
        "not_yaml.yaml": "supervisor: [",
        "list.yaml": "- 1\n- 2\n",
        "other_node.yaml": good.replace("supervisor:", "tracker:"),
        "no_ros_parameters.yaml": "supervisor:\n  approach: static\n",
        "negative.yaml": good.replace("v_h_m_s: 1.6 ", "v_h_m_s: -1.6"),
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(ParameterError, match=name):
            load_params(path)
    with pytest.raises(ParameterError, match="zones.v_h_m_s"):
        load_params(tmp_path / "negative.yaml")
    with pytest.raises(ParameterError):
        load_params(tmp_path / "missing.yaml")


def test_wildcard_section_merged(tmp_path):
    doc = yaml.safe_load(config_path("optimal").read_text())
    doc["/**"] = {"ros__parameters": {"use_sim_time": True}}
    path = tmp_path / "wild.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert load_params(path) == load("optimal")


def test_dataclasses_have_no_defaults():
    p = load()
    for group in ("timing", "zones", "capsules", "resume"):
        for f in dataclasses.fields(getattr(p, group)):
            assert f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING, f.name


@pytest.mark.parametrize("approach", APPROACHES)
def test_rclpy_reads_the_files_with_the_declared_types(approach):
    """The node's path: rclpy's own params-file parser, typed values, then from_ros_parameters."""
    rclpy_parameter = pytest.importorskip("rclpy.parameter")
    from rcl_interfaces.msg import ParameterType

    kinds = {
        "bool": ParameterType.PARAMETER_BOOL,
        "integer": ParameterType.PARAMETER_INTEGER,
        "double": ParameterType.PARAMETER_DOUBLE,
        "string": ParameterType.PARAMETER_STRING,
        "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    }
    path = str(config_path(approach))
    msgs = rclpy_parameter.parameter_dict_from_yaml_file(path, target_nodes=["supervisor"])
    for spec in parameter_specs():
        assert msgs[spec.name].value.type == kinds[spec.kind], spec.name
    values = {name: rclpy_parameter.parameter_value_to_python(m.value) for name, m in msgs.items()}
    assert from_ros_parameters(values) == load(approach)


def test_the_packaged_parameter_file_is_found_and_complete() -> None:
    """Without a parameter file the node takes ssm_bringup's optimal.yaml (one home for every number)."""
    from ssm_supervisor.params import (
        bringup_config_file,
        packaged_params_file,
        parameter_specs,
        read_params_section,
    )

    path = packaged_params_file()
    assert path.name == "optimal.yaml" and path.parent.name == "config"
    flat = read_params_section(path, "supervisor")
    assert set(flat) == {s.name for s in parameter_specs()}
    assert load_params(path).approach == "optimal"
    with pytest.raises(ParameterError, match="no_such.yaml"):
        bringup_config_file("no_such.yaml")


def test_params_file_given_reads_the_ros_arguments() -> None:
    from ssm_supervisor.params import params_file_given

    assert not params_file_given(["supervisor"])
    assert not params_file_given(["supervisor", "--ros-args", "-p", "solver:=ipopt"])
    assert params_file_given(["supervisor", "--ros-args", "--params-file", "x.yaml"])
    assert not params_file_given(["supervisor", "--params-file", "x.yaml"])  # not a ROS argument
    assert not params_file_given(["supervisor", "--ros-args", "-p", "a:=1", "--", "--params-file", "x"])


def test_every_packaged_parameter_has_its_source_as_help_text() -> None:
    from ssm_supervisor.params import packaged_params_file, parameter_notes, parameter_specs

    notes = parameter_notes(packaged_params_file())
    assert set(notes) == {s.name for s in parameter_specs()}
    assert all(notes.values()), [name for name, note in notes.items() if not note]
    assert notes["stop_time.t_s_wc_s"].startswith("worst-case stop time: paper Table V")
