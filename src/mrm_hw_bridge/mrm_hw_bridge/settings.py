"""Parameters of ``can_bridge`` and ``module_emulator`` (ROS-free): field tables, validation, helpers.

The nodes declare the graph's common parameters (``scenario``, ``robot``, ``controller``,
``seed``, ``duration``, ``lockstep``, ``diagnostics_period_s``: ``mrm_common.ros.run_params``)
plus the fields here, each with its description and range; a bad value is a
:class:`~mrm_common.errors.ParameterError` naming the parameter and the allowed range, so
the node stops at start-up. :func:`validate` does the same without ROS (tests, benches).
"""

from __future__ import annotations

from typing import Any

import yaml

from mrm_common.errors import ParameterError
from mrm_common.bridge_run import RUN_FIELDS as RUN_FIELDS_OF_BRIDGE
from mrm_common.schema import Field
from mrm_common.schema import validate as _validate

BUS_FIELDS: dict[str, Field] = {
    "interface": Field("str", default="mrm_loopback", doc="python-can interface: socketcan, pcan, kvaser, slcan, "
                       "udp_multicast, remote, virtual, mrm_loopback, mrm_emulator, ..."),
    "channel": Field("str", default="127.0.0.1:47500", doc="python-can channel (can0, PCAN_USBBUS1, 127.0.0.1:47500)"),
    "bitrate": Field("int", default=1_000_000, low=10_000, high=1_000_000, doc="nominal bitrate [bit/s], classic CAN"),
    "interface_args": Field("str", default="", doc="extra python-can keyword arguments: 'key=value, key=value' "
                            "(e.g. 'index=1, size=2') or a YAML mapping string"),
    "module_ids": Field("str", default="", doc="CAN node ids of the modules in joint order, e.g. '1, 2, 3' "
                        "('' = 1..n)"),
    "force_node_id": Field("int", default=16, low=0, high=127, doc="CAN node id of the handle force sensor (0 = none)"),
    "rate_hz": Field("float", default=0.0, low=0.0, high=10_000.0, doc="control rate [Hz] (0 = the scenario's)"),
    "protocol": Field("str", default="", choices=("", "mrm", "cia402"),
                      doc="module protocol: mrm or cia402 ('' = the robot description's can.protocol, default mrm)"),
    "eds": Field("str", default="", doc="CiA 402: the modules' EDS file ('' = the robot description's can.eds)"),
}

BRIDGE_FIELDS: dict[str, Field] = {
    **BUS_FIELDS,
    **RUN_FIELDS_OF_BRIDGE,
    "lockstep_feedback_wait_s": Field("float", default=0.0, low=0.0, high=3600.0,
                                      doc="lockstep: wait this long for a cycle's feedback before it counts as lost, "
                                      "then 20 ms for the rest of the burst [s]; 0 = lockstep_timeout_s (deterministic)",
                               runtime=True),
    "feedback_deadline": Field("float", default=0.5, low=0.05, high=0.95,
                               doc="real time: wait for a cycle's feedback at most this fraction of T",
                               runtime=True),
    "feedback_loss_cycles": Field("int", default=10, low=1, high=10_000,
                                  doc="cycles without a module's feedback before it counts as lost"),
    "can_log": Field("str", default="", doc="write the bus as a python-can log (.asc, .blf, .log); '' = off"),
    "run_until_stopped": Field("bool", default=False, doc="real modules: run until stopped (Ctrl-C / SIGTERM), "
                               "not for the scenario's duration"),
}

EMULATOR_FIELDS: dict[str, Field] = {
    **BUS_FIELDS,
    "command_timeout_s": Field("float", default=0.02, low=0.001, high=60.0,
                               doc="module-side command timeout [s]: no valid command → torque off"),
    "stale_cycles": Field("int", default=2, low=1, high=100, doc="commands for a cycle this many SYNCs old are ignored"),
    "heartbeat_period_s": Field("float", default=0.1, low=0.01, high=10.0, doc="heartbeat period [s]"),
    "fault_drop_rate": Field("float", default=0.0, low=0.0, high=1.0, doc="fraction of frames lost, each direction"),
    "fault_delay_s": Field("float", default=0.0, low=0.0, high=10.0, doc="extra latency of every module frame [s]"),
    "fault_corrupt_rate": Field("float", default=0.0, low=0.0, high=1.0, doc="fraction of feedback/force frames corrupted"),
    "fault_unknown_rate": Field("float", default=0.0, low=0.0, high=1.0,
                                doc="probability per cycle of a frame with an unknown id"),
    "fault_reset_node": Field("int", default=0, low=0, high=127, doc="node id that reboots at fault_reset_cycle (0 = none)"),
    "fault_reset_cycle": Field("int", default=0, low=0, high=2**31 - 1, doc="SYNC cycle of the injected module reset"),
    "fault_bus_off_cycle": Field("int", default=-1, low=-1, high=2**31 - 1,
                                 doc="SYNC cycle at which the bus goes off (-1 = never)"),
    "fault_bus_off_s": Field("float", default=0.05, low=0.0, high=10.0, doc="bus-off duration [s]"),
    "fault_fault_node": Field("int", default=0, low=0, high=127,
                              doc="node id that enters FAULT (error report / CiA 402 EMCY) at fault_fault_cycle (0 = none)"),
    "fault_fault_cycle": Field("int", default=0, low=0, high=2**31 - 1, doc="SYNC cycle of the injected module fault"),
    "fault_heartbeat_loss_node": Field("int", default=0, low=0, high=127,
                                       doc="node id whose heartbeat stops at fault_heartbeat_loss_cycle (0 = none)"),
    "fault_heartbeat_loss_cycle": Field("int", default=0, low=0, high=2**31 - 1,
                                        doc="SYNC cycle from which that node sends no heartbeat"),
    "fault_seed": Field("int", default=0, low=0, high=2**31 - 1, doc="seed of the fault generator"),
}

RUN_FIELDS: dict[str, Field] = {
    "scenario": Field("str", default="nominal", doc="scenario YAML path, or a name under config/scenarios/"),
    "lockstep": Field("bool", default=False, doc="lockstep SYNC"),
}
"""The common graph parameters this package reads (declared by ``mrm_common.ros.run_params`` in the nodes)."""


def _err(key: str, msg: str) -> ParameterError:
    return ParameterError(key, msg)


def validate(values: dict[str, Any], fields: dict[str, Field]) -> dict[str, Any]:
    """ROS-free: defaults filled in, each value checked (unknown names are errors), derived values parsed."""
    return finish(_validate(values, {**RUN_FIELDS, **fields}, err=_err))


def finish(values: dict[str, Any]) -> dict[str, Any]:
    """Parse ``interface_args`` into a mapping and ``module_ids`` into a list (raises ParameterError)."""
    out = dict(values)
    out["interface_args"] = parse_interface_args(out.get("interface_args", ""))
    out["module_ids"] = parse_ids(out.get("module_ids", ""))
    return out


def parse_ids(text: str) -> list[int]:
    """``"1, 2, 5"`` → [1, 2, 5]; ``""`` → [] (meaning 1..n)."""
    out = []
    for item in filter(None, (t.strip() for t in str(text).strip("[]").split(","))):
        try:
            v = int(item)
        except ValueError:
            raise ParameterError("module_ids", f"expected integers like '1, 2, 3', got {item!r}") from None
        if not 1 <= v <= 127:
            raise ParameterError("module_ids", f"node ids must be in [1, 127], got {v}")
        out.append(v)
    return out


def parse_interface_args(text: str) -> dict[str, Any]:
    """``"index=1, size=2"`` or ``"{index: 1, size: 2}"`` → ``{"index": 1, "size": 2}`` (values as YAML scalars)."""
    text = text.strip()
    try:
        if text.startswith("{"):
            extra = yaml.safe_load(text) or {}
        else:
            extra = {}
            for item in filter(None, (t.strip() for t in text.split(","))):
                key, sep, value = item.partition("=")
                if not sep or not key.strip():
                    raise ParameterError("interface_args", f"expected key=value, got {item!r}")
                extra[key.strip()] = yaml.safe_load(value.strip())
    except yaml.YAMLError as exc:
        raise ParameterError("interface_args", f"not valid YAML: {exc}") from exc
    if not isinstance(extra, dict):
        raise ParameterError("interface_args", f"must be key=value pairs or a YAML mapping, got {extra!r}")
    return extra


def module_ids(values: dict[str, Any], n: int) -> list[int]:
    """The node ids of an ``n``-module robot (empty = 1..n)."""
    ids = values["module_ids"]
    if not ids:
        return list(range(1, n + 1))
    if len(ids) != n:
        raise ParameterError("module_ids", f"the robot has {n} modules, got {len(ids)} node ids {ids}")
    return ids


def fault_dict(values: dict[str, Any]) -> dict[str, Any]:
    """FaultConfig mapping from the ``fault_*`` parameters."""
    out = {"drop_rate": values["fault_drop_rate"], "delay_s": values["fault_delay_s"],
           "corrupt_rate": values["fault_corrupt_rate"], "unknown_rate": values["fault_unknown_rate"],
           "bus_off_s": values["fault_bus_off_s"], "seed": values["fault_seed"]}
    if values["fault_reset_node"]:
        out["reset_at_cycle"] = {values["fault_reset_node"]: values["fault_reset_cycle"]}
    if values.get("fault_fault_node"):
        out["fault_at_cycle"] = {values["fault_fault_node"]: values["fault_fault_cycle"]}
    if values.get("fault_heartbeat_loss_node"):
        out["heartbeat_loss_at_cycle"] = {values["fault_heartbeat_loss_node"]: values["fault_heartbeat_loss_cycle"]}
    if values["fault_bus_off_cycle"] >= 0:
        out["bus_off_at_cycle"] = values["fault_bus_off_cycle"]
    return out
