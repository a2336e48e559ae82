"""Minimal little-endian CDR (XCDR1, as ROS 2 / Fast DDS uses it) writing primitives.

A buffer is a ``bytearray`` that starts with the 4-byte encapsulation header
``00 01 00 00`` (CDR_LE); alignment is relative to the first byte after it.
Padding bytes are written as zeros (rosbags does the same; rclpy leaves them
uninitialised, so only values, never padding, may be compared with rclpy's bytes).

These functions are the building blocks of :mod:`mrm_common.messages`; they do
no validation beyond what ``struct``/numpy do, so callers pass well-formed values.
"""

from __future__ import annotations

import struct
import sys
from collections.abc import Sequence

import numpy as np

from mrm_common.errors import ProtocolError

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"
NS_PER_S = 1_000_000_000

_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_F64 = np.dtype("<f8")
_NATIVE_LE = sys.byteorder == "little"
_ZEROS = b"\x00" * 8

# Encoded CDR strings (length prefix + UTF-8 + NUL), keyed by the Python string.
# Names, frame ids and labels repeat every cycle, so caching them saves most of the work.
_STRING_CACHE: dict[str, bytes] = {}
_STRING_CACHE_MAX = 4096


def new_buffer() -> bytearray:
    """A buffer holding only the encapsulation header."""
    return bytearray(ENCAPSULATION_CDR_LE)


def align(buf: bytearray, alignment: int) -> None:
    """Pad ``buf`` with zeros so the body offset is a multiple of ``alignment`` (1, 2, 4 or 8)."""
    pad = (4 - len(buf)) & (alignment - 1)
    if pad:
        buf += _ZEROS[:pad]


def _encode_string(text: str) -> bytes:
    raw = text.encode("utf-8")
    if b"\x00" in raw:
        raise ProtocolError(f"ROS strings cannot contain NUL characters: {text!r}")
    return _U32.pack(len(raw) + 1) + raw + b"\x00"


def encoded_string(text: str) -> bytes:
    """CDR encoding of a ROS string (uint32 length incl. NUL, UTF-8 bytes, NUL), without alignment."""
    cached = _STRING_CACHE.get(text)
    if cached is None:
        cached = _encode_string(text)
        if len(_STRING_CACHE) >= _STRING_CACHE_MAX:
            _STRING_CACHE.clear()
        _STRING_CACHE[text] = cached
    return cached


def put_string(buf: bytearray, text: str) -> None:
    """Append a ROS string."""
    align(buf, 4)
    buf += encoded_string(text)


def put_uint32(buf: bytearray, value: int) -> None:
    """Append a uint32."""
    align(buf, 4)
    buf += _U32.pack(value)


def split_stamp(stamp_ns: int) -> tuple[int, int]:
    """Integer nanoseconds → (sec, nanosec) of builtin_interfaces/Time (nanosec in [0, 1e9))."""
    return divmod(int(stamp_ns), NS_PER_S)


def put_time(buf: bytearray, stamp_ns: int) -> None:
    """Append a builtin_interfaces/Time (or Duration) given in integer nanoseconds."""
    align(buf, 4)
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    buf += _TIME.pack(sec, nsec)


def put_header(buf: bytearray, stamp_ns: int, frame_id: str) -> None:
    """Append a std_msgs/Header."""
    put_time(buf, stamp_ns)
    buf += encoded_string(frame_id)


def put_string_seq(buf: bytearray, texts: Sequence[str]) -> None:
    """Append a sequence<string>."""
    align(buf, 4)
    buf += _U32.pack(len(texts))
    for text in texts:
        align(buf, 4)
        buf += encoded_string(text)


def as_f64(values: object) -> np.ndarray:
    """A 1-D little-endian float64 array view or copy of ``values``."""
    if type(values) is np.ndarray and values.dtype == _F64 and values.ndim == 1:
        return values
    arr = np.asarray(values, dtype=_F64)
    if arr.ndim != 1:
        arr = arr.reshape(-1)
    return arr


_DOUBLES: dict[int, struct.Struct] = {}


def f64_bytes(values: object) -> tuple[bytes, int]:
    """Little-endian float64 bytes of a 1-D array, tuple or list, and the element count."""
    kind = type(values)
    if kind is tuple or kind is list:
        count = len(values)  # type: ignore[arg-type]
        packer = _DOUBLES.get(count)
        if packer is None:
            packer = _DOUBLES.setdefault(count, struct.Struct(f"<{count}d"))
        return packer.pack(*values), count  # type: ignore[misc]
    arr = as_f64(values)
    return (arr.tobytes() if _NATIVE_LE else arr.astype(_F64).tobytes()), arr.shape[0]


def put_f64_seq(buf: bytearray, values: object) -> None:
    """Append a sequence<float64> (length, then 8-aligned doubles if not empty)."""
    raw, count = f64_bytes(values)
    put_f64_raw_seq(buf, raw, count)


def put_f64_raw_seq(buf: bytearray, raw: bytes, count: int) -> None:
    """Append a sequence<float64> whose little-endian element bytes are already packed."""
    pad = (4 - len(buf)) & 3
    if pad:
        buf += _ZEROS[:pad]
    buf += _U32.pack(count)
    if count:
        pad = (4 - len(buf)) & 7
        if pad:
            buf += _ZEROS[:pad]
        buf += raw


_SEQS: dict[tuple[int, ...], struct.Struct] = {}


def _seqs_packer(key: tuple[int, ...]) -> struct.Struct:
    """Struct for consecutive float64 sequences: key = (body offset mod 8, count, count, …)."""
    offset, fmt = key[0], ["<"]
    for count in key[1:]:
        pad = -offset & 3
        fmt.append(f"{pad}xI" if pad else "I")
        offset += pad + 4
        if count:
            pad = -offset & 7
            fmt.append(f"{pad}x{count}d" if pad else f"{count}d")
            offset += pad + 8 * count
    packer = struct.Struct("".join(fmt))
    if len(_SEQS) >= _STRING_CACHE_MAX:
        _SEQS.clear()
    _SEQS[key] = packer
    return packer


def put_f64_seqs(buf: bytearray, *seqs: object) -> None:
    """Append several consecutive sequence<float64> fields with one ``struct.pack``.

    Equivalent to calling :func:`put_f64_seq` for each, but ≈3× faster.
    """
    args: list[float] = []
    key = [(len(buf) - 4) & 7]
    for values in seqs:
        if type(values) is np.ndarray:
            values = values.tolist() if values.ndim == 1 else values.reshape(-1).tolist()
        count = len(values)  # type: ignore[arg-type]
        key.append(count)
        args.append(count)
        args.extend(values)  # type: ignore[arg-type]
    tkey = tuple(key)
    packer = _SEQS.get(tkey) or _seqs_packer(tkey)
    buf += packer.pack(*args)


def put_f64_fixed(buf: bytearray, values: object) -> None:
    """Append float64 fields or a fixed-size float64 array (8-aligned, no length prefix)."""
    align(buf, 8)
    buf += f64_bytes(values)[0]


_PREFIX_CACHE: dict[tuple[str, tuple[str, ...]], bytes] = {}


def put_header_and_names(buf: bytearray, stamp_ns: int, frame_id: str, names: Sequence[str],
                         cache_frame: bool = True) -> None:
    """Append a std_msgs/Header then a sequence<string> (JointState/JointTrajectory start).

    Must be called on a fresh buffer (the cached bytes assume body offset 0). ``cache_frame`` False: a
    frame_id that changes every message (a command's credential) is encoded without entering the caches,
    where it only pushed out the names and frames that do repeat (and made every call a miss).
    """
    if not cache_frame:
        put_time(buf, stamp_ns)
        buf += _encode_string(frame_id)
        put_string_seq(buf, names)
        return
    key = (frame_id, names if type(names) is tuple else tuple(names))
    tail = _PREFIX_CACHE.get(key)
    if tail is None:
        scratch = new_buffer()
        put_header(scratch, 0, frame_id)
        put_string_seq(scratch, key[1])
        tail = bytes(scratch[12:])
        if len(_PREFIX_CACHE) >= _STRING_CACHE_MAX:
            _PREFIX_CACHE.clear()
        _PREFIX_CACHE[key] = tail
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    buf += _TIME.pack(sec, nsec)
    buf += tail
