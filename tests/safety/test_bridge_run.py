"""BridgeRun: the one run lifecycle of both bridges (enable, estop, lockstep, real time, hold, timeout, finish)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from mrm_common.bridge_cycle import BridgeCycle
from mrm_common.bridge_run import RUN_FIELDS, BridgeRun
from mrm_common.safety import MODE_COMMAND, MODE_DAMPING, MODE_OFF, JointLimits, SafetyConfig, SafetySupervisor
from mrm_common.schema import validate
from mrm_common.signals import EffortCommand

T = 1_000_000  # 1 kHz


class FakeCycle(BridgeCycle):
    """A plant-free cycle: records what the runtime asked for."""

    def __init__(self, n_cycles: int = 100, lifetime_s: float = 0.005, watchdog_s: float = 0.015) -> None:
        lim = JointLimits(np.full(2, 5.0), np.full(2, 3.0), np.full(2, -2.0), np.full(2, 2.0), np.full(2, 1.0))
        self.supervisor = SafetySupervisor(lim, SafetyConfig(period_ns=T, command_lifetime_s=lifetime_s,
                                                             watchdog_s=watchdog_s, arm_after_commands=1))
        self.period_ns, self.n_cycles = T, n_cycles
        self.k = -1
        self.published: list[int] = []
        self.outputs = []
        self.off_calls = 0

    @property
    def cycle(self) -> int:
        return self.k

    def begin(self, origin_ns: int, wait_s: float) -> None:
        self.origin_ns = origin_ns
        self.supervisor.set_origin(origin_ns)
        self.k = 0
        self.last_stamp = origin_ns
        self.published.append(0)
        self.supervisor.note_published(origin_ns)

    def step(self, publish: bool, wait_s: float) -> None:
        # the commands answering sample k, by the stamp it went out with (a slip moves the origin after it)
        self.outputs.append(self.supervisor.output(self.last_stamp, [0, 0], [0.5, 0.5]))
        self.k += 1
        self.last_stamp = self.origin_ns + self.k * T
        if publish:
            self.published.append(self.k)
            self.supervisor.note_published(self.origin_ns + self.k * T)

    def offer_command(self, cmd: EffortCommand) -> str | None:
        return self.supervisor.offer_command(cmd.joint_index, cmd.effort, cmd.stamp_ns,
                                             self.origin_ns + max(self.k, 0) * T)

    def torque_off(self) -> None:
        self.off_calls += 1


class Clock:
    def __init__(self) -> None:
        self.ns = 5 * T + 123  # the grid origin is wherever the first tick falls
        self.slew = 0          # how far the node's (system) clock ran ahead of the monotonic one [ns]

    def mono(self) -> float:
        return self.ns * 1e-9


def make(lockstep: bool, **over):
    cyc = over.pop("cycle_cls", FakeCycle)(**{k: over.pop(k) for k in ("n_cycles", "lifetime_s", "watchdog_s") if k in over})
    over.setdefault("cpu_latency_us", -1)   # the machine's PM QoS device is not these tests' business
    params = validate(over, RUN_FIELDS)
    ends, logs = [], []
    clock = Clock()
    run = BridgeRun(cyc, lockstep, params, ends.append, lambda lvl, text: logs.append((lvl, text)),
                    clock_ns=lambda: clock.ns, monotonic=clock.mono, monotonic_ns=lambda: clock.ns - clock.slew)
    return run, cyc, clock, ends, logs


def answer(run: BridgeRun, cyc: FakeCycle, joints=(1, 2), effort: float = 1.0) -> None:
    for j in joints:
        assert run.on_command(EffortCommand(cyc.last_stamp, j, effort)) is None


def test_enable_held_until_estop_known_then_lockstep_steps_on_complete_commands():
    run, cyc, clock, ends, _ = make(True, n_cycles=5)
    run.on_enable(True, estop_publishers=1)
    assert not run.started and run.pending_enable is not None  # a latched estop may be on its way
    run.on_estop(False)
    assert run.started and cyc.published == [0]
    assert run.on_command(EffortCommand(0, 1, 1.0)) is None
    assert cyc.published == [0]  # joint 2 missing: lockstep waits
    answer(run, cyc, (2,))
    assert cyc.published == [0, 1]
    for _ in range(3):
        answer(run, cyc)
    assert cyc.published == [0, 1, 2, 3, 4] and not ends
    answer(run, cyc)  # the last cycle answered: the run is complete
    assert run.done and ends and ends[0].code == 0
    assert all(o.modes == [MODE_COMMAND] * 2 for o in cyc.outputs) and run.sup.held_cycles == 0


def test_enable_without_estop_publisher_applies_after_the_wait():
    run, _, clock, _, _ = make(True)
    run.on_enable(True, estop_publishers=0)
    assert not run.started
    clock.ns += int(0.1e9)
    run.poll_enable(0)
    assert not run.started
    clock.ns += int(0.2e9)
    run.poll_enable(0)
    assert run.started


def test_estop_latches_torque_off_at_once_and_refuses_enable():
    run, cyc, clock, _, logs = make(True)
    run.on_estop(False)
    run.on_enable(True, 1)
    answer(run, cyc)
    run.on_estop(True)
    assert cyc.off_calls == 1 and run.sup.state == "estop"
    answer(run, cyc)
    assert cyc.outputs[-1].modes == [MODE_OFF] * 2 and np.all(cyc.outputs[-1].effort == 0)
    kv = run.values()
    assert float(kv["estop_to_torque_off_s"]) <= T * 1e-9
    run.on_enable(True, 1)
    assert any("estop" in text for lvl, text in logs if lvl == "error") and run.sup.state == "estop"


def test_lockstep_timeout_stops_with_error_and_torque_off():
    run, cyc, clock, ends, _ = make(True, lockstep_timeout_s=0.5)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_command(EffortCommand(0, 1, 1.0))
    clock.ns += int(0.4e9)
    run.check_timeout()
    assert not ends
    clock.ns += int(0.2e9)
    run.check_timeout()
    assert ends and ends[0].code == 3 and "joint_2" in ends[0].message and cyc.off_calls == 1


def test_real_time_late_command_held_within_lifetime_missed_ticks_stepped_unpublished():
    run, cyc, clock, ends, _ = make(False, lifetime_s=0.003, watchdog_s=0.008, n_cycles=1000)
    run.on_estop(False)
    run.on_enable(True, 1)
    assert not run.started  # cycle 0 = the next timer tick
    run.on_timer()
    assert run.started and cyc.origin_ns == clock.ns
    for _ in range(3):
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    assert cyc.published == [0, 1, 2, 3] and run.sup.held_cycles == 0
    # joint 2 late for two cycles: held (counted), not damped
    for _ in range(2):
        answer(run, cyc, (1,))
        clock.ns += T
        run.on_timer()
    assert [o.reasons[1] for o in cyc.outputs[-2:]] == ["held", "held"]
    assert run.sup.counters.held[2] == 2 and run.stats()["held_cycles"] == 2
    answer(run, cyc)
    # the bridge itself misses 4 ticks (late timer): stepped unpublished, counted as missed
    clock.ns += 5 * T + T // 3
    run.on_timer()
    assert run.missed == 4 and cyc.published[-1] == cyc.k == 10 and 9 not in cyc.published
    assert run.sup.stale_joints == []  # skipped ticks never shorten a command's life
    # joint 2 dies: held for the lifetime (3 published cycles), then damped (expired); latched and
    # reported once its newest command is older than the watchdog (8 published cycles)
    modes, reasons = [], []
    for _ in range(9):
        answer(run, cyc, (1,))
        clock.ns += T
        run.on_timer()
        modes.append(cyc.outputs[-1].modes[1])
        reasons.append(cyc.outputs[-1].reasons[1])
        if len(modes) == 5:
            assert run.sup.stale_joints == []  # expired, not (yet) a dead controller
    assert modes[:3] == [MODE_COMMAND] * 3 and modes[3:] == [MODE_DAMPING] * 6
    assert reasons[3:8] == ["expired"] * 5 and reasons[8] == "stale" and run.sup.stale_joints == [2]
    assert run.values()["joint_2_stale_after_published_cycles"] == "9"
    assert not ends


def test_run_fields_have_ranges_and_the_default_lifetime():
    f = RUN_FIELDS["command_lifetime_s"]
    assert f.default == pytest.approx(0.01) and f.low == 0.0 and f.high == 1.0
    with pytest.raises(Exception, match="command_lifetime_s"):
        validate({"command_lifetime_s": -1.0}, RUN_FIELDS)


class SlippingCycle(FakeCycle):
    """An emulator's cycle: its own late ticks slip the grid (see BridgeCycle.slip)."""

    slips = True

    def slip(self, periods: int) -> None:
        self.origin_ns += periods * T


def test_an_emulator_late_for_its_ticks_slips_instead_of_stepping_them_unpublished():
    """Real time, emulator: after a stall of the bridge itself nothing is integrated for the ticks it was
    late for; the next sample is stamped at the tick due, on the same grid, and the players' answers to
    the sample before the stall are still applied (held), never expired."""
    run, cyc, clock, ends, _ = make(False, lifetime_s=0.003, watchdog_s=0.008, n_cycles=1000,
                                    cycle_cls=SlippingCycle)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    origin = cyc.origin_ns
    for _ in range(3):
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    answer(run, cyc)  # the players answered sample 3
    clock.ns += 6 * T + T // 3  # the bridge stalls: due is tick 9
    run.on_timer()
    assert cyc.k == 4 and len(cyc.outputs) == 4  # one step, not six
    assert cyc.origin_ns + cyc.k * T == origin + 9 * T  # the sample is stamped at the tick due
    assert (cyc.origin_ns - origin) % T == 0  # on the same grid: commands in flight stay valid
    assert run.missed == 0 and run.stats()["slipped_cycles"] == 5 and run.values()["slipped_cycles"] == "5"
    assert cyc.outputs[-1].modes == [MODE_COMMAND] * 2  # the answer to sample 3 drove the step
    done = run.latency.complete_cycles
    for _ in range(3):
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    assert cyc.k == 7 and run.stats()["slipped_cycles"] == 5 and not ends
    # latency is keyed by stamp: each answer after the slip completes its own cycle
    assert run.latency.complete_cycles == done + 3
    assert run.sup.counters.expired[1] == run.sup.counters.expired[2] == 0


def test_latency_of_a_sample_answered_after_the_emulator_slipped_counts_for_that_sample():
    """Cycles are keyed by stamp: an answer to the sample published before a slip, arriving after it,
    completes that sample's latency (origin + k·T no longer names it)."""
    run, cyc, clock, ends, _ = make(False, n_cycles=1000, cycle_cls=SlippingCycle)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    for _ in range(3):
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    before = cyc.origin_ns + cyc.k * T  # sample 3, published, not yet answered
    done = run.latency.complete_cycles
    clock.ns += 6 * T + T // 3
    run.on_timer()  # stall: slipped, sample 4 published at the tick due
    assert run.stats()["slipped_cycles"] == 5
    for j in (1, 2):
        assert run.on_command(EffortCommand(before, j, 1.0)) is None
    assert run.latency.complete_cycles == done + 1 and run.latency.missing(before) == []


def test_run_complete_log_names_slipped_cycles_and_the_emulation_speed():
    run, cyc, clock, ends, logs = make(False, n_cycles=8, cycle_cls=SlippingCycle)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    clock.ns += 4 * T  # a stall at once: 3 ticks slipped
    answer(run, cyc)
    run.on_timer()
    while not ends:
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    done = [text for _, text in logs if text.startswith("run complete")]
    assert len(done) == 1 and "3 slipped (emulation at" in done[0] and "expired" in done[0], done
    assert ends[0].code == 0


def make_waiting(wait_s: float = 0.004, **over):
    """A real-time emulator run whose BridgeRun waits up to ``wait_s`` for late answers."""
    cyc = SlippingCycle(**{k: over.pop(k) for k in ("n_cycles", "lifetime_s", "watchdog_s") if k in over})
    over.setdefault("cpu_latency_us", -1)   # not the machine's PM QoS device (as make())
    params = validate(over, RUN_FIELDS)
    ends, logs = [], []
    clock = Clock()
    run = BridgeRun(cyc, False, params, ends.append, lambda lvl, text: logs.append((lvl, text)),
                    clock_ns=lambda: clock.ns, monotonic=clock.mono, command_wait_s=wait_s)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    for _ in range(3):  # three cycles answered in time
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    return run, cyc, clock, ends, logs


def test_an_emulator_waits_for_a_late_answer_and_slips_instead_of_holding():
    run, cyc, clock, ends, logs = make_waiting(n_cycles=1000, lifetime_s=0.003, watchdog_s=0.008)
    origin, k = cyc.origin_ns, cyc.k
    answer(run, cyc, (1,))  # joint 2 is slow for sample k
    clock.ns += T
    run.on_timer()
    assert cyc.k == k and run.command_wait.waiting  # the tick is due: it waits, nothing stepped
    clock.ns += 2 * T + T // 2  # 2.5 periods later the answer comes: the step happens at once
    answer(run, cyc, (2,))
    assert cyc.k == k + 1 and not run.command_wait.waiting
    assert cyc.outputs[-1].modes == [MODE_COMMAND] * 2 and cyc.outputs[-1].reasons[1] != "held"
    assert run.sup.held_cycles == 0 and run.stats()["waited_cycles"] == 1
    assert run.stats()["slipped_cycles"] == 3  # due is tick k + 4 on the old grid: 3 periods slipped
    assert cyc.origin_ns + cyc.k * T == origin + (k + 4) * T and (cyc.origin_ns - origin) % T == 0
    assert run.values()["waited_cycles"] == "1"


def test_the_wait_ends_at_command_wait_s_and_the_late_command_is_then_held():
    run, cyc, clock, ends, logs = make_waiting(wait_s=0.004, n_cycles=1000, lifetime_s=0.003, watchdog_s=0.008)
    k = cyc.k
    answer(run, cyc, (1,))
    for _ in range(4):  # 4 timer ticks: still within the 4 ms wait
        clock.ns += T
        run.on_timer()
        assert cyc.k == k
    clock.ns += T
    run.on_timer()  # 5 ms: the wait is over, the step holds joint 2's previous command
    assert cyc.k == k + 1 and cyc.outputs[-1].reasons[1] == "held"
    assert run.command_wait.timeouts == 1 and run.sup.held_cycles == 1


def test_a_silent_controller_is_not_waited_for_and_goes_stale_as_on_hardware():
    """Only joints still answering are awaited: a dead joint_2 costs at most the lifetime's worth of
    waits, then the run goes on at full speed and latches it stale at the same published-cycle count."""
    run, cyc, clock, ends, logs = make_waiting(wait_s=0.004, n_cycles=1000, lifetime_s=0.003, watchdog_s=0.008)
    reasons, waits = [], []
    for _ in range(12):
        answer(run, cyc, (1,))
        k, before = cyc.k, run.command_wait.waited_cycles
        while cyc.k == k:  # timer ticks until the cycle is stepped (waited for, or not)
            clock.ns += T
            run.on_timer()
        assert cyc.k == k + 1
        reasons.append(cyc.outputs[-1].reasons[1])
        waits.append(run.command_wait.waited_cycles - before)
    assert reasons[:3] == ["held"] * 3 and reasons[3:8] == ["expired"] * 5 and reasons[8] == "stale"
    assert waits[:3] == [1] * 3 and waits[3:] == [0] * 9  # waited while within the lifetime, then not
    assert run.sup.stale_joints == [2]


def test_hardware_and_lockstep_never_wait():
    run, cyc, clock, ends, _ = make(False, n_cycles=1000)  # FakeCycle: hardware (no slips)
    assert not run.command_wait.enabled
    run2 = BridgeRun(SlippingCycle(), True, validate({}, RUN_FIELDS), lambda e: None, lambda a, b: None,
                     command_wait_s=0.01)
    assert not run2.command_wait.enabled


def test_run_complete_log_names_the_waits():
    run, cyc, clock, ends, logs = make_waiting(n_cycles=8)
    answer(run, cyc, (1,))
    clock.ns += T
    run.on_timer()
    clock.ns += T // 4
    answer(run, cyc, (2,))
    while not ends:
        answer(run, cyc)
        clock.ns += T
        run.on_timer()
    line = [text for lvl, text in logs if text.startswith("run complete")][0]
    assert "1 waited for late commands" in line and "0 held" in line


def _run_with_device(lockstep: bool, device, **over):
    cyc = FakeCycle(n_cycles=over.pop("n_cycles", 5))
    params = validate(over, RUN_FIELDS)
    ends, logs, clock = [], [], Clock()
    run = BridgeRun(cyc, lockstep, params, ends.append, lambda lvl, text: logs.append((lvl, text)),
                    clock_ns=lambda: clock.ns, monotonic=clock.mono, cpu_latency_device=str(device))
    return run, cyc, clock, logs


def test_a_real_time_run_holds_the_wake_up_latency_from_start_to_finish(tmp_path):
    dev = tmp_path / "cpu_dma_latency"
    dev.write_bytes(b"")
    run, cyc, clock, logs = _run_with_device(False, dev, n_cycles=4)
    run.on_estop(False)
    run.on_enable(True, 1)
    assert not run.cpu_latency.held   # nothing before the run starts
    run.on_timer()                    # cycle 0: the run starts
    assert run.cpu_latency.held and dev.read_bytes() == struct.pack("=i", 0)
    assert run.values()["cpu_latency"] == "0 us"
    assert any("held at 0 µs" in t for _, t in logs)
    for _ in range(5):
        if not run.done:
            answer(run, cyc)
        clock.ns += T
        run.on_timer()
    assert run.done and not run.cpu_latency.held   # released with the last cycle
    rtf, wall = run.real_time_factor(), run.stats()["wall_s"]
    assert rtf == pytest.approx(1.0, rel=0.35) and wall > 0
    clock.ns += 10_000 * T   # the node closes 10 s later: the run's figures end with its last cycle
    assert run.real_time_factor() == rtf and run.stats()["wall_s"] == wall


def test_lockstep_and_minus_one_make_no_request_and_a_refusal_is_logged(tmp_path):
    dev = tmp_path / "dev"
    dev.write_bytes(b"")
    for lockstep, over in ((True, {}), (False, {"cpu_latency_us": -1})):
        run, cyc, clock, logs = _run_with_device(lockstep, dev, **over)
        run.on_estop(False)
        run.on_enable(True, 1)
        run.on_timer()
        assert not run.cpu_latency.held and dev.read_bytes() == b""
    run, cyc, clock, logs = _run_with_device(False, tmp_path / "absent")
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    assert run.started and not run.cpu_latency.held
    assert [t for lvl, t in logs if lvl == "warn" and "not held" in t and "absent" in t]
    assert run.values()["cpu_latency"].startswith("refused: ")
    run.close()


class Source:
    """A tick source that records what the run asked (``on_grid``: whether it can fire on the grid)."""

    def __init__(self, on_grid=True):
        self.origins, self.on_grid = [], on_grid

    def align(self, origin_monotonic_ns):
        self.origins.append(origin_monotonic_ns)
        return self.on_grid


def test_real_time_start_aligns_the_tick_source_to_the_grid_origin():
    """The tick source is told the run's origin at the start (monotonic, read beside the node clock), so it
    fires on the ticks; lockstep has none to tell."""
    run, cyc, clock, _, _ = make(False, n_cycles=100)
    run.tick_source = src = Source()
    run.on_estop(False)
    run.on_enable(True, 1)
    clock.slew = 777
    run.on_timer()
    assert run.started and src.origins == [clock.ns - 777] and cyc.origin_ns == clock.ns
    lock, _, _, _, _ = make(True, n_cycles=5)
    lock.tick_source = src2 = Source()
    lock.on_estop(False)
    lock.on_enable(True, 1)
    assert lock.started and src2.origins == []


@pytest.mark.parametrize("on_grid", [True, False])
def test_a_late_wake_up_serves_its_own_tick_when_the_ticks_are_on_the_grid(on_grid):
    """On the grid (aligned) a tick 0.7 periods late is still its own tick, nothing missed; without (the rclpy
    timer's own phase) the nearest grid point is due, and 0.7 periods late is the next tick: one missed."""
    run, cyc, clock, _, _ = make(False, n_cycles=100)
    run.tick_source = Source(on_grid)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    for k in range(1, 4):
        answer(run, cyc)
        clock.ns = cyc.origin_ns + k * T + (7 * T // 10 if k == 2 else 0)
        run.on_timer()
    assert run.missed == (0 if on_grid else 1)
    assert cyc.published == ([0, 1, 2, 3] if on_grid else [0, 1, 3])


def test_on_the_grid_the_tick_due_follows_the_monotonic_clock_not_a_slewed_system_clock():
    """NTP slews the system clock (the stamps' clock): counted on it, a tick source firing on the monotonic grid
    would drift against the grid and serve ticks a period late or skip one; counted on the monotonic clock it
    serves each tick once, whatever the slew."""
    run, cyc, clock, _, _ = make(False, n_cycles=100)
    run.tick_source = Source(True)
    run.on_estop(False)
    run.on_enable(True, 1)
    run.on_timer()
    mono0 = clock.ns - clock.slew
    for k in range(1, 40):
        answer(run, cyc)
        clock.slew += T // 8                     # the system clock gains ⅛ period per tick (absurdly fast)
        clock.ns = mono0 + k * T + 20_000 + clock.slew   # each tick 20 µs after its monotonic grid point
        run.on_timer()
    assert run.missed == 0 and cyc.published == list(range(40))
