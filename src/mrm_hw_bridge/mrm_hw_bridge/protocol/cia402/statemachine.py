"""The CiA 402 drive state machine (power drive system): statusword, controlword, transitions.

Written once and used on both ends: the emulated drive applies :func:`next_state` to each
controlword it receives; the bridge reads the state from the statusword
(:func:`state_from_statusword`) and sends :func:`controlword_toward` the state it wants, one
transition per control period (shutdown → switch on → enable operation; fault reset on a rising
edge of bit 7; quick stop). Bit patterns: CiA 402-2 (IEC 61800-7-201), tables "statusword" and
"device control commands".
"""

from __future__ import annotations

from enum import IntEnum

from mrm_hw_bridge.protocol.dbc import ModuleState


class DriveState(IntEnum):
    """CiA 402 power drive system states."""

    NOT_READY_TO_SWITCH_ON = 0
    SWITCH_ON_DISABLED = 1
    READY_TO_SWITCH_ON = 2
    SWITCHED_ON = 3
    OPERATION_ENABLED = 4
    QUICK_STOP_ACTIVE = 5
    FAULT_REACTION_ACTIVE = 6
    FAULT = 7


# statusword (mask, value) per state, bits 0-3, 5, 6 (CiA 402-2 table 30)
_STATUS = {
    DriveState.NOT_READY_TO_SWITCH_ON: (0x004F, 0x0000),
    DriveState.SWITCH_ON_DISABLED: (0x004F, 0x0040),
    DriveState.READY_TO_SWITCH_ON: (0x006F, 0x0021),
    DriveState.SWITCHED_ON: (0x006F, 0x0023),
    DriveState.OPERATION_ENABLED: (0x006F, 0x0027),
    DriveState.QUICK_STOP_ACTIVE: (0x006F, 0x0007),
    DriveState.FAULT_REACTION_ACTIVE: (0x004F, 0x000F),
    DriveState.FAULT: (0x004F, 0x0008),
}
SW_VOLTAGE_ENABLED = 0x0010
SW_REMOTE = 0x0200
SW_TARGET_REACHED = 0x0400

# controlword commands (CiA 402-2 table 28); bit 7 = fault reset
CW_SHUTDOWN = 0x0006
CW_SWITCH_ON = 0x0007
CW_ENABLE_OPERATION = 0x000F
CW_DISABLE_VOLTAGE = 0x0000
CW_QUICK_STOP = 0x0002
CW_DISABLE_OPERATION = 0x0007
CW_FAULT_RESET = 0x0080

MODE_CST = 10
"""Modes of operation 0x6060: cyclic synchronous torque."""


def statusword(state: DriveState) -> int:
    """The statusword a drive in ``state`` reports (voltage enabled and remote set, as a powered drive does)."""
    return _STATUS[state][1] | SW_REMOTE | (SW_VOLTAGE_ENABLED if state not in (
        DriveState.NOT_READY_TO_SWITCH_ON, DriveState.SWITCH_ON_DISABLED) else 0)


def state_from_statusword(word: int) -> DriveState | None:
    """The state a statusword reports, or None for a pattern that is no state (malformed)."""
    for state, (mask, value) in _STATUS.items():
        if int(word) & mask == value:
            return state
    return None


def next_state(state: DriveState, controlword: int, fault_reset_edge: bool = False) -> DriveState:
    """The drive's state after receiving ``controlword`` in ``state`` (CiA 402-2 figure 20).

    Args:
        state: current state.
        controlword: the received 0x6040.
        fault_reset_edge: bit 7 rose since the previous controlword (transition 15 needs the edge).
    """
    cw = int(controlword)
    if state == DriveState.FAULT:
        return DriveState.SWITCH_ON_DISABLED if fault_reset_edge else state
    if state in (DriveState.NOT_READY_TO_SWITCH_ON, DriveState.FAULT_REACTION_ACTIVE):
        return state  # leave these by themselves (self test done / fault reaction finished)
    disable_voltage = cw & 0x0002 == 0
    quick_stop = cw & 0x0006 == 0x0002
    shutdown = cw & 0x0087 == 0x0006
    switch_on = cw & 0x008F == 0x0007
    enable_op = cw & 0x008F == 0x000F
    if state == DriveState.SWITCH_ON_DISABLED:
        return DriveState.READY_TO_SWITCH_ON if shutdown else state          # 2
    if state == DriveState.READY_TO_SWITCH_ON:
        if switch_on:
            return DriveState.SWITCHED_ON                                     # 3
        if enable_op:
            return DriveState.OPERATION_ENABLED                               # 3 + 4 (allowed by CiA 402)
        return DriveState.SWITCH_ON_DISABLED if disable_voltage or quick_stop else state  # 7
    if state == DriveState.SWITCHED_ON:
        if enable_op:
            return DriveState.OPERATION_ENABLED                               # 4
        if shutdown:
            return DriveState.READY_TO_SWITCH_ON                              # 6
        return DriveState.SWITCH_ON_DISABLED if disable_voltage or quick_stop else state  # 10
    if state == DriveState.OPERATION_ENABLED:
        if quick_stop:
            return DriveState.QUICK_STOP_ACTIVE                               # 11
        if disable_voltage:
            return DriveState.SWITCH_ON_DISABLED                              # 9
        if shutdown:
            return DriveState.READY_TO_SWITCH_ON                              # 8
        if switch_on:
            return DriveState.SWITCHED_ON                                     # 5
        return state
    if state == DriveState.QUICK_STOP_ACTIVE:
        if disable_voltage:
            return DriveState.SWITCH_ON_DISABLED                              # 12
        return DriveState.OPERATION_ENABLED if enable_op else state           # 16
    return state


def controlword_toward(state: DriveState | None, enable: bool, fault_reset: bool = False,
                       quick_stop: bool = False, toggle: bool = False) -> int:
    """The controlword that moves a drive in ``state`` one transition toward what the master wants.

    Args:
        state: the drive's reported state (None: not yet known → shutdown, the harmless command).
        enable: operation enabled wanted (else: ready to switch on, torque off).
        fault_reset: clear a FAULT (sent as a rising edge: bit 7 alternates with ``toggle``).
        quick_stop: quick stop (estop): overrides everything.
        toggle: alternates every period; a fault reset needs bit 7 to rise.
    """
    if quick_stop:
        return CW_QUICK_STOP
    if state in (DriveState.FAULT, DriveState.FAULT_REACTION_ACTIVE):
        return CW_FAULT_RESET if fault_reset and toggle else CW_DISABLE_VOLTAGE
    if not enable:
        return CW_DISABLE_VOLTAGE if state == DriveState.QUICK_STOP_ACTIVE else CW_SHUTDOWN
    if state == DriveState.QUICK_STOP_ACTIVE:
        return CW_DISABLE_VOLTAGE
    if state == DriveState.READY_TO_SWITCH_ON:
        return CW_SWITCH_ON
    if state in (DriveState.SWITCHED_ON, DriveState.OPERATION_ENABLED):
        return CW_ENABLE_OPERATION
    return CW_SHUTDOWN


MODULE_STATE = {
    DriveState.NOT_READY_TO_SWITCH_ON: ModuleState.BOOT,
    DriveState.SWITCH_ON_DISABLED: ModuleState.READY,
    DriveState.READY_TO_SWITCH_ON: ModuleState.READY,
    DriveState.SWITCHED_ON: ModuleState.READY,
    DriveState.OPERATION_ENABLED: ModuleState.ENABLED,
    DriveState.QUICK_STOP_ACTIVE: ModuleState.READY,
    DriveState.FAULT_REACTION_ACTIVE: ModuleState.FAULT,
    DriveState.FAULT: ModuleState.FAULT,
}
"""The protocol-neutral module state the bridge core works with, per drive state (torque only in ENABLED)."""
