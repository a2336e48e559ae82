"""SafetySupervisor: state machine, watchdog, limits, force monitor; outputs always within limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrm_common.errors import ConfigError, SafetyError
from mrm_common.safety import (
    COMPLIANT_STOP, DEFAULT_COMMAND_LIFETIME_S, DEFAULT_WATCHDOG_S, DISABLED, ENABLED, ESTOP, MODE_COMMAND,
    MODE_DAMPING, MODE_OFF, JointLimits, SafetyConfig, SafetySupervisor,
)

T = 2_000_000  # 500 Hz


def make(n: int = 2, **cfg) -> SafetySupervisor:
    lim = JointLimits(effort=np.full(n, 5.0), velocity=np.full(n, 3.0), position_low=np.full(n, -2.0),
                      position_high=np.full(n, 2.0), damping=np.full(n, 1.5))
    cfg.setdefault("arm_after_commands", 1)
    # the watchdog at the lifetime (latch at expiry) unless a test sets it: the latch tests below
    cfg.setdefault("watchdog_s", cfg.get("command_lifetime_s", DEFAULT_COMMAND_LIFETIME_S))
    return SafetySupervisor(lim, SafetyConfig(period_ns=T, force_bound_n=cfg.pop("force_bound_n", 2.6), **cfg))


def feed(s: SafetySupervisor, k: int, efforts) -> None:
    for j, e in enumerate(efforts, start=1):
        assert s.offer_command(j, e, k * T, k * T) is None


def test_starts_disabled_torque_off_until_enable():
    s = make()
    feed(s, 0, [1.0, -1.0])
    out = s.output(T, [0, 0], [0.5, 0.5])
    assert s.state == DISABLED and out.modes == [MODE_OFF] * 2 and np.all(out.effort == 0)
    s.set_enable(True, T)
    out = s.output(T, [0, 0], [0.5, 0.5])
    assert out.modes == [MODE_COMMAND] * 2
    np.testing.assert_array_equal(out.effort, [1.0, -1.0])


def test_no_command_yet_gives_damping_not_zero():
    s = make()
    s.set_enable(True, 0)
    out = s.output(T, [0, 0], [0.4, -2.0])
    assert out.modes == [MODE_DAMPING] * 2
    np.testing.assert_allclose(out.effort, [-1.5 * 0.4, -1.5 * -2.0])


LIFE = 4  # periods: make() uses a lifetime of 4·T = 8 ms


def test_late_command_is_held_and_counted_within_the_lifetime():
    s = make(command_lifetime_s=LIFE * T * 1e-9)
    s.set_enable(True, 0)
    feed(s, 0, [1.0, 2.0])
    assert s.output(0, [0, 0], [0, 0]).reasons == ["", ""]  # fresh: the command of its own cycle
    assert s.held_cycles == 0
    feed(s, 1, [1.5, 2.5])
    for k in range(2, 2 + LIFE):  # joint 2 silent from k = 2: its command of cycle 1 is held
        assert s.offer_command(1, 0.1 * k, k * T, k * T) is None
        out = s.output(k * T, [0, 0], [1.0, 1.0])
        assert out.modes == [MODE_COMMAND] * 2 and out.reasons == ["", "held"]
        np.testing.assert_array_equal(out.effort, [0.1 * k, 2.5])  # zero-order hold, not damping
    assert s.counters.held[2] == LIFE and s.counters.held[1] == 0 and s.held_cycles == LIFE
    assert s.counters.longest_hold[2] == LIFE and s.level() == 0 and s.stale_joints == []
    # the late command of cycle 4 arrives: accepted (newer than the held one), held once more, then fresh again
    assert s.offer_command(2, -1.0, 4 * T, 5 * T) is None
    assert s.output(5 * T, [0, 0], [0, 0]).effort[1] == -1.0 and s.counters.held[2] == LIFE + 1
    feed(s, 6, [0.0, 0.5])
    out = s.output(6 * T, [0, 0], [0, 0])
    assert out.reasons == ["", ""] and s.counters.longest_hold[2] == LIFE + 1
    st = s.status()
    assert st["held_cycles"] == str(LIFE + 1) and st["joint_2_held_cycles"] == str(LIFE + 1)
    assert st["longest_hold_cycles"] == str(LIFE + 1)


def test_stale_past_the_lifetime_damped_and_latched_until_enable():
    s = make(command_lifetime_s=LIFE * T * 1e-9)
    s.set_enable(True, 0)
    for k in range(5):
        feed(s, k, [1.0, 1.0])
        assert s.output(k * T, [0, 0], [0, 0]).modes == [MODE_COMMAND] * 2
    # joint 2 dies after its command for k = 4; joint 1 goes on
    for k in range(5, 5 + LIFE):
        assert s.offer_command(1, 1.0, k * T, k * T) is None
        out = s.output(k * T, [0, 0], [1.0, 1.0])  # age (k - 4)·T <= lifetime: held
        assert out.modes == [MODE_COMMAND, MODE_COMMAND] and out.reasons[1] == "held"
    k = 5 + LIFE
    assert s.offer_command(1, 1.0, k * T, k * T) is None
    out = s.output(k * T, [0, 0], [1.0, 1.0])  # age (LIFE + 1)·T > lifetime: stale -> damping
    assert out.modes == [MODE_COMMAND, MODE_DAMPING] and out.reasons[1] == "stale"
    assert out.effort[1] == pytest.approx(-1.5)
    assert s.level() == 2 and s.stale_joints == [2] and s.stale_at_ns[2] == k * T
    assert s.counters.held[2] == LIFE  # the held cycles before, not the damped one
    # the controller comes back: commands accepted but not applied until enable
    feed(s, k + 1, [1.0, 2.0])
    assert s.output((k + 1) * T, [0, 0], [0, 0]).modes == [MODE_COMMAND, MODE_DAMPING]
    s.set_enable(True, (k + 1) * T)
    feed(s, k + 2, [1.0, 2.0])
    out = s.output((k + 2) * T, [0, 0], [0, 0])
    assert out.modes == [MODE_COMMAND] * 2 and out.effort[1] == 2.0 and s.level() == 0


def test_expired_command_damps_until_a_fresh_one_and_only_the_watchdog_latches():
    """Lifetime < watchdog: past the lifetime the joint is damped (``expired``, counted, not latched)
    and its next fresh command is applied at once; a joint silent past the watchdog is latched."""
    WD = 10  # periods
    s = make(command_lifetime_s=LIFE * T * 1e-9, watchdog_s=WD * T * 1e-9)
    s.set_enable(True, 0)
    feed(s, 0, [1.0, 1.0])
    s.output(0, [0, 0], [0, 0])
    reasons = []
    for k in range(1, WD + 2):  # joint 2 silent after its command of cycle 0
        assert s.offer_command(1, 1.0, k * T, k * T) is None
        reasons.append(s.output(k * T, [0, 0], [1.0, 1.0]).reasons[1])
        if k == LIFE + 3:  # a stalled controller: damped a few cycles, its fresh command back at once
            assert s.stale_joints == [] and s.level() == 1
    assert reasons[:LIFE] == ["held"] * LIFE  # ages 1..LIFE periods
    assert reasons[LIFE:WD] == ["expired"] * (WD - LIFE)  # ages LIFE+1..WD
    assert reasons[WD] == "stale" and s.stale_joints == [2] and s.stale_at_ns[2] == (WD + 1) * T
    assert s.counters.expired[2] == WD - LIFE and s.status()["joint_2_expired_cycles"] == str(WD - LIFE)
    assert s.counters.stale_events == 1 and s.level() == 2
    # the stalled-then-back case: a second supervisor, joint 2 answers again before the watchdog
    s = make(command_lifetime_s=LIFE * T * 1e-9, watchdog_s=WD * T * 1e-9)
    s.set_enable(True, 0)
    feed(s, 0, [1.0, 1.0])
    for k in range(1, LIFE + 3):
        assert s.offer_command(1, 1.0, k * T, k * T) is None
        out = s.output(k * T, [0, 0], [1.0, 1.0])
    assert out.reasons[1] == "expired" and out.effort[1] == pytest.approx(-1.5)
    k = LIFE + 3
    feed(s, k, [1.0, 2.0])
    out = s.output(k * T, [0, 0], [1.0, 1.0])
    assert out.modes == [MODE_COMMAND] * 2 and out.effort[1] == 2.0 and s.stale_joints == [] and s.level() == 0


def test_default_watchdog_is_longer_than_the_lifetime_and_checked():
    assert DEFAULT_WATCHDOG_S > DEFAULT_COMMAND_LIFETIME_S
    assert SafetyConfig(period_ns=T).watchdog_periods == round(DEFAULT_WATCHDOG_S * 1e9 / T)
    with pytest.raises(ConfigError, match="watchdog_s"):
        SafetyConfig(period_ns=T, command_lifetime_s=0.02, watchdog_s=0.01)
    with pytest.raises(ConfigError, match="watchdog_s"):
        SafetyConfig(period_ns=T, watchdog_s=math.inf)


def test_zero_lifetime_is_the_one_cycle_deadline():
    s = make(command_lifetime_s=0.0)
    s.set_enable(True, 0)
    feed(s, 0, [1.0, 1.0])
    assert s.output(0, [0, 0], [0, 0]).modes == [MODE_COMMAND] * 2
    assert s.offer_command(1, 1.0, T, T) is None
    out = s.output(T, [0, 0], [1.0, 1.0])
    assert out.modes == [MODE_COMMAND, MODE_DAMPING] and s.stale_joints == [2] and s.held_cycles == 0


def test_bad_lifetime_named():
    with pytest.raises(ConfigError, match="command_lifetime_s"):
        SafetyConfig(period_ns=T, command_lifetime_s=-0.001)
    with pytest.raises(ConfigError, match="command_lifetime_s"):
        SafetyConfig(period_ns=T, command_lifetime_s=math.nan)


def test_estop_torque_off_next_tick_latched_and_refuses_enable():
    s = make()
    s.set_enable(True, 0)
    feed(s, 0, [3.0, 3.0])
    assert np.all(s.output(T, [0, 0], [0, 0]).effort == 3.0)
    s.set_estop(True, T + 10)
    out = s.output(2 * T, [0, 0], [1, 1])
    assert s.state == ESTOP and np.all(out.effort == 0) and out.modes == [MODE_OFF] * 2
    assert s.torque_off_at_ns - s.estop_at_ns <= T
    with pytest.raises(SafetyError):
        s.set_enable(True, 3 * T)
    assert s.counters.refused_enables == 1 and s.state == ESTOP
    assert s.counters.enables == 1 and s.status()["enables"] == "1"  # the refused one is not counted
    s.set_estop(False, 4 * T)
    assert s.state == DISABLED  # clearing the latch does not re-enable
    s.set_enable(True, 4 * T)
    assert s.state == ENABLED and s.counters.enables == 2


def test_force_monitor_compliant_stop_after_trip_cycles():
    s = make(force_trip_cycles=3)
    s.set_enable(True, 0)
    for k in range(3):
        s.observe_force([0.0, 3.0, 0.0])  # |f| = 3 N > b_f = 2.6 N
        feed(s, k, [2.0, 2.0])
        out = s.output((k + 1) * T, [0, 0], [0.2, 0.2])
    assert s.state == COMPLIANT_STOP and out.modes == [MODE_DAMPING] * 2
    np.testing.assert_allclose(out.effort, [-0.3, -0.3])
    s.observe_force([0.0, 0.0, 0.0])
    assert s.state == COMPLIANT_STOP  # latched
    s.set_enable(True, 4 * T)
    assert s.state == ENABLED


def test_force_below_bound_or_interrupted_never_trips():
    s = make(force_trip_cycles=3)
    s.set_enable(True, 0)
    for f in ([0, 3, 0], [0, 3, 0], [0, 1, 0], [0, 3, 0], [0, 3, 0], [0, 2.5, 0]):
        s.observe_force(f)
    assert s.state == ENABLED


def test_torque_velocity_and_position_limits():
    s = make()
    s.set_enable(True, 0)
    feed(s, 0, [50.0, -50.0])
    out = s.output(T, [0, 0], [0, 0])
    np.testing.assert_array_equal(out.effort, [5.0, -5.0])
    feed(s, 1, [1.0, 1.0])
    out = s.output(2 * T, [0, 0], [4.0, 0.0])  # joint 1 too fast
    assert out.modes[0] == MODE_DAMPING and out.effort[0] == pytest.approx(-5.0)  # -1.5*4 clipped
    feed(s, 2, [1.0, -1.0])
    out = s.output(3 * T, [2.5, -2.5], [0.0, 0.0])  # both beyond the range, commands push outwards
    np.testing.assert_array_equal(out.effort, [0.0, 0.0])
    feed(s, 3, [-1.0, 1.0])
    out = s.output(4 * T, [2.5, -2.5], [0.0, 0.0])  # pushing back inwards is allowed
    np.testing.assert_array_equal(out.effort, [-1.0, 1.0])


@pytest.mark.parametrize("stamp,reason", [(3 * T + 1, "off_grid"), (6 * T, "future"), (0, "stale"), (4 * T, "old")])
def test_command_stamp_checks(stamp, reason):
    s = make(command_lifetime_s=4 * T * 1e-9)  # at 5·T, stamps before 1·T are older than the lifetime
    assert s.offer_command(1, 1.0, 4 * T, 5 * T) is None
    assert s.offer_command(1, 1.0, stamp, 5 * T) == reason
    assert s.counters.rejected[reason] == 1


@pytest.mark.parametrize("effort", [math.nan, math.inf, -math.inf])
def test_non_finite_command_dropped(effort):
    s = make()
    s.set_enable(True, 0)
    assert s.offer_command(1, effort, 0, 0) == "not_finite"
    assert s.offer_command(3, 1.0, 0, 0) == "joint"
    assert s.output(T, [0, 0], [0, 0]).reasons[0] == "no_command"


def test_bad_limits_named():
    with pytest.raises(ConfigError, match="safety.damping"):
        JointLimits(np.ones(2), np.ones(2), -np.ones(2), np.ones(2), -np.ones(2))
    with pytest.raises(ConfigError, match="safety.velocity"):
        JointLimits(np.ones(2), np.ones(3), -np.ones(2), np.ones(2), np.ones(2))


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
arrays = st.lists(floats, min_size=0, max_size=4)
op = st.one_of(
    st.tuples(st.just("cmd"), st.integers(0, 3), floats, st.integers(-3, 12)),
    st.tuples(st.just("enable"), st.booleans()),
    st.tuples(st.just("estop"), st.booleans()),
    st.tuples(st.just("force"), arrays),
    st.tuples(st.just("tick"), arrays, arrays),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(op, max_size=40))
def test_output_never_exceeds_limits_for_arbitrary_inputs(ops):
    """Property: any sequence of commands, enables, estops, forces and states (incl. NaN/inf,
    wrong lengths) yields finite outputs within ±effort limits, and zero while disabled or estopped."""
    s = make(n=3)
    k = 1
    for o in ops:
        if o[0] == "cmd":
            s.offer_command(o[1], o[2], (k - o[3] % 3) * T + (o[3] // 10), k * T)
        elif o[0] == "enable":
            try:
                s.set_enable(o[1], k * T)
            except SafetyError:
                assert s.estop_latched
        elif o[0] == "estop":
            s.set_estop(o[1], k * T)
        elif o[0] == "force":
            s.observe_force(np.array(o[1]))
        else:
            k += 1
            out = s.output(k * T, np.array(o[1]), np.array(o[2]))
            assert out.effort.shape == (3,)
            assert np.all(np.isfinite(out.effort))
            assert np.all(np.abs(out.effort) <= s.limits.effort)
            if out.state in (DISABLED, ESTOP):
                assert np.all(out.effort == 0)


def test_lifetime_counts_published_ticks_only():
    """Once a bridge notes its published cycles, ticks it skipped never shorten a command's life."""
    s = make(command_lifetime_s=2 * T * 1e-9)
    s.set_enable(True, 0)
    s.note_published(0)
    feed(s, 0, [1.0, 1.0])
    # ticks 1..5 skipped by the bridge (nothing published): command(0) is held, never stale
    for k in range(1, 6):
        out = s.output(k * T, [0, 0], [0, 0])
        assert out.modes == [MODE_COMMAND] * 2 and out.reasons == ["held"] * 2
    s.note_published(6 * T)
    assert s.offer_command(1, 2.0, 0, 6 * T) == "old"  # the same stamp again
    assert s.offer_command(1, 2.0, 6 * T, 6 * T) is None
    assert s.output(6 * T, [0, 0], [0, 0]).reasons == ["", "held"]
    for k in (7, 8):  # joint 2 answers none of ticks 6, 7, 8: past the lifetime (2 periods) at the third
        s.note_published(k * T)
        assert s.offer_command(1, 2.0, k * T, k * T) is None
        out = s.output(k * T, [0, 0], [0, 0])
        assert out.modes == ([MODE_COMMAND] * 2 if k == 7 else [MODE_COMMAND, MODE_DAMPING]), k
    assert s.stale_joints == [2]
    s.set_origin(100 * T)  # a new run forgets the published cycles: plain time again until noted


def test_watchdog_latches_only_once_armed_by_enough_commands():
    s = make(arm_after_commands=3, command_lifetime_s=T * 1e-9)
    s.set_enable(True, 0)
    feed(s, 0, [1.0, 1.0])
    out = s.output(2 * T, [0, 0], [1.0, 1.0])  # both stale after one command: damping, not latched
    assert out.modes == [MODE_DAMPING] * 2 and out.reasons == ["expired"] * 2 and s.stale_joints == []
    for k in (3, 4, 5):
        feed(s, k, [1.0, 1.0])
        assert s.output(k * T, [0, 0], [0, 0]).modes == [MODE_COMMAND] * 2  # resumes by itself
    out = s.output(7 * T, [0, 0], [1.0, 1.0])  # armed now (4 commands): stale latches
    assert s.stale_joints == [1, 2] and out.reasons == ["stale"] * 2
    feed(s, 8, [1.0, 1.0])
    assert s.output(8 * T, [0, 0], [0, 0]).modes == [MODE_DAMPING] * 2  # latched until enable


def test_watchdog_armed_is_reported_per_joint():
    s = make(arm_after_commands=3)
    s.set_enable(True, 0)
    assert s.status()["watchdog_armed"] == ""
    for k in range(3):
        assert s.offer_command(1, 1.0, k * T, k * T) is None
    assert s.status()["watchdog_armed"] == "1"
    s.set_enable(True, 3 * T)  # a new run counts again
    assert s.status()["watchdog_armed"] == ""


def test_a_dead_controller_is_reported_in_the_compliant_stop_too():
    """The compliant stop already damps every joint; a controller that dies then is still latched and
    reported stale (and stays damped: the torque is the same)."""
    s = make(force_trip_cycles=1, command_lifetime_s=T * 1e-9)
    s.set_enable(True, 0)
    for k in range(3):
        feed(s, k, [1.0, 1.0])
        s.output(k * T, [0, 0], [0, 0])
    s.observe_force([0.0, 3.0, 0.0])
    assert s.state == COMPLIANT_STOP
    for k in range(3, 6):  # joint 2 dies; joint 1 goes on
        assert s.offer_command(1, 1.0, k * T, k * T) is None
        out = s.output(k * T, [0, 0], [0.2, 0.2])
        assert out.modes == [MODE_DAMPING] * 2
    assert s.stale_joints == [2] and s.counters.stale_events == 1 and s.level() == 2
    np.testing.assert_allclose(out.effort, [-0.3, -0.3])


def test_supervisor_for_a_scenario_is_the_one_every_bridge_uses():
    """supervisor_for (mrm_common.safety): the robot file's limits × effort_limit_scale, b_f from the
    scenario; sim_bridge's core and can_bridge's builder both take theirs from it."""
    import mrm_hw_bridge.build as hw_build
    import mrm_sim.nodes.bridge_core as sim_core
    from mrm_common.safety import supervisor_for
    from mrm_common.scenario import load_scenario
    from mrm_description.robot_spec import load_robot

    sc = load_scenario("nominal", {"control.effort_limit_scale": 0.5, "human.force_bound_n": 7.5})
    robot = load_robot(sc.robot_path)
    sup = supervisor_for(sc, robot, T, command_lifetime_s=0.004, arm_after_commands=7)
    assert np.allclose(sup.limits.effort, 0.5 * np.array([m.effort_limit for m in robot.modules]))
    assert np.allclose(sup.limits.position_low, [m.lower for m in robot.modules])
    assert np.allclose(sup.limits.position_high, [m.upper for m in robot.modules])
    assert sup.config.force_bound_n == 7.5 and sup.config.command_lifetime_s == 0.004
    assert sup.config.arm_after_commands == 7 and sup.config.period_ns == T
    assert sim_core.supervisor_for is supervisor_for and hw_build.supervisor_for is supervisor_for
