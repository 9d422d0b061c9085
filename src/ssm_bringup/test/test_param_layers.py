"""The supervisor's parameter layers (``param_layers``, ``ssm-params``): one file for what all approaches
share, one small file per approach, and the complete files ``--params-file`` takes, generated from them."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from ssm_bringup.param_layers import (
    COMMON_FILE,
    approach_layers,
    approach_names,
    approach_text,
    complete_text,
    layer_values,
    load_layers,
    stale_complete_files,
)
from ssm_bringup.params_cli import main, source_config_dir
from ssm_common.node_params import ParameterError, file_values
from ssm_supervisor.params import load_params, parameter_notes

CONFIG = source_config_dir()
APPROACHES = ("linear_search", "optimal", "pfl_scaling", "speed_scaling", "static")


def _layer(path: Path, body: str) -> Path:
    path.write_text("# a layer\nsupervisor:\n  ros__parameters:\n" + body, encoding="utf-8")
    return path


def test_every_approach_has_a_layer_and_its_complete_file_gives_the_same_parameters() -> None:
    assert approach_names(CONFIG) == APPROACHES
    for approach in APPROACHES:
        merged = load_layers(approach_layers(CONFIG, approach))
        assert merged == load_params(CONFIG / f"{approach}.yaml"), approach
        assert merged.approach == approach


def test_the_packaged_complete_files_are_their_layers_merged() -> None:
    assert stale_complete_files(CONFIG) == {}, "run make params"


def test_an_approach_file_holds_only_its_own_keys() -> None:
    common = file_values(CONFIG / COMMON_FILE, "supervisor")
    for approach in APPROACHES:
        own = file_values(CONFIG / "approaches" / f"{approach}.yaml", "supervisor")
        assert "approach" in own and "approach" not in common
        repeated = [name for name, value in own.items() if common.get(name, object()) == value]
        assert not repeated, f"{approach}.yaml repeats the common values of {repeated}"
        assert len(own) <= 3, f"{approach}.yaml: {sorted(own)}"


def test_a_later_layer_overrides_key_by_key_and_the_text_keeps_every_comment(tmp_path: Path) -> None:
    common, optimal = approach_layers(CONFIG, "optimal")
    mine = _layer(
        tmp_path / "mine.yaml",
        "    solver: ipopt  # mine: the paper's solver\n    zones:\n      v_h_m_s: 2.0  # mine: a faster human\n",
    )
    values = layer_values([common, optimal, mine])
    assert values["solver"] == "ipopt" and values["zones.v_h_m_s"] == 2.0 and values["approach"] == "optimal"
    text = complete_text([common, optimal, mine], file_name="mine_full.yaml")
    out = tmp_path / "mine_full.yaml"
    out.write_text(text)
    assert load_params(out) == load_layers([common, optimal, mine])
    notes = parameter_notes(out)
    assert notes["zones.v_h_m_s"] == "mine: a faster human" and notes["solver"] == "mine: the paper's solver"
    assert notes["zones.v_r_m_s"] == parameter_notes(CONFIG / "optimal.yaml")["zones.v_r_m_s"]  # kept
    assert text.splitlines()[0] == "# a layer" and "--params-file mine_full.yaml" in text
    assert len(notes) == len(layer_values([common, optimal]))


def test_bad_layers_are_one_clear_error_naming_the_file_and_the_key(tmp_path: Path) -> None:
    common, static = approach_layers(CONFIG, "static")
    typo = _layer(tmp_path / "typo.yaml", "    zones:\n      v_h_ms: 2.0  # a typo\n")
    with pytest.raises(ParameterError, match=r"typo\.yaml: unknown parameter\(s\): zones\.v_h_ms"):
        load_layers([common, static, typo])
    with pytest.raises(ParameterError, match=r"missing parameter\(s\): approach"):
        load_layers([common])  # the common file alone is not a complete set
    bad = _layer(tmp_path / "bad.yaml", "    zones:\n      v_h_m_s: -1.0  # invalid\n")
    with pytest.raises(ParameterError, match=r"bad\.yaml: .*v_h_m_s"):
        load_layers([common, static, bad])
    deep = _layer(tmp_path / "deep.yaml", "    zones:\n      a:\n        b: 1.0\n")
    with pytest.raises(ParameterError, match=r"deep\.yaml:\d+: a nested deeper"):
        complete_text([common, deep])
    with pytest.raises(ParameterError, match="no approach file .*nope.yaml .*approaches: linear_search"):
        approach_layers(CONFIG, "nope")


def test_adding_an_approach_is_one_small_file(tmp_path: Path) -> None:
    config = tmp_path / "config"
    shutil.copytree(CONFIG, config)
    _layer(
        config / "approaches" / "cautious.yaml",
        "    approach: static  # mine\n    zones:\n      v_r_m_s: 1.0  # mine\n",
    )
    assert "cautious" in approach_names(config) and stale_complete_files(config) == {
        "cautious.yaml": "missing",
        "ur10/cautious.yaml": "missing",  # and on every robot with a layer
    }
    assert main(["--all", "--config-dir", str(config)]) == 0
    assert stale_complete_files(config) == {}
    params = load_params(config / "cautious.yaml")
    assert params.approach == "static" and params.zones.v_r_m_s == 1.0
    assert params == load_layers(approach_layers(config, "cautious"))


def test_the_command_line_writes_a_complete_file_and_checks_the_packaged_ones(tmp_path: Path, capsys) -> None:
    out = tmp_path / "static_full.yaml"
    assert main(["static", "-o", str(out)]) == 0
    assert load_params(out) == load_params(CONFIG / "static.yaml")
    assert out.read_text() == approach_text(CONFIG, "static")
    assert main(["optimal"]) == 0
    assert yaml.safe_load(capsys.readouterr().out)["supervisor"]["ros__parameters"]["approach"] == "optimal"
    config = tmp_path / "config"
    shutil.copytree(CONFIG, config)
    (config / "static.yaml").write_text((config / "static.yaml").read_text() + "# edited by hand\n")
    assert main(["--check", "--config-dir", str(config)]) == 1
    assert "static.yaml: differs from its layers" in capsys.readouterr().err
    for argv, text in [
        (["nope"], "no approach file"),
        ([], "give an approach or --layers"),
        (["--layers", str(tmp_path / "missing.yaml")], "missing.yaml: cannot read parameter file"),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("approach", APPROACHES)
def test_a_robot_layer_changes_only_what_differs_for_that_robot(approach: str) -> None:
    """config/ur10/<approach>.yaml = the Panda's file with the UR10 layer's keys: the robot and its stop times."""
    panda = load_params(CONFIG / f"{approach}.yaml").to_ros_parameters()
    ur10 = load_params(CONFIG / "ur10" / f"{approach}.yaml").to_ros_parameters()
    layer = set(file_values(CONFIG / "robots" / "ur10.yaml", "supervisor"))
    assert {k for k in panda if panda[k] != ur10[k]} == layer
    assert ur10["robot"] == "ur10" and ur10["stop_time.t_s_wc_s"] == 0.80
    with pytest.raises(ParameterError, match="robot"):
        approach_layers(CONFIG, approach, "kuka")
