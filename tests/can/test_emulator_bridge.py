"""Bridge core ↔ emulated modules in one process (python-can backend, simulated clock)."""

from __future__ import annotations

import sys
from pathlib import Path

import can
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from harness import LIMIT, T, make_rig, pd  # noqa: E402

from mrm_common.errors import SafetyError  # noqa: E402
from mrm_hw_bridge.protocol.codec import ModuleCodec  # noqa: E402
from mrm_hw_bridge.protocol.dbc import Mode, ModuleState  # noqa: E402

TARGET = np.array([0.3, 0.1])


def _decode_commands(frames: list[can.Message]) -> list[dict]:
    c = ModuleCodec([1, 2], 16, accept=("command",))
    return [c.decode(f).values for f in frames]


def run(rig, cycles: int, controller=None):
    return [rig.loop.cycle(controller) for _ in range(cycles)]


def test_starts_disabled_then_tracks_after_enable() -> None:
    rig = make_rig()
    res = run(rig, 20, pd(TARGET))
    assert all(v["Enable"] == 0 and v["TorqueSetpoint"] == 0 for r in res for v in _decode_commands(r.commands))
    assert np.all(rig.emu.applied_torque == 0)
    rig.core.set_enable(True)
    res = run(rig, 1500, pd(TARGET))
    assert all(r.complete for r in res)
    assert np.all(np.abs(rig.plant.q - TARGET) < 2e-3)
    # what the plant got equals the quantised command the bridge computed
    last = _decode_commands(res[-1].commands)
    assert np.allclose(rig.emu.applied_torque, [v["TorqueSetpoint"] for v in last], atol=1e-12)
    assert rig.emu.states == [ModuleState.ENABLED] * 2
    # joint_states carry the DBC resolution of the plant's measurement
    js = res[-1].js
    assert np.all(np.abs(js.position - rig.plant.q) < 0.01)
    d = rig.core.diagnostics(rig.clock())
    assert d.level == 0, d.message
    assert 0.3 < float(d.values["bus_load"]) < 0.9  # 2 modules + force at 1 kHz, 1 Mbit/s


def test_estop_turns_torque_off_in_the_next_cycle() -> None:
    rig = make_rig()
    rig.core.set_enable(True)
    run(rig, 50, pd(TARGET + 1.0))
    assert np.all(rig.emu.applied_torque != 0)
    off = rig.loop.estop()
    assert all(v["Enable"] == 0 and v["Mode"] == Mode.OFF and v["TorqueSetpoint"] == 0 for v in _decode_commands(off))
    assert np.all(rig.emu.applied_torque == 0)  # before the next SYNC
    nxt = run(rig, 3, pd(TARGET + 1.0))
    assert all(v["TorqueSetpoint"] == 0 for r in nxt for v in _decode_commands(r.commands))
    with pytest.raises(SafetyError):
        rig.core.set_enable(True)
    assert rig.core.diagnostics(rig.clock()).level == 2


def test_module_reset_is_noticed_within_3_cycles_and_needs_enable() -> None:
    rig = make_rig({"reset_at_cycle": {2: 300}})
    rig.core.set_enable(True)
    run(rig, 300, pd(TARGET))  # cycles 0..299
    m2 = rig.core.modules[1]
    assert not m2.latched
    noticed = None
    for _ in range(3):
        r = rig.loop.cycle(pd(TARGET))
        if m2.latched and noticed is None:
            noticed = rig.core.cycle - 300
            print(f"module reset at cycle 300 noticed after {noticed} cycles ({m2.latch_reason})")
    assert noticed is not None and noticed <= 3 and m2.latch_reason == "reset"
    run(rig, 20, pd(TARGET))
    cmds = _decode_commands(rig.loop.cycle(pd(TARGET)).commands)
    assert cmds[1]["Enable"] == 0 and cmds[0]["Enable"] == 1
    assert rig.emu.states[1] == ModuleState.READY and rig.emu.applied_torque[1] == 0
    assert rig.core.diagnostics(rig.clock()).level == 2
    rig.core.set_enable(True)
    run(rig, 3, pd(TARGET))
    assert rig.emu.states == [ModuleState.ENABLED] * 2


def test_bus_off_goes_safe_with_error_and_stays_disabled() -> None:
    rig = make_rig({"bus_off_at_cycle": 100, "bus_off_s": 0.03})
    rig.core.set_enable(True)
    run(rig, 102, pd(TARGET))
    assert rig.core.bus_off and rig.core.counters["error_frames"] >= 1
    d = rig.core.diagnostics(rig.clock())
    assert d.level == 2 and d.message == "bus-off"
    assert np.all(rig.emu.applied_torque == 0)
    assert rig.sup.state == "disabled"
    run(rig, 60, pd(TARGET))  # the bus recovers after 30 ms
    assert not rig.core.bus_off
    assert all(v["Enable"] == 0 for v in _decode_commands(rig.loop.cycle(pd(TARGET)).commands))
    assert np.all(rig.emu.applied_torque == 0)
    rig.core.set_enable(True)
    run(rig, 3, pd(TARGET))
    assert rig.emu.states == [ModuleState.ENABLED] * 2


def test_five_percent_drop_stays_bounded_and_counts_losses() -> None:
    rig = make_rig({"drop_rate": 0.05, "seed": 3})
    rig.core.set_enable(True)
    res = run(rig, 2000, pd(TARGET))
    err = np.abs(np.array([r.js.position for r in res[1000:]]) - TARGET)
    print(f"5 % drop: max |e| {err.max():.2e} rad over the last 1 s, lost feedback {rig.core.counters['lost_feedback']}, "
          f"codec lost {dict(rig.core.codec.stats.lost)}, emulator dropped in/out "
          f"{rig.emu.faults.dropped_in}/{rig.emu.faults.dropped_out}")
    assert err.max() < 0.01
    assert rig.core.counters["lost_feedback"] > 50 and sum(rig.core.codec.stats.lost.values()) > 50
    assert rig.emu.faults.dropped_in > 50
    for r in res:
        assert all(abs(v["TorqueSetpoint"]) <= LIMIT for v in _decode_commands(r.commands))
    assert not any(m.latched for m in rig.core.modules)


def test_dead_bridge_modules_go_torque_off_within_their_timeout() -> None:
    rig = make_rig(timeout_s=0.02)
    rig.core.set_enable(True)
    run(rig, 100, pd(TARGET + 0.5))
    assert np.all(rig.emu.applied_torque != 0)
    last_cmd = rig.clock()
    for _ in range(40):  # the bridge is gone: no SYNC, no commands; the modules' timers keep running
        rig.clock.advance(0.001)
        rig.bus.recv(0)
    trips = rig.emu.timeouts
    assert len(trips) == 2 and np.all(rig.emu.applied_torque == 0)
    for node, cmd_s, off_s in trips:
        print(f"node {node}: torque off {1e3 * (off_s - cmd_s):.1f} ms after the last command (timeout 20 ms)")
        assert off_s - cmd_s <= 0.02 + 0.0011 and off_s - last_cmd <= 0.021


def test_corrupted_unknown_and_delayed_frames_are_counted() -> None:
    rig = make_rig({"corrupt_rate": 0.05, "unknown_rate": 0.1, "seed": 1})
    rig.core.set_enable(True)
    run(rig, 400, pd(TARGET))
    rej = rig.core.codec.stats.rejected
    print("rejected by the bridge:", dict(rej))
    assert rej["unknown_id"] > 10 and rej["dlc"] > 0 and rej["out_of_range"] > 0 and rej["repeated_counter"] > 0
    assert rig.core.diagnostics(rig.clock()).values["malformed_frames"] == str(sum(rej.values()))
    late = make_rig({"delay_s": 0.0012})
    late.core.set_enable(True)
    run(late, 50, pd(TARGET))
    assert late.core.counters["late_feedback"] > 40


def test_fault_latches_until_enable_then_fault_reset() -> None:
    rig = make_rig()
    rig.core.set_enable(True)
    run(rig, 20, pd(TARGET))
    q0 = rig.plant.q.copy()
    rig.plant.dq[0] = np.nan  # encoder/velocity garbage → module 1 FAULT
    run(rig, 3, pd(TARGET))
    m1 = rig.core.modules[0]
    assert rig.emu.states[0] == ModuleState.FAULT and m1.latched and m1.latch_reason == "fault"
    rig.plant.q[:], rig.plant.dq[:] = q0, 0.0
    rig.core.set_enable(True)
    cmds = _decode_commands(rig.loop.cycle(pd(TARGET)).commands)
    assert cmds[0]["Mode"] == Mode.FAULT_RESET
    run(rig, 3, pd(TARGET))
    assert rig.emu.states == [ModuleState.ENABLED] * 2


def test_can_log_replays_with_python_can(tmp_path) -> None:
    log = tmp_path / "bus.log"
    rig = make_rig(log_path=str(log))
    rig.core.set_enable(True)
    run(rig, 30, pd(TARGET))
    rig.bus.shutdown()
    frames = list(can.LogReader(str(log)))
    assert len(frames) >= 30 * 6
    ids = {f.arbitration_id for f in frames}
    assert {0x010, 0x181, 0x182, 0x201, 0x202, 0x290} <= ids



def test_python_can_entry_point() -> None:
    """can.Bus(interface="mrm_emulator") once the environment has the package's can.interface entry points."""
    if "mrm_emulator" not in can.interfaces.BACKENDS:
        pytest.skip("mrm_hw_bridge's can.interface entry points not installed yet (re-sync the venv)")
    bus = can.Bus(interface="mrm_emulator", scenario="nominal", module_ids=[1, 2], force_id=16)
    try:
        codec = ModuleCodec([1, 2], 16)
        bus.send(codec.sync(0))
        got = [bus.recv(0.5) for _ in range(3)]
        assert {m.arbitration_id for m in got if m is not None} >= {0x181, 0x182}
    finally:
        bus.shutdown()


def test_open_bus_falls_back_to_the_classes() -> None:
    from mrm_hw_bridge.transport import open_bus

    bus = open_bus("mrm_loopback", "127.0.0.1:47990", index=0, size=2)
    peer = open_bus("mrm_loopback", "127.0.0.1:47990", index=1, size=2)
    try:
        bus.send(can.Message(arbitration_id=0x123, data=b"\x01\x02", is_extended_id=False))
        m = peer.recv(1.0)
        assert m is not None and m.arbitration_id == 0x123 and bytes(m.data) == b"\x01\x02"
    finally:
        bus.shutdown()
        peer.shutdown()
    from mrm_common.errors import ConfigError
    with pytest.raises(ConfigError, match="loopback"):
        open_bus("mrm_loopback", "10.0.0.1:47990", index=0, size=2)


def test_boot_heartbeats_before_the_run_do_not_latch() -> None:
    """Modules powered long before the bridge starts repeat BOOT heartbeats: that is no reset."""
    rig = make_rig()
    for _ in range(3):  # heartbeats only, no SYNC yet
        rig.clock.advance(0.1)
        rig.loop.drain()
    assert all(m.state == ModuleState.BOOT and not m.latched for m in rig.core.modules)
    rig.core.set_enable(True)
    run(rig, 5, pd(TARGET))
    assert rig.emu.states == [ModuleState.ENABLED] * 2 and not any(m.latched for m in rig.core.modules)


def test_module_side_sees_every_command_in_order() -> None:
    """Each module's command stream has its own counter: no false losses, repeats or stale frames there."""
    rig = make_rig(n=7)
    rig.core.set_enable(True)
    run(rig, 50, pd(np.zeros(7)))
    rig.loop.estop()
    run(rig, 5, pd(np.zeros(7)))
    st = rig.emu.codec.stats
    assert st.rx["command"] == 7 * 56 and st.lost["command"] == 0 and not st.rejected


def test_feedback_after_the_sample_is_late_not_fresh() -> None:
    """A cycle's feedback that comes after its sample was published is counted late and not used as fresh."""
    rig = make_rig()
    rig.core.set_enable(True)
    run(rig, 3, pd(TARGET))
    core = rig.core
    rig.bus.send(core.begin_cycle())
    frames = []
    while (m := rig.bus.recv(0)) is not None:
        frames.append(m)
    core.sample()  # published before the frames were handled
    for f in frames:
        core.on_frame(f)
    assert core.counters["late_feedback"] == 2 and core.counters["late_force"] == 1
    assert not core.sample_complete()
    rig.bus.send(core.begin_cycle())
    assert core.counters["lost_feedback"] == 2
