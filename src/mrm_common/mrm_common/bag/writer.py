"""BagWriter: the one rosbag2 (v9, MCAP) bag writer every mrm recorder uses."""

from __future__ import annotations

import operator
import os
import queue
import shutil
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.records import DataEnd, Footer, Metadata

from mrm_common.bag import metadata as meta
from mrm_common.bag._file import DirectFile
from mrm_common.bag.mcap_file import MAGIC, McapFileWriter
from mrm_common.bag.msgdefs import message_definition, normalise_msgtype, type_hash
from mrm_common.bag.qos import qos_profile, qos_yaml
from mrm_common.errors import BagError

_COMPRESSION = {None: "", "none": "", "zstd": "zstd", "lz4": "lz4"}
_U64_END = 2**64


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """A topic to record: absolute name, ROS type (``pkg/msg/Name`` or ``pkg/Name``), QoS preset, depth."""

    name: str
    msgtype: str
    qos: str = "default"
    depth: int | None = None


@dataclass(slots=True)
class _Channel:
    id: int
    spec: TopicSpec
    msgtype: str
    profiles: list[dict[str, Any]]
    count: int = 0


class BagWriter:
    """Write a rosbag2 bag directory: ``metadata.yaml`` (v9) + ``<name>_0.mcap`` (profile ros2, cdr).

    Args:
        path: bag directory to create; must not exist (parents are created).
        topics: topics to record (more can be added with :meth:`add_topic`).
        chunk_size: MCAP chunk size [bytes]; a SIGKILL loses at most the chunk being built.
        compression: None, ``"zstd"`` or ``"lz4"`` (MCAP chunk compression).
        run_info: YAML text stored in ``custom_data["run_info"]`` of metadata.yaml.
        custom_data: further ``custom_data`` string entries.
        threaded: if True, :meth:`write` only enqueues and a background thread writes.
        max_chunk_age_s: a chunk older than this (wall clock) [s] is closed at the next write.
        min_free_bytes: refuse to start if the file system has less free space [bytes].

    Raises:
        BagError: the path exists, cannot be created, the disk is (nearly) full, or a topic is bad.
    """

    def __init__(self, path: Path | str, topics: Sequence[TopicSpec] = (), *, chunk_size: int = 256 * 1024,
                 compression: str | None = None, run_info: str | None = None,
                 custom_data: Mapping[str, str] | None = None, threaded: bool = False,
                 max_chunk_age_s: float = 1.0, min_free_bytes: int = 16 * 1024 * 1024) -> None:
        self.path = Path(path)
        if compression not in _COMPRESSION:
            raise BagError(f"bag compression {compression!r} is not one of None, 'zstd', 'lz4'")
        if chunk_size < 1024:
            raise BagError(f"bag chunk_size {chunk_size} is below 1024 bytes")
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        if run_info is not None:
            self.custom_data["run_info"] = run_info
        self.mcap_path = self.path / f"{self.path.name}_0.mcap"
        self.error: BagError | None = None
        self._file = self._create(min_free_bytes)
        self._channels: dict[str, _Channel] = {}
        self._schemas: dict[str, int] = {}
        self._committed: tuple[dict[str, int], int, int] = ({}, 0, 0)
        self._max_age_s = max_chunk_age_s
        self._chunk_started = time.monotonic()
        self._lock = threading.Lock()
        self._closed = False
        self._busy = False
        self.pending_signal: int | None = None
        self.signal_hook: Any = None  # set by install_signal_finaliser: called with the pending signal
        try:
            self._mcap = McapFileWriter(self._file, chunk_size, _COMPRESSION[compression])
            self._mcap.start(profile="ros2", library="mrm_common.bag")
            for spec in topics:
                self.add_topic(spec)
        except (OSError, BagError) as exc:
            self._discard()
            if isinstance(exc, BagError):
                raise
            raise BagError(f"cannot start bag {self.path}: {exc}") from exc
        self._commit()
        self._queue: queue.SimpleQueue[tuple[_Channel, int, bytes, int] | None] | None = None
        self._thread: threading.Thread | None = None
        if threaded:
            self._queue = queue.SimpleQueue()
            self._thread = threading.Thread(target=self._drain, name=f"bag-writer {self.path.name}", daemon=True)
            self._thread.start()

    # ------------------------------------------------------------------ set-up
    def _create(self, min_free_bytes: int) -> DirectFile:
        if self.path.exists():
            raise BagError(f"bag path {self.path} exists already; choose a new directory")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            free = shutil.disk_usage(self.path.parent).free
            if free < min_free_bytes:
                raise BagError(f"only {free} bytes free under {self.path.parent} (< {min_free_bytes}); not recording")
            self.path.mkdir()
            fd = os.open(self.mcap_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except OSError as exc:
            raise BagError(f"cannot create bag {self.path}: {exc.strerror or exc}") from exc
        return DirectFile(fd)

    def _discard(self) -> None:
        """Remove what the constructor created (the bag never started)."""
        self._file.close()
        try:
            self.mcap_path.unlink()
            self.path.rmdir()
        except OSError:
            pass

    def add_topic(self, spec: TopicSpec) -> None:
        """Register a topic (schema + channel with QoS and type hash). BagError if bad or duplicate."""
        if not spec.name.startswith("/") or spec.name.endswith("/") or "//" in spec.name:
            raise BagError(f"topic name {spec.name!r} must be absolute, e.g. /mrm/joint_states")
        if spec.name in self._channels:
            raise BagError(f"topic {spec.name} is registered twice")
        msgtype = normalise_msgtype(spec.msgtype)
        profiles = [qos_profile(spec.qos, spec.depth)]
        with self._section():
            if self.error is not None:
                raise self.error
            try:
                schema_id = self._schemas.get(msgtype)
                if schema_id is None:
                    schema_id = self._mcap.register_schema(msgtype, "ros2msg", message_definition(msgtype).encode())
                    self._schemas[msgtype] = schema_id
                channel_id = self._mcap.register_channel(
                    spec.name, "cdr", schema_id,
                    {"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": type_hash(msgtype)})
            except OSError as exc:
                self._fail(exc)
            self._channels[spec.name] = _Channel(channel_id, spec, msgtype, profiles)

    @property
    def topics(self) -> list[str]:
        """Registered topic names."""
        return list(self._channels)

    @property
    def message_count(self) -> int:
        """Messages accepted so far (in threaded mode: written so far)."""
        return sum(c.count for c in self._channels.values())

    # ------------------------------------------------------------------ writing
    def write(self, topic: str, log_time_ns: int, cdr: bytes, publish_time_ns: int | None = None) -> None:
        """Record one CDR message on ``topic`` at ``log_time_ns`` [ns]. BagError at once on failure."""
        if self.error is not None:
            raise self.error
        channel = self._channels.get(topic)
        if channel is None:
            raise BagError(f"topic {topic!r} is not registered in bag {self.path}")
        if self._closed:
            raise BagError(f"bag {self.path} is closed")
        try:
            if type(log_time_ns) is not int:
                log_time_ns = operator.index(log_time_ns)
            publish = log_time_ns if publish_time_ns is None else operator.index(publish_time_ns)
        except TypeError:
            raise BagError(f"bag time stamps must be integer ns, got {log_time_ns!r}, {publish_time_ns!r}") from None
        if not (0 <= log_time_ns < _U64_END and 0 <= publish < _U64_END):
            raise BagError(f"bag time stamps must be in [0, 2^64) ns, got {log_time_ns}, {publish}")
        if not isinstance(cdr, (bytes, bytearray, memoryview)):
            raise BagError(f"message for {topic} must be CDR bytes, got {type(cdr).__name__}")
        if self._queue is not None:
            self._queue.put((channel, log_time_ns, cdr, publish))
            return
        with self._section():
            self._write_one(channel, log_time_ns, cdr, publish)
        if self.pending_signal is not None:
            self._on_pending_signal()

    def write_many(self, log_time_ns: int, messages: list[tuple[str, bytes]]) -> None:
        """Record several CDR messages ``(topic, cdr)`` at one log time [ns], in order (as :meth:`write`
        each; the stamp is checked once and the lock taken once: the in-process recorder's cycle)."""
        if self.error is not None:
            raise self.error
        if self._closed:
            raise BagError(f"bag {self.path} is closed")
        try:
            t = operator.index(log_time_ns)
        except TypeError:
            raise BagError(f"bag time stamps must be integer ns, got {log_time_ns!r}") from None
        if not 0 <= t < _U64_END:
            raise BagError(f"bag time stamps must be in [0, 2^64) ns, got {t}")
        items = []
        for topic, cdr in messages:
            channel = self._channels.get(topic)
            if channel is None:
                raise BagError(f"topic {topic!r} is not registered in bag {self.path}")
            if not isinstance(cdr, (bytes, bytearray, memoryview)):
                raise BagError(f"message for {topic} must be CDR bytes, got {type(cdr).__name__}")
            items.append((channel, cdr))
        if self._queue is not None:
            for channel, cdr in items:
                self._queue.put((channel, t, cdr, t))
            return
        with self._section():
            for channel, cdr in items:
                self._write_one(channel, t, cdr, t)
        if self.pending_signal is not None:
            self._on_pending_signal()

    def _write_one(self, channel: _Channel, log_time_ns: int, cdr: bytes, publish: int) -> None:
        try:
            channel.count += 1
            if self._mcap.add_message(channel.id, log_time_ns, publish, channel.count, cdr):
                self._commit()
            elif time.monotonic() - self._chunk_started > self._max_age_s:
                self._mcap.close_chunk()
                self._commit()
        except OSError as exc:
            self._fail(exc)

    @contextmanager
    def _section(self) -> Iterator[None]:
        """The lock, held by the calling (main) thread and marked :attr:`busy` from before it is taken
        until after it is released: a signal landing anywhere in between is deferred to the end
        (its handler closes the bag, which takes the lock: inside the section that would deadlock)."""
        outer = not self._busy
        self._busy = True
        try:
            with self._lock:
                yield
        finally:
            if outer:
                self._busy = False

    def _commit(self) -> None:
        """Right after a chunk went to the file: remember the offset and what it holds."""
        self._file.commit()
        self._chunk_started = time.monotonic()
        counts = {c.spec.name: self._mcap.channel_counts[c.id] for c in self._channels.values()}
        self._committed = (counts, self._mcap.start_time, self._mcap.end_time)

    def _fail(self, exc: OSError) -> None:
        self._file.rollback()
        self.error = BagError(f"writing bag {self.mcap_path} failed ({exc.strerror or exc}); "
                              f"messages up to offset {self._file.good_offset} are kept, "
                              f"run 'mrm bag repair {self.path}' if it is not finalised")
        raise self.error

    def flush(self) -> None:
        """Close the current chunk now so everything written so far survives a SIGKILL."""
        if self._queue is not None:
            return
        with self._section():
            if self.error is None and not self._closed:
                try:
                    self._mcap.close_chunk()
                    self._commit()
                except OSError as exc:
                    self._fail(exc)
        if self.pending_signal is not None:
            self._on_pending_signal()

    def _drain(self) -> None:
        assert self._queue is not None
        while True:
            item = self._queue.get()
            if item is None:
                return
            if self.error is not None:
                continue
            try:
                with self._lock:
                    self._write_one(*item)
            except BagError:
                pass

    @property
    def busy(self) -> bool:
        """True while this thread-unsafe moment (a write or close in progress) must not be interrupted."""
        return self._busy

    def _on_pending_signal(self) -> None:
        """A signal arrived during a write or close: let :func:`install_signal_finaliser` act now."""
        signum, self.pending_signal = self.pending_signal, None
        if signum is not None and self.signal_hook is not None:
            self.signal_hook(signum)

    # ------------------------------------------------------------------ closing
    def close(self) -> None:
        """Finish the MCAP (summary, ``rosbag2`` metadata record) and write metadata.yaml. Idempotent.

        After a write failure it ends the MCAP without a summary where space allows (readers scan it)
        and writes metadata.yaml with the messages kept; BagError if metadata.yaml cannot be written.
        """
        if self._closed:
            return
        outer = not self._busy
        self._busy = True   # a signal while the queue drains or the summary is written waits for the end
        try:
            if self._thread is not None and self._queue is not None:
                self._queue.put(None)
                self._thread.join()
            with self._section():
                if self._closed:
                    return
                self._closed = True
                try:
                    if self.error is None:
                        self._finish_complete()
                    else:
                        self._finish_broken()
                finally:
                    self._file.close()
        finally:
            if outer:
                self._busy = False
        if self.pending_signal is not None:
            self._on_pending_signal()

    def _info(self, counts: Mapping[str, int], start_ns: int, end_ns: int) -> dict[str, Any]:
        topics = [meta.TopicRecord(c.spec.name, c.msgtype, c.profiles, type_hash(c.msgtype), counts.get(name, 0))
                  for name, c in self._channels.items()]
        return meta.bagfile_information(self.mcap_path.name, topics, start_ns, end_ns, self.custom_data)

    def _finish_complete(self) -> None:
        try:
            self._mcap.close_chunk()
            self._commit()
            counts, start_ns, end_ns = self._committed
            info = self._info(counts, start_ns, end_ns)
            self._mcap.add_metadata(meta.RECORD_NAME, meta.record_data(info))
            self._mcap.finish()
            self._file.sync()
            meta.write_metadata_file(self.path, info)
        except OSError as exc:
            self._file.rollback()
            self.error = BagError(f"finalising bag {self.path} failed ({exc.strerror or exc}); "
                                  f"run 'mrm bag repair {self.path}'")
            self._finish_broken()
            raise self.error from exc

    def _finish_broken(self) -> None:
        """End a failed file validly without a summary (readers scan it), where space allows."""
        counts, start_ns, end_ns = self._committed
        info = self._info(counts, start_ns, end_ns)
        builder = RecordBuilder()
        Metadata(name=meta.RECORD_NAME, metadata=meta.record_data(info)).write(builder)
        DataEnd(data_section_crc=0).write(builder)
        Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
        try:
            self._file.write(builder.end() + MAGIC)
            self._file.sync()
            meta.write_metadata_file(self.path, info)
        except OSError:
            self._file.rollback()  # leave a clean prefix for 'mrm bag repair'

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
