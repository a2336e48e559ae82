"""src/mrm_tools/launch/mrm.launch.py: import-safe here (no `launch` package), and with a
stand-in `launch`/`launch_ros` it declares the arguments and one controller per module."""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "src" / "mrm_tools" / "launch" / "mrm.launch.py"


class _Action:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


@pytest.fixture
def fake_launch(monkeypatch):
    made: dict[str, type] = {}
    mods = {name: types.ModuleType(name) for name in ("launch", "launch.actions", "launch_ros", "launch_ros.actions")}
    for mod, names in (("launch.actions", ("DeclareLaunchArgument", "OpaqueFunction", "SetEnvironmentVariable")),
                       ("launch_ros.actions", ("Node",))):
        for n in names:
            made[n] = type(n, (_Action,), {})
            setattr(mods[mod], n, made[n])
    made["LaunchDescription"] = type("LaunchDescription", (_Action,), {})
    mods["launch"].LaunchDescription = made["LaunchDescription"]
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)
    return made


def load():
    spec = importlib.util.spec_from_file_location("mrm_launch_file", LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_import_safe_without_launch():
    assert "launch" not in sys.modules or not hasattr(sys.modules["launch"], "LaunchDescription")
    mod = load()
    assert callable(mod.generate_launch_description)


@pytest.mark.parametrize("scenario,n", [("nominal", 2), ("chain3", 3)])
def test_structure_with_stand_in_launch(fake_launch, scenario, n):
    ld = load().generate_launch_description()
    entities = ld.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in entities if type(a).__name__ == "DeclareLaunchArgument"}
    assert {"scenario", "robot", "controller", "lockstep", "params_file", "record", "out"} <= set(declared)
    opaque = [a for a in entities if type(a).__name__ == "OpaqueFunction"]
    assert len(opaque) == 1
    ctx = types.SimpleNamespace(launch_configurations={**declared, "scenario": scenario, "controller": "pd"})
    actions = opaque[0].kwargs["function"](ctx)
    env = {a.args[0]: a.args[1] for a in actions if type(a).__name__ == "SetEnvironmentVariable"}
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("config/fastdds_localhost.xml")
    nodes = [a.kwargs for a in actions if type(a).__name__ == "Node"]
    names = [k["name"] for k in nodes]
    # the order and names of the graph description (recorder first: it misses nothing)
    assert names == ["recorder", "sim_bridge"] + [f"joint_{i}_controller" for i in range(1, n + 1)] + ["intention_estimator"]
    for k in nodes:
        params_file, overrides = k["parameters"]
        assert params_file.endswith("config/params/mrm.yaml") and Path(params_file).is_file()
        assert overrides["scenario"] == scenario and overrides["controller"] == "pd"
    ctrl = [k for k in nodes if k["executable"] == "joint_controller"]
    assert [k["parameters"][1]["joint_index"] for k in ctrl] == list(range(1, n + 1))
    assert {k["package"] for k in ctrl} == {"mrm_control"}
    assert nodes[1]["package"] == "mrm_sim"
    assert nodes[0]["parameters"][1]["out"] == declared["out"]


def test_composed_launch_is_one_process(fake_launch):
    ld = load().generate_launch_description()
    entities = ld.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in entities if type(a).__name__ == "DeclareLaunchArgument"}
    assert declared["composed"] == "false"
    fn = [a for a in entities if type(a).__name__ == "OpaqueFunction"][0].kwargs["function"]
    ctx = types.SimpleNamespace(launch_configurations={**declared, "scenario": "chain3", "composed": "true"})
    nodes = [a.kwargs for a in fn(ctx) if type(a).__name__ == "Node"]
    assert [k["name"] for k in nodes] == ["recorder", "control_graph"]
    cg = nodes[1]
    assert (cg["package"], cg["executable"]) == ("mrm_bringup", "control_graph")
    assert cg["arguments"] == ["--bridge", "sim", "--nodes",
                               "sim_bridge,joint_1_controller,joint_2_controller,joint_3_controller,intention_estimator"]


def test_keystore_argument_puts_each_node_in_its_enclave(fake_launch):
    ld = load().generate_launch_description()
    entities = ld.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in entities if type(a).__name__ == "DeclareLaunchArgument"}
    assert declared["keystore"] == "" and declared["enclave_prefix"] == "/mrm"
    fn = [a for a in entities if type(a).__name__ == "OpaqueFunction"][0].kwargs["function"]
    off = fn(types.SimpleNamespace(launch_configurations=dict(declared)))
    env_off = {a.args[0]: a.args[1] for a in off if type(a).__name__ == "SetEnvironmentVariable"}
    assert "ROS_SECURITY_ENABLE" not in env_off and len(env_off["MRM_COMMAND_KEY"]) == 64   # signed commands
    assert all(not a.kwargs["ros_arguments"] for a in off if type(a).__name__ == "Node")
    on = fn(types.SimpleNamespace(launch_configurations={**declared, "keystore": "/keys"}))
    env = {a.args[0]: a.args[1] for a in on if type(a).__name__ == "SetEnvironmentVariable"}
    assert env["ROS_SECURITY_KEYSTORE"] == "/keys" and env["ROS_SECURITY_ENABLE"] == "true"
    assert env["ROS_SECURITY_STRATEGY"] == "Enforce"
    for a in (a for a in on if type(a).__name__ == "Node"):
        assert a.kwargs["ros_arguments"] == ["--enclave", f"/mrm/{a.kwargs['name']}"]
