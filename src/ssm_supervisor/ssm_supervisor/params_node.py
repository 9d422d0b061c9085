"""Declaring the supervisor's and the sim's parameters: the project's one way (``ssm_common.node_params``).

A thin call of ``node_params.declare_values`` for nodes whose parameters are given as {dotted name: ROS
type} (the supervisor's nested groups, ``params.parameter_specs``; the sim's ``sim_params.parameter_kinds``)
rather than as one flat dataclass: each is declared typed with its help text and no default; without a
parameter file the packaged values fill in and are set on the node; a value of the wrong type is a
``ParameterError`` naming the parameter (the node exits with status 2). The pure ``from_ros_parameters`` of
the package then says which is missing or invalid.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ssm_common.node_params import ParameterSpec, declare_values


def declare_parameters(
    node,
    kinds: Mapping[str, str],
    helps: Mapping[str, str],
    packaged: Callable[[], Mapping[str, Any]] | None,
    lenient_doubles: bool = False,
) -> dict[str, Any]:
    """Declare ``kinds`` (name -> ROS type) on the rclpy ``node``; return {name: value} of those set,
    completed from ``packaged()`` when it is given (no parameter file on the command line).
    ``lenient_doubles``: doubles are declared dynamically typed, so ``-p rate:=5`` is accepted (the caller
    converts)."""
    specs = [ParameterSpec(name, kind, helps.get(name, "")) for name, kind in kinds.items()]
    return declare_values(node, specs, packaged, lenient_doubles=lenient_doubles)
