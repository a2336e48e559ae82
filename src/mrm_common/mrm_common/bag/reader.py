"""Reading mrm bags, finished or not: a tolerant sequential MCAP scan and rosbags decoding.

The scan uses the mcap *stream* reader (no summary or footer needed), so it reads
a bag cut short by SIGKILL or a full disk up to its last complete record; a chunk
counts only if it is complete (and its CRC matches).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from io import BytesIO
from pathlib import Path
from typing import Any, NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, get_chunk_data_stream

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


class ChunkMessage(NamedTuple):
    """A Message record read from a chunk: the fields of ``mcap.records.Message``, without its per-record cost."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


_RECORD = struct.Struct("<BQ")  # opcode, content length
_MESSAGE = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def chunk_records(chunk: Chunk) -> list[Any]:
    """The records of a chunk, decompressed and CRC-checked by the mcap library (``get_chunk_data_stream``).

    Message records (all but a handful of a bag's) are cut out here as :class:`ChunkMessage`: the
    library's ``breakup_chunk`` reads each through a byte stream into a record object, ≈ 11 µs per
    message against ≈ 1 µs here (the main job's bag, 286 000 messages: 3.1 s against 0.3 s). Schema and
    Channel records go through the library's readers.

    Raises:
        ValueError: a record runs past the end of the chunk (or the library's CRC error).
    """
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    data = stream.read(size)
    records: list[Any] = []
    at = 0
    while at < size:
        if at + 9 > size:
            raise ValueError(f"chunk record header truncated at byte {at} of {size}")
        opcode, length = _RECORD.unpack_from(data, at)
        body, at = at + 9, at + 9 + length
        if at > size:
            raise ValueError(f"chunk record (opcode {opcode:#x}) runs {at - size} bytes past the chunk")
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE.size:
                raise ValueError(f"message record of {length} bytes")
            channel_id, sequence, log_time, publish_time = _MESSAGE.unpack_from(data, body)
            records.append(ChunkMessage(channel_id, sequence, log_time, publish_time, data[body + _MESSAGE.size:at]))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            kind = Schema if opcode == Opcode.SCHEMA else Channel
            records.append(kind.read(ReadDataStream(BytesIO(data[body:at]))))
    return records


class _IndexSkippingReader(StreamReader):
    """The library's sequential reader, passing over MessageIndex records (a scan never needs them; reading
    one costs ≈ 0.5 ms per chunk of a bag: 1.3 s of the main job's bag). Overrides the library's
    ``_read_record``; should that hook go, the scan only gets slower, not different."""

    def _read_record(self, opcode: int, length: int) -> Any:
        if opcode == Opcode.MESSAGE_INDEX:
            self._stream.read(length)
            return None
        return super()._read_record(opcode, length)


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

    def messages(self) -> Iterator[tuple[Channel, Message | ChunkMessage]]:
        """Yield (channel, message) in file order (``message``: channel_id, sequence, log_time,
        publish_time, data)."""
        try:
            stream = open(self.path, "rb")
        except OSError as exc:
            raise BagError(f"cannot open {self.path}: {exc.strerror or exc}") from exc
        with stream:
            reader = _IndexSkippingReader(stream, emit_chunks=True)
            records = reader.records
            while True:
                try:
                    record = next(records)
                    inner = chunk_records(record) if isinstance(record, Chunk) else [record]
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

    def _handle(self, record: Any) -> Iterator[tuple[Channel, Message | ChunkMessage]]:
        if isinstance(record, (ChunkMessage, Message)):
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


def decode(raw: RawMessage, known: set[str] | None = None) -> BagMessage:
    """One message decoded with rosbags (``known``: types already checked, filled in as they are).

    Raises:
        BagError: the type is unknown and its schema does not parse, or the bytes do not decode.
    """
    store = typestore()
    if known is None or raw.msgtype not in known:
        _ensure_type(raw.msgtype, raw.schema)
        if raw.msgtype not in store.types:
            raise BagError(f"{raw.topic}: message type {raw.msgtype!r} is unknown")
        if known is not None:
            known.add(raw.msgtype)
    try:
        message = store.deserialize_cdr(raw.data, raw.msgtype)
    except Exception as exc:
        raise BagError(f"{raw.topic} at {raw.log_time_ns} ns: cannot decode {raw.msgtype}: {exc}") from exc
    return BagMessage(raw.topic, raw.msgtype, raw.log_time_ns, message)


def read_bag(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Decoded messages (topic, msgtype, log_time_ns, message) of a bag, decoded with rosbags."""
    known: set[str] = set()
    for raw in iter_raw(path, topics):
        yield decode(raw, known)
