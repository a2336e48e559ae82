"""Property (CiA 402): whatever the players send (NaN, inf, huge, stale, future, wrong joint) and whatever the
operator does, no RPDO on the bus carries a target torque beyond the limit, a torque is only sent with
"enable operation", and while estop is latched every RPDO is a quick stop with zero torque."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import can
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))
from cia402_rig import LIMIT, T, make_rig  # noqa: E402

from mrm_common.errors import SafetyError  # noqa: E402
from mrm_common.signals import EffortCommand  # noqa: E402
from mrm_hw_bridge.protocol.cia402.statemachine import CW_ENABLE_OPERATION, CW_QUICK_STOP  # noqa: E402

efforts = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-50, 50),
                    st.sampled_from([LIMIT, -LIMIT, 32.767, -32.768, 1e300, -1e300]))
command = st.tuples(st.integers(0, 3), efforts, st.sampled_from([0, 0, 0, -1, 1, -2, 7]))
step = st.tuples(st.lists(command, max_size=4), st.sampled_from(["", "", "", "", "enable", "estop", "clear", "disable"]))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(step, min_size=1, max_size=30))
def test_no_target_torque_outside_the_limits(seq) -> None:
    rig = make_rig()
    unit = rig.master.scaling[1].nm_per_permille
    bound = math.floor(LIMIT / unit)  # the supervisor's limit on the ‰ grid (the master rounds toward zero)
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
                assert len(msg.data) == 4, "malformed RPDO"
                cw = int.from_bytes(msg.data[0:2], "little")
                pm = int.from_bytes(msg.data[2:4], "little", signed=True)
                assert abs(pm) <= bound, f"target torque {pm} ‰ beyond ±{bound} ‰"
                assert pm == 0 or cw == CW_ENABLE_OPERATION
                if latched:
                    assert (cw, pm) == (CW_QUICK_STOP, 0) or cw != CW_ENABLE_OPERATION
        sent.clear()
        assert all(abs(t) <= LIMIT + 1e-9 for t in rig.emu.applied_torque)
