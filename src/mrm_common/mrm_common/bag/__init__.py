"""The one rosbag2 bag module of mrm: writing, reading, finalising and repairing contract bags.

Writing (``mrm_common.bag.writer``)::

    TopicSpec(name: str, msgtype: str, qos: str = "default", depth: int | None = None)
        name absolute ("/mrm/joint_states"); msgtype "pkg/msg/Name" or "pkg/Name";
        qos one of "default" (reliable, volatile, keep-last 10), "transient_local"
        (reliable, transient-local, keep-last 1), "best_effort", "sensor_data".
    BagWriter(path: Path | str, topics: Sequence[TopicSpec] = (), *, chunk_size: int = 256 KiB,
              compression: None | "zstd" | "lz4" = None, run_info: str | None = None,
              custom_data: Mapping[str, str] | None = None, threaded: bool = False,
              max_chunk_age_s: float = 1.0, min_free_bytes: int = 16 MiB)
        .add_topic(spec)                      register another topic
        .write(topic, log_time_ns, cdr, publish_time_ns=None)   record CDR bytes (cheap)
        .write_many(log_time_ns, [(topic, cdr), ...])           several at one log time (one check, one lock)
        .flush()                              close the current chunk now
        .close()                              finalise (idempotent); also via `with BagWriter(...) as w:`
        .topics, .message_count, .path, .mcap_path, .error
    Errors: BagError (mrm_common.errors) at construction if the path exists / cannot be created /
    the disk has < min_free_bytes free / a topic is bad; at once from write() if the disk write
    fails (the file is cut back to its last complete chunk, so what was written stays readable).
    threaded=True: write() only enqueues; a background thread writes; a failure is raised by the
    next write() or close().

Output: <path>/metadata.yaml (rosbag2 v9, storage mcap, per-topic offered_qos_profiles and
type_description_hash, counts, duration, custom_data with run_info) and <path>/<name>_0.mcap
(profile ros2, ros2msg schemas = complete .msg definitions as rosbag2 builds them, cdr messages,
channel metadata offered_qos_profiles + topic_type_hash (RIHS01), `rosbag2` metadata record with
serialized_metadata and ros_distro). Chunks go to the kernel as soon as they are complete, so a
SIGKILL loses at most the chunk being built (≤ chunk_size bytes or max_chunk_age_s of data).

Reading (``mrm_common.bag.reader``, ``mrm_common.bag.series``)::

    read_bag(path, topics=None) -> Iterator[BagMessage(topic, msgtype, log_time_ns, message)]
        messages decoded with rosbags (Stores.ROS2_JAZZY); works on unfinished bags too.
    iter_raw(path, topics=None) -> Iterator[RawMessage(topic, msgtype, log_time_ns,
        publish_time_ns, data, channel, schema)]
    read_series(path, topics=None) -> dict[topic, TopicSeries]   numpy time series per topic

Trust (``mrm_common.bag.finaliser``, ``mrm_common.bag.repair``)::

    install_signal_finaliser(writer, signals=(SIGINT, SIGTERM), exit_after=True, on_close=None)
        -> previous handlers; on the signal: writer.close(), then the previous Python handler
        (SIGINT: KeyboardInterrupt) or SystemExit(128 + signum). A signal during write()/close()
        is deferred to the end of that call. Main thread only; with rclpy install it before
        rclpy.init() (or use SignalHandlerOptions.NO). restore_signal_handlers(previous).
    repair(path, *, keep_original=False, chunk_size=256 KiB, force=False) -> RepairReport
        rewrites a bag cut short (SIGKILL, full disk) from every complete chunk: new MCAP with
        summary + rosbag2 record, new metadata.yaml. RepairReport: repaired, was_complete,
        messages_recovered, chunks_recovered, bytes_dropped, messages_expected, messages_lost,
        per_topic, backup, summary(). CLI: ``mrm bag repair BAG``, ``mrm bag info BAG``.

CDR encoding of the contract messages: :mod:`mrm_common.messages`.
"""

from mrm_common.bag.finaliser import install_signal_finaliser, restore_signal_handlers
from mrm_common.bag.reader import BagMessage, McapScan, RawMessage, iter_raw, mcap_files, read_bag
from mrm_common.bag.repair import RepairReport, repair
from mrm_common.bag.series import TopicSeries, read_series
from mrm_common.bag.writer import BagWriter, TopicSpec

__all__ = ["BagMessage", "BagWriter", "McapScan", "RawMessage", "RepairReport", "TopicSeries", "TopicSpec",
           "install_signal_finaliser", "iter_raw", "mcap_files", "read_bag", "read_series", "repair",
           "restore_signal_handlers"]
