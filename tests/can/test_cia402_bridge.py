"""CiA 402 over the in-process emulator: SDO mapping read back, closed loop, heartbeat loss, EMCY, estop, reboot."""

from __future__ import annotations

import canopen
import numpy as np
import pytest

from cia402_rig import FORCE_ID, LIMIT, T, make_rig
from harness import pd
from mrm_common.safety import DISABLED, ENABLED
from mrm_hw_bridge.protocol.cia402 import objects as ob
from mrm_hw_bridge.protocol.cia402.network import LockstepNetwork
from mrm_hw_bridge.protocol.cia402.statemachine import CW_QUICK_STOP, DriveState, state_from_statusword
from mrm_hw_bridge.protocol.dbc import ModuleState


def _rpdos(frames, node):
    return [f for f in frames if f.arbitration_id == ob.RPDO1_BASE + node]


def _cw_torque(frame):
    return int.from_bytes(frame.data[0:2], "little"), int.from_bytes(frame.data[2:4], "little", signed=True)


def test_pdo_mapping_reads_back_by_sdo() -> None:
    """A second, independent canopen client reads the drives' PDO configuration by SDO (canopen's own
    ``PdoMap.read``) and finds what the bridge wrote."""
    rig = make_rig()
    eds = str(rig.master.bus.eds)
    net = LockstepNetwork(rig.bus.send, rig.bus.recv)
    for n in (1, 2):
        node = net.add_node(n, eds)
        node.tpdo.read(from_od=False)
        node.rpdo.read(from_od=False)
        t1, t2, r1 = node.tpdo[1], node.tpdo[2], node.rpdo[1]
        assert (t1.cob_id, t1.trans_type, [v.index for v in t1.map]) == (0x180 + n, 1, [0x6041, 0x6064, 0x6077])
        assert (t2.cob_id, t2.trans_type, [v.index for v in t2.map]) == (0x280 + n, 1, [0x606C, 0x2110])
        assert (r1.cob_id, r1.trans_type, [v.index for v in r1.map]) == (0x200 + n, 255, [0x6040, 0x6071])
        assert int(node.sdo[0x6060].raw) == 10  # cyclic synchronous torque
        assert int(node.sdo[0x6072].raw) == rig.master.scaling[n].max_torque_permille


def test_a_changed_mapping_is_what_the_drive_sends() -> None:
    """The emulated drive sends what its dictionary holds: swap TPDO1's objects by SDO and the frame changes."""
    rig = make_rig(start=False)
    m = rig.master
    pdo = m.maps[1]["tpdo1"]
    pdo.clear()
    for index in (ob.POSITION_ACTUAL, ob.STATUSWORD, ob.TORQUE_ACTUAL):
        pdo.add_variable(index)
    rig.loop.open()
    assert m.read_mapping(1)["tpdo1"][2] == [ob.POSITION_ACTUAL, ob.STATUSWORD, ob.TORQUE_ACTUAL]
    rig.core.set_enable(True)
    for _ in range(5):
        q_before = rig.plant.q.copy()
        r = rig.loop.cycle(pd(np.zeros(2)))
    assert r.complete
    assert np.abs(r.js.position - q_before).max() <= 2 * np.pi / 2**19  # one encoder count


def test_closed_loop_tracks_and_commands_decode_with_the_eds() -> None:
    rig = make_rig()
    rig.core.set_enable(True)
    target = np.array([0.2, 0.25])
    unit = rig.master.scaling[1].nm_per_permille
    for _ in range(1500):
        r = rig.loop.cycle(pd(target))
        assert r.complete
        # the torque the drives apply is the supervisor's within one ‰ (rounded toward zero)
        assert np.all(np.abs(rig.emu.applied_torque - rig.core.last_output.effort) < unit)
    assert np.abs(rig.plant.q - target).max() < 2e-3
    assert [rig.master.drive_state[n] for n in (1, 2)] == [DriveState.OPERATION_ENABLED] * 2
    # the command frames decode with canopen's object dictionary of the EDS (the RPDO1 default mapping)
    od = canopen.import_od(str(rig.master.bus.eds), 1)
    node = canopen.Network().add_node(1, od)
    node.rpdo.read(from_od=True)
    rpdo = node.rpdo[1]
    rpdo.data = bytearray(_rpdos(r.commands, 1)[0].data)
    effort = rpdo["Target torque"].raw * rig.master.scaling[1].nm_per_permille
    assert rpdo["Controlword"].raw == 0x000F
    assert abs(effort - rig.core.last_output.effort[0]) < rig.master.scaling[1].nm_per_permille  # toward zero


def test_missed_heartbeat_puts_every_joint_in_the_safe_state_in_time() -> None:
    """Node 2's heartbeat stops (its TPDOs go on): within heartbeat_timeout_s + one period of its last
    heartbeat the supervisor is disabled and every RPDO says shutdown with zero torque."""
    rig = make_rig({"heartbeat_loss_at_cycle": {2: 300}})
    rig.core.set_enable(True)
    ctl = pd(np.array([0.2, 0.25]))
    timeout = rig.master.bus.heartbeat_timeout_s
    last_hb, safe_at = None, None
    for k in range(1200):
        r = rig.loop.cycle(ctl)
        hb = rig.master.heartbeat_at[2]
        last_hb = hb if hb is not None else last_hb
        torques = [_cw_torque(f) for f in r.commands]
        if safe_at is None and rig.core.supervisor.state == DISABLED:
            safe_at = rig.core.stamp() * 1e-9
            assert all(t == 0 and cw & 0x000F != 0x000F for cw, t in torques)
    assert safe_at is not None, "heartbeat loss not noticed"
    delay = safe_at - last_hb
    print(f"safe state {1e3 * delay:.1f} ms after the last heartbeat (consumer time {1e3 * timeout:.0f} ms)")
    assert timeout < delay <= timeout + 2 * T
    assert rig.core.modules[1].latch_reason == "heartbeat"
    assert np.all(rig.emu.applied_torque == 0.0)
    assert rig.core.diagnostics(rig.clock()).level == 2


def test_emcy_puts_every_joint_in_the_safe_state_in_the_same_cycle() -> None:
    rig = make_rig({"fault_at_cycle": {1: 200}, "fault_code": 0x4002})
    rig.core.set_enable(True)
    ctl = pd(np.array([0.2, 0.25]))
    for _ in range(200):
        rig.loop.cycle(ctl)
    assert rig.core.supervisor.state == ENABLED
    r = rig.loop.cycle(ctl)  # cycle 200: the EMCY comes with the SYNC answer
    assert rig.master.emcy_log and rig.master.emcy_log[-1][:2] == (1, 0x4210)
    assert rig.core.supervisor.state == DISABLED
    assert all(_cw_torque(f)[1] == 0 for f in r.commands)
    assert np.all(rig.emu.applied_torque == 0.0)  # node 2 switched off by the same cycle's RPDO
    assert rig.core.modules[0].latched and rig.core.modules[0].state == ModuleState.FAULT
    # enable: fault reset edge, then shutdown → switch on → enable operation
    rig.core.set_enable(True)
    for _ in range(6):
        rig.loop.cycle(ctl)
    assert rig.master.drive_state[1] == DriveState.OPERATION_ENABLED
    assert np.all(rig.emu.applied_torque != 0.0)


def test_estop_sends_quick_stop_at_once() -> None:
    rig = make_rig()
    rig.core.set_enable(True)
    for _ in range(20):
        rig.loop.cycle(pd(np.array([0.2, 0.25])))
    frames = rig.loop.estop()
    assert [_cw_torque(f) for f in frames] == [(CW_QUICK_STOP, 0)] * 2
    assert np.all(rig.emu.applied_torque == 0.0)  # before the next SYNC
    rig.loop.cycle(pd(np.array([0.2, 0.25])))
    assert all(rig.master.drive_state[n] in (DriveState.QUICK_STOP_ACTIVE, DriveState.SWITCH_ON_DISABLED,
                                             DriveState.READY_TO_SWITCH_ON) for n in (1, 2))


def test_reboot_is_latched_and_reconfigured_at_enable() -> None:
    rig = make_rig({"reset_at_cycle": {2: 100}})
    rig.core.set_enable(True)
    ctl = pd(np.array([0.2, 0.25]))
    for _ in range(130):
        rig.loop.cycle(ctl)
    m2 = rig.core.modules[1]
    assert m2.latched and m2.latch_reason == "reset"
    assert rig.drives.nodes[2].nmt.state == "PRE-OPERATIONAL"  # no PDOs until the bridge starts it again
    rig.core.set_enable(True)  # SDO configuration again (the reboot restored the EDS mapping), NMT start
    for _ in range(10):
        r = rig.loop.cycle(ctl)
    assert r.complete and rig.master.drive_state[2] == DriveState.OPERATION_ENABLED


def test_malformed_frames_are_rejected_and_counted() -> None:
    import can

    rig = make_rig()
    rig.core.set_enable(True)
    rig.loop.cycle(pd(np.zeros(2)))
    bad = [can.Message(arbitration_id=0x181, data=bytes(7), is_extended_id=False),            # short TPDO1
           can.Message(arbitration_id=0x181, data=bytes([0x49, 0, 0, 0, 0, 0, 0, 0]), is_extended_id=False),
           can.Message(arbitration_id=0x701, data=bytes([0x33]), is_extended_id=False),       # no NMT state
           can.Message(arbitration_id=0x081, data=bytes(3), is_extended_id=False),            # short EMCY
           can.Message(arbitration_id=0x123, data=bytes(2), is_extended_id=False)]
    for f in bad:
        assert rig.core.on_frame(f) is None
    rej = rig.master.stats.rejected
    assert (rej["dlc"], rej["out_of_range"], rej["unknown_id"]) == (2, 2, 1)
    assert state_from_statusword(0x0049) is None


@pytest.mark.parametrize("faults", [{"drop_rate": 0.05, "seed": 3}, {"corrupt_rate": 0.05, "seed": 4}])
def test_lossy_bus_is_counted_and_bounded(faults) -> None:
    """Dropped / corrupted TPDOs are held and counted; the loop stays bounded and no torque exceeds the limit."""
    rig = make_rig(faults, start=False)
    rig.master.nodes[1].sdo.MAX_RETRIES = rig.master.nodes[2].sdo.MAX_RETRIES = 10
    rig.emu.faults.config.drop_rate, saved = 0.0, rig.emu.faults.config.drop_rate  # clean start-up
    rig.loop.open()
    rig.emu.faults.config.drop_rate = saved
    rig.core.set_enable(True)
    target = np.array([0.2, 0.25])
    for _ in range(1000):
        r = rig.loop.cycle(pd(target))
        assert all(abs(_cw_torque(f)[1]) * rig.master.scaling[1].nm_per_permille <= LIMIT + 1e-9 for f in r.commands)
    assert rig.core.counters["lost_feedback"] > 0 or rig.master.stats.rejected
    assert np.abs(rig.plant.q - target).max() < 0.05


def test_one_diagnostics_status_per_module_with_its_hardware_id() -> None:
    from mrm_hw_bridge.bridge.diagnostics import module_diagnostics

    rig = make_rig({"fault_at_cycle": {2: 5}})
    rig.core.set_enable(True)
    for _ in range(8):
        rig.loop.cycle(pd(np.zeros(2)))
    parts = module_diagnostics(rig.core)
    assert [(p[0], p[3]) for p in parts] == [("joint_1", "cia402 node 1"), ("joint_2", "cia402 node 2")]
    assert parts[1][1] == 2 and "FAULT" in parts[1][2] and parts[1][4]["last_error"] == "OVER_TEMPERATURE"
    assert parts[0][1] == 1 and parts[0][4]["drive"].startswith("READY_TO_SWITCH_ON")  # safe state: shut down, WARN


def test_candump_log_decodes_with_the_canopen_object_dictionary(tmp_path) -> None:
    from mrm_hw_bridge.protocol.cia402.log_decode import decode_log

    log = tmp_path / "can.log"
    rig = make_rig(log_path=str(log))
    rig.core.set_enable(True)
    qs = []
    for _ in range(50):
        q = rig.plant.q.copy()
        rig.loop.cycle(pd(np.array([0.2, 0.25])))
        qs.append(q)
    rig.bus.shutdown()
    frames = decode_log(log, [1, 2], rig.master.bus.eds)
    kinds = {f.kind for f in frames}
    assert {"sync", "nmt", "sdo_request", "sdo_response", "rpdo1", "tpdo1", "tpdo2", "heartbeat"} <= kinds
    tpdo1 = [f for f in frames if f.kind == "tpdo1" and f.node == 1]
    assert len(tpdo1) == 50
    res = 2 * np.pi / 2**19
    got = np.array([f.values["Position actual value"] * res for f in tpdo1])
    assert np.abs(got - np.array(qs)[:, 0]).max() <= res
    assert all(state_from_statusword(f.values["Statusword"]) is not None for f in tpdo1)
    assert all(f.values["Controlword"] in (0x0F, 0x06, 0x07) for f in frames if f.kind == "rpdo1")
