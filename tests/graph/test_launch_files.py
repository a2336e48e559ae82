"""src/mrm_bringup/launch/*.launch.py: import-safe here (no `launch` package), and with stand-in
`launch`/`launch_ros` modules they declare the arguments and start the right processes, each in
the namespace, robot_state_publisher with ``robot_description`` and ``joint_states``."""

from __future__ import annotations

import importlib.util
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mrm_bringup.launch_graph import arguments

LAUNCH = Path(__file__).resolve().parents[2] / "src" / "mrm_bringup" / "launch"
FILES = {"emulated": "mrm.launch.py", "can_hardware": "can_hardware.launch.py", "can_bench": "can_bench.launch.py"}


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


def load(graph: str):
    spec = importlib.util.spec_from_file_location(f"mrm_launch_{graph}", LAUNCH / FILES[graph])
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run(graph: str, **over):
    ld = load(graph).generate_launch_description()
    entities = ld.args[0]
    declared = {a.kwargs.get("name", a.args[0] if a.args else None): a.kwargs["default_value"]
                for a in entities if type(a).__name__ == "DeclareLaunchArgument"}
    (opaque,) = [a for a in entities if type(a).__name__ == "OpaqueFunction"]
    ctx = types.SimpleNamespace(launch_configurations={**declared, **over})
    actions = opaque.kwargs["function"](ctx)
    env = {a.args[0]: a.args[1] for a in actions if type(a).__name__ == "SetEnvironmentVariable"}
    return declared, env, [a.kwargs for a in actions if type(a).__name__ == "Node"]


@pytest.mark.parametrize("graph", sorted(FILES))
def test_import_safe_without_launch(graph):
    assert "launch" not in sys.modules or not hasattr(sys.modules["launch"], "LaunchDescription")
    assert callable(load(graph).generate_launch_description)


@pytest.mark.parametrize("scenario,n", [("nominal", 2), ("chain3", 3)])
def test_emulated_graph(fake_launch, scenario, n):
    declared, env, nodes = run("emulated", scenario=scenario, controller="pd", namespace="/arm_b")
    assert {"scenario", "robot", "controller", "namespace", "lockstep", "params_file", "record", "out"} <= set(declared)
    assert declared["namespace"] == "/mrm"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("fastdds_localhost.xml")
    names = [k["name"] for k in nodes]
    # the graph description's order (recorder first: it misses nothing), then robot_state_publisher
    assert names == (["recorder", "sim_bridge"] + [f"joint_{i}_controller" for i in range(1, n + 1)]
                     + ["intention_estimator", "robot_state_publisher"])
    assert {k["namespace"] for k in nodes} == {"/arm_b"}
    assert nodes[0]["parameters"][1]["out"] == declared["out"]
    for k in nodes[:-1]:
        params_file, overrides = k["parameters"]
        assert params_file.endswith("params/mrm.yaml") and Path(params_file).is_file()
        assert overrides["scenario"] == scenario and overrides["controller"] == "pd"
    ctrl = [k for k in nodes if k["executable"] == "joint_controller"]
    assert [k["parameters"][1]["joint_index"] for k in ctrl] == list(range(1, n + 1))
    assert nodes[1]["package"] == "mrm_sim"


def test_composed_launch_is_one_control_process(fake_launch):
    declared, _, nodes = run("emulated", scenario="chain3", composed="true", lockstep="true")
    assert declared["composed"] == "false"
    assert [k["name"] for k in nodes] == ["recorder", "control_graph", "robot_state_publisher"]
    cg = nodes[1]
    assert (cg["package"], cg["executable"]) == ("mrm_bringup", "control_graph")
    assert cg["arguments"] == ["--bridge", "sim", "--nodes",
                               "sim_bridge,joint_1_controller,joint_2_controller,joint_3_controller,intention_estimator"]
    # real time: the same process, the emulated plant in it
    _, _, rt = run("emulated", scenario="chain3", composed="true")
    assert [k["name"] for k in rt] == ["recorder", "control_graph", "robot_state_publisher"]
    assert rt[1]["arguments"][-1] == "sim_bridge,joint_1_controller,joint_2_controller,joint_3_controller,intention_estimator"


@pytest.mark.parametrize("graph", sorted(FILES))
@pytest.mark.parametrize("lockstep", ["false", "true"])
def test_robot_state_publisher_gets_the_description_and_sim_time(fake_launch, graph, lockstep):
    _, _, nodes = run(graph, lockstep=lockstep, scenario="chain3")
    (rsp,) = [k for k in nodes if k["package"] == "robot_state_publisher"]
    assert rsp["executable"] == "robot_state_publisher" and rsp["namespace"] == "/mrm"
    (p,) = rsp["parameters"]
    root = ET.fromstring(p["robot_description"])
    assert root.get("name") == "chain3" and root.find("ros2_control") is not None
    assert [j.get("name") for j in root.findall("joint") if j.get("type") == "revolute"] == ["joint_1", "joint_2", "joint_3"]
    assert p["use_sim_time"] is (lockstep == "true")  # /clock drives a lockstep run
    # it reads joint_states (relative) in the same namespace as the bridge publishes it
    (bridge,) = [k for k in nodes if k["name"] in ("sim_bridge", "can_bridge")]
    assert bridge["namespace"] == rsp["namespace"]
    assert "remappings" not in rsp


def test_can_hardware_graph_takes_the_bus_from_launch_arguments(fake_launch):
    declared, _, nodes = run("can_hardware", interface="socketcan", channel="can1", bitrate="500000",
                             module_ids="3, 4", force_node_id="0")
    assert {"interface", "channel", "bitrate", "module_ids", "force_node_id"} <= set(declared)
    assert declared["interface"] == "socketcan" and declared["channel"] == "can0"
    names = [k["name"] for k in nodes]
    assert "can_bridge" in names and "module_emulator" not in names and "sim_bridge" not in names
    params_file, can_file, over = nodes[names.index("can_bridge")]["parameters"]
    assert Path(can_file).is_file() and can_file.endswith("can/params.yaml")
    assert over["interface"] == "socketcan" and over["channel"] == "can1" and over["bitrate"] == 500000
    assert over["module_ids"] == "3, 4" and over["force_node_id"] == 0
    assert over["run_until_stopped"] is True  # real modules: until stopped


def test_can_bench_adds_the_emulator_on_the_loopback_bus(fake_launch):
    declared, _, nodes = run("can_bench")
    assert declared["interface"] == "mrm_loopback"
    names = [k["name"] for k in nodes]
    assert names[:3] == ["recorder", "module_emulator", "can_bridge"]
    emu, bridge = nodes[1]["parameters"][2], nodes[2]["parameters"][2]
    assert emu["channel"] == bridge["channel"] == "127.0.0.1:47500"
    assert (emu["interface_args"], bridge["interface_args"]) == ("index=1, size=2", "index=0, size=2")
    assert "run_until_stopped" not in bridge


def test_every_declared_argument_is_documented():
    for graph in FILES:
        for name, default, doc in arguments(graph):
            assert doc and isinstance(default, str), (graph, name)


def test_one_launch_description_serves_every_file(fake_launch):
    """The files only name their graph: the description is mrm_bringup.launch_description's."""
    from mrm_bringup.launch_description import launch_description

    for graph in FILES:
        assert load(graph).GRAPH == graph
    with pytest.raises(ValueError, match="unknown graph"):
        launch_description("no_such_graph")


SECURITY_ENV = ("ROS_SECURITY_KEYSTORE", "ROS_SECURITY_ENABLE", "ROS_SECURITY_STRATEGY")


@pytest.mark.parametrize("graph", sorted(FILES))
def test_no_keystore_no_security(fake_launch, graph):
    declared, env, nodes = run(graph)
    assert declared["keystore"] == "" and declared["enclave"] == "" and declared["security_strategy"] == "Enforce"
    assert not set(SECURITY_ENV) & set(env)
    assert all(k["ros_arguments"] == [] for k in nodes)


@pytest.mark.parametrize("graph,composed", [("emulated", "false"), ("emulated", "true"), ("can_bench", "false")])
def test_keystore_sets_the_security_environment_and_an_enclave_per_process(fake_launch, tmp_path, graph, composed):
    """The SROS2 variables for every process and ``--enclave <prefix>/<process>``, each an enclave of the
    keystore ``mrm keystore`` writes (the PyPI Fast DDS has no security plugins: nothing runs secured here)."""
    from mrm_tools.sros2_keystore import create_keystore

    create_keystore(tmp_path / "keys", 3, prefix="/arm_b")
    _, env, nodes = run(graph, scenario="chain3", namespace="/arm_b", composed=composed, keystore=str(tmp_path / "keys"),
                        security_strategy="Permissive")
    assert env["ROS_SECURITY_KEYSTORE"] == str((tmp_path / "keys").resolve())
    assert env["ROS_SECURITY_ENABLE"] == "true" and env["ROS_SECURITY_STRATEGY"] == "Permissive"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"  # security does not replace localhost-only
    for k in nodes:
        assert k["ros_arguments"] == ["--enclave", f"/arm_b/{k['name']}"], k["name"]
        assert (tmp_path / "keys" / "enclaves" / "arm_b" / k["name"] / "permissions.p7s").is_file()
    assert "control_graph" in [k["name"] for k in nodes] or composed == "false"


def test_enclave_prefix_and_bad_security_settings_are_clear_errors(fake_launch, tmp_path):
    from mrm_common.errors import ConfigError
    from mrm_tools.sros2_keystore import create_keystore

    create_keystore(tmp_path / "keys", 2, prefix="/lab/mrm")
    _, env, nodes = run("emulated", keystore=str(tmp_path / "keys"), enclave="/lab/mrm")
    assert env["ROS_SECURITY_STRATEGY"] == "Enforce"
    assert {k["ros_arguments"][1] for k in nodes} == {f"/lab/mrm/{k['name']}" for k in nodes}
    with pytest.raises(ConfigError, match="no enclave /mrm/recorder"):  # the namespace's prefix: not in the keystore
        run("emulated", keystore=str(tmp_path / "keys"))
    with pytest.raises(ConfigError, match="joint_3_controller"):  # a 2-joint keystore for a 3-joint robot
        run("emulated", scenario="chain3", keystore=str(tmp_path / "keys"), enclave="/lab/mrm")
    with pytest.raises(ConfigError, match="not an SROS2 keystore"):
        run("emulated", keystore=str(tmp_path))
    with pytest.raises(ConfigError, match="Enforce, Permissive"):
        run("emulated", keystore=str(tmp_path / "keys"), enclave="/lab/mrm", security_strategy="enforce")
