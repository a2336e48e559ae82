"""Node parameters: a bad value is an error naming the parameter and the range."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mrm_common.errors import ParameterError
from mrm_sim.module_emulator.faults import FaultConfig
from mrm_hw_bridge.settings import BRIDGE_FIELDS, EMULATOR_FIELDS, fault_dict, module_ids, validate


def test_defaults_validate() -> None:
    v = validate({}, BRIDGE_FIELDS)
    assert v["bitrate"] == 1_000_000 and v["interface_args"] == {}
    assert module_ids(v, 3) == [1, 2, 3]
    assert validate({"interface_args": "index=1, size=2, host=lo"}, BRIDGE_FIELDS)["interface_args"] == \
        {"index": 1, "size": 2, "host": "lo"}
    assert validate({"interface_args": "{index: 1}"}, BRIDGE_FIELDS)["interface_args"] == {"index": 1}
    assert module_ids(validate({"module_ids": "3, 5"}, BRIDGE_FIELDS), 2) == [3, 5]


@pytest.mark.parametrize("name,value,match", [
    ("bitrate", 2_000_000, "bitrate"),
    ("feedback_deadline", 1.5, "feedback_deadline"),
    ("module_ids", "1, 200", "module_ids"),
    ("module_ids", "1, x", "module_ids"),
    ("interface_args", "index", "interface_args"),
    ("lockstep", "yes", "lockstep"),
    ("no_such_thing", 1, "no_such_thing"),
])
def test_bad_values_name_the_parameter(name, value, match) -> None:
    with pytest.raises(ParameterError, match=match):
        validate({name: value}, BRIDGE_FIELDS)


def test_fault_parameters_build_a_fault_config() -> None:
    v = validate({"fault_drop_rate": 0.05, "fault_reset_node": 2, "fault_reset_cycle": 100,
                  "fault_bus_off_cycle": 50}, EMULATOR_FIELDS)
    fc = FaultConfig.from_dict(fault_dict(v))
    assert fc.drop_rate == 0.05 and fc.reset_at_cycle == {2: 100} and fc.bus_off_at_cycle == 50
    with pytest.raises(ParameterError, match="drop_rate"):
        FaultConfig.from_dict({"drop_rate": 2.0})
    with pytest.raises(ParameterError, match="module_ids"):
        module_ids(validate({"module_ids": "1, 2"}, BRIDGE_FIELDS), 3)


def test_shipped_params_file_is_valid() -> None:
    from mrm_common.ros.run_params import plain_sections

    d = plain_sections(yaml.safe_load((Path(__file__).resolve().parents[2] / "config" / "can" / "params.yaml").read_text()))
    common = {k: v for k, v in d["/**"]["ros__parameters"].items() if k in ("scenario", "lockstep")}
    def section(name: str) -> dict:  # node sections may be namespace-wildcarded (``/**/can_bridge``)
        return (d.get(f"/**/{name}") or d[name])["ros__parameters"]

    validate({**common, **section("can_bridge")}, BRIDGE_FIELDS)
    validate({**common, **section("module_emulator")}, EMULATOR_FIELDS)
