"""Small rclpy helpers for the two CAN nodes (QoS, stamps, parameters, diagnostics).

Replace with ``mrm_common.ros`` once the shared helpers exist; kept tiny on purpose.
"""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mrm_common.topics import QosSpec
from mrm_hw_bridge.settings import Param, validate


def qos(spec: QosSpec) -> QoSProfile:
    """rclpy profile of a contract QoS."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local" else DurabilityPolicy.VOLATILE)


def to_time(ns: int) -> Time:
    """builtin_interfaces/Time of an integer nanosecond stamp."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def from_time(t: Time) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def declare_and_validate(node: Node, specs: list[Param]) -> dict[str, Any]:
    """Declare every parameter with its description and range; validate (ParameterError names a bad one)."""
    values = {}
    for p in specs:
        rng = f" [{p.low}, {p.high}]" if p.low is not None else ""
        desc = ParameterDescriptor(description=p.description + rng, dynamic_typing=True,
                                   additional_constraints=rng.strip())
        node.declare_parameter(p.name, p.default, desc)
        values[p.name] = node.get_parameter(p.name).value
    return validate(values, specs)


def diagnostics(node: Node, name: str, level: int, message: str, values: dict[str, str]) -> DiagnosticArray:
    """One DiagnosticArray with one status."""
    st = DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=name,
                          values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    arr = DiagnosticArray()
    arr.header.stamp = node.get_clock().now().to_msg()
    arr.status = [st]
    return arr
