"""Contract QoS (:class:`mrm_common.topics.QosSpec`) → rclpy ``QoSProfile``."""

from __future__ import annotations

from functools import lru_cache

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mrm_common.topics import QosSpec, TopicInfo

_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}


@lru_cache(maxsize=16)
def qos_profile(spec: QosSpec) -> QoSProfile:
    """The rclpy profile of a contract QoS (keep-last ``depth``)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
                      reliability=_RELIABILITY[spec.reliability], durability=_DURABILITY[spec.durability])


def topic_qos(topic: TopicInfo) -> QoSProfile:
    """The rclpy profile of a contract topic."""
    return qos_profile(topic.qos)


def spec_of_profile(profile: QoSProfile) -> QosSpec:
    """Back to a QosSpec (to compare a discovered endpoint's QoS with the contract)."""
    rel = "reliable" if profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
    dur = "transient_local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return QosSpec(rel, dur, int(profile.depth))


WRITER_HISTORY_DEPTH = 1000
"""Keep-last depth of the graph's reliable, volatile *writers* (the contract's 10 on the readers'
side; history depth is not part of QoS matching). A reliable keep-last writer overwrites the
oldest sample a slow reader has not acknowledged yet: with 10, a recorder held off the CPU for
10 ms at 1 kHz lost messages; with 1000 it may lag 1 s at 1 kHz (≈ 200 B per sample)."""


def writer_qos(profile: QoSProfile) -> QoSProfile:
    """The profile a graph publisher uses: reliable volatile keep-last → :data:`WRITER_HISTORY_DEPTH` deep."""
    if (profile.history == HistoryPolicy.KEEP_LAST and profile.reliability == ReliabilityPolicy.RELIABLE
            and profile.durability == DurabilityPolicy.VOLATILE and profile.depth < WRITER_HISTORY_DEPTH):
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=WRITER_HISTORY_DEPTH,
                          reliability=profile.reliability, durability=profile.durability)
    return profile
