"""The scenario a node's (or the launcher's) common parameters select. ROS-free.

Shared by every node (:mod:`mrm_common.ros.run_params`) and ``mrm launch``, so that the
in-process twin, the launcher's ``run_info`` and the nodes all load the same scenario.
A ``duration`` shorter than the scenario's ``settle_s`` also sets ``settle_s = 0`` (a
short run keeps every sample for the metrics).
"""

from __future__ import annotations

from typing import Any

from mrm_common.errors import ParameterError, ScenarioError
from mrm_common.scenario import Scenario, load_scenario


def scenario_overrides(robot: str = "", controller: str = "", seed: int = -1, duration: float = 0.0) -> dict[str, Any]:
    """Dotted scenario overrides ('' / -1 / 0 = keep the scenario's value)."""
    over: dict[str, Any] = {}
    if robot:
        over["robot"] = robot
    if controller:
        over["controller.name"] = controller
    if seed is not None and seed >= 0:
        over["seed"] = int(seed)
    if duration and duration > 0.0:
        over["duration_s"] = float(duration)
    return over


def node_scenario(scenario: str, controller: str = "", seed: int = -1, duration: float = 0.0, robot: str = "",
                  more: dict[str, Any] | None = None) -> Scenario:
    """Load and validate the selected scenario.

    Raises:
        ParameterError: naming parameter ``scenario`` with the scenario error.
    """
    over = scenario_overrides(robot, controller, seed, duration)
    over.update(more or {})
    try:
        if "duration_s" in over:
            base = load_scenario(scenario, overrides={k: v for k, v in over.items() if k != "duration_s"})
            if base["settle_s"] >= over["duration_s"]:
                over["settle_s"] = 0.0
        return load_scenario(scenario, overrides=over)
    except ScenarioError as exc:
        raise ParameterError("scenario", str(exc)) from None
