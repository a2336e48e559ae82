"""Scenario schema: unknown keys and bad values fail naming the key; defaults fill in."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mrm_common.errors import ConfigError, ScenarioError
from mrm_common.scenario import load_scenario, scenario_from_dict


@pytest.fixture
def robot_file(tmp_path: Path) -> Path:
    p = tmp_path / "robot.yaml"
    p.write_text("name: test\n")
    return p


def _write(tmp_path: Path, data: dict) -> Path:
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_minimal_scenario_gets_defaults(tmp_path, robot_file):
    sc = load_scenario(_write(tmp_path, {"name": "x", "robot": str(robot_file)}))
    assert sc.rate_hz == 1000.0
    assert sc["controller"]["name"] == "fuzzy_nzsg"
    assert sc["human"]["stiffness"] == [300.0, 300.0, 300.0]
    assert sc.n_cycles == 22000
    assert sc.robot_path == robot_file.resolve()


@pytest.mark.parametrize(
    "patch, key",
    [
        ({"colour": "red"}, "colour"),
        ({"human": {"stifness": [1, 2, 3]}}, "human.stifness"),
        ({"human": {"handshake": {"amplitude": [0, 0.03]}}}, "human.handshake.amplitude"),
        ({"control": {"rate_hz": -5}}, "control.rate_hz"),
        ({"control": {"rate_hz": "fast"}}, "control.rate_hz"),
        ({"human": {"stiffness": [300, -1, 300]}}, "human.stiffness[1]"),
        ({"controller": {"name": "lqr"}}, "controller.name"),
        ({"seed": 1.5}, "seed"),
        ({"duration_s": float("nan")}, "duration_s"),
        ({"plant": {"dbc_quantisation": "yes"}}, "plant.dbc_quantisation"),
        ({"settle_s": 30.0}, "settle_s"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, robot_file, patch, key):
    data = {"name": "x", "robot": str(robot_file), **patch}
    with pytest.raises(ScenarioError) as exc:
        load_scenario(_write(tmp_path, data))
    assert exc.value.key == key
    assert f"'{key}'" in str(exc.value)
    assert isinstance(exc.value, ConfigError)


def test_missing_required_and_missing_robot(tmp_path, robot_file):
    with pytest.raises(ScenarioError, match="'name': is required"):
        scenario_from_dict({"robot": str(robot_file)})
    with pytest.raises(ScenarioError, match="not found"):
        scenario_from_dict({"name": "x", "robot": "no_such_robot.yaml"})


def test_bad_yaml_is_a_clear_error(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(p)


def test_overrides_are_validated(tmp_path, robot_file):
    path = _write(tmp_path, {"name": "x", "robot": str(robot_file)})
    sc = load_scenario(path, overrides={"controller.name": "pd", "seed": 7, "duration_s": None})
    assert sc["controller"]["name"] == "pd" and sc["seed"] == 7 and sc["duration_s"] == 22.0
    with pytest.raises(ScenarioError, match="controller.name"):
        load_scenario(path, overrides={"controller.name": "nope"})


def test_robot_named_like_the_scenario_resolves_to_the_robot(tmp_path, monkeypatch):
    cfg = tmp_path / "config"
    (cfg / "robots").mkdir(parents=True)
    (cfg / "scenarios").mkdir()
    (cfg / "robots" / "chain3.yaml").write_text("name: chain3\n")
    sc_file = cfg / "scenarios" / "chain3.yaml"
    sc_file.write_text(yaml.safe_dump({"name": "c3", "robot": "chain3.yaml"}))
    monkeypatch.setenv("MRM_CONFIG_DIR", str(cfg))
    sc = load_scenario(sc_file)
    assert sc.robot_path == (cfg / "robots" / "chain3.yaml").resolve()
