"""ROS-free core of ``mrm replay``: which messages of a bag are published, and when.

The twin of ``ros2 bag play`` without rosbag2: the bag is scanned in file order
(:func:`mrm_common.bag.iter_raw`, raw CDR), each selected message is handed to a
:class:`ReplaySink` at ``t0 + (log_time − first_log_time) / rate`` on the
monotonic clock, and ``/clock`` is generated from the bag times (never copied from
the bag). The rclpy side (``mrm_tools.nodes.replay_node``) is one such sink.

Safety (issue 6): ``estop``, ``enable``, every ``…/effort_command`` and ``/clock``
are *never* replayed unless ``include_unsafe`` is set explicitly: they would act on
a live robot.

Pacing (:mod:`mrm_tools.replay_pacing`): :class:`PacedClock` sleeps until
``target − spin_margin`` and busy-waits the rest; :func:`play` runs the loop.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from mrm_common import topics as T
from mrm_common.bag import iter_raw
from mrm_common.bag.metadata import read_metadata_file
from mrm_common.bag.reader import McapScan, mcap_files
from mrm_common.errors import BagError, ConfigError
from mrm_common.messages import encode_clock
from mrm_common.topics import QosSpec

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


# Playback (pacing, read-ahead, the loop) lives in mrm_tools.replay_pacing; re-exported here.
from mrm_tools.replay_pacing import PacedClock, ReadAhead, ReplaySink, ReplayStats, play  # noqa: E402

__all__ = ["BagTopic", "DEFAULT_CLOCK_HZ", "PacedClock", "ReadAhead", "ReplayItem", "ReplaySink", "ReplayStats",
           "TopicSelection", "bag_topics", "is_unsafe", "play", "qos_from_offered", "replay_items", "select_topics"]
