"""read_series returns exactly the values written, per contract type."""

from __future__ import annotations

import numpy as np

from mrm_common import messages as M

from mrm_common import signal_cdr
from mrm_common.bag import BagWriter, TopicSpec, read_series
from mrm_common.signals import CriticState, EffortCommand, JointStateSample, PlayerState, WrenchSample


def test_series_of_contract_topics(tmp_path):
    rng = np.random.default_rng(4)
    n = 50
    q, qd, tau = rng.normal(size=(n, 2)), rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    force, z = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    w = rng.normal(size=(n, 5))
    specs = [TopicSpec("/mrm/joint_states", M.JOINT_STATE), TopicSpec("/mrm/wrench", M.WRENCH_STAMPED),
             TopicSpec("/mrm/joint_1/effort_command", M.JOINT_STATE),
             TopicSpec("/mrm/joint_1/player_state", M.JOINT_TRAJECTORY),
             TopicSpec("/mrm/joint_1/critic", M.FLOAT64_MULTI_ARRAY),
             TopicSpec("/mrm/intention_cartesian", M.POINT_STAMPED), TopicSpec("/mrm/estop", M.BOOL, "transient_local"),
             TopicSpec("/mrm/run_info", M.STRING, "transient_local"), TopicSpec("/clock", M.CLOCK)]
    path = tmp_path / "bag"
    t0 = 5_000_000_000
    with BagWriter(path, specs) as bag:
        bag.write("/mrm/run_info", t0, M.encode_string("seed: 1"))
        for k in range(n):
            t = t0 + k * 1_000_000
            bag.write("/clock", t, M.encode_clock(t))
            bag.write("/mrm/joint_states", t + 7, signal_cdr.joint_state_to_cdr(JointStateSample(t, q[k], qd[k], tau[k])))
            bag.write("/mrm/wrench", t + 8, signal_cdr.wrench_to_cdr(WrenchSample(t, force[k])))
            bag.write("/mrm/joint_1/effort_command", t + 9, signal_cdr.effort_command_to_cdr(EffortCommand(t, 1, tau[k, 0])))
            bag.write("/mrm/joint_1/player_state", t + 9,
                      signal_cdr.player_state_to_cdr(PlayerState(t, 1, q[k, 0], qd[k, 0], 0.5, -tau[k, 1])))
            bag.write("/mrm/joint_1/critic", t + 9,
                      signal_cdr.critic_to_cdr(CriticState(t, 1, w[k], float(k), -1.0, (("own", 3), ("neighbours", 2)))))
            bag.write("/mrm/intention_cartesian", t + 9, M.encode_point_stamped(t, z[k]))
            bag.write("/mrm/estop", t + 9, M.encode_bool(k == n - 1))
    series = read_series(path)
    stamps = t0 + np.arange(n) * 1_000_000
    js = series["/mrm/joint_states"]
    assert js.names == ("joint_1", "joint_2") and len(js) == n
    assert np.array_equal(js.stamp_ns, stamps) and np.array_equal(js.log_time_ns, stamps + 7)
    assert np.array_equal(js.fields["position"], q) and np.array_equal(js.fields["effort"], tau)
    assert np.allclose(js.t, np.arange(n) * 1e-3)
    assert np.array_equal(series["/mrm/wrench"].fields["force"], force)
    assert np.array_equal(series["/mrm/wrench"].fields["torque"], np.zeros((n, 3)))
    cmd = series["/mrm/joint_1/effort_command"]
    assert cmd.fields["position"].shape == (n, 0) and np.array_equal(cmd.fields["effort"][:, 0], tau[:, 0])
    ps = series["/mrm/joint_1/player_state"]
    assert np.array_equal(ps.fields["effort"][:, 0], -tau[:, 1]) and np.all(ps.fields["accelerations"] == 0.5)
    assert np.array_equal(ps.fields["time_from_start_ns"], np.zeros(n))
    critic = series["/mrm/joint_1/critic"]
    assert critic.names == ("own", "neighbours", "cost", "residual")
    assert np.array_equal(critic.fields["data"][:, :5], w) and np.array_equal(critic.fields["data"][:, 5], np.arange(n))
    assert np.array_equal(series["/mrm/intention_cartesian"].fields["point"], z)
    assert series["/mrm/estop"].fields["data"].tolist() == [False] * (n - 1) + [True]
    assert series["/mrm/run_info"].values == ["seed: 1"]
    assert np.array_equal(series["/clock"].stamp_ns, stamps)
    assert set(read_series(path, ["/clock"])) == {"/clock"}
