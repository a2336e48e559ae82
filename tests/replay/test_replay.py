"""mrm_tools.replay (ROS-free): topic filter, QoS from the bag, generated /clock, pacing, playback."""

from __future__ import annotations

import struct
import time

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from mrm_common import topics as T
from mrm_common.errors import ConfigError
from mrm_tools.replay import (
    BagTopic,
    PacedClock,
    bag_topics,
    is_unsafe,
    play,
    qos_from_offered,
    replay_items,
    select_topics,
)

UNSAFE = {"/mrm/estop", "/mrm/enable", "/clock", "/mrm/joint_1/effort_command", "/mrm/joint_2/effort_command"}


class ListSink:
    """Collects (monotonic_ns, topic, data) of every publication."""

    def __init__(self) -> None:
        self.got: list[tuple[int, str, bytes]] = []

    def publish(self, topic: str, data: bytes) -> None:
        self.got.append((time.monotonic_ns(), topic, data))


def _clock_ns(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nsec


def _bag_messages(path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, raw CDR) of every message, read independently with rosbags."""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


def test_unsafe_topics_are_exactly_the_ones_that_act_on_a_robot():
    for name in UNSAFE | {"/mrm/joint_7/effort_command"}:
        assert is_unsafe(name), name
    for name in ("/mrm/joint_states", "/mrm/wrench", "/mrm/intention", "/mrm/joint_1/player_state",
                 "/mrm/joint_1/critic", "/mrm/run_info", "/diagnostics", "/mrm/clock_info"):
        assert not is_unsafe(name), name


def test_default_filter_withholds_estop_enable_effort_command_and_clock(sim_bag):
    available = bag_topics(sim_bag)
    names = {t.name for t in available}
    assert UNSAFE <= names  # the bag has them...
    sel = select_topics(available)
    chosen = {t.name for t in sel.selected}
    assert not (chosen & UNSAFE)  # ...but they are not replayed
    assert set(sel.withheld_unsafe) == UNSAFE
    assert chosen == names - UNSAFE
    forced = select_topics(available, include_unsafe=True)
    assert {t.name for t in forced.selected} == names and not forced.withheld_unsafe


def test_topic_subset_relative_or_absolute_and_unknown_names(sim_bag):
    available = bag_topics(sim_bag)
    sel = select_topics(available, ["joint_states", "/mrm/wrench", " estop "])
    assert [t.name for t in sel.selected] == ["/mrm/joint_states", "/mrm/wrench"] or \
        {t.name for t in sel.selected} == {"/mrm/joint_states", "/mrm/wrench"}
    assert sel.withheld_unsafe == ["/mrm/estop"]  # asked for, still withheld without --include-unsafe
    with pytest.raises(ConfigError, match="no_such_topic"):
        select_topics(available, ["joint_states", "no_such_topic"])


def test_qos_comes_from_the_bag_and_latched_topics_stay_transient_local(sim_bag):
    by_name = {t.name: t for t in bag_topics(sim_bag)}
    for latched in ("/mrm/estop", "/mrm/enable", "/mrm/run_info", "/mrm/robot_description"):
        q = by_name[latched].qos
        assert (q.reliability, q.durability, q.depth) == ("reliable", "transient_local", 1), latched
    q = by_name["/mrm/joint_states"].qos
    assert (q.reliability, q.durability, q.depth) == ("reliable", "volatile", 10)
    assert by_name["/mrm/joint_states"].count == 300
    assert by_name["/mrm/joint_states"].msgtype == "sensor_msgs/msg/JointState"


def test_qos_parsing_of_other_rosbag2_forms():
    yaml_text = "- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n"
    assert qos_from_offered(yaml_text) == T.QosSpec("best_effort", "transient_local", 5)
    assert qos_from_offered([{"reliability": "reliable", "durability": "volatile", "depth": 3}]) == T.QosSpec(depth=3)
    assert qos_from_offered("") == T.DEFAULT_QOS and qos_from_offered(None) == T.DEFAULT_QOS


def test_items_are_the_bag_bytes_with_a_generated_clock_before_each_new_time(sim_bag):
    sel = select_topics(bag_topics(sim_bag))
    names = [t.name for t in sel.selected]
    items = list(replay_items(sim_bag, names))
    expected = [(t, ts, raw) for t, ts, raw in _bag_messages(sim_bag) if t in names]
    published = [(i.topic, i.bag_time_ns, i.data) for i in items if i.topic != "/clock"]
    assert sorted(published) == sorted(expected)  # every selected message, bytes unchanged
    clocks = [i for i in items if i.topic == "/clock"]
    bag_times = sorted({ts for _, ts, _ in expected})
    assert [_clock_ns(c.data) for c in clocks] == bag_times  # one clock per bag time, its value = the time
    seen = set()
    for i in items:  # a clock precedes the first message of its time
        if i.topic == "/clock":
            seen.add(i.bag_time_ns)
        else:
            assert i.bag_time_ns in seen


def test_clock_rate_limit_counts_bag_time(sim_bag):
    items = list(replay_items(sim_bag, ["/mrm/joint_states"], clock_hz=100.0))
    clocks = [_clock_ns(i.data) for i in items if i.topic == "/clock"]
    assert len(clocks) == 30  # 0.3 s of bag time at 100 Hz
    assert all(b - a >= 10_000_000 for a, b in zip(clocks, clocks[1:]))
    assert not [i for i in replay_items(sim_bag, ["/mrm/joint_states"], clock=False) if i.topic == "/clock"]


def test_paced_clock_maps_bag_time_through_the_rate_and_spins_the_last_part():
    now = [1_000_000_000]
    sleeps: list[float] = []

    def fake_now() -> int:
        now[0] += 1_000  # every read of the clock advances 1 µs
        return now[0]

    def fake_sleep(s: float) -> None:
        sleeps.append(s)
        now[0] += int(s * 1e9)

    pacer = PacedClock(10.0, spin_margin_s=200e-6, now_ns=fake_now, sleep=fake_sleep)
    pacer.start(5_000_000_000, wall0_ns=2_000_000_000)
    assert pacer.target_ns(6_000_000_000) == 2_100_000_000  # 1 s of bag = 0.1 s at ×10
    now[0] = 2_000_000_000
    late = pacer.wait_until(2_100_000_000)
    assert 0 <= late <= 2_000
    assert len(sleeps) == 1 and abs(sleeps[0] - (0.1 - 200e-6)) < 5e-6  # slept all but the spin margin
    sleeps.clear()
    assert pacer.wait_until(2_100_000_100) >= 0 and not sleeps  # within the margin: spin only
    with pytest.raises(ConfigError):
        PacedClock(0.0)
    with pytest.raises(ConfigError):
        PacedClock(float("nan"))


@pytest.mark.parametrize("rate", [10.0, 3.0])
def test_play_publishes_the_selection_in_order_at_the_rate(sim_bag, rate):
    sel = select_topics(bag_topics(sim_bag))
    sink = ListSink()
    pacer = PacedClock(rate)
    stats = play(sim_bag, sink, sel, rate=rate, pacer=pacer)
    topics = {t for _, t, _ in sink.got}
    assert not (topics & (UNSAFE - {"/clock"}))
    assert stats.counts["/mrm/joint_states"] == 300 and stats.counts["/clock"] == 300
    # Pacing: message k goes out no earlier than (t_k − t_0) / rate after the start.
    clocks = [(w, _clock_ns(d)) for w, t, d in sink.got if t == "/clock"]
    for wall, bag_ns in clocks:
        assert wall - pacer.wall0_ns >= (bag_ns - clocks[0][1]) / rate
    span = clocks[-1][1] - clocks[0][1]
    assert stats.wall_s >= span / rate * 1e-9
    assert len(stats.offset_ns) == sum(stats.counts.values())


def test_loop_and_stop(sim_bag):
    sel = select_topics(bag_topics(sim_bag), ["joint_states"])
    stats = play(sim_bag, ListSink(), sel, rate=50.0, loop=True, max_loops=2)
    assert stats.loops == 2 and stats.counts["/mrm/joint_states"] == 600
    calls = [0]

    def stop_after_100() -> bool:
        calls[0] += 1
        return calls[0] > 100

    stats = play(sim_bag, ListSink(), sel, rate=50.0, loop=True, should_stop=stop_after_100)
    assert stats.interrupted and stats.counts["/mrm/joint_states"] == 100


def test_empty_selection_publishes_nothing(sim_bag):
    sink = ListSink()
    sel = select_topics([BagTopic("/mrm/estop", "std_msgs/msg/Bool", T.LATCHED_QOS, 1)])
    stats = play(sim_bag, sink, sel)
    assert not sink.got and not stats.counts


def _mrm(*args: str):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "mrm_tools.cli", *args], capture_output=True, text=True, timeout=60)


def test_cli_lists_safe_topics_and_is_loud_about_unsafe_ones(sim_bag):
    res = _mrm("replay", str(sim_bag), "--ros2-topics")
    assert res.returncode == 0, res.stderr
    names = res.stdout.split()
    assert "/mrm/joint_states" in names and not set(names) & UNSAFE
    res = _mrm("replay", str(sim_bag), "--list")
    assert res.returncode == 0 and "not replayed" in res.stdout and "REPLAYING" not in res.stdout
    res = _mrm("replay", str(sim_bag), "--list", "--include-unsafe", "--topics", "estop,joint_states")
    assert res.returncode == 0, res.stderr
    assert "REPLAYING /mrm/estop" in res.stdout and "WARNING" in res.stderr
    res = _mrm("replay", str(sim_bag), "--topics", "nope", "--list")
    assert res.returncode == 2 and "nope" in res.stderr


def test_a_cut_bag_without_metadata_still_replays_what_it_holds(sim_bag, tmp_path):
    """A recording killed mid-way: no metadata.yaml, MCAP cut inside a chunk; topics come from a scan."""
    cut = tmp_path / "cut"
    cut.mkdir()
    data = (sim_bag / "bag_0.mcap").read_bytes()
    (cut / "bag_0.mcap").write_bytes(data[: len(data) * 2 // 3])
    topics = {t.name: t for t in bag_topics(cut)}
    assert topics["/mrm/estop"].qos.durability == "transient_local"  # QoS from the channel metadata
    n = topics["/mrm/joint_states"].count
    assert 0 < n < 300
    stats = play(cut, ListSink(), select_topics(list(topics.values()), ["joint_states"]), rate=100.0)
    assert stats.counts["/mrm/joint_states"] == n
