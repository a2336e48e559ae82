"""A lean chunked MCAP writer with a fast message path (records from the ``mcap`` library).

Why not ``mcap.writer.Writer``: its ``add_message`` costs ≈3.5 µs here (a dataclass
and five ``struct.pack`` calls per message, statistics in dicts), which is a third of
a lockstep cycle's budget at 10× real time with ≈10 messages per cycle. This writer
packs the 31-byte Message record header with one ``struct.pack`` and keeps the
message index in ``array('Q')``; every other record (Header, Schema, Channel,
Chunk, Metadata, indexes, Statistics, Summary Offsets, Footer) is written with the
``mcap`` library's record classes, and the tests read the files with the ``mcap``
reader (seeking and streaming) and rosbags.

Layout: magic, Header, then Schema/Channel records *outside* chunks (so a file cut
short still defines every channel), Chunks (each followed by its Message Indexes),
Metadata records, DataEnd, summary (schemas, channels, statistics, chunk indexes,
metadata indexes, summary offsets), Footer, magic. ``stream`` must be a
:class:`~mrm_common.bag._file.DirectFile`-like object (``write``, ``tell``).
"""

from __future__ import annotations

import struct
import sys
import zlib
from array import array
from collections.abc import Callable, Sequence
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, McapRecord, Metadata, MetadataIndex,
                          Schema, Statistics, SummaryOffset)

MAGIC = b"\x89MCAP0\r\n"
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, length, channel_id, sequence, log_time, publish_time
_INDEX_HEADER = struct.Struct("<BQHI")  # opcode, length, channel_id, records byte length
_LITTLE = sys.byteorder == "little"


def _compressor(name: str) -> Callable[[bytes], bytes]:
    if name == "":
        return lambda data: data
    if name == "zstd":
        import zstandard

        return zstandard.ZstdCompressor().compress
    if name == "lz4":
        import lz4.frame

        return lz4.frame.compress
    raise ValueError(f"unknown MCAP compression {name!r}")


class McapFileWriter:
    """Chunked MCAP writer; call :meth:`start`, register, add messages, then :meth:`finish`."""

    def __init__(self, stream: Any, chunk_size: int = 256 * 1024, compression: str = "") -> None:
        self.stream = stream
        self.chunk_size = chunk_size
        self.compression = compression
        self._compress = _compressor(compression)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.channel_counts: dict[int, int] = {}
        self.chunk_indexes: list[ChunkIndex] = []
        self.metadata_indexes: list[MetadataIndex] = []
        self.message_count = 0
        self.start_time = 0
        self.end_time = 0
        self._reset_chunk()

    def _reset_chunk(self) -> None:
        self.chunk = bytearray()
        self.chunk_index: dict[int, array] = {}
        self.chunk_start = 0
        self.chunk_end = 0

    def _write_records(self, *records: Any) -> int:
        """Write records straight to the file; returns the offset of the first."""
        builder = RecordBuilder()
        for record in records:
            record.write(builder)
        offset = self.stream.tell()
        self.stream.write(builder.end())
        return int(offset)

    def start(self, profile: str, library: str) -> None:
        """Magic and Header record."""
        self.stream.write(MAGIC)
        self._write_records(Header(profile=profile, library=library))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """New schema id (1, 2, …); the record goes to the file at once."""
        schema = Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data)
        self._write_records(schema)
        self.schemas[schema.id] = schema
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        """New channel id (1, 2, …); the record goes to the file at once."""
        channel = Channel(id=len(self.channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata))
        self._write_records(channel)
        self.channels[channel.id] = channel
        self.channel_counts[channel.id] = 0
        return channel.id

    def add_message(self, channel_id: int, log_time: int, publish_time: int, sequence: int, data: bytes) -> bool:
        """Append a message to the current chunk; True if that closed (wrote) a chunk."""
        chunk = self.chunk
        if chunk:
            if log_time < self.chunk_start:
                self.chunk_start = log_time
            elif log_time > self.chunk_end:
                self.chunk_end = log_time
        else:
            self.chunk_start = self.chunk_end = log_time
        index = self.chunk_index.get(channel_id)
        if index is None:
            index = self.chunk_index[channel_id] = array("Q")
        index.append(log_time)
        index.append(len(chunk))
        chunk += _MESSAGE_HEADER.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log_time, publish_time)
        chunk += data
        self.channel_counts[channel_id] += 1
        if len(chunk) >= self.chunk_size:
            self.close_chunk()
            return True
        return False

    def close_chunk(self) -> None:
        """Write the current chunk (if it has messages) and its message indexes."""
        if not self.chunk:
            return
        raw = bytes(self.chunk)
        compressed = self._compress(raw)
        record = Chunk(compression=self.compression, data=compressed, message_start_time=self.chunk_start,
                       message_end_time=self.chunk_end, uncompressed_crc=zlib.crc32(raw), uncompressed_size=len(raw))
        chunk_offset = self._write_records(record)
        index_offset = self.stream.tell()
        offsets: dict[int, int] = {}
        parts = []
        position = index_offset
        for channel_id, entries in self.chunk_index.items():
            if not _LITTLE:
                entries.byteswap()
            body = entries.tobytes()
            offsets[channel_id] = position
            parts.append(_INDEX_HEADER.pack(Opcode.MESSAGE_INDEX, 6 + len(body), channel_id, len(body)))
            parts.append(body)
            position += 15 + len(body)
        self.stream.write(b"".join(parts))
        count = sum(len(e) for e in self.chunk_index.values()) // 2
        if self.message_count == 0:
            self.start_time, self.end_time = self.chunk_start, self.chunk_end
        else:
            self.start_time = min(self.start_time, self.chunk_start)
            self.end_time = max(self.end_time, self.chunk_end)
        self.message_count += count
        self.chunk_indexes.append(ChunkIndex(
            message_start_time=self.chunk_start, message_end_time=self.chunk_end, chunk_start_offset=chunk_offset,
            chunk_length=index_offset - chunk_offset, message_index_offsets=offsets,
            message_index_length=position - index_offset, compression=self.compression,
            compressed_size=len(compressed), uncompressed_size=len(raw)))
        self._reset_chunk()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A Metadata record (outside chunks) with its index entry."""
        builder = RecordBuilder()
        Metadata(name=name, metadata=dict(data)).write(builder)
        raw = builder.end()
        offset = self.stream.tell()
        self.stream.write(raw)
        self.metadata_indexes.append(MetadataIndex(offset=offset, length=len(raw), name=name))

    def finish(self) -> None:
        """Close the chunk, write DataEnd, the summary, the footer and the closing magic."""
        self.close_chunk()
        self._write_records(DataEnd(data_section_crc=0))
        summary_start = self.stream.tell()
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []
        statistics = Statistics(
            message_count=self.message_count, schema_count=len(self.schemas), channel_count=len(self.channels),
            attachment_count=0, metadata_count=len(self.metadata_indexes), chunk_count=len(self.chunk_indexes),
            message_start_time=self.start_time, message_end_time=self.end_time,
            channel_message_counts={k: v for k, v in self.channel_counts.items() if v})
        groups: list[tuple[Opcode, Sequence[McapRecord]]] = [(Opcode.SCHEMA, list(self.schemas.values())), (Opcode.CHANNEL, list(self.channels.values())),
                  (Opcode.STATISTICS, [statistics]), (Opcode.CHUNK_INDEX, self.chunk_indexes),
                  (Opcode.METADATA_INDEX, self.metadata_indexes)]
        for opcode, records in groups:
            if not records:
                continue
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                         group_length=builder.count - group_start))
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), crc)
        self.stream.write(summary)
        self._write_records(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                                   summary_crc=crc))
        self.stream.write(MAGIC)
