"""Property, for each module protocol: whatever the players send (NaN, inf, huge, stale, future, wrong joint)
and whatever the operator does, no command frame on the bus is outside the limits, and while estop is
latched every command is torque off (mrm: TorqueSetpoint 0, Enable 0; CiA 402: no "enable operation",
a quick stop with zero target torque)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import can
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))
from harness import LIMIT, PROTOCOLS, T, Rig, make_rig  # noqa: E402

from mrm_common.errors import SafetyError  # noqa: E402
from mrm_common.signals import EffortCommand  # noqa: E402
from mrm_hw_bridge.protocol.cia402.statemachine import CW_ENABLE_OPERATION, CW_QUICK_STOP  # noqa: E402
from mrm_hw_bridge.protocol.codec import ModuleCodec  # noqa: E402

efforts = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-50, 50),
                    st.sampled_from([LIMIT, -LIMIT, 32.767, -32.768, 1e300, -1e300]))
command = st.tuples(st.integers(0, 3), efforts, st.sampled_from([0, 0, 0, -1, 1, -2, 7]))
step = st.tuples(st.lists(command, max_size=4), st.sampled_from(["", "", "", "", "enable", "estop", "clear", "disable"]))


def mrm_check(rig: Rig):
    """Asserts on one mrm command frame (decoded with the DBC codec)."""
    seen = ModuleCodec([1, 2], 16, accept=("command",))

    def check(msg: can.Message, latched: bool) -> None:
        v = seen.decode(msg)
        assert v is not None, "the bridge sent a malformed command frame"
        assert abs(v.values["TorqueSetpoint"]) <= LIMIT + 1e-9
        if latched:
            assert v.values["TorqueSetpoint"] == 0 and v.values["Enable"] == 0
    return check


def cia402_check(rig: Rig):
    """Asserts on one CiA 402 RPDO (controlword, target torque [‰ of rated])."""
    assert rig.master is not None
    bound = math.floor(LIMIT / rig.master.scaling[1].nm_per_permille)  # the limit on the ‰ grid (rounded to 0)

    def check(msg: can.Message, latched: bool) -> None:
        assert len(msg.data) == 4, "malformed RPDO"
        cw = int.from_bytes(msg.data[0:2], "little")
        pm = int.from_bytes(msg.data[2:4], "little", signed=True)
        assert abs(pm) <= bound, f"target torque {pm} ‰ beyond ±{bound} ‰"
        assert pm == 0 or cw == CW_ENABLE_OPERATION
        if latched:
            assert (cw, pm) == (CW_QUICK_STOP, 0) or cw != CW_ENABLE_OPERATION
    return check


CHECKS = {"mrm": mrm_check, "cia402": cia402_check}


@pytest.mark.parametrize("protocol", PROTOCOLS)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(seq=st.lists(step, min_size=1, max_size=35))
def test_no_command_frame_outside_the_limits(protocol, seq) -> None:
    rig = make_rig(protocol=protocol)
    check = CHECKS[protocol](rig)
    sent: list[can.Message] = []
    real_send = rig.bus.send

    def tap(msg, timeout=None):
        sent.append(msg)
        return real_send(msg, timeout)

    rig.bus.send = tap
    period = int(T * 1e9)
    for cmds, op in seq:
        if op == "enable":
            try:
                rig.core.set_enable(True)
            except SafetyError:
                pass
        elif op == "disable":
            rig.core.set_enable(False)
        elif op == "estop":
            rig.loop.estop()
        elif op == "clear":
            rig.core.set_estop(False)

        def controller(js, wr, cmds=cmds):
            return [EffortCommand(js.stamp_ns + dk * period, j, e) for j, e, dk in cmds]
        rig.loop.cycle(controller)
        latched = rig.sup.estop_latched
        for msg in sent:
            if 0x200 < msg.arbitration_id < 0x280:
                check(msg, latched)
        sent.clear()
        assert all(abs(t) <= LIMIT + 1e-9 for t in rig.emu.applied_torque)
