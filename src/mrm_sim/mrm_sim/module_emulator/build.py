"""Build a :class:`~mrm_sim.module_emulator.emulator.ModuleEmulator` on the simulated plant (ROS-free).

Two entry points: :func:`emulator_from_scenario` (benches, tests, the ROS-free emulator process) and
:func:`make_emulator` (the ``module_emulator`` node's validated parameters). Both put the emulated
modules on ``mrm_sim.scenario_plant.make_plant(scenario)`` with the module protocol (``mrm`` or ``cia402``)
of the robot description; the scenario/rate helpers are the CAN bridge's (``mrm_hw_bridge.build``),
so SYNC and plant run at the same rate on both ends of the bus.
"""

from __future__ import annotations

from typing import Any, Sequence

from mrm_common.errors import ParameterError
from mrm_common.scenario import Scenario, load_scenario
from mrm_description.robot_spec import load_robot
from mrm_hw_bridge.build import LOCKSTEP_WALL_TIMEOUT_S, period_ns, scenario_of, with_rate
from mrm_hw_bridge.protocol.bus_description import module_protocol
from mrm_hw_bridge.settings import fault_dict, module_ids
from mrm_sim.module_emulator.emulator import ModuleEmulator
from mrm_sim.module_emulator.faults import FaultConfig
from mrm_sim.scenario_plant import make_plant


def emulator_from_scenario(scenario: Any, module_ids: Sequence[int] | None = None, force_id: int | None = 16,
                           faults: FaultConfig | dict | None = None, command_timeout_s: float = 0.02,
                           stale_cycles: int = 2, protocol: str = "") -> ModuleEmulator:
    """A ModuleEmulator on ``make_plant(scenario)`` (scenario: path, name or Scenario);
    ``protocol``: ``mrm``, ``cia402`` or '' (the robot description's)."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    robot = load_robot(sc.robot_path)
    n = len(robot.modules)
    ids = list(module_ids) if module_ids is not None else list(range(1, n + 1))
    if len(ids) != n:
        raise ParameterError("module_ids", f"the robot has {n} modules, got {len(ids)} node ids")
    rated = [float(m.effort_limit) for m in robot.modules]
    fc = faults if isinstance(faults, FaultConfig) else FaultConfig.from_dict(faults)
    return ModuleEmulator(make_plant(sc), ids, force_id, sc.period_s, rated, command_timeout_s, stale_cycles,
                          faults=fc, protocol=module_protocol(robot, ids, force_id, protocol))


def make_emulator(values: dict[str, Any], scenario: Scenario | None = None) -> tuple[Scenario, ModuleEmulator]:
    """(scenario, ModuleEmulator on ``make_plant(scenario)``) for the module_emulator parameters
    (``mrm_hw_bridge.settings.EMULATOR_FIELDS``, validated; scenario default: ``values``')."""
    sc = with_rate(values, scenario or scenario_of(values))
    robot = load_robot(sc.robot_path)
    T = period_ns(values, sc)
    ids = module_ids(values, len(robot.modules))
    rated = [float(m.effort_limit) for m in robot.modules]
    wall = max(values["command_timeout_s"], LOCKSTEP_WALL_TIMEOUT_S) if values.get("lockstep") else None
    force = values["force_node_id"] or None
    emu = ModuleEmulator(make_plant(sc), ids, force, T * 1e-9, rated,
                         values["command_timeout_s"], values["stale_cycles"], values["heartbeat_period_s"],
                         FaultConfig.from_dict(fault_dict(values)), wall_timeout_s=wall,
                         protocol=module_protocol(robot, ids, force, values.get("protocol", ""), values.get("eds", "")))
    return sc, emu
