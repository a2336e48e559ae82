"""Which protocol a module bus speaks, and its drive scaling: the robot description's ``can`` section.

``config/robots/<robot>.yaml`` may carry (all optional)::

    can:
      protocol: cia402                 # mrm (default) or cia402
      eds: can/mrm_cia402.eds          # the modules' EDS: a path, or relative to config/
      rated_torque_nm: 0.04            # motor rated torque 0x6076 [N·m]: one value or one per module
                                       #   (default: effort limit / (3 γ), i.e. 0x6072 = 3000 ‰ = the limit)
      torque_sensor_object: Joint torque sensor value   # EDS name or index of the τ_s object
      torque_sensor_unit_nm: 1.0e-4    # τ_s per count [N·m]
      heartbeat_timeout_s: 0.25        # bridge-side heartbeat consumer time [s]

The bridge and emulator parameters ``protocol`` and ``eds`` override the description
(``''`` = the description's). Encoder counts come from each module's
``sensors.encoder_resolution``, the gear ratio from ``actuator.gear_ratio``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from mrm_common.errors import ConfigError
from mrm_common.schema import Field, validate
from mrm_hw_bridge.protocol.backend import PROTOCOL_NAMES, BridgeProtocol, EmulatedProtocol, check_name
from mrm_hw_bridge.protocol.cia402.emulated import Cia402Emulated
from mrm_hw_bridge.protocol.cia402.master import Cia402Master
from mrm_hw_bridge.protocol.codec import ModuleCodec
from mrm_hw_bridge.protocol.emulated_mrm import MrmEmulated
from mrm_hw_bridge.protocol.cia402.scaling import DriveScaling
from mrm_common.scenario import config_dir

DEFAULT_EDS = "can/mrm_cia402.eds"

CAN_SCHEMA = {
    "protocol": Field("str", default="mrm", choices=PROTOCOL_NAMES, doc="module protocol of the bus"),
    "eds": Field("str", default=DEFAULT_EDS, doc="EDS of the modules (path, or relative to config/)"),
    "rated_torque_nm": Field("any", default=None, nullable=True,
                             doc="motor rated torque 0x6076 [N·m]: a number or one per module"),
    "torque_sensor_object": Field("any", default="Joint torque sensor value",
                                  doc="EDS name or index of the joint torque sensor object"),
    "torque_sensor_unit_nm": Field("float", default=1e-4, low=1e-9, high=1.0, doc="τ_s per count [N·m]"),
    "heartbeat_timeout_s": Field("float", default=0.25, low=0.001, high=60.0,
                                 doc="heartbeat consumer time of the bridge [s]"),
}


@dataclass(frozen=True)
class BusDescription:
    """The bus of one robot: protocol, EDS and one DriveScaling per module (joint order)."""

    protocol: str
    eds: Path
    scalings: tuple[DriveScaling, ...]
    torque_sensor_object: str | int
    heartbeat_timeout_s: float


def eds_path(text: str) -> Path:
    """An EDS file: a path, or relative to config/ (ConfigError if missing)."""
    p = Path(text).expanduser()
    if not p.is_absolute() and not p.is_file():
        p = config_dir() / p
    if not p.is_file():
        raise ConfigError("can.eds", f"EDS file {text!r} not found (looked for {p})")
    return p.resolve()


def bus_description(robot: Any, protocol: str = "", eds: str = "") -> BusDescription:
    """The robot's bus; ``protocol`` / ``eds`` (node parameters) override the description when not ''.

    Raises:
        ConfigError: naming the bad ``can.*`` key.
    """
    raw = dict(getattr(robot, "raw", {}) or {}).get("can") or {}
    c = validate(raw, CAN_SCHEMA, "can.", ConfigError)
    name = check_name(protocol or c["protocol"])
    n = len(robot.modules)
    rated = c["rated_torque_nm"]
    if rated is None or isinstance(rated, (int, float)):
        rated = [rated] * n
    if not isinstance(rated, list) or len(rated) != n:
        raise ConfigError("can.rated_torque_nm", f"must be a number or a list of {n} numbers, got {rated!r}")
    scalings = tuple(DriveScaling.for_module(m, r, c["torque_sensor_unit_nm"]) for m, r in zip(robot.modules, rated))
    obj = c["torque_sensor_object"]
    if not isinstance(obj, (str, int)):
        raise ConfigError("can.torque_sensor_object", f"must be an EDS name or an index, got {obj!r}")
    path = eds_path(eds or c["eds"]) if name == "cia402" else Path(eds or c["eds"])
    return BusDescription(name, path, scalings, obj, c["heartbeat_timeout_s"])


def module_protocol(robot: Any, ids: list[int], force: int | None, protocol: str = "", eds: str = "") -> EmulatedProtocol:
    """The modules' end of the robot's bus protocol (``protocol`` / ``eds`` override the description)."""
    bus = bus_description(robot, protocol, eds)
    return emulated_protocol(bus.protocol, ids, force, **({"bus": bus} if bus.protocol == "cia402" else {}))


def master_protocol(robot: Any, ids: list[int], force: int | None, protocol: str = "", eds: str = "",
                    min_heartbeat_timeout_s: float = 0.0) -> BridgeProtocol:
    """The bridge's end of the robot's bus protocol; the heartbeat consumer time is at least
    ``min_heartbeat_timeout_s`` (lockstep: wall time between cycles is not the plant's time)."""
    bus = bus_description(robot, protocol, eds)
    if bus.heartbeat_timeout_s < min_heartbeat_timeout_s:
        bus = replace(bus, heartbeat_timeout_s=float(min_heartbeat_timeout_s))
    return bridge_protocol(bus.protocol, ids, force, **({"bus": bus} if bus.protocol == "cia402" else {}))


def bridge_protocol(name: str, module_ids: list[int], force_id: int | None, **kwargs: Any) -> BridgeProtocol:
    """The bridge-side backend ``name`` (``cia402`` needs ``bus=`` a BusDescription and ``robot=``)."""
    check_name(name)
    if name == "mrm":
        return ModuleCodec(module_ids, force_id, accept=("feedback", "force", "heartbeat", "error"))
    return Cia402Master(module_ids, force_id, **kwargs)


def emulated_protocol(name: str, module_ids: list[int], force_id: int | None, **kwargs: Any) -> EmulatedProtocol:
    """The module-side backend ``name``."""
    check_name(name)
    if name == "mrm":
        return MrmEmulated(module_ids, force_id)
    return Cia402Emulated(module_ids, force_id, **kwargs)
