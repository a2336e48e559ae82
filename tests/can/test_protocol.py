"""The module DBC and codec: layout vs can_scaling, round trips at range ends, rejection of malformed frames."""

from __future__ import annotations

import math

import can
import pytest

from mrm_common import can_scaling as cs
from mrm_common.errors import ProtocolError
from mrm_hw_bridge.protocol import dbc
from mrm_hw_bridge.protocol.codec import ModuleCodec
from mrm_hw_bridge.protocol.counters import RollingCounter

SCALED = {
    ("ModuleFeedback", "Position"): cs.POSITION,
    ("ModuleFeedback", "Velocity"): cs.VELOCITY,
    ("ModuleFeedback", "JointTorque"): cs.JOINT_TORQUE,
    ("ModuleCommand", "TorqueSetpoint"): cs.EFFORT_COMMAND,
    ("ForceSensor", "ForceX"): cs.FORCE,
    ("ForceSensor", "ForceY"): cs.FORCE,
    ("ForceSensor", "ForceZ"): cs.FORCE,
}
MODULES = [3, 5, 9]
FORCE = 20


@pytest.fixture()
def pair() -> tuple[ModuleCodec, ModuleCodec]:
    return ModuleCodec(MODULES, FORCE), ModuleCodec(MODULES, FORCE)


def test_shipped_dbc_is_the_generated_one_and_classic_can() -> None:
    shipped = dbc.load_database()
    built = dbc.build_database()
    assert shipped.as_dbc_string() == built.as_dbc_string()
    for m in shipped.messages:
        assert m.length <= 8 and not m.is_extended_frame and not m.is_fd
        assert sum(s.length for s in m.signals) <= 8 * m.length


def test_dbc_agrees_with_can_scaling() -> None:
    db = dbc.load_database()
    for (msg, sig), (res, lo, hi) in SCALED.items():
        s = db.get_message_by_name(msg).get_signal_by_name(sig)
        assert s.scale == pytest.approx(res, rel=1e-12)
        assert s.minimum == pytest.approx(lo, abs=res / 100) and s.maximum == pytest.approx(hi, abs=res / 100)
        # the range is exactly what the signed raw field can hold at that resolution
        assert s.is_signed
        assert lo == pytest.approx(-(2 ** (s.length - 1)) * res) and hi == pytest.approx((2 ** (s.length - 1) - 1) * res)
    assert cs.EFFORT_COMMAND[0] <= 1e-3 and cs.EFFORT_COMMAND[1] <= -32.0 and cs.EFFORT_COMMAND[2] >= 32.0


def _raw_signed(data: bytes, start: int, length: int) -> int:
    """Independent little-endian bit extraction (no cantools)."""
    v = (int.from_bytes(data, "little") >> start) & ((1 << length) - 1)
    return v - (1 << length) if v >> (length - 1) else v


@pytest.mark.parametrize("end", ["min", "max", "min+res", "max-res", "zero"])
def test_every_frame_round_trips_at_its_range_ends(pair, end) -> None:
    tx, rx = pair
    db = tx.db
    for tmpl in db.messages:
        kind = {"Sync": "sync", "ModuleFeedback": "feedback", "ModuleCommand": "command", "ForceSensor": "force",
                "Heartbeat": "heartbeat", "ErrorReport": "error"}[tmpl.name]
        node = FORCE if kind == "force" else MODULES[1]
        values = {}
        for s in tmpl.signals:
            res = s.scale
            values[s.name] = {"min": s.minimum, "max": s.maximum, "min+res": s.minimum + res,
                              "max-res": s.maximum - res, "zero": 0}[end]
            if s.choices is None and s.scale == 1:
                values[s.name] = int(round(values[s.name]))
        if kind == "error":
            values["ErrorCode"] = int(dbc.ErrorCode.COMMAND_TIMEOUT)
        msg = tx.encode(kind, node, values)
        assert msg.arbitration_id == tmpl.frame_id + (0 if kind == "sync" else node)
        assert msg.dlc == tmpl.length
        got = rx.decode(msg)
        assert got is not None and got.kind == kind and got.node == (0 if kind == "sync" else node)
        for s in tmpl.signals:
            assert got.values[s.name] == pytest.approx(values[s.name], abs=s.scale * 0.5 + 1e-12), (tmpl.name, s.name)
            raw = _raw_signed(bytes(msg.data), s.start, s.length) if s.is_signed else \
                (int.from_bytes(bytes(msg.data), "little") >> s.start) & ((1 << s.length) - 1)
            assert raw * s.scale == pytest.approx(values[s.name], abs=s.scale * 0.5 + 1e-12)


def test_resolution_is_the_stated_one(pair) -> None:
    tx, rx = pair
    for i, torque in enumerate((0.0004, 0.0006, -0.0016, 31.9994, 12.3456)):
        got = rx.decode(tx.command(MODULES[0], torque, True, dbc.Mode.TORQUE, counter=i, cycle=0))
        assert got.values["TorqueSetpoint"] == pytest.approx(cs.quantise(torque, cs.EFFORT_COMMAND), abs=1e-9)
        assert abs(got.values["TorqueSetpoint"] - torque) <= 0.5e-3 + 1e-12


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 32.768, -32.769, 1e6])
def test_encoding_refuses_non_finite_and_out_of_range(pair, bad) -> None:
    tx, _ = pair
    with pytest.raises(ProtocolError, match="TorqueSetpoint"):
        tx.command(MODULES[0], bad, True, dbc.Mode.TORQUE, 0, 0)


def _feedback(codec: ModuleCodec, node: int, counter: int, state: int = 2) -> can.Message:
    return codec.encode("feedback", node, {"Position": 0.1, "Velocity": 0.2, "JointTorque": 0.3,
                                           "State": state, "Counter": counter})


def test_malformed_frames_are_rejected_and_counted(pair) -> None:
    tx, rx = pair
    good = _feedback(tx, 3, 0)
    assert rx.decode(good) is not None
    short = can.Message(arbitration_id=good.arbitration_id, data=bytes(good.data[:7]), is_extended_id=False)
    assert rx.decode(short) is None
    assert rx.decode(can.Message(arbitration_id=0x181 + 100, data=bytes(8), is_extended_id=False)) is None
    assert rx.decode(can.Message(arbitration_id=good.arbitration_id, data=bytes(good.data), is_extended_id=True)) is None
    assert rx.decode(can.Message(is_error_frame=True)) is None
    # undefined state 7 (a valid bit pattern, an out-of-range value)
    data = bytearray(_feedback(tx, 3, 1).data)
    data[7] = (data[7] & 0xF0) | 7
    assert rx.decode(can.Message(arbitration_id=good.arbitration_id, data=bytes(data), is_extended_id=False)) is None
    # reserved command mode 3
    cmd = bytearray(tx.command(3, 1.0, True, dbc.Mode.TORQUE, 0, 0).data)
    cmd[2] |= 0b110
    assert rx.decode(can.Message(arbitration_id=0x203, data=bytes(cmd), is_extended_id=False)) is None
    # repeated and stale counters
    assert rx.decode(good) is None  # counter 0 again: repeated
    assert rx.decode(_feedback(tx, 3, 1)) is not None
    assert rx.decode(_feedback(tx, 3, 15)) is None  # behind: stale
    r = rx.stats.rejected
    assert (r["dlc"], r["unknown_id"], r["extended"], r["error_frame"], r["out_of_range"],
            r["repeated_counter"], r["stale_counter"]) == (1, 1, 1, 1, 2, 1, 1)
    assert rx.stats.summary()["malformed_frames"] == 8
    # a counter gap is accepted and counted as lost frames
    got = rx.decode(_feedback(tx, 3, 5))
    assert got is not None and got.lost == 3 and rx.stats.lost["feedback"] == 3


def test_a_receiver_only_accepts_its_kinds() -> None:
    tx = ModuleCodec(MODULES, FORCE)
    module_side = ModuleCodec(MODULES, FORCE, accept=("sync", "command"))
    assert module_side.decode(_feedback(tx, 3, 0)) is None
    assert module_side.stats.rejected["unknown_id"] == 1
    assert module_side.decode(tx.sync(70000)).values["SyncCounter"] == 70000 % 65536


def test_rolling_counter_wraps_and_classifies() -> None:
    rc = RollingCounter()
    seen = [rc.check(c % 16).reason for c in range(14, 40)]
    assert seen[0] == "first" and set(seen[1:]) == {"ok"}
    assert rc.check(39 % 16).reason == "repeated"
    assert rc.check((39 + 8) % 16).lost == 7
    assert rc.check((47 + 9) % 16).reason == "stale"


def test_node_ids_are_validated() -> None:
    from mrm_common.errors import ConfigError
    with pytest.raises(ConfigError, match="node"):
        ModuleCodec([1, 1])
    with pytest.raises(ConfigError, match="128"):
        ModuleCodec([1, 128])
    with pytest.raises(ConfigError, match="unique"):
        ModuleCodec([1, 2], force_id=2)


def test_concrete_database_decodes_bus_ids() -> None:
    tx = ModuleCodec(MODULES, FORCE)
    full = dbc.concrete_database(MODULES, FORCE)
    msg = _feedback(tx, 9, 4)
    assert full.get_message_by_frame_id(msg.arbitration_id).name == "ModuleFeedback_9"
    assert full.decode_message(msg.arbitration_id, bytes(msg.data))["Position"] == pytest.approx(0.1)
