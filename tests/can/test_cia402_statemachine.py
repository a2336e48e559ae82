"""CiA 402 state machine: every transition of CiA 402-2 figure 20, statuswords, the master's controlword walk."""

from __future__ import annotations

import pytest

from mrm_hw_bridge.protocol.cia402.statemachine import (
    CW_DISABLE_VOLTAGE, CW_ENABLE_OPERATION, CW_FAULT_RESET, CW_QUICK_STOP, CW_SHUTDOWN, CW_SWITCH_ON,
    MODULE_STATE, DriveState as S, controlword_toward, next_state, state_from_statusword, statusword)
from mrm_hw_bridge.protocol.dbc import ModuleState

# (transition number, from, controlword, to), numbering of CiA 402-2 figure 20
TRANSITIONS = [
    (2, S.SWITCH_ON_DISABLED, CW_SHUTDOWN, S.READY_TO_SWITCH_ON),
    (3, S.READY_TO_SWITCH_ON, CW_SWITCH_ON, S.SWITCHED_ON),
    (4, S.SWITCHED_ON, CW_ENABLE_OPERATION, S.OPERATION_ENABLED),
    (5, S.OPERATION_ENABLED, CW_SWITCH_ON, S.SWITCHED_ON),
    (6, S.SWITCHED_ON, CW_SHUTDOWN, S.READY_TO_SWITCH_ON),
    (7, S.READY_TO_SWITCH_ON, CW_DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    (7, S.READY_TO_SWITCH_ON, CW_QUICK_STOP, S.SWITCH_ON_DISABLED),
    (8, S.OPERATION_ENABLED, CW_SHUTDOWN, S.READY_TO_SWITCH_ON),
    (9, S.OPERATION_ENABLED, CW_DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    (10, S.SWITCHED_ON, CW_DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    (10, S.SWITCHED_ON, CW_QUICK_STOP, S.SWITCH_ON_DISABLED),
    (11, S.OPERATION_ENABLED, CW_QUICK_STOP, S.QUICK_STOP_ACTIVE),
    (12, S.QUICK_STOP_ACTIVE, CW_DISABLE_VOLTAGE, S.SWITCH_ON_DISABLED),
    (16, S.QUICK_STOP_ACTIVE, CW_ENABLE_OPERATION, S.OPERATION_ENABLED),
]


@pytest.mark.parametrize("number, start, cw, end", TRANSITIONS)
def test_every_transition(number, start, cw, end) -> None:
    assert next_state(start, cw) == end, f"transition {number}"


def test_fault_reset_needs_a_rising_edge() -> None:
    assert next_state(S.FAULT, CW_FAULT_RESET, fault_reset_edge=False) == S.FAULT
    assert next_state(S.FAULT, CW_ENABLE_OPERATION, fault_reset_edge=False) == S.FAULT
    assert next_state(S.FAULT, CW_FAULT_RESET, fault_reset_edge=True) == S.SWITCH_ON_DISABLED  # 15


def test_no_torque_state_is_left_by_a_wrong_command() -> None:
    """Commands that are no transition leave the state as it is (e.g. enable operation from switch on disabled)."""
    assert next_state(S.SWITCH_ON_DISABLED, CW_ENABLE_OPERATION) == S.SWITCH_ON_DISABLED
    assert next_state(S.SWITCH_ON_DISABLED, CW_SWITCH_ON) == S.SWITCH_ON_DISABLED
    assert next_state(S.NOT_READY_TO_SWITCH_ON, CW_SHUTDOWN) == S.NOT_READY_TO_SWITCH_ON
    assert next_state(S.FAULT_REACTION_ACTIVE, CW_FAULT_RESET, True) == S.FAULT_REACTION_ACTIVE


@pytest.mark.parametrize("state", list(S))
def test_statusword_round_trip(state) -> None:
    assert state_from_statusword(statusword(state)) == state


def test_invalid_statusword_is_no_state() -> None:
    assert state_from_statusword(0x0049) is None
    assert state_from_statusword(0x0025) is None


@pytest.mark.parametrize("state", [s for s in S if s not in (S.NOT_READY_TO_SWITCH_ON, S.FAULT_REACTION_ACTIVE)])
def test_master_walk_reaches_operation_enabled_and_torque_off(state) -> None:
    """The master's controlword sequence reaches operation enabled (≤ 4 periods incl. a fault reset) and
    torque off (≤ 2 periods) from every state a drive can sit in."""
    st, k = state, 0
    while st != S.OPERATION_ENABLED:
        st = next_state(st, controlword_toward(st, True, fault_reset=True, toggle=k % 2 == 0),
                        fault_reset_edge=k % 2 == 0)
        k += 1
        assert k <= 4, f"stuck in {st.name}"
    st, k = state, 0
    while MODULE_STATE[st] == ModuleState.ENABLED or st == S.QUICK_STOP_ACTIVE:
        st = next_state(st, controlword_toward(st, False))
        k += 1
        assert k <= 2
    assert next_state(S.OPERATION_ENABLED, controlword_toward(S.OPERATION_ENABLED, True, quick_stop=True)) == \
        S.QUICK_STOP_ACTIVE
