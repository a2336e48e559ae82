"""Parameters every mrm graph node declares, and the scenario they select.

The same ``config/params/*.yaml`` (``/**: ros__parameters:`` plus per-node sections)
works with ``ros2 run … --ros-args --params-file`` and with ``mrm launch``.
"""

from __future__ import annotations

from typing import Any

from mrm_common.ros.params import declare_fields
from mrm_common.ros.scenario_select import node_scenario
from mrm_common.scenario import CONTROLLERS, Scenario
from mrm_common.schema import Field

ANY_NAMESPACE = "/**/"
"""Params-file key prefix matching a node name in every namespace (a plain key matches only ``/``)."""

COMMON_FIELDS: dict[str, Field] = {
    "scenario": Field("str", default="nominal",
                      doc="scenario YAML path, or a name under config/scenarios/"),
    "robot": Field("str", default="", doc="module-chain YAML overriding the scenario's robot ('' = scenario's)"),
    "controller": Field("str", default="", choices=("",) + CONTROLLERS,
                        doc="controller overriding the scenario's ('' = scenario's)"),
    "seed": Field("int", default=-1, low=-1, high=2**31 - 1, doc="seed overriding the scenario's (-1 = scenario's)"),
    "duration": Field("float", default=0.0, low=0.0, high=3600.0,
                      doc="run length overriding the scenario's [s] (0 = scenario's)"),
    "lockstep": Field("bool", default=False,
                      doc="lockstep: the bridge steps only when every command of the cycle arrived"),
    "diagnostics_period_s": Field("float", default=1.0, low=0.05, high=60.0, doc="/diagnostics period [s]"),
}


def declare_common(node, extra: dict[str, Field] | None = None) -> dict[str, Any]:
    """Declare the common fields (and ``extra``) on ``node``; return the validated values."""
    return declare_fields(node, {**COMMON_FIELDS, **(extra or {})})


def load_node_scenario(values: dict[str, Any], more: dict[str, Any] | None = None) -> Scenario:
    """The scenario the common parameter values select (overrides applied, validated).

    Raises:
        ParameterError: the scenario cannot be loaded (names parameter ``scenario``).
    """
    return node_scenario(values["scenario"], values.get("controller", ""), values.get("seed", -1),
                         values.get("duration", 0.0), values.get("robot", ""), more)


def plain_sections(data: dict[str, Any]) -> dict[str, Any]:
    """A params-file mapping with ``/**/<node>`` keys as plain ``<node>`` keys (for editing by node name)."""
    return {(k[len(ANY_NAMESPACE):] if k.startswith(ANY_NAMESPACE) else k): v for k, v in (data or {}).items()}


def any_namespace(data: dict[str, Any]) -> dict[str, Any]:
    """A params-file mapping whose per-node sections match the node in any namespace (``/**/<node>``).

    ROS 2 matches a plain ``<node>:`` key against ``/<node>`` only; mrm nodes live in ``/mrm`` (or the
    namespace given), so every file mrm writes or ships keys node sections this way.
    """
    return {(k if k.startswith("/") else ANY_NAMESPACE + k): v for k, v in (data or {}).items()}
