"""Decode a recorded CAN log (candump ``.log``, ``.asc``, ``.blf``) of a CiA 402 bus with canopen's object dictionary.

The PDO layout is the EDS's default mapping (``PdoMap.read(from_od=True)``), which for
``config/can/mrm_cia402.eds`` is what the bridge writes; for a vendor EDS with another default
pass the EDS the bridge's configuration corresponds to (a DCF). ``python -m
mrm_hw_bridge.protocol.cia402.log_decode OUT/can.log --nodes 1,2`` prints a summary and the first frames.
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import can
import canopen

from mrm_hw_bridge.protocol.bus_description import DEFAULT_EDS, eds_path as _eds_path
from mrm_hw_bridge.protocol.cia402 import objects as ob


@dataclass
class LoggedFrame:
    """One frame of the log, named by the object dictionary.

    Attributes:
        timestamp: log time [s].
        node: node id (0 for SYNC / NMT).
        kind: ``sync``, ``nmt``, ``rpdo1``, ``tpdo1``, ``tpdo2``, ``emcy``, ``heartbeat``, ``sdo_request``,
            ``sdo_response`` or ``other``.
        values: object name → raw value (PDOs), ``code``/``register`` (EMCY), ``state`` (heartbeat), ``counter`` (SYNC).
    """

    timestamp: float
    node: int
    kind: str
    values: dict[str, int] = field(default_factory=dict)


def decode_log(path: str | Path, node_ids: list[int], eds: str | Path | None = None) -> list[LoggedFrame]:
    """Every frame of the log decoded with canopen (PDO maps and variables from the EDS)."""
    eds_path = str(_eds_path(str(eds or DEFAULT_EDS)))
    net = canopen.Network()
    pdos: dict[int, tuple[int, str, canopen.pdo.PdoMap]] = {}
    for n in node_ids:
        node = net.add_node(n, eds_path)
        for kind, maps in (("rpdo", node.rpdo), ("tpdo", node.tpdo)):
            maps.read(from_od=True)
            for i, pdo in (maps.map or {}).items():
                if pdo.enabled and pdo.map:
                    pdos[pdo.cob_id] = (n, f"{kind}{i}", pdo)
    out = []
    for msg in can.LogReader(str(path)):
        if msg.is_error_frame:
            continue
        cid, data, t = msg.arbitration_id, bytes(msg.data), float(msg.timestamp)
        if cid in pdos:
            n, kind, pdo = pdos[cid]
            if len(data) * 8 == pdo.length:
                pdo.data = bytearray(data)
                out.append(LoggedFrame(t, n, kind, {v.name: int(v.raw) for v in pdo.map}))
                continue
        nid = cid & 0x7F
        base = cid - nid
        if cid == ob.SYNC_ID:
            out.append(LoggedFrame(t, 0, "sync", {"counter": data[0] if data else 0}))
        elif cid == 0:
            out.append(LoggedFrame(t, data[1] if len(data) > 1 else 0, "nmt", {"command": data[0] if data else 0}))
        elif base == ob.EMCY_BASE and len(data) == 8:
            out.append(LoggedFrame(t, nid, "emcy", {"code": data[0] | data[1] << 8, "register": data[2]}))
        elif base == ob.HEARTBEAT_BASE and len(data) == 1:
            out.append(LoggedFrame(t, nid, "heartbeat", {"state": data[0]}))
        elif base in (0x600, 0x580):
            out.append(LoggedFrame(t, nid, "sdo_request" if base == 0x600 else "sdo_response",
                                   {"index": data[1] | data[2] << 8 if len(data) > 2 else 0}))
        else:
            out.append(LoggedFrame(t, nid, "other"))
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--nodes", default="1,2", help="drive node ids, e.g. 1,2,3")
    ap.add_argument("--eds", default="", help=f"EDS (default {DEFAULT_EDS})")
    ap.add_argument("--show", type=int, default=12, help="frames to print")
    a = ap.parse_args(argv)
    frames = decode_log(a.log, [int(x) for x in a.nodes.split(",") if x.strip()], a.eds or None)
    print(dict(Counter(f.kind for f in frames)))
    for f in frames[:a.show]:
        print(f"{f.timestamp:.6f} node {f.node} {f.kind} {f.values}")


if __name__ == "__main__":
    main()
