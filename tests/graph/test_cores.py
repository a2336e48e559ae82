"""ROS-free cores of the nodes: the player scheduler (lockstep buffering by stamp; the tests up to
the lag-0 ones use the contract-v2 order, ``intention_lag=1``), the bridge core (watchdog on
published ticks), the latency tracker."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.safety import MODE_COMMAND, MODE_DAMPING
from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState
from mrm_control.nodes.player_core import PlayerScheduler
from mrm_common.run_timing import LatencyStats

T = 1_000_000


def meas(k):
    return JointMeasurement(k * T, 0.1 * k, 0.0, 0.0)


def intent(k):
    return IntentionSample(k * T, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(3))


def state(j, k):
    return PlayerState(k * T, j, 0.0, 0.0, 0.0, float(k))


def test_lockstep_first_tick_has_no_inputs_then_waits_for_k_minus_1():
    s = PlayerScheduler((2,), lockstep=True, intention_lag=1)
    s.add_measurement(meas(0))
    (m, i, nb), = list(s.ready())
    assert m.stamp_ns == 0 and i is None and nb == {}
    s.add_measurement(meas(1))
    assert list(s.ready()) == []  # needs intention(0) and player 2's state(0)
    s.add_intention(intent(0))
    assert list(s.ready()) == []
    s.add_state(state(2, 1))  # the wrong cycle does not help
    assert list(s.ready()) == []
    s.add_state(state(2, 0))
    (m, i, nb), = list(s.ready())
    assert m.stamp_ns == T and i.stamp_ns == 0 and nb[2].stamp_ns == 0


def test_lockstep_out_of_order_arrivals_release_ticks_in_order_once():
    s = PlayerScheduler((1, 3), lockstep=True, intention_lag=1)
    for k in range(4):
        s.add_measurement(meas(k))
    got = [m.stamp_ns for m, _, _ in s.ready()]
    assert got == [0]
    for k in (2, 0, 1):  # intention and states arrive shuffled
        s.add_intention(intent(k))
        s.add_state(state(3, k))
        s.add_state(state(1, k))
    got = [(m.stamp_ns, i.stamp_ns, nb[1].stamp_ns, nb[3].stamp_ns) for m, i, nb in s.ready()]
    assert got == [(T, 0, 0, 0), (2 * T, T, T, T), (3 * T, 2 * T, 2 * T, 2 * T)]
    assert list(s.ready()) == []
    s.add_measurement(meas(2))  # a repeated (stale) measurement is never computed again
    assert list(s.ready()) == []


def test_realtime_uses_newest_older_inputs_without_waiting():
    s = PlayerScheduler((2,), lockstep=False, intention_lag=1)
    s.add_intention(intent(3))
    s.add_intention(intent(5))
    s.add_state(state(2, 4))
    s.add_measurement(meas(5))
    (m, i, nb), = list(s.ready())
    assert i.stamp_ns == 3 * T and nb[2].stamp_ns == 4 * T  # strictly older than t_5


def test_realtime_waits_for_the_previous_ticks_intention_and_states_while_they_are_coming():
    """Real time: tick k waits for intention(k−1) and the neighbours' state(k−1) (the lockstep inputs)
    while their streams are alive; it then uses the newest older than t_k, as without the wait."""
    span = 10 * T
    s = PlayerScheduler((2,), lockstep=False, intention_lag=1, alive_ticks=10)
    s.add_measurement(meas(0))
    assert len(list(s.ready(0, span))) == 1  # the first tick never waits
    s.add_intention(intent(0))
    s.add_state(state(2, 0))
    s.add_measurement(meas(1))
    assert [m.stamp_ns for m, _, _ in s.ready(T, span)] == [T]  # its inputs (of tick 0) are in
    s.add_measurement(meas(2))
    assert list(s.ready(2 * T, span)) == [] and s.waited_ticks == 1  # intention(1), state(1) not yet
    s.add_state(state(2, 1))
    assert list(s.ready(2 * T, span)) == [] and s.waited_ticks == 1  # still intention(1); counted once
    s.add_intention(intent(1))
    (m, i, nb), = list(s.ready(2 * T, span))
    assert (m.stamp_ns, i.stamp_ns, nb[2].stamp_ns) == (2 * T, T, T) and s.wait_ended_by_newer == 0


def test_realtime_input_wait_ends_with_a_newer_sample_or_for_a_dead_input_and_a_late_tick_waits_if_newest():
    span = 3 * T  # the lateness bound [ns]; alive_ticks 3: an input 3 ticks old is not waited for
    s = PlayerScheduler((), lockstep=False, intention_lag=1, alive_ticks=3)
    s.add_measurement(meas(0))
    s.add_intention(intent(0))
    s.add_measurement(meas(1))
    assert [m.stamp_ns for m, _, _ in s.ready(T, span)] == [0, T]
    s.add_measurement(meas(2))
    assert list(s.ready(2 * T, span)) == []  # intention(1) is coming (intention(0) is 2 ticks old)
    s.add_measurement(meas(3))  # a newer sample: tick 2 goes (a period late) with intention(0); 3 waits
    assert [(m.stamp_ns, i.stamp_ns) for m, i, _ in s.ready(3 * T, span)] == [(2 * T, 0)]
    s.add_measurement(meas(4))  # tick 3 goes; for tick 4 intention(0) is 4 ticks old: dead, no wait
    assert [m.stamp_ns for m, _, _ in s.ready(4 * T, span)] == [3 * T, 4 * T]
    assert (s.waited_ticks, s.wait_ended_by_newer) == (2, 2)
    s.add_intention(intent(3))
    s.add_measurement(meas(5))
    assert list(s.ready(5 * T, span)) == []  # intention(4) is coming again
    late = []
    assert list(s.ready(9 * T, span, lambda: late.append(1))) == [] and late == []  # late, but the newest: waits on
    s.add_intention(intent(4))
    assert [m.stamp_ns for m, _, _ in s.ready(9 * T, span, lambda: late.append(1))] == [5 * T] and late == []
    for k in (6, 7, 8):  # fell behind: a late tick with two newer ones in is skipped (counted), with one not
        s.add_measurement(meas(k))
    assert [m.stamp_ns for m, _, _ in s.ready(12 * T, span, lambda: late.append(1))] == [7 * T, 8 * T]
    assert late == [1]  # tick 8: intention(4) is now 3 ticks old (5, 6, 7 since): not waited for


def test_realtime_input_wait_counts_ticks_not_ns_when_the_emulator_slips():
    """An emulator that waited spaces its stamps several periods apart: the previous tick's inputs
    are then older than the lateness bound in ns but one tick old, and are still waited for."""
    s = PlayerScheduler((2,), lockstep=False, intention_lag=1, alive_ticks=10)
    for k in (0, 15, 30):  # 15 periods between samples (slipped)
        s.add_measurement(meas(k))
        assert len(list(s.ready(k * T, 10 * T))) == 1
        if k < 30:
            s.add_intention(intent(k))
            s.add_state(state(2, k))
    s.add_measurement(meas(45))
    s.add_state(state(2, 30))
    assert list(s.ready(45 * T, 10 * T)) == []  # intention(30) not in yet: waits though 15 periods passed
    s.add_intention(intent(30))
    assert len(list(s.ready(45 * T, 10 * T))) == 1


def test_realtime_waits_for_a_stream_not_heard_from_only_during_the_first_alive_ticks():
    s = PlayerScheduler((2,), lockstep=False, intention_lag=1, alive_ticks=3)
    s.add_measurement(meas(0))
    assert len(list(s.ready(0, 10 * T))) == 1
    s.add_measurement(meas(1))
    s.add_state(state(2, 0))
    assert list(s.ready(T, 10 * T)) == []  # no intention ever: the estimator may be starting
    s.add_measurement(meas(2))  # a newer sample releases tick 1; tick 2 waits too (2 ticks seen)
    s.add_state(state(2, 1))
    assert [m.stamp_ns for m, _, _ in s.ready(2 * T, 10 * T)] == [T]
    s.add_measurement(meas(3))
    s.add_state(state(2, 2))
    assert [m.stamp_ns for m, _, _ in s.ready(3 * T, 10 * T)] == [2 * T, 3 * T]  # 3 ticks, none yet: not coming


def test_realtime_never_waits_without_a_bound_or_with_its_inputs_in():
    s = PlayerScheduler((2,), lockstep=False, intention_lag=1)
    for k in range(5):
        s.add_measurement(meas(k))
        assert len(list(s.ready(k * T, None))) == 1  # no alive_ticks: as before (nothing waited for)
        if k == 0:
            s.add_intention(intent(0))
    c = PlayerScheduler((2,), lockstep=False, intention_lag=1, alive_ticks=10)
    for k in range(5):  # inputs always in before the next sample (the composed process): never waits
        c.add_measurement(meas(k))
        assert len(list(c.ready(k * T, 10 * T))) == 1
        c.add_intention(intent(k))
        c.add_state(state(2, k))
    assert c.waited_ticks == 0


def test_realtime_tick_older_than_the_bound_is_skipped_and_counted():
    """Real time: a tick older than the bound (the command lifetime) when its turn comes is skipped
    (its answer would be refused) and counted if a newer one is in; one within the bound, or the
    newest (an emulator waiting for it publishes no newer one), is answered however late."""
    late_ns = 2 * T
    s = PlayerScheduler((), lockstep=False, intention_lag=1)
    skipped = []
    for k in (1, 2, 3, 4):
        s.add_measurement(meas(k))
    got = [m.stamp_ns for m, _, _ in s.ready(now_ns=4 * T - 1, late_ns=late_ns, on_late=lambda: skipped.append(1))]
    assert got == [2 * T, 3 * T, 4 * T] and len(skipped) == 1  # t_1 is nearly 3 periods old; t_2 under 2
    s.add_measurement(meas(5))
    assert [m.stamp_ns for m, _, _ in s.ready(now_ns=8 * T, late_ns=late_ns)] == [5 * T]  # late, but the newest
    for k in (6, 7):
        s.add_measurement(meas(k))
    lockstep_off = [m.stamp_ns for m, _, _ in s.ready(now_ns=99 * T, late_ns=None)]
    assert lockstep_off == [6 * T, 7 * T]  # no bound: nothing is late
    ls = PlayerScheduler((), lockstep=True, intention_lag=1)
    ls.add_measurement(meas(0))
    assert len(list(ls.ready(now_ns=99 * T, late_ns=late_ns))) == 1  # lockstep is never late


def test_lag0_lockstep_tick_waits_for_its_own_intention_and_the_previous_states():
    """D11: tick k needs intention(k) (the estimator answers the sample first), neighbours still from k−1."""
    s = PlayerScheduler((2,), lockstep=True)
    s.add_measurement(meas(0))
    assert list(s.ready()) == []  # even the first tick waits for intention(0)
    s.add_intention(intent(0))
    (m, i, nb), = list(s.ready())
    assert m.stamp_ns == 0 and i.stamp_ns == 0 and nb == {}
    s.add_measurement(meas(1))
    s.add_state(state(2, 0))
    assert list(s.ready()) == []  # intention(0) is not tick 1's
    s.add_intention(intent(1))
    (m, i, nb), = list(s.ready())
    assert (m.stamp_ns, i.stamp_ns, nb[2].stamp_ns) == (T, T, 0)


def test_lag0_realtime_waits_for_this_ticks_intention_then_takes_it():
    span = 10 * T
    s = PlayerScheduler((2,), lockstep=False, alive_ticks=10)
    s.add_measurement(meas(0))
    assert list(s.ready(0, span)) == []  # the first tick waits for its own intention (no neighbour state due)
    s.add_intention(intent(0))
    (m, i, nb), = list(s.ready(0, span))
    assert (m.stamp_ns, i.stamp_ns, nb) == (0, 0, {})
    s.add_state(state(2, 0))
    s.add_measurement(meas(1))
    assert list(s.ready(T, span)) == [] and s.waited_ticks == 2  # intention(1) is coming
    s.add_intention(intent(1))
    (m, i, nb), = list(s.ready(T, span))
    assert (m.stamp_ns, i.stamp_ns, nb[2].stamp_ns) == (T, T, 0)  # at or before t_k; states strictly older
    s.add_measurement(meas(2))
    s.add_measurement(meas(3))  # a newer sample ends the wait: tick 2 goes with intention(1)
    assert [(m.stamp_ns, i.stamp_ns) for m, i, _ in s.ready(3 * T, span)] == [(2 * T, T)]
    first = PlayerScheduler((), lockstep=False, alive_ticks=10)
    first.add_measurement(meas(0))
    first.add_measurement(meas(1))  # no estimator yet: a newer sample releases the first tick without q̂
    assert [(m.stamp_ns, i) for m, i, _ in first.ready(T, span)][:1] == [(0, None)]


def test_intention_lag_is_zero_or_one():
    with pytest.raises(ValueError, match="intention_lag"):
        PlayerScheduler((), lockstep=True, intention_lag=2)


def test_latency_tracker_completes_a_cycle_when_every_player_answered():
    lat = LatencyStats(2)
    lat.published(0, 1_000)
    assert not lat.command(0, 1, 2_000)
    assert not lat.command(0, 1, 2_500)  # duplicate
    assert lat.missing(0) == [2]
    assert lat.command(0, 2, 4_000)
    assert lat.samples_us == [pytest.approx(3.0)]
    assert not lat.command(7, 1, 9_000)  # never published


def test_bridge_core_lifetime_counts_only_published_ticks():
    from mrm_common.ros.scenario_select import node_scenario
    from mrm_common.signals import EffortCommand
    from mrm_sim.nodes.bridge_core import SimBridgeCore

    sc = node_scenario("nominal", duration=0.1)
    T_ = int(round(1e9 / sc.rate_hz))
    life = 3  # periods
    core = SimBridgeCore(sc, command_lifetime_s=life * T_ * 1e-9, arm_after_commands=1)
    sup = core.supervisor
    published = []
    core.sink = published.append
    core.begin(0)
    sup.set_enable(True, 0)
    for i in (1, 2):
        assert core.offer_command(EffortCommand(0, i, 0.01)) is None
    core.step(True)  # applies command(0) over [t_0, t_1): fresh
    assert core.last_output.reasons == ["", ""] and [s_.k for s_ in published] == [0, 1]
    for i in (1, 2):
        assert core.offer_command(EffortCommand(T_, i, 0.01)) is None
    # the bridge misses ticks 2..6 (nothing published): command(1) is held, never stale
    for _ in range(5):
        core.step(False)
    assert core.last_output.modes == [MODE_COMMAND] * 2 and sup.stale_joints == []
    assert sup.counters.held[1] == 4  # cycles 2..5 (cycle 1 had its own command)
    # cycle 6 (unpublished) and the published ticks 7, 8, 9, never answered: held while within the lifetime
    for _ in range(life + 1):
        core.step(True)
        assert core.last_output.modes == [MODE_COMMAND] * 2, core.k
    core.step(True)
    assert core.last_output.modes == [MODE_DAMPING] * 2 and core.last_output.reasons == ["expired"] * 2
    assert sup.stale_joints == []  # damped, not latched: the watchdog (100 ms) has not passed
    assert np.all(np.abs(core.last_output.effort) <= sup.limits.effort)


def test_new_run_detected_only_after_consecutive_rejected_ticks():
    from mrm_control.nodes.player_core import NewRunDetector

    d = NewRunDetector(T, needed=3)
    assert not d.rejected(5 * T)  # one stale message: nothing
    assert not d.rejected(2 * T)  # not one period after the previous: starts again
    assert not d.rejected(3 * T)
    assert d.rejected(4 * T)  # three consecutive ticks of a new run
    assert not d.rejected(5 * T)  # detection resets the count
    d.clear()
    assert not d.rejected(6 * T) and not d.rejected(7 * T)
    # an emulator that slipped: whole periods apart still make a run; off the grid or back in time does not
    d.clear()
    assert not d.rejected(10 * T) and not d.rejected(13 * T) and d.rejected(15 * T)
    assert not d.rejected(20 * T) and not d.rejected(20 * T + T // 2) and not d.rejected(21 * T + T // 2 - 7)
    assert not d.rejected(30 * T) and not d.rejected(29 * T) and not d.rejected(30 * T)


@pytest.mark.parametrize("delay", [0, 1])
def test_bridge_core_holds_a_command_the_lifetime_past_its_own_period(delay):
    """With or without the one-period delay, a command drives its own period and is then held for
    exactly the lifetime (published periods) before the joint is damped: the delay moves the period a
    command is for, never its life."""
    from mrm_common.ros.scenario_select import node_scenario
    from mrm_common.signals import EffortCommand
    from mrm_sim.nodes.bridge_core import SimBridgeCore

    sc = node_scenario("nominal", duration=0.1)
    T_ = int(round(1e9 / sc.rate_hz))
    life = 3
    core = SimBridgeCore(sc, command_lifetime_s=life * T_ * 1e-9, arm_after_commands=1,
                         command_delay_periods=delay)
    core.sink = lambda s: None
    core.begin(0)
    core.supervisor.set_enable(True, 0)
    for i in (1, 2):
        assert core.offer_command(EffortCommand(0, i, 0.01)) is None
    driven = 0
    for _ in range(life + 4):
        core.step(True)
        if core.last_output.modes == [MODE_COMMAND] * 2 and np.allclose(core.last_output.effort, 0.01):
            driven += 1
        elif driven:
            break
    assert driven == 1 + life and core.last_output.reasons == ["expired"] * 2


def test_bridge_core_one_period_delay_applies_each_command_a_period_later():
    """command_delay_periods = 1: the published sample k+1 is the state integrated right after sample k was
    published, and the command answering sample k drives [t_k+1, t_k+2). Oracle: a second plant of the same
    scenario stepped by hand with the commands shifted by one period (damping before the first)."""
    from mrm_common.ros.scenario_select import node_scenario
    from mrm_common.signals import EffortCommand
    from mrm_sim.nodes.bridge_core import SimBridgeCore
    from mrm_sim.scenario_plant import make_plant

    sc = node_scenario("nominal", duration=0.1)
    T_ = int(round(1e9 / sc.rate_hz))
    core = SimBridgeCore(sc, arm_after_commands=1, command_delay_periods=1)
    published = []
    core.sink = published.append
    core.begin(0)
    core.supervisor.set_enable(True, 0)
    efforts = [0.05 * (k % 3) - 0.02 for k in range(8)]
    applied = []
    for k, e in enumerate(efforts):
        for i in (1, 2):
            assert core.offer_command(EffortCommand(k * T_, i, e)) is None
        core.step(True)  # publishes sample k+1 (integrated before command k existed), integrates the next period
        applied.append(core.last_output.effort.copy())
    assert [s.k for s in published] == list(range(len(efforts) + 1))
    assert all(s.stamp_ns == s.k * T_ for s in published)
    # the period [t_k+1, t_k+2) ran on command k
    for k in range(len(efforts)):
        assert np.allclose(applied[k], efforts[k]), (k, applied[k])
    oracle = make_plant(sc)
    first = core.supervisor.safe_torque(published[0].joint_state.velocity)  # [t_0, t_1): no command yet
    oracle.step(first)
    for k in range(len(efforts) - 1):
        oracle.step(np.full(2, efforts[k]))
        js, _ = oracle.measure((k + 2) * T_)
        assert np.allclose(js.position, published[k + 2].joint_state.position, atol=1e-12), k
    with pytest.raises(ValueError, match="command_delay_periods"):
        SimBridgeCore(sc, command_delay_periods=2)


def test_sim_bridge_core_slip_integrates_nothing_for_the_late_ticks_and_restamps():
    """Oracle: a second core of the same scenario that never slips. After a slip of 7 periods the slipping
    core's samples are the other's, sample for sample, stamped 7 periods later (delay 1: the sample
    integrated ahead is restamped too)."""
    from mrm_common.ros.scenario_select import node_scenario
    from mrm_common.signals import EffortCommand
    from mrm_sim.nodes.bridge_core import SimBridgeCore

    sc = node_scenario("nominal", duration=0.1)
    T_ = int(round(1e9 / sc.rate_hz))
    cores, seen = [], []
    for _ in range(2):
        core = SimBridgeCore(sc, arm_after_commands=1, command_delay_periods=1)
        got = []
        core.sink = got.append
        core.begin(0)
        core.supervisor.set_enable(True, 0)
        cores.append(core)
        seen.append(got)
    assert cores[0].slips and not SimBridgeCore(sc, catch_up=True).slips
    for k in range(6):
        for c in cores:
            for i in (1, 2):
                assert c.offer_command(EffortCommand(c.stamp(c.k), i, 0.02 * (i + k))) is None
        if k == 3:
            cores[1].slip(7)
        for c in cores:
            c.step(True)
    a, b = seen
    assert [s.k for s in a] == [s.k for s in b] == list(range(7))
    for sa, sb in zip(a, b):
        np.testing.assert_array_equal(sa.joint_state.position, sb.joint_state.position)
        shift = 7 * T_ if sa.k >= 4 else 0
        assert sb.stamp_ns == sa.stamp_ns + shift == sb.joint_state.stamp_ns == sb.wrench.stamp_ns
