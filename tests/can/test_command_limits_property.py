"""Property: whatever the players send (NaN, inf, huge, stale, future, wrong joint), no command frame on the
bus is outside the limits, and while estop is latched every frame is torque off."""

from __future__ import annotations

import sys
from pathlib import Path

import can
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))
from harness import LIMIT, T, make_rig  # noqa: E402

from mrm_common.errors import SafetyError  # noqa: E402
from mrm_common.signals import EffortCommand  # noqa: E402
from mrm_hw_bridge.protocol.codec import ModuleCodec  # noqa: E402

efforts = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-50, 50),
                    st.sampled_from([LIMIT, -LIMIT, 32.767, -32.768, 1e300]))
command = st.tuples(st.integers(0, 3), efforts, st.sampled_from([0, 0, 0, -1, 1, -2, 7]))
step = st.tuples(st.lists(command, max_size=4), st.sampled_from(["", "", "", "", "enable", "estop", "clear", "disable"]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(step, min_size=1, max_size=40))
def test_no_command_frame_outside_the_limits(seq) -> None:
    rig = make_rig()
    seen = ModuleCodec([1, 2], 16, accept=("command",))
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
                v = seen.decode(msg)
                assert v is not None, "the bridge sent a malformed command frame"
                assert abs(v.values["TorqueSetpoint"]) <= LIMIT + 1e-9
                if latched:
                    assert v.values["TorqueSetpoint"] == 0 and v.values["Enable"] == 0
        sent.clear()
        assert abs(rig.emu.applied_torque).max() <= LIMIT + 1e-9
