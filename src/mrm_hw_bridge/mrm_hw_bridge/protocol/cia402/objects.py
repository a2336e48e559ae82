"""The CiA 402 objects and PDO layout mrm uses, EMCY codes, and the τ_s object looked up in an EDS."""

from __future__ import annotations

import canopen

from mrm_common.errors import ConfigError
from mrm_hw_bridge.protocol.dbc import ErrorCode

CONTROLWORD, STATUSWORD = 0x6040, 0x6041
MODES_OF_OPERATION, MODES_DISPLAY = 0x6060, 0x6061
POSITION_ACTUAL, VELOCITY_ACTUAL = 0x6064, 0x606C
TARGET_TORQUE, MAX_TORQUE, RATED_TORQUE, TORQUE_ACTUAL = 0x6071, 0x6072, 0x6076, 0x6077
DEVICE_TYPE, ERROR_REGISTER, PRODUCER_HEARTBEAT = 0x1000, 0x1001, 0x1017
PROFILE_402 = 402
"""Low 16 bits of the device type 0x1000 of a CiA 402 drive."""

SYNC_ID = 0x080
SYNC_OVERFLOW = 240
"""SYNC counter overflow 0x1019: the SYNC carries (k mod 240) + 1."""
EMCY_BASE, TPDO1_BASE, TPDO2_BASE, RPDO1_BASE, HEARTBEAT_BASE = 0x080, 0x180, 0x280, 0x200, 0x700
NMT_BOOTUP, NMT_STOPPED, NMT_OPERATIONAL, NMT_PRE_OPERATIONAL = 0x00, 0x04, 0x05, 0x7F

RPDO_TRANSMISSION = 255
"""RPDO1 applied on reception (event-driven): the torque from SYNC k's sample acts over [t_k, t_k+T)
as in the mrm profile (a synchronous RPDO, type 1, would act from SYNC k+1: one period more dead time)."""
TPDO_TRANSMISSION = 1
"""TPDOs sent on every SYNC (synchronous, cyclic)."""


def layout(sensor_index: int) -> dict[str, tuple[int, list[int]]]:
    """PDO → (COB-ID base, mapped objects in order): RPDO1 controlword + target torque (4 bytes);
    TPDO1 statusword + position + torque actual (8 bytes); TPDO2 velocity + τ_s (8 bytes)."""
    return {"rpdo1": (RPDO1_BASE, [CONTROLWORD, TARGET_TORQUE]),
            "tpdo1": (TPDO1_BASE, [STATUSWORD, POSITION_ACTUAL, TORQUE_ACTUAL]),
            "tpdo2": (TPDO2_BASE, [VELOCITY_ACTUAL, sensor_index])}


def sensor_index(od: canopen.ObjectDictionary, obj: str | int) -> int:
    """Index of the joint torque sensor object (an EDS name or an index), checked to be a mappable variable."""
    try:
        var = od[obj]
    except KeyError:
        raise ConfigError("can.torque_sensor_object", f"the EDS has no object {obj!r}") from None
    if not isinstance(var, canopen.objectdictionary.ODVariable) or var.data_type not in (
            canopen.objectdictionary.INTEGER16, canopen.objectdictionary.INTEGER32):
        raise ConfigError("can.torque_sensor_object", f"{obj!r} must be an INTEGER16/32 variable in the EDS")
    return var.index


ERROR_TO_EMCY = {
    ErrorCode.COMMAND_TIMEOUT: 0x8250,     # RPDO timeout
    ErrorCode.COMMAND_REJECTED: 0x8210,    # PDO not processed due to length error
    ErrorCode.TORQUE_SENSOR: 0x7300,       # sensor
    ErrorCode.ENCODER: 0x7305,             # incremental sensor 1 fault
    ErrorCode.OVER_TORQUE: 0x8311,         # excess torque
    ErrorCode.OVER_TEMPERATURE: 0x4210,    # excess temperature device
    ErrorCode.BUS_OFF_RECOVERED: 0x8140,   # recovered from bus off
}
"""EMCY error codes (CiA 301 / CiA 402) of the emulated firmware's error events."""
EMCY_TO_ERROR = {v: k for k, v in ERROR_TO_EMCY.items()}
EMCY_HEARTBEAT = 0x8130
"""Life guard / heartbeat error."""


def error_from_emcy(code: int) -> ErrorCode:
    """The protocol-neutral error of an EMCY code (by its class where no exact match: 0x42xx temperature …)."""
    if code in EMCY_TO_ERROR:
        return EMCY_TO_ERROR[code]
    cls = code & 0xFF00
    return {0x4200: ErrorCode.OVER_TEMPERATURE, 0x8300: ErrorCode.OVER_TORQUE, 0x7300: ErrorCode.TORQUE_SENSOR,
            0x8100: ErrorCode.COMMAND_TIMEOUT, 0x8200: ErrorCode.COMMAND_REJECTED}.get(cls, ErrorCode.NONE)


def od_variable(od: canopen.ObjectDictionary, index: int) -> canopen.objectdictionary.ODVariable:
    """The object ``index`` of a dictionary as a variable (ConfigError if the EDS has a record/array there)."""
    obj = od[index]
    if not isinstance(obj, canopen.objectdictionary.ODVariable):
        raise ConfigError("eds", f"object 0x{index:04X} is a {type(obj).__name__}, not a variable")
    return obj


def sdo_int(node: canopen.LocalNode | canopen.RemoteNode, index: int) -> int:
    """The integer value of variable ``index`` through the node's SDO interface (ConfigError if no variable)."""
    var = node.sdo[index]
    if not isinstance(var, canopen.sdo.SdoVariable):
        raise ConfigError("eds", f"object 0x{index:04X} is a {type(var).__name__}, not a variable")
    return int(var.raw)
