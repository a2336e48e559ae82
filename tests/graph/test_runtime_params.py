"""Node parameters: read-only ones refuse ``ros2 param set``; the run-time ones are validated and
applied to what the node reads (sim_bridge and can_bridge, every parameter of each)."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros

NEW = {"float": lambda f: float(f.high if f.high is not None and f.high < 1e6 else (f.low or 0.0) + 1.0),
       "int": lambda f: int(f.high if f.high is not None and f.high < 1e6 else (f.low or 0) + 1),
       "bool": lambda f: not f.default, "str": lambda f: "/tmp/mrm_param_probe.json"}


def _node(kind: str):
    if kind == "sim_bridge":
        from mrm_sim.nodes.sim_bridge import BRIDGE_FIELDS, SimBridge

        return SimBridge(), BRIDGE_FIELDS
    from mrm_hw_bridge.nodes.can_bridge import CanBridgeNode
    from mrm_hw_bridge.settings import BRIDGE_FIELDS

    return CanBridgeNode(), BRIDGE_FIELDS


@pytest.mark.parametrize("kind", ["sim_bridge", "can_bridge"])
def test_read_only_refused_runtime_applied(kind, ros_env):
    import rclpy
    from rclpy.parameter import Parameter

    from mrm_common.ros.run_params import COMMON_FIELDS

    rclpy.init(args=["x", "--ros-args", "-p", "channel:=127.0.0.1:47900"] if kind == "can_bridge" else None)
    try:
        node, fields = _node(kind)
        runtime_seen = 0
        for name, f in {**COMMON_FIELDS, **fields}.items():
            if f.kind not in NEW or not node.has_parameter(name):
                continue
            before = node.get_parameter(name).value
            value = NEW[f.kind](f)
            if value == before:
                continue
            (res,) = node.set_parameters([Parameter(name, value=value)])
            desc = node.describe_parameter(name)
            if f.runtime:
                runtime_seen += 1
                assert res.successful, (name, res.reason)
                assert node.p[name] == value and not desc.read_only, name
            else:
                assert not res.successful and "read-only" in res.reason.lower(), (name, res.reason)
                assert node.get_parameter(name).value == before and desc.read_only, name
        assert runtime_seen >= 3
        # a run-time value out of its range is refused and the old one stays
        rt = next(k for k, f in fields.items() if f.runtime and f.kind == "float")
        old = node.p[rt]
        (res,) = node.set_parameters([Parameter(rt, value=-1.0)])
        assert not res.successful and node.p[rt] == old
        node.destroy_node()
    finally:
        rclpy.shutdown()
