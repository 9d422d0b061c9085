"""The node parameter pattern (``node_params``): parameter specs from a dataclass, strict types, unknown and
missing names, and where a params file is given. The recorder's and replay's own parameters are tested in
fluency_logger (``test_logger_params.py``)."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from ssm_common.node_params import (
    ParameterError,
    from_values,
    param,
    parameter_specs,
    params_files_given,
)


@dataclass(frozen=True)
class _Example:
    rate_hz: float = param("a rate [Hz]")
    names: tuple[str, ...] = param("some names")
    tag: str = param("metadata", any_scalar=True)

    def validate(self) -> None:
        if self.rate_hz <= 0.0:
            raise ParameterError(f"rate_hz must be > 0, got {self.rate_hz}")


def test_specs_types_and_strictness() -> None:
    assert [(s.name, s.kind, s.help) for s in parameter_specs(_Example)] == [
        ("rate_hz", "double", "a rate [Hz]"), ("names", "string_array", "some names"), ("tag", "string", "metadata"),
    ]  # fmt: skip
    ok = from_values(_Example, {"rate_hz": 2.0, "names": ["a"], "tag": 4, "use_sim_time": True})
    assert ok == _Example(2.0, ("a",), "4")
    for values, text in [
        ({"rate_hz": 2, "names": [], "tag": ""}, "rate_hz: expected double"),
        ({"rate_hz": 2.0, "names": "a", "tag": ""}, "names: expected a list"),
        ({"rate_hz": 2.0, "tag": ""}, "missing parameter(s): names"),
        ({"rate_hz": 2.0, "names": [], "tag": "", "rat_hz": 1.0}, "unknown parameter(s): rat_hz"),
        ({"rate_hz": -1.0, "names": [], "tag": ""}, "rate_hz must be > 0"),
    ]:
        with pytest.raises(ParameterError, match=f"^{text.replace('(', '.').replace(')', '.')}"):
            from_values(_Example, values)


def test_params_file_is_found_in_ros_args_only() -> None:
    assert not params_files_given(["recorder"])
    assert not params_files_given(["recorder", "--params-file", "x", "--ros-args", "-p", "a:=1"])
    assert params_files_given(["recorder", "--ros-args", "-r", "__node:=r", "--params-file", "x.yaml"])
    assert not params_files_given(["recorder", "--ros-args", "-p", "a:=1", "--", "--params-file"])
