"""config/foxglove/mrm_layout.json: every panel is placed, every plotted path exists in its message type."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.base import Nodetype

from mrm_common import topics as T

LAYOUT = Path(__file__).resolve().parents[2] / "config" / "foxglove" / "mrm_layout.json"
TS = get_typestore(Stores.ROS2_JAZZY)
NUMERIC = {"float64", "float32", "int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64", "bool"}


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text(encoding="utf-8"))


def _contract_types(n: int = 7) -> dict[str, str]:
    return {t.name: t.msgtype for t in T.contract_topics(n)}


def _leaf_type(msgtype: str, fields: str) -> str:
    """Walk ``.a.b[0].c`` through the rosbags field definitions; return the leaf's base type."""
    current: tuple = (Nodetype.NAME, msgtype)
    for part in re.findall(r"\.?([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)", fields):
        name, index = part
        assert current[0] == Nodetype.NAME, f"{fields}: {name} below a non-message field"
        defs = dict(TS.fielddefs[current[1]][1])
        assert name in defs, f"{current[1]} has no field {name!r}"
        current = defs[name]
        for _ in re.findall(r"\[\d+\]", index):
            assert current[0] in (Nodetype.SEQUENCE, Nodetype.ARRAY), f"{name} is not an array"
            current = current[1][0]
    assert current[0] == Nodetype.BASE, f"{fields} does not end in a number"
    return current[1][0]


def _plot_paths(layout: dict) -> list[tuple[str, str]]:
    out = []
    for pid, cfg in layout["configById"].items():
        if pid.startswith(("Plot!", "StateTransitions!")):
            out += [(pid, p["value"]) for p in cfg["paths"]]
    return out


def _script_outputs(layout: dict) -> dict[str, str]:
    outs = {}
    for node in layout["userNodes"].values():
        m = re.search(r'export const output = "([^"]+)"', node["sourceCode"])
        assert m, f"user script {node['name']} declares no output"
        outs[m.group(1)] = node["sourceCode"]
    return outs


def test_every_panel_is_placed_once_and_every_placed_panel_is_configured(layout):
    placed: list[str] = []

    def walk(node) -> None:
        if isinstance(node, str):
            placed.append(node)
        else:
            walk(node["first"])
            walk(node["second"])
            assert node["direction"] in ("row", "column") and 0 < node["splitPercentage"] < 100

    walk(layout["layout"])
    for pid in list(placed):
        if pid.startswith("Tab!"):
            for tab in layout["configById"][pid]["tabs"]:
                walk(tab["layout"])
    assert len(placed) == len(set(placed))
    assert set(placed) == set(layout["configById"])


def test_plotted_paths_exist_in_the_contract_messages(layout):
    types = _contract_types()
    scripts = _script_outputs(layout)
    seen_topics = set()
    for pid, value in _plot_paths(layout):
        topic, _, fields = re.match(r"(/[^.]+)(\.)(.*)", value).groups()
        seen_topics.add(topic)
        if topic in scripts:  # a user script's output: the field must be in its returned object
            assert re.search(rf"\b{fields.split('[')[0].split('.')[0]}\s*:", scripts[topic]), (pid, value)
            continue
        assert topic in types, f"{pid}: {topic} is not a contract topic"
        assert _leaf_type(types[topic], fields) in NUMERIC, (pid, value)
    # the brief's plots: q vs q̂, effort commands, τ_s, force, critic weights
    for must in ("/mrm/joint_states", "/mrm/intention", "/mrm/joint_1/effort_command", "/mrm/wrench",
                 "/mrm/joint_1/critic", "/studio_script/mrm_tracking_error"):
        assert must in seen_topics, must


def test_headerless_messages_are_plotted_by_receive_time(layout):
    types = _contract_types()
    for cfg_id, cfg in layout["configById"].items():
        for p in cfg.get("paths", []):
            topic = p["value"].split(".")[0]
            if topic in types and "header" not in dict(TS.fielddefs[types[topic]][1]):
                assert p.get("timestampMethod") == "receiveTime", (cfg_id, p["value"])


def test_script_inputs_are_contract_topics(layout):
    types = _contract_types()
    for node in layout["userNodes"].values():
        m = re.search(r"export const inputs = \[([^\]]*)\]", node["sourceCode"])
        assert m, node["name"]
        for topic in re.findall(r'"([^"]+)"', m.group(1)):
            assert topic in types, f"{node['name']}: input {topic} is not a contract topic"


def test_robot_panel_and_diagnostics_use_the_contract_topics(layout):
    cfg = layout["configById"]
    urdf = [layer for pid, c in cfg.items() if pid.startswith("3D!") for layer in c["layers"].values()
            if layer["layerId"] == "foxglove.Urdf"]
    assert urdf and urdf[0]["sourceType"] == "topic" and urdf[0]["topic"] == T.ROBOT_DESCRIPTION.name
    diag = [c for pid, c in cfg.items() if pid.startswith("DiagnosticSummary!")]
    assert diag and diag[0]["topicToRender"] == T.DIAGNOSTICS.name
