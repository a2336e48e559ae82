"""CdrTemplate: byte-identical to the real encoders for random values; the in-process recorder's bag
equals the one the encoders write."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common import messages as msg

from mrm_common import signal_cdr
from mrm_common.bag.cdr_template import CdrTemplate
from mrm_common.errors import ProtocolError
from mrm_common.signals import CriticState, EffortCommand, PlayerState

RNG = np.random.default_rng(7)


def _cases(n: int):
    names = msg.joint_names(n)
    labels = (("own", 5), ("neighbours", 3))
    return {
        "clock": (lambda t, v: msg.encode_clock(t), 0),
        "joint_state": (lambda t, v: msg.encode_joint_state(t, names, v[:n], v[n:2 * n], v[2 * n:]), 3 * n),
        "wrench": (lambda t, v: msg.encode_wrench_stamped(t, v), 3),
        "point": (lambda t, v: msg.encode_point_stamped(t, v), 3),
        "trajectory": (lambda t, v: msg.encode_joint_trajectory(t, names, v[:n], v[n:2 * n], v[2 * n:]), 3 * n),
        "player_state": (lambda t, v: signal_cdr.player_state_to_cdr(PlayerState(t, n, *v)), 4),
        "effort_command": (lambda t, v: signal_cdr.effort_command_to_cdr(EffortCommand(t, n, v[0])), 1),
        "critic": (lambda t, v: signal_cdr.critic_to_cdr(CriticState(t, n, np.array(v[:8]), v[8], v[9], labels)), 10),
    }


@pytest.mark.parametrize("n", [1, 2, 7])
def test_template_bytes_equal_the_encoder_for_random_values(n):
    for name, (build, count) in _cases(n).items():
        tpl = CdrTemplate(build, count, stamped=name != "critic")
        for _ in range(50):
            stamp = int(RNG.integers(0, (2**31 - 1) * 10**9))
            values = list(RNG.normal(size=count) * 10.0 ** RNG.integers(-9, 9))
            values[:1] = [0.0] if RNG.random() < 0.2 else values[:1]
            assert tpl.encode(stamp, values) == bytes(build(stamp, values)), name


def test_a_value_the_template_cannot_place_is_refused():
    with pytest.raises(ProtocolError, match="value 0"):
        CdrTemplate(lambda t, v: msg.encode_point_stamped(t, (v[0], v[0], v[1])), 2)  # value 0 written twice
    with pytest.raises(ProtocolError, match="value 2"):
        CdrTemplate(lambda t, v: msg.encode_point_stamped(t, (v[0], v[1], 0.0)), 3)  # value 2 never written
    with pytest.raises(ProtocolError, match="stamp"):
        CdrTemplate(lambda t, v: msg.encode_point_stamped(0, v), 3)  # the stamp is not in the message


def test_sim_recorder_bag_equals_the_encoders(tmp_path):
    from mrm_common import topics as T
    from mrm_common.bag.reader import iter_raw
    from mrm_common.scenario import load_scenario
    from mrm_tools.lockstep import build, run_scenario
    from mrm_tools.sim_recorder import SimRecorder

    sc = load_scenario("nominal", overrides={"duration_s": 0.05, "settle_s": 0.0})
    comps = build(sc)
    rec = SimRecorder(tmp_path / "bag", sc, comps)
    expected: list[tuple[str, int, bytes]] = []
    names = rec.names

    class Tee:
        def on_cycle(self, k, js, wr, intent, outs, truth):
            t = js.stamp_ns
            # the plain encoders (tests/bag/test_messages.py holds them against rosbags), not the templated ones
            expected.extend([(T.JOINT_STATES.name, t, msg.encode_joint_state(t, names, js.position, js.velocity,
                                                                             js.effort)),
                             (T.WRENCH.name, t, msg.encode_wrench_stamped(wr.stamp_ns, wr.force)),
                             (T.HUMAN_FORCE_TRUE.name, t, msg.encode_wrench_stamped(t, truth.f)),
                             (T.HUMAN_INTENTION_TRUE.name, t, msg.encode_point_stamped(t, truth.z_hd)),
                             (T.INTENTION.name, t, msg.encode_joint_trajectory(
                                 intent.stamp_ns, names, intent.position, intent.velocity, intent.acceleration)),
                             (T.INTENTION_CARTESIAN.name, t, msg.encode_point_stamped(intent.stamp_ns,
                                                                                      intent.cartesian))])
            for o in outs:
                i, ps, c = o.command.joint_index, o.player_state, o.critic
                expected.append((T.PLAYER_STATE.for_joint(i).name, t, msg.encode_joint_trajectory(
                    ps.stamp_ns, (f"joint_{i}",), (ps.position,), (ps.velocity,), (ps.acceleration,), (ps.u2,))))
                expected.append((T.EFFORT_COMMAND.for_joint(i).name, t, msg.encode_joint_state(
                    o.command.stamp_ns, (f"joint_{i}",), (), (), (o.command.effort,))))
                if c is not None:
                    expected.append((T.CRITIC.for_joint(i).name, t, msg.encode_float64_multi_array(
                        list(c.weights) + [c.cost, c.residual], signal_cdr.critic_layout(c))))
            rec.on_cycle(k, js, wr, intent, outs, truth)

    run_scenario(sc, observer=Tee(), components=comps, true_intention_ik=lambda z, q: q)
    rec.close()
    got = {(m.topic, m.log_time_ns): m.data for m in iter_raw(tmp_path / "bag")}
    assert len(expected) >= 50 * 4
    for topic, t, data in expected:
        assert got[(topic, t)] == data, (topic, t)
