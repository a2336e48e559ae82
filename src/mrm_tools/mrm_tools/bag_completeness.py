"""Did the recorder lose anything? The bag's per-topic counts against the publishers' own counters.

Every graph node counts what it published (:class:`mrm_common.ros.intra_process.CountingPublisher`)
and writes ``<out>/counts/<process>.json`` at exit (:func:`mrm_common.ros.node.write_publish_counts`).
:func:`check_completeness` sums them per topic and compares with the bag's ``metadata.yaml``. A
message missing on a *cycle topic* (published once per control cycle:
:meth:`mrm_bringup.graph_description.GraphDescription.cycle_topics`) is a loss and fails the run;
``/diagnostics`` and the latched topics are reported too, but their samples published before the
recorder had discovered the node are not counted as lost (DDS delivers nothing to a reader it
has not matched yet).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml


@dataclass
class Completeness:
    """Per topic: published (sum of the publishers' counters), recorded (bag), lost = published − recorded.

    Attributes:
        topics: ``{topic: {"published": p, "recorded": r, "lost": p - r}}`` for every counted topic.
        lost_cycle_messages: sum of ``lost`` over the cycle topics (> 0 = the run lost data).
        missing_counts: processes that wrote no counts (crashed or killed: nothing can be compared).
        callback_s: per node, time in its callbacks [s] (wall clock; composed process only; else 0).
    """

    topics: dict[str, dict[str, int]] = field(default_factory=dict)
    lost_cycle_messages: int = 0
    cycle_topics: list[str] = field(default_factory=list)
    missing_counts: list[str] = field(default_factory=list)
    callback_s: dict[str, float] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return self.lost_cycle_messages == 0 and not self.missing_counts

    def as_dict(self) -> dict:
        return {**asdict(self), "complete": self.complete}

    def summary(self) -> str:
        """One line for the console."""
        cyc = [self.topics[t] for t in self.cycle_topics if t in self.topics]
        pub, rec = sum(c["published"] for c in cyc), sum(c["recorded"] for c in cyc)
        if self.complete:
            return f"bag complete: {rec} of {pub} cycle messages on {len(cyc)} topics recorded"
        worst = sorted(((c["lost"], t) for t, c in self.topics.items() if t in self.cycle_topics), reverse=True)[:3]
        parts = [f"{t} lost {n}" for n, t in worst if n]
        if self.missing_counts:
            parts.append(f"no counts from {', '.join(self.missing_counts)}")
        return f"bag INCOMPLETE: {self.lost_cycle_messages} of {pub} cycle messages lost ({'; '.join(parts)})"


def bag_counts(bag: Path) -> dict[str, int]:
    """Messages per topic from a rosbag2 ``metadata.yaml``."""
    meta = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in meta["topics_with_message_count"]}


def read_counts(counts_dir: Path) -> tuple[dict[str, int], dict[str, float]]:
    """Sum of every node's published counts per topic, and the nodes' callback CPU [s]."""
    published: dict[str, int] = {}
    cpu: dict[str, float] = {}
    for f in sorted(Path(counts_dir).glob("*.json")):
        for node, data in json.loads(f.read_text()).items():
            cpu[node] = float(data.get("callback_s", 0.0))
            for topic, n in data.get("published", {}).items():
                published[topic] = published.get(topic, 0) + int(n)
    return published, cpu


def check_completeness(bag: Path, counts_dir: Path, cycle_topics: list[str] | tuple[str, ...],
                       processes: list[str] | tuple[str, ...] = ()) -> Completeness:
    """Compare the bag with the publishers' counters (see module docstring)."""
    recorded = bag_counts(bag)
    published, cpu = read_counts(counts_dir)
    have = {f.stem for f in Path(counts_dir).glob("*.json")} if Path(counts_dir).is_dir() else set()
    out = Completeness(cycle_topics=list(cycle_topics), missing_counts=[p for p in processes if p not in have],
                       callback_s=cpu)
    for topic, p in sorted(published.items()):
        if topic not in recorded and topic not in cycle_topics:
            continue  # not a recorded topic (/rosout, /parameter_events)
        r = recorded.get(topic, 0)
        out.topics[topic] = {"published": p, "recorded": r, "lost": p - r}
    out.lost_cycle_messages = sum(max(0, out.topics[t]["lost"]) for t in cycle_topics if t in out.topics)
    return out
