"""Reading mrm bags, finished or not: a tolerant sequential MCAP scan and rosbags decoding.

The scan uses the mcap *stream* reader (no summary or footer needed), so it reads
a bag cut short by SIGKILL or a full disk up to its last complete record; a chunk
counts only if it is complete (and its CRC matches).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, NamedTuple

from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from mrm_common.bag import metadata as meta
from mrm_common.bag.msgdefs import typestore
from mrm_common.errors import BagError


class RawMessage(NamedTuple):
    """One undecoded message of a bag."""

    topic: str
    msgtype: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    channel: Channel
    schema: Schema | None


class BagMessage(NamedTuple):
    """One decoded message: topic, ROS type, log time [ns] and the rosbags message object."""

    topic: str
    msgtype: str
    log_time_ns: int
    message: Any


MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The first 8 bytes of every MCAP file (MCAP specification)."""


def mcap_files(path: Path | str) -> list[Path]:
    """The MCAP file(s) of a bag directory (from metadata.yaml, else ``*.mcap``), or ``[path]`` for a file."""
    path = Path(path)
    if path.is_file():
        with path.open("rb") as fh:
            head = fh.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            hint = f"; the bag is the directory {path.parent}" if path.name == "metadata.yaml" else ""
            raise BagError(f"{path} is not an MCAP file (it does not start with the MCAP magic){hint}: "
                           "give a bag directory or its .mcap file")
        return [path]
    if not path.is_dir():
        raise BagError(f"bag {path} does not exist")
    info = meta.read_metadata_file(path)
    if info:
        listed = [path / str(name) for name in info.get("relative_file_paths") or []]
        if listed and all(p.is_file() for p in listed):
            return listed
    found = sorted(path.glob("*.mcap"))
    if not found:
        raise BagError(f"bag {path} has no .mcap file")
    return found


class McapScan:
    """Sequential scan of one MCAP file that stops cleanly at the first incomplete or corrupt record.

    After iterating :meth:`messages`: ``header``, ``schemas``, ``channels``, ``metadata`` (name → dict),
    ``complete`` (footer reached), ``has_summary``, ``stop_reason`` (why the scan ended early, or None) and
    ``good_offset`` (bytes of the file that form complete records) are filled in.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.header: Header | None = None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.complete = False
        self.has_summary = False
        self.stop_reason: str | None = None
        self.good_offset = 0
        self.chunks = 0

    def messages(self) -> Iterator[tuple[Channel, Message]]:
        """Yield (channel, message) in file order."""
        try:
            stream = open(self.path, "rb")
        except OSError as exc:
            raise BagError(f"cannot open {self.path}: {exc.strerror or exc}") from exc
        with stream:
            reader = StreamReader(stream, emit_chunks=True)
            records = reader.records
            while True:
                try:
                    record = next(records)
                    inner = breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) else [record]
                except StopIteration:
                    break
                except Exception as exc:  # noqa: BLE001 - truncated or corrupt tail (any decoder error): keep what came before
                    self.stop_reason = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                    break
                if isinstance(record, Chunk):
                    self.chunks += 1
                for item in inner:
                    yield from self._handle(item)
                self.good_offset = stream.tell()
                if isinstance(record, Footer):
                    self.complete = True
                    self.has_summary = record.summary_start != 0
                    self.good_offset += 8  # the closing magic
                    break
        if not self.complete and self.stop_reason is None:
            self.stop_reason = "file ends without a footer"

    def _handle(self, record: Any) -> Iterator[tuple[Channel, Message]]:
        if isinstance(record, Message):
            channel = self.channels.get(record.channel_id)
            if channel is not None:
                yield channel, record
        elif isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Metadata):
            self.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Header):
            self.header = record


def iter_raw(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """Undecoded messages of a bag (directory or .mcap), in file order, optionally only ``topics``."""
    wanted = set(topics) if topics is not None else None
    for file in mcap_files(path):
        scan = McapScan(file)
        for channel, message in scan.messages():
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = scan.schemas.get(channel.schema_id)
            msgtype = schema.name if schema is not None else ""
            yield RawMessage(channel.topic, msgtype, message.log_time, message.publish_time, message.data, channel,
                             schema)


def _ensure_type(msgtype: str, schema: Schema | None) -> None:
    store = typestore()
    if msgtype in store.types or schema is None or schema.encoding != "ros2msg":
        return
    from rosbags.typesys import get_types_from_msg

    try:
        store.register(get_types_from_msg(schema.data.decode(), msgtype))
    except Exception as exc:
        raise BagError(f"cannot parse the schema of {msgtype}: {exc}") from exc


def read_bag(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Decoded messages (topic, msgtype, log_time_ns, message) of a bag, decoded with rosbags."""
    store = typestore()
    known: set[str] = set()
    for raw in iter_raw(path, topics):
        if raw.msgtype not in known:
            _ensure_type(raw.msgtype, raw.schema)
            if raw.msgtype not in store.types:
                raise BagError(f"{raw.topic}: message type {raw.msgtype!r} is unknown")
            known.add(raw.msgtype)
        try:
            message = store.deserialize_cdr(raw.data, raw.msgtype)
        except Exception as exc:
            raise BagError(f"{raw.topic} at {raw.log_time_ns} ns: cannot decode {raw.msgtype}: {exc}") from exc
        yield BagMessage(raw.topic, raw.msgtype, raw.log_time_ns, message)
