"""/diagnostics content of the CAN bridge (ROS-free): level, message and key values."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from mrm_common.safety import ENABLED, ESTOP
from mrm_hw_bridge.protocol.dbc import ModuleState

if TYPE_CHECKING:
    from mrm_hw_bridge.bridge.core import CanBridgeCore  # core.py calls bridge_diagnostics

OK, WARN, ERROR = 0, 1, 2


@dataclass
class BridgeDiagnostics:
    """One /diagnostics status, ROS-free."""

    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)


def bridge_diagnostics(core: "CanBridgeCore", now_s: float) -> BridgeDiagnostics:
    """ERROR on bus-off, a FAULT module, a latched module while enabled, or estop; else the supervisor's level."""
    s = core.codec.stats.summary()
    c = core.counters
    kv = {"cycle": str(core.cycle), "bus_load": f"{core.bus_load(now_s):.4f}", "bus_off": str(core.bus_off).lower(),
          "bus_off_events": str(core.bus_off_events), "error_frames": str(c["error_frames"]),
          "lost_feedback": str(c["lost_feedback"]), "lost_force": str(c["lost_force"]),
          "late_feedback": str(c["late_feedback"]), "late_force": str(c["late_force"]),
          "skipped_cycles": str(c["skipped_cycles"])}
    kv.update({k: str(v) for k, v in s.items()})
    kv.update({k: str(v) for k, v in c.items() if k.startswith("safe_stop_")})
    kv["protocol"] = core.codec.name
    kv.update(core.codec.describe())
    for m in core.modules:
        state = m.state.name if m.state is not None else "UNKNOWN"
        kv[f"joint_{m.joint_index}_module"] = f"node {m.node} {state}" + (
            f" latched:{m.latch_reason}@{m.latched_at_cycle}" if m.latched else "")
    if core.config.force_id is not None:
        kv["force_sensor"] = core.force_state.name if core.force_state is not None else "UNKNOWN"
    kv.update(core.supervisor.status())
    if core.wrench_source is not None:       # f̂ from the joint torque sensors: the observer's state
        kv.update({f"wrench.{k}": v for k, v in core.wrench_source.state().items()})
    level, msg = core.supervisor.level(), core.supervisor.state
    latched = [m for m in core.modules if m.latched]
    faulted = [m for m in core.modules if m.state == ModuleState.FAULT]
    if core.bus_off:
        level, msg = ERROR, "bus-off"
    elif any(m.latch_reason in ("heartbeat", "emcy") for m in latched):
        level = ERROR
        msg = "safe state until enable: " + ", ".join(
            f"joint_{m.joint_index} ({m.latch_reason})" for m in latched if m.latch_reason in ("heartbeat", "emcy"))
    elif faulted or (latched and core.supervisor.state == ENABLED):
        level = ERROR
        msg = "modules disabled until enable: " + ", ".join(
            f"joint_{m.joint_index} ({m.latch_reason or 'fault'})" for m in latched or faulted)
    elif core.supervisor.state == ESTOP:
        level, msg = ERROR, "estop"
    return BridgeDiagnostics(level, msg, kv)


def module_diagnostics(core: "CanBridgeCore") -> list[tuple[str, int, str, str, dict[str, str]]]:
    """One status per joint module: ``(joint_<i>, level, message, hardware id, key values)``; the hardware id
    names the protocol and CAN node (``cia402 node 3``). ERROR: latched or FAULT; WARN: not ENABLED."""
    extra = core.codec.describe()
    out = []
    for m in core.modules:
        state = m.state.name if m.state is not None else "UNKNOWN"
        level = ERROR if m.latched or m.state == ModuleState.FAULT else (OK if m.state == ModuleState.ENABLED else WARN)
        msg = state + (f", latched: {m.latch_reason} at cycle {m.latched_at_cycle}" if m.latched else "")
        kv = {"node_id": str(m.node), "state": state, "last_error": m.last_error.name, "sent_enable": str(m.sent_enable).lower(),
              **{k: str(v) for k, v in m.counters.items()}}
        if f"drive_{m.node}" in extra:
            kv["drive"] = extra[f"drive_{m.node}"]
        out.append((f"joint_{m.joint_index}", level, msg, f"{core.codec.name} node {m.node}", kv))
    return out
