"""Parameters of ``can_bridge`` and ``module_emulator`` (ROS-free): declaration table, validation, builders.

The nodes declare every entry of :data:`BRIDGE_PARAMS` / :data:`EMULATOR_PARAMS`
with its description and range; :func:`validate` raises
:class:`~mrm_common.errors.ParameterError` naming the parameter and the allowed
range, so a bad value stops the node at start-up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import yaml

from mrm_common.errors import ParameterError


@dataclass(frozen=True)
class Param:
    """One node parameter: default (its type is the parameter type), range, description with unit."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None


_BUS = [
    Param("interface", "mrm_loopback", "python-can interface: socketcan, pcan, kvaser, slcan, udp_multicast, "
          "remote, virtual, mrm_loopback, mrm_emulator, ..."),
    Param("channel", "127.0.0.1:47500", "python-can channel (e.g. can0, PCAN_USBBUS1, 127.0.0.1:47500)"),
    Param("bitrate", 1_000_000, "nominal bitrate [bit/s] (classic CAN)", 10_000, 1_000_000),
    Param("interface_args", "", "extra python-can keyword arguments, 'key=value, key=value' "
          "(e.g. 'index=1, size=2') or a YAML mapping string"),
    Param("module_ids", [0], "CAN node ids of the modules in joint order; [0] = 1..n", 0, 127),
    Param("force_node_id", 16, "CAN node id of the handle force sensor (0 = none)", 0, 127),
    Param("scenario", "", "scenario YAML (path or name under config/scenarios): robot, rate, limits, physics"),
    Param("rate_hz", 0.0, "control rate [Hz]; 0 = the scenario's", 0.0, 10_000.0),
    Param("lockstep", False, "lockstep SYNC: one cycle only when every command of the previous one arrived"),
]

BRIDGE_PARAMS = _BUS + [
    Param("lockstep_timeout_s", 10.0, "lockstep: longest wait for the cycle's commands before the run stops [s]",
          0.01, 3600.0),
    Param("feedback_deadline", 0.5, "real time: wait for the cycle's feedback at most this fraction of T", 0.05, 0.95),
    Param("feedback_loss_cycles", 10, "cycles without a module's feedback before it counts as lost", 1, 10_000),
    Param("stale_periods", 2, "a command older than this many periods is stale (safe torque)", 1, 100),
    Param("can_log", "", "also write the bus as a python-can log (.asc, .blf, .log); empty = off"),
    Param("diagnostics_period_s", 1.0, "/diagnostics period [s]", 0.05, 60.0),
]

EMULATOR_PARAMS = _BUS + [
    Param("command_timeout_s", 0.02, "module-side command timeout [s]: no valid command → torque off", 0.001, 60.0),
    Param("stale_cycles", 2, "commands for a cycle this many SYNCs old are ignored", 1, 100),
    Param("heartbeat_period_s", 0.1, "heartbeat period [s]", 0.01, 10.0),
    Param("fault_drop_rate", 0.0, "fraction of frames lost each direction", 0.0, 1.0),
    Param("fault_delay_s", 0.0, "extra latency of every module frame [s]", 0.0, 10.0),
    Param("fault_corrupt_rate", 0.0, "fraction of feedback/force frames corrupted", 0.0, 1.0),
    Param("fault_unknown_rate", 0.0, "probability per cycle of a frame with an unknown id", 0.0, 1.0),
    Param("fault_reset_node", 0, "node id that reboots at fault_reset_cycle (0 = none)", 0, 127),
    Param("fault_reset_cycle", 0, "SYNC cycle of the injected module reset", 0, 2**31 - 1),
    Param("fault_bus_off_cycle", -1, "SYNC cycle at which the bus goes off (-1 = never)", -1, 2**31 - 1),
    Param("fault_bus_off_s", 0.05, "bus-off duration [s]", 0.0, 10.0),
    Param("fault_seed", 0, "seed of the fault generator", 0, 2**31 - 1),
]


def _check(p: Param, value: Any) -> Any:
    kind = type(p.default)
    if kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(p.name, f"must be true or false, got {value!r}")
        return value
    if kind is list:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, int) and not isinstance(v, bool)
                                                           for v in value):
            raise ParameterError(p.name, f"must be a list of integers, got {value!r}")
        for v in value:
            if not p.low <= v <= p.high:
                raise ParameterError(p.name, f"elements must be in [{p.low}, {p.high}], got {v}")
        return [int(v) for v in value]
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(p.name, f"must be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind is int and not float(value).is_integer()):
        raise ParameterError(p.name, f"must be {'an integer' if kind is int else 'a number'}, got {value!r}")
    if not math.isfinite(value) or (p.low is not None and value < p.low) or (p.high is not None and value > p.high):
        raise ParameterError(p.name, f"must be in [{p.low}, {p.high}], got {value!r}")
    return kind(value)


def validate(values: dict[str, Any], specs: list[Param]) -> dict[str, Any]:
    """Defaults filled in, each value checked; unknown names are errors."""
    known = {p.name: p for p in specs}
    bad = sorted(set(values) - set(known))
    if bad:
        raise ParameterError(bad[0], f"unknown parameter (known: {', '.join(sorted(known))})")
    out = {p.name: _check(p, values.get(p.name, p.default)) for p in specs}
    out["interface_args"] = parse_interface_args(out["interface_args"])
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
    """The node ids of an ``n``-module robot ([0] = 1..n)."""
    ids = values["module_ids"]
    if ids in ([0], []):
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
    if values["fault_bus_off_cycle"] >= 0:
        out["bus_off_at_cycle"] = values["fault_bus_off_cycle"]
    return out
