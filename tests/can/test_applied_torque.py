"""The torque the bridge believes the modules apply (``BridgeProtocol.applied_torque`` of its own command
frames, ``CanBridgeCore.applied_effort``: the estimated force's τ_s jump correction) against the torque the
emulated modules and CiA 402 drives really hold (``ModuleEmulator.applied_torque``), bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from harness import LIMIT, make_rig, pd

from mrm_common.signals import EffortCommand
from mrm_control.wrench_source import SensorWrench


@pytest.mark.parametrize("protocol", ["mrm", "cia402"])
def test_the_bridge_knows_the_torque_each_module_applies(protocol) -> None:
    rig = make_rig(protocol=protocol)
    rig.core.wrench_source = SensorWrench()  # any wrench source: the bridge then notes what its frames carry
    r = rig.loop.cycle(pd(np.array([0.2, 0.25])))  # disabled: every frame off
    assert r.complete and np.array_equal(rig.core.applied_effort, np.zeros(2))
    rig.core.set_enable(True)
    seen_nonzero = 0
    for k in range(400):
        target = np.array([0.2, 0.25]) + 0.05 * np.sin(0.05 * k)
        r = rig.loop.cycle(pd(target, kp=60.0))
        assert r.complete
        np.testing.assert_array_equal(rig.core.applied_effort, rig.emu.applied_torque)
        seen_nonzero += bool(np.any(rig.core.applied_effort != 0.0))
    assert seen_nonzero > 300  # the modules were commanded, not only switched off
    # a quantum apart from the supervisor's decision: the wire's, not a copy of the decision
    assert np.abs(rig.core.applied_effort - rig.core.last_output.effort).max() < 5e-3


def test_beyond_the_limit_the_module_applies_the_clipped_command() -> None:
    rig = make_rig()
    rig.core.wrench_source = SensorWrench()
    rig.core.set_enable(True)
    for _ in range(5):
        r = rig.loop.cycle(lambda js, wr: [EffortCommand(js.stamp_ns, i + 1, 10 * LIMIT) for i in range(2)])
        assert r.complete
    np.testing.assert_array_equal(rig.core.applied_effort, rig.emu.applied_torque)
    assert np.all(rig.core.applied_effort <= LIMIT)


def test_estop_frames_switch_the_applied_torque_off() -> None:
    rig = make_rig()
    rig.core.wrench_source = SensorWrench()
    rig.core.set_enable(True)
    for _ in range(20):
        rig.loop.cycle(pd(np.array([0.3, -0.3]), kp=60.0))
    assert np.any(rig.core.applied_effort != 0.0)
    rig.core.off_frames()
    assert np.array_equal(rig.core.applied_effort, np.zeros(2))
