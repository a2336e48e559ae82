"""The signal encoders (``messages.*_to_cdr``) write by template: the plain encoders' bytes for every shape and
value, the plain encoders' errors for every input a template cannot take. The plain encoders are held
against rosbags in tests/bag/test_messages.py; here the oracle is the plain encoder itself."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from mrm_common import messages as M

from mrm_common import signal_cdr
from mrm_common.bag.cdr_template import CdrTemplate
from mrm_common.errors import ProtocolError
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

RNG = np.random.default_rng(11)


def _values(n: int) -> np.ndarray:
    v = RNG.normal(size=n) * 10.0 ** RNG.integers(-9, 9, size=n)
    if n and RNG.random() < 0.3:
        v[int(RNG.integers(n))] = RNG.choice([0.0, -0.0, math.inf, -math.inf, math.nan])
    return v


def _stamp() -> int:
    return int(RNG.integers(0, (2**31 - 1) * 10**9))


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_the_signal_encoders_give_the_plain_encoders_bytes(n):
    names = M.joint_names(n)
    for _ in range(40):
        t = _stamp()
        js = JointStateSample(t, _values(n), _values(n), _values(n))
        assert signal_cdr.joint_state_to_cdr(js) == M.encode_joint_state(t, names, js.position, js.velocity, js.effort)
        custom = tuple(f"arm_{i}" for i in range(n))
        assert signal_cdr.joint_state_to_cdr(js, list(custom)) == M.encode_joint_state(t, custom, js.position, js.velocity,
                                                                               js.effort)
        it = IntentionSample(t, _values(n), _values(n), _values(n), _values(3))
        assert signal_cdr.intention_to_cdr(it) == M.encode_joint_trajectory(t, names, it.position, it.velocity, it.acceleration)
        assert signal_cdr.intention_cartesian_to_cdr(it) == M.encode_point_stamped(t, it.cartesian)
        wr = WrenchSample(t, _values(3))
        assert signal_cdr.wrench_to_cdr(wr) == M.encode_wrench_stamped(t, wr.force)
        ps = PlayerState(t, n, *_values(4).tolist())
        assert signal_cdr.player_state_to_cdr(ps) == M.encode_joint_trajectory(
            t, (f"joint_{n}",), (ps.position,), (ps.velocity,), (ps.acceleration,), (ps.u2,))
        cmd = EffortCommand(t, n, float(_values(1)[0]))
        for cred in ("", RNG.bytes(16).hex(), "k"):
            assert signal_cdr.effort_command_to_cdr(cmd, cred) == M.encode_joint_state(t, (f"joint_{n}",), (), (), (cmd.effort,),
                                                                              cred)
        labels = (("own", 2 * n), ("neighbours", n))
        for lab in (labels, ()):
            c = CriticState(t, n, _values(3 * n), float(_values(1)[0]), float(_values(1)[0]), lab)
            assert signal_cdr.critic_to_cdr(c) == M.encode_float64_multi_array(list(c.weights) + [c.cost, c.residual],
                                                                      signal_cdr.critic_layout(c))


def test_other_shapes_and_element_types_give_the_plain_encoders_bytes():
    t = _stamp()
    f32 = JointStateSample(t, np.array([0.1, 0.2], np.float32), np.array([1, 2]), np.array([], float))  # ints, empty
    assert signal_cdr.joint_state_to_cdr(f32) == M.encode_joint_state(t, M.joint_names(2), f32.position, f32.velocity, ())
    listed = JointStateSample(t, [0.5, 0.25], (1.0, 2.0), [3.0, 4.0])  # type: ignore[arg-type]
    assert signal_cdr.joint_state_to_cdr(listed) == M.encode_joint_state(t, M.joint_names(2), listed.position, listed.velocity,
                                                                 listed.effort)
    assert signal_cdr.force_to_cdr(t, (1, 2, 3)) == M.encode_wrench_stamped(t, (1.0, 2.0, 3.0))
    assert signal_cdr.point_to_cdr(t, [0.1, 0.2, 0.3]) == M.encode_point_stamped(t, [0.1, 0.2, 0.3])
    unicode = "übung"  # not ASCII: no template, the plain encoder
    cmd = EffortCommand(t, 1, 0.5)
    assert signal_cdr.effort_command_to_cdr(cmd, unicode) == M.encode_joint_state(t, ("joint_1",), (), (), (0.5,), unicode)


def test_inputs_the_plain_encoder_refuses_are_refused():
    with pytest.raises(ProtocolError, match="3 components"):
        signal_cdr.wrench_to_cdr(WrenchSample(0, np.ones(2)))
    with pytest.raises(ProtocolError, match="3 components"):
        signal_cdr.point_to_cdr(0, (1.0, 2.0, 3.0, 4.0))
    with pytest.raises(ProtocolError):
        signal_cdr.effort_command_to_cdr(EffortCommand(0, 1, 0.0), "a\x00b")  # NUL in a CDR string
    with pytest.raises(ProtocolError, match="do not add up"):
        signal_cdr.critic_to_cdr(CriticState(0, 1, np.ones(3), 0.0, 0.0, (("own", 2),)))
    with pytest.raises(struct.error):  # as the plain encoder: not a float
        signal_cdr.joint_state_to_cdr(JointStateSample(0, np.array(["a", "b"]), np.ones(2), np.ones(2)))


def test_a_text_field_is_written_in_place_and_checked():
    build = lambda t, v, text: M.encode_joint_state(t, ("joint_3",), (), (), v, text, False)  # noqa: E731
    tpl = CdrTemplate(build, 1, text_length=32)
    for _ in range(20):
        t, cred, e = _stamp(), RNG.bytes(16).hex(), float(_values(1)[0])
        assert tpl.encode(t, [e], cred) == build(t, [e], cred)
    for bad in ("short", "x" * 33, "ü" * 32, "\x00" * 32):
        with pytest.raises(ProtocolError, match="32 ASCII"):
            tpl.encode(0, [1.0], bad)


def test_warm_encoders_builds_the_templates_a_cycle_then_uses():
    signal_cdr._TEMPLATES.clear()
    labels = (("own", 5), ("mismatch", 3))
    signal_cdr.warm_encoders(2, 1, 32, (labels, 8))
    warmed = set(signal_cdr._TEMPLATES)
    assert all(tpl is not None for tpl in signal_cdr._TEMPLATES.values())
    t = _stamp()
    signal_cdr.joint_state_to_cdr(JointStateSample(t, _values(2), _values(2), _values(2)))
    signal_cdr.intention_to_cdr(IntentionSample(t, _values(2), _values(2), _values(2), _values(3)))
    signal_cdr.intention_cartesian_to_cdr(IntentionSample(t, _values(2), _values(2), _values(2), _values(3)))
    signal_cdr.wrench_to_cdr(WrenchSample(t, _values(3)))
    signal_cdr.player_state_to_cdr(PlayerState(t, 1, 0.1, 0.2, 0.3, 0.4))
    signal_cdr.effort_command_to_cdr(EffortCommand(t, 1, 0.5), RNG.bytes(16).hex())
    signal_cdr.critic_to_cdr(CriticState(t, 1, _values(8), 0.0, 0.0, labels))
    assert set(signal_cdr._TEMPLATES) == warmed       # nothing left to build in the first cycle
