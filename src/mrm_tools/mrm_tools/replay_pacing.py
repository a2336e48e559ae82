"""Pacing of ``mrm replay`` (ROS-free): a precise monotonic-clock scheduler, read-ahead, playback loop.

:func:`play` hands the items of :func:`mrm_tools.replay.replay_items` to a sink at
``t0 + (bag time − first bag time) / rate``. :class:`PacedClock` sleeps until
``target − spin_margin`` and busy-waits the rest; :class:`ReadAhead` decodes the bag
on a background thread so a chunk boundary never delays a publication.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mrm_common.errors import ConfigError

if TYPE_CHECKING:
    from mrm_tools.replay import ReplayItem, TopicSelection

SPIN_MARGIN_S = 200e-6
"""Busy-wait this long before each target time (sleep overshoot on Linux is ≈ 50-100 µs)."""
GIL_SWITCH_S = 50e-6
"""Python thread switch interval during playback, so the reader thread yields the GIL quickly."""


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
        except BaseException as exc:  # noqa: BLE001 - handed to the consumer, which re-raises it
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
    """From the first publication to the end [s]."""
    bag_span_s: float = 0.0

    def offset_percentiles_ms(self) -> dict[str, float]:
        """p50, p99 and max of |offset| [ms] (NaN if nothing was published)."""
        if not self.offset_ns:
            return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
        a = np.abs(np.asarray(self.offset_ns, dtype=float)) * 1e-6
        return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


def play(path: Path | str, sink: ReplaySink, selection: TopicSelection, *, rate: float = 1.0, clock: bool = True,
         clock_hz: float = 1000.0, loop: bool = False, should_stop: Callable[[], bool] = lambda: False,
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
    from mrm_tools.replay import replay_items  # cycle: replay re-exports this module's names

    pacer = pacer or PacedClock(rate)
    stats = ReplayStats(rate=pacer.rate)
    names = [t.name for t in selection.selected]
    if not names:
        return stats
    t_start: float | None = None  # first publication (the read-ahead prefill is not playback time)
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
                        t_start = time.perf_counter() if t_start is None else t_start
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
    stats.wall_s = 0.0 if t_start is None else time.perf_counter() - t_start
    stats.bag_span_s = 0.0 if first is None or last is None else (last - first) * 1e-9
    return stats
