"""Relative contract topic names, namespaces and their validation (topics.py)."""

from __future__ import annotations

import pytest

from mrm_common import topics as T
from mrm_common.errors import ParameterError


def test_robot_topics_are_relative_and_global_ones_absolute():
    assert T.JOINT_STATES.relative == "joint_states"
    assert T.EFFORT_COMMAND.for_joint(3).relative == "joint_3/effort_command"
    assert T.DIAGNOSTICS.relative == "/diagnostics" and T.CLOCK.relative == "/clock"
    assert T.JOINT_STATES.name == T.NAMESPACE + "/joint_states"  # the default namespace stays /mrm
    assert T.NAMESPACE == "/mrm"


@pytest.mark.parametrize("ns,want", [("arm2", "/arm2"), ("/arm2/", "/arm2"), ("/lab/arm_2", "/lab/arm_2"),
                                     ("", "/mrm"), (None, "/mrm"), ("/", "/")])
def test_normalize_namespace(ns, want):
    assert T.normalize_namespace(ns) == want


@pytest.mark.parametrize("bad", ["2arm", "arm-2", "arm 2", "/a//b", "ä"])
def test_bad_namespace_is_a_clear_error(bad):
    with pytest.raises(ParameterError, match="namespace"):
        T.normalize_namespace(bad)


def test_in_namespace_and_back():
    for t in T.contract_topics(3):
        moved = t.in_namespace("/arm2")
        if t.relative.startswith("/"):
            assert moved.name == t.name
        else:
            assert moved.name == "/arm2/" + t.relative
            assert T.default_name(moved.name, "/arm2") == t.name
            assert T.qualified_name(t.name, "/arm2") == moved.name
        assert moved.msgtype == t.msgtype and moved.qos == t.qos
    assert T.JOINT_STATES.in_namespace("/").name == "/joint_states"


def test_namespace_of_a_bag_from_its_topics():
    assert T.namespace_of([t.name for t in T.contract_topics(2, namespace="/arm_b")]) == "/arm_b"
    assert T.namespace_of([t.name for t in T.contract_topics(2)]) == "/mrm"
    assert T.namespace_of(["/diagnostics"]) == "/mrm"
