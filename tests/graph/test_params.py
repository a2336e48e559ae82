"""Node parameters: descriptors with description and range; a bad value stops the node at
start-up with one line naming the parameter and the allowed range (exit code 2)."""

from __future__ import annotations

import sys

import pytest
from rcl_interfaces.msg import ParameterType

from graph_support import shared_probe
from mrm_common.ros.params import allowed_text, descriptor
from mrm_common.ros.run_params import COMMON_FIELDS
from mrm_common.schema import Field
from mrm_control.nodes.joint_controller import CONTROLLER_FIELDS
from mrm_control.nodes.recorder import RECORDER_FIELDS
from mrm_sim.nodes.sim_bridge import BRIDGE_FIELDS


def test_descriptor_carries_range_type_and_description():
    d = descriptor("force_trip_cycles", BRIDGE_FIELDS["force_trip_cycles"])
    assert d.type == ParameterType.PARAMETER_INTEGER
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value, d.integer_range[0].step) == (1, 100000, 1)
    assert "compliant stop" in d.description and "[1, 100000]" in d.description
    d = descriptor("command_lifetime_s", BRIDGE_FIELDS["command_lifetime_s"])
    assert d.type == ParameterType.PARAMETER_DOUBLE
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 1.0)
    assert "held" in d.description and "[0, 1]" in d.description
    d = descriptor("x", Field("float", default=1.0, low=0.05, high=3600.0, doc="a time [s]"))
    assert d.type == ParameterType.PARAMETER_DOUBLE
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.05, 3600.0)
    d = descriptor("c", COMMON_FIELDS["controller"])
    assert d.type == ParameterType.PARAMETER_STRING and "'pd'" in d.description
    assert allowed_text(Field("float", default=0.0)) == "[-inf, inf]"


@pytest.mark.parametrize("fields", [COMMON_FIELDS, BRIDGE_FIELDS, CONTROLLER_FIELDS, RECORDER_FIELDS])
def test_every_node_parameter_has_a_description_and_a_range_or_choices(fields):
    for name, f in fields.items():
        assert f.doc, name
        d = descriptor(name, f)
        if f.kind == "float":
            assert d.floating_point_range, name
        elif f.kind == "int":
            assert d.integer_range, name
        assert "allowed:" in d.description


def test_controller_parameters_have_ranges():
    from mrm_control.factory import CONTROLLER_CLASSES

    for cls in CONTROLLER_CLASSES.values():
        for name, f in cls.PARAMS.items():
            if f.kind in ("float", "int"):
                d = descriptor("controller." + name, f)
                assert d.floating_point_range or d.integer_range, name


@pytest.fixture
def bad(request):
    return shared_probe(request, "bad_params", timeout=120)


@pytest.mark.parametrize("case,words", [
    ("bridge_command_lifetime", ["command_lifetime_s", "[0, 1]"]),
    ("controller_joint_index", ["joint_index", "[1, 2]"]),
    ("controller_gain", ["controller.bandwidth_rad_s", "[1, 2000]"]),
    ("estimator_type", ["seed"]),
    ("recorder_scenario", ["scenario", "no_such_scenario"]),
])
def test_bad_value_stops_the_node_naming_parameter_and_range(bad, case, words):
    r = bad[case]
    assert r["code"] == 2, r
    line = [ln for ln in r["output"].splitlines() if "error:" in ln]
    assert line, r["output"]
    for w in words:
        assert w in line[-1], (w, line[-1])
    assert "Traceback" not in r["output"]
