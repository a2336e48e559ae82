"""bag_series on a graph-like bag: header stamps t_k, log times = receive times (later, jittered)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common import messages as msg

from mrm_common import signal_cdr
from mrm_common import topics as T
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.signals import CriticState, EffortCommand
from mrm_tools.bag_series import series_from_bag


def _write_graph_like_bag(path, K=40, period_ns=1_000_000):
    specs = [TopicSpec(t.name, t.msgtype) for t in (T.JOINT_STATES, T.INTENTION, T.WRENCH)]
    specs += [TopicSpec(T.EFFORT_COMMAND.for_joint(1).name, T.EFFORT_COMMAND.msgtype),
              TopicSpec(T.CRITIC.for_joint(1).name, T.CRITIC.msgtype)]
    rng = np.random.default_rng(0)
    with BagWriter(path, specs) as w:
        for k in range(K):
            t = 5_000_000_000 + k * period_ns           # sim time stamps
            recv = 9_000_000_000 + k * period_ns + int(rng.integers(0, 3 * period_ns))  # wall-clock log times
            q = [0.001 * k]
            w.write(T.JOINT_STATES.name, recv, msg.encode_joint_state(t, ("joint_1",), q, [0.0], [0.0]))
            w.write(T.INTENTION.name, recv, msg.encode_joint_trajectory(t, ("joint_1",), [0.0], [0.0], [0.0]))
            w.write(T.WRENCH.name, recv, msg.encode_wrench_stamped(t, [0.0, 0.1, 0.0]))
            w.write(T.EFFORT_COMMAND.for_joint(1).name, recv, signal_cdr.effort_command_to_cdr(EffortCommand(t, 1, 0.5 * k)))
            w.write(T.CRITIC.for_joint(1).name, recv + 7,
                    signal_cdr.critic_to_cdr(CriticState(t, 1, np.array([float(k), 1.0]), 0.0, 0.0)))


def test_topics_align_on_header_stamps_and_critic_on_its_command(tmp_path):
    _write_graph_like_bag(tmp_path / "bag")
    s = series_from_bag(tmp_path / "bag", true_intention=False)
    assert s.n == 1 and len(s.t) == 40
    np.testing.assert_allclose(s.t, np.arange(40) * 1e-3, atol=1e-12)
    np.testing.assert_allclose(s.q[:, 0], 0.001 * np.arange(40), atol=1e-12)
    np.testing.assert_allclose(s.effort[:, 0], 0.5 * np.arange(40), atol=1e-12)
    # the critic of cycle k carries weight k: paired with the k-th command despite jittered log times
    np.testing.assert_allclose(s.weights[0][:, 0], np.arange(40), atol=1e-12)


@pytest.mark.slow
def test_estimated_force_run_keeps_the_published_estimate_beside_the_true_force(tmp_path):
    """force_source: estimated — the bag's wrench is f̂; the series scores the true force and keeps f̂,
    and Fig. 6 draws both."""
    from mrm_tools.figures import fig_force
    from mrm_tools.sim_recorder import record_lockstep_bag

    bag = record_lockstep_bag(tmp_path / "est", duration_s=0.6, overrides={"human.force_source": "estimated"})
    s = series_from_bag(bag)
    assert s.meta["force_source"] == "true"
    assert s.force_estimate is not None and s.force_estimate.shape == s.force.shape
    assert np.isfinite(s.force_estimate).all()
    assert np.all(s.force_estimate[:, 2] == 0.0) and not np.allclose(s.force_estimate, s.force)
    assert fig_force([s], tmp_path / "force.png").exists()
