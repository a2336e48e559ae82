"""ROS-free core of ``mrm replay``: which messages of a bag are published, and when.

The twin of ``ros2 bag play`` without rosbag2: the bag is scanned in file order
(:func:`mrm_common.bag.iter_raw`, raw CDR), each selected message is handed to a
:class:`ReplaySink` at ``t0 + (log_time − first_log_time) / rate`` on the
monotonic clock, and ``/clock`` is generated from the bag times (never copied from
the bag). The rclpy side (``mrm_tools.nodes.replay_node``) is one such sink.

Safety (issue 6): ``estop``, ``enable``, every ``…/effort_command`` and ``/clock``
are *never* replayed unless ``include_unsafe`` is set explicitly: they would act on
a live robot.

Pacing: :class:`PacedClock` sleeps until ``target − spin_margin`` and busy-waits the
rest, so ×1 timing stays well inside 1 ms of the recording on an idle core.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numpy as np
import yaml

from mrm_common import topics as T
from mrm_common.bag import iter_raw
from mrm_common.bag.metadata import read_metadata_file
from mrm_common.bag.reader import McapScan, mcap_files
from mrm_common.errors import BagError, ConfigError
from mrm_common.messages import encode_clock
from mrm_common.topics import QosSpec

SPIN_MARGIN_S = 200e-6
"""Busy-wait this long before each target time (sleep overshoot on Linux is ≈ 50-100 µs)."""
GIL_SWITCH_S = 50e-6
"""Python thread switch interval during playback, so the reader thread yields the GIL quickly."""
DEFAULT_CLOCK_HZ = 1000.0
"""Most /clock messages per second of *bag* time (a 1 kHz lockstep bag gets one per tick)."""


def is_unsafe(topic: str) -> bool:
    """True for topics that could act on a live robot: estop, enable, ``…/effort_command``, ``/clock``."""
    return topic in T.UNSAFE_TO_REPLAY or topic.endswith(T.UNSAFE_TO_REPLAY_SUFFIX)


@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag: name, ROS type, the QoS it was offered with, message count."""

    name: str
    msgtype: str
    qos: QosSpec
    count: int = 0


_RELIABILITY = {1: "reliable", 2: "best_effort", "reliable": "reliable", "best_effort": "best_effort"}
_DURABILITY = {1: "transient_local", 2: "volatile", "transient_local": "transient_local", "volatile": "volatile"}


def qos_from_offered(profiles: Any, topic: str = "") -> QosSpec:
    """The QoS of rosbag2 ``offered_qos_profiles`` (list of dicts, or its YAML string; first profile).

    Accepts the v9 string values and the older integer enums. No profile → the ROS 2 default.
    Transient-local stays transient-local (latched topics keep working for late joiners).
    """
    if isinstance(profiles, str):
        try:
            profiles = yaml.safe_load(profiles) if profiles.strip() else []
        except yaml.YAMLError as exc:
            raise BagError(f"{topic}: offered_qos_profiles is not YAML: {exc}") from exc
    if not profiles:
        return T.DEFAULT_QOS
    if not isinstance(profiles, list) or not isinstance(profiles[0], dict):
        raise BagError(f"{topic}: offered_qos_profiles must be a list of mappings, got {profiles!r:.80}")
    p = profiles[0]
    rel = _RELIABILITY.get(p.get("reliability", "reliable"), "reliable")
    dur = _DURABILITY.get(p.get("durability", "volatile"), "volatile")
    depth = p.get("depth", 10)
    depth = int(depth) if isinstance(depth, int) and depth > 0 else (1 if dur == "transient_local" else 10)
    return QosSpec(reliability=rel, durability=dur, depth=depth)


def bag_topics(path: Path | str) -> list[BagTopic]:
    """Topics of a bag with type, offered QoS and count (metadata.yaml, else a scan of the MCAP)."""
    path = Path(path)
    info = read_metadata_file(path) if path.is_dir() else None
    out: list[BagTopic] = []
    if info and info.get("topics_with_message_count"):
        for entry in info["topics_with_message_count"]:
            tm = entry.get("topic_metadata", {})
            name = str(tm.get("name", ""))
            out.append(BagTopic(name, str(tm.get("type", "")), qos_from_offered(tm.get("offered_qos_profiles"), name),
                                int(entry.get("message_count", 0))))
        return out
    counts: dict[str, int] = {}
    seen: dict[str, BagTopic] = {}
    for file in mcap_files(path):
        scan = McapScan(file)
        for channel, _ in scan.messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic not in seen:
                schema = scan.schemas.get(channel.schema_id)
                seen[channel.topic] = BagTopic(channel.topic, schema.name if schema else "", qos_from_offered(
                    channel.metadata.get("offered_qos_profiles", ""), channel.topic))
    return [BagTopic(t.name, t.msgtype, t.qos, counts[t.name]) for t in seen.values()]


@dataclass(frozen=True)
class TopicSelection:
    """What :func:`select_topics` decided: topics to publish and those held back as unsafe."""

    selected: list[BagTopic]
    withheld_unsafe: list[str]
    unknown_requested: list[str] = field(default_factory=list)


def select_topics(available: Sequence[BagTopic], only: Iterable[str] | None = None,
                  include_unsafe: bool = False) -> TopicSelection:
    """Filter a bag's topics: ``only`` (names, absolute or relative to ``/mrm``) and the safety rule.

    Raises:
        ConfigError: a requested topic is not in the bag.
    """
    names = {t.name for t in available}
    wanted = None
    if only is not None:
        wanted = set()
        missing = []
        for raw in only:
            raw = raw.strip()
            if not raw:
                continue
            full = raw if raw.startswith("/") else f"{T.NAMESPACE}/{raw}"
            if full in names:
                wanted.add(full)
            elif raw in names:
                wanted.add(raw)
            else:
                missing.append(raw)
        if missing:
            raise ConfigError("--topics", f"not in the bag: {', '.join(missing)}; the bag has: {', '.join(sorted(names))}")
    selected, withheld = [], []
    for t in available:
        if wanted is not None and t.name not in wanted:
            continue
        if is_unsafe(t.name) and not include_unsafe:
            withheld.append(t.name)
            continue
        selected.append(t)
    return TopicSelection(selected, withheld)


class ReplayItem(NamedTuple):
    """One publication: bag time [ns], topic, CDR bytes (``/clock`` items are generated)."""

    bag_time_ns: int
    topic: str
    data: bytes


def replay_items(path: Path | str, topics: Iterable[str], clock: bool = True,
                 clock_hz: float = DEFAULT_CLOCK_HZ, offset_ns: int = 0) -> Iterator[ReplayItem]:
    """Messages of ``topics`` in file order, with a generated ``/clock`` whenever bag time advances.

    A clock message precedes the first message of each new bag time, at most ``clock_hz``
    per second of bag time; its value is the bag (log) time + ``offset_ns``. The bag's own
    ``/clock`` is never yielded unless listed in ``topics``.
    """
    wanted = set(topics)
    min_step = int(round(1e9 / clock_hz)) if clock and clock_hz > 0 else 0
    last_clock: int | None = None
    for raw in iter_raw(path, wanted):
        t = raw.log_time_ns
        if clock and (last_clock is None or t - last_clock >= min_step) and (last_clock is None or t > last_clock):
            last_clock = t
            yield ReplayItem(t, T.CLOCK.name, encode_clock(t + offset_ns))
        yield ReplayItem(t, raw.topic, bytes(raw.data))


class PacedClock:
    """Maps bag time to monotonic wall time at ``rate`` × and waits precisely for it.

    Args:
        rate: playback speed (1 = recorded pace, 10 = ten times faster); > 0.
        spin_margin_s: busy-wait this long before a target instead of sleeping.
        now_ns, sleep: clock and sleep functions (injectable for tests).
    """

    def __init__(self, rate: float = 1.0, spin_margin_s: float = SPIN_MARGIN_S,
                 now_ns: Callable[[], int] = time.monotonic_ns, sleep: Callable[[float], None] = time.sleep) -> None:
        if not (rate > 0 and np.isfinite(rate)):
            raise ConfigError("--rate", f"must be a positive finite number, got {rate!r}")
        self.rate = float(rate)
        self.margin_ns = int(spin_margin_s * 1e9)
        self.now_ns, self.sleep = now_ns, sleep
        self.wall0_ns: int | None = None
        self.bag0_ns = 0

    def start(self, bag0_ns: int, wall0_ns: int | None = None) -> None:
        """Bag time ``bag0_ns`` happens at ``wall0_ns`` (default: now)."""
        self.bag0_ns = bag0_ns
        self.wall0_ns = self.now_ns() if wall0_ns is None else wall0_ns

    def target_ns(self, bag_ns: int) -> int:
        """Monotonic time [ns] at which bag time ``bag_ns`` is due."""
        if self.wall0_ns is None:
            raise RuntimeError("PacedClock.start() first")
        return self.wall0_ns + int(round((bag_ns - self.bag0_ns) / self.rate))

    def wait_until(self, target_ns: int) -> int:
        """Sleep, then spin, until ``target_ns``; returns the lateness [ns] (≥ 0 unless the clock is odd)."""
        now = self.now_ns()
        remaining = target_ns - now - self.margin_ns
        if remaining > 0:
            self.sleep(remaining * 1e-9)
        now = self.now_ns()
        while now < target_ns:
            now = self.now_ns()
        return now - target_ns


def _same_time_groups(items: Iterable[ReplayItem]) -> Iterator[list[ReplayItem]]:
    """Consecutive items with the same bag time, read ahead as one list (read before waiting, not after)."""
    group: list[ReplayItem] = []
    for item in items:
        if group and item.bag_time_ns != group[0].bag_time_ns:
            yield group
            group = []
        group.append(item)
    if group:
        yield group


class ReadAhead:
    """Reads groups of a bag on a background thread so chunk decoding never delays a publication.

    Parsing one MCAP chunk takes milliseconds (all its records at once); done on the
    publishing thread it would make every message after a chunk boundary late. The
    queue holds up to ``max_groups`` bag times; :meth:`prefill` waits until it is full
    (or the bag is read) before playback starts. Errors of the reader are re-raised
    by :meth:`__iter__`.
    """

    _END = object()

    def __init__(self, groups: Iterable[list[ReplayItem]], max_groups: int = 4000) -> None:
        import queue
        import threading

        self._queue: queue.Queue = queue.Queue(maxsize=max_groups)
        self._groups = groups
        self._error: BaseException | None = None
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mrm-replay-reader", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import queue

        try:
            for group in self._groups:
                while not self._stop.is_set():
                    try:
                        self._queue.put(group, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if self._stop.is_set():
                    return
        except BaseException as exc:  # handed to the consumer
            self._error = exc
        finally:
            self._done.set()
            while not self._stop.is_set():
                try:
                    self._queue.put(self._END, timeout=0.1)
                    break
                except queue.Full:
                    continue

    def prefill(self, timeout_s: float = 10.0) -> None:
        """Block until the queue is full or the reader finished (at most ``timeout_s``)."""
        deadline = time.monotonic() + timeout_s
        while not (self._queue.full() or self._done.is_set()) and time.monotonic() < deadline:
            time.sleep(0.005)

    def __iter__(self) -> Iterator[list[ReplayItem]]:
        while True:
            group = self._queue.get()
            if group is self._END:
                if self._error is not None:
                    raise self._error
                return
            yield group

    def close(self) -> None:
        """Stop the reader thread (idempotent)."""
        self._stop.set()
        self._thread.join(timeout=1.0)


class ReplaySink(Protocol):
    """Where replayed messages go (rclpy publishers, or a list in tests)."""

    def publish(self, topic: str, data: bytes) -> None: ...


@dataclass
class ReplayStats:
    """Timing and counts of one playback.

    ``offset_ns`` holds, per publication, the time ``sink.publish`` was called − its due time
    (the bag time mapped through the rate); messages of one bag time go out back to back.
    """

    rate: float
    counts: dict[str, int] = field(default_factory=dict)
    offset_ns: list[int] = field(default_factory=list)
    loops: int = 0
    interrupted: bool = False
    wall_s: float = 0.0
    bag_span_s: float = 0.0

    def offset_percentiles_ms(self) -> dict[str, float]:
        """p50, p99 and max of |offset| [ms] (NaN if nothing was published)."""
        if not self.offset_ns:
            return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
        a = np.abs(np.asarray(self.offset_ns, dtype=float)) * 1e-6
        return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


def play(path: Path | str, sink: ReplaySink, selection: TopicSelection, *, rate: float = 1.0, clock: bool = True,
         clock_hz: float = DEFAULT_CLOCK_HZ, loop: bool = False, should_stop: Callable[[], bool] = lambda: False,
         pacer: PacedClock | None = None, max_loops: int | None = None) -> ReplayStats:
    """Publish the selected topics of a bag at ``rate`` × the recorded pace.

    Args:
        path: bag directory or .mcap file.
        sink: receives ``publish(topic, cdr_bytes)``.
        selection: from :func:`select_topics`.
        rate: playback speed factor.
        clock: generate ``/clock`` from the bag times.
        loop: start over at the end (until ``should_stop`` or ``max_loops``).
        should_stop: polled between messages (Ctrl-C handling).
        pacer: a :class:`PacedClock` (one is made from ``rate`` if None).
    """
    pacer = pacer or PacedClock(rate)
    stats = ReplayStats(rate=pacer.rate)
    names = [t.name for t in selection.selected]
    if not names:
        return stats
    t_start = time.perf_counter()
    first = last = None
    switch = sys.getswitchinterval()
    sys.setswitchinterval(GIL_SWITCH_S)
    try:
        while True:
            started = False
            reader = ReadAhead(_same_time_groups(replay_items(path, names, clock=clock, clock_hz=clock_hz)))
            try:
                reader.prefill()
                for group in reader:
                    if should_stop():
                        loop = False
                        stats.interrupted = True
                        break
                    bag_ns = group[0].bag_time_ns
                    if not started:
                        pacer.start(bag_ns)
                        started = True
                        first = bag_ns if first is None else first
                    target = pacer.target_ns(bag_ns)
                    pacer.wait_until(target)
                    for item in group:
                        stats.offset_ns.append(pacer.now_ns() - target)
                        sink.publish(item.topic, item.data)
                        stats.counts[item.topic] = stats.counts.get(item.topic, 0) + 1
                    last = bag_ns
            finally:
                reader.close()
            stats.loops += 1
            if not loop or not started or (max_loops is not None and stats.loops >= max_loops):
                break
    except KeyboardInterrupt:
        stats.interrupted = True
    finally:
        sys.setswitchinterval(switch)
    stats.wall_s = time.perf_counter() - t_start
    stats.bag_span_s = 0.0 if first is None or last is None else (last - first) * 1e-9
    return stats
