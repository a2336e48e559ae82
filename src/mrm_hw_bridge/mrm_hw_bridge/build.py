"""Build the CAN bridge core from validated node parameters (ROS-free; the emulator's builder is
``mrm_sim.module_emulator.build``, which reuses the scenario/rate helpers here)."""

from __future__ import annotations

from typing import Any


from mrm_common.bridge_run import arm_after_commands
from mrm_common.errors import MrmError, ParameterError
from mrm_common.safety import supervisor_for
from mrm_common.scenario import Scenario, load_scenario, scenario_from_dict
from mrm_control.wrench_source import make_wrench_source
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_hw_bridge.bridge.core import BridgeConfig, CanBridgeCore
from mrm_hw_bridge.protocol.bus_description import master_protocol
from mrm_hw_bridge.settings import module_ids


LOCKSTEP_WALL_TIMEOUT_S = 2.0
"""Lockstep: the modules' wall-clock watchdog is at least this long (a slow graph is no dead bridge);
the watchdog in SYNC cycles keeps ``command_timeout_s``."""


def scenario_of(values: dict[str, Any]) -> Scenario:
    """The scenario named by the ``scenario`` parameter (required)."""
    if not values["scenario"]:
        raise ParameterError("scenario", "a scenario file (or name under config/scenarios) is required")
    return load_scenario(values["scenario"])


def with_rate(values: dict[str, Any], scenario: Scenario) -> Scenario:
    """The scenario with ``rate_hz`` (if set) as its control rate, so plant and SYNC agree."""
    rate = values.get("rate_hz") or 0.0
    if not rate or rate == scenario.rate_hz:
        return scenario
    data = dict(scenario.data)
    data["control"] = {**data["control"], "rate_hz": float(rate)}
    try:
        return scenario_from_dict(data, scenario.path)
    except MrmError as exc:
        raise ParameterError("rate_hz", str(exc)) from None


def period_ns(values: dict[str, Any], scenario: Scenario) -> int:
    rate = values.get("rate_hz") or scenario.rate_hz
    if rate < 50.0:
        raise ParameterError("rate_hz", f"must be in [50, 10000] Hz, got {rate}")
    return int(round(1e9 / rate))


def make_bridge(values: dict[str, Any], scenario: Scenario | None = None,
                clock=None) -> tuple[Scenario, Any, CanBridgeCore]:
    """(scenario, robot spec, CanBridgeCore) for the can_bridge parameters (scenario default: ``values``')."""
    sc = with_rate(values, scenario or scenario_of(values))
    robot = load_robot(sc.robot_path)
    T = period_ns(values, sc)
    ids = module_ids(values, len(robot.modules))
    force = values["force_node_id"] or None
    cfg = BridgeConfig(ids, force, T, values["bitrate"], values["feedback_loss_cycles"])
    codec = master_protocol(robot, ids, force, values.get("protocol", ""), values.get("eds", ""),
                            LOCKSTEP_WALL_TIMEOUT_S if values.get("lockstep") else 0.0)
    sup = supervisor_for(sc, robot, T, values["command_lifetime_s"],
                         arm_after_commands=arm_after_commands(values["watchdog_arm_s"], 1e9 / T),
                         watchdog_s=values["watchdog_s"])
    core = CanBridgeCore(cfg, sup, codec=codec, clock=clock)
    if sc["human"]["force_source"] == "estimated":
        core.wrench_source = make_wrench_source(sc, robot, RobotModel(robot))
    return sc, robot, core
