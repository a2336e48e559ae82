"""Fixed-layout CDR messages by template: the bytes of the real encoder, at a fraction of its cost.

A message whose shape does not change from cycle to cycle (the same joint names, frame id and
array lengths: ``joint_states``, ``wrench``, ``effort_command``, ``critic`` …) differs between
cycles only in its stamp and its float64 values, at fixed byte offsets. :class:`CdrTemplate`
encodes the message once with the real encoder (:mod:`mrm_common.messages`) and unique sentinel
values, finds where the stamp and each value landed, and from then on writes a new message by
copying the template and packing the stamp and the values in place (a few µs instead of tens).
The result is byte-identical to the real encoder (tests/bag/test_cdr_template.py checks that
for every template it builds with random values); a shape the template cannot locate (a
sentinel not found exactly once) raises ProtocolError at construction, never a wrong message.

A fixed-length text field (a command's credential: a hex tag of constant length) is located the
same way, with a sentinel text, and written in place as ASCII.

Used by the signal encoders of :mod:`mrm_common.signal_cdr` (``joint_state_to_cdr`` …), i.e. by every
publisher of the cycle's messages and by the in-process recorder (``mrm sim``).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

from mrm_common.errors import ProtocolError

NS_PER_S = 1_000_000_000
_TIME = struct.Struct("<iI")
_SENTINEL_SEC, _SENTINEL_NSEC = 0x3C5A3C5A, 0x1D2B3C4D  # nsec < 1e9
_SENTINEL_STAMP = _SENTINEL_SEC * NS_PER_S + _SENTINEL_NSEC
_STAMP, _TEXT, _RUN = "stamp", "text", "run"
_SENTINEL_TEXT = "~|}{`^"  # printable ASCII that no name, frame id or hex tag of the contract contains


def _sentinel(i: int) -> float:
    """A finite float64 with an 8-byte pattern that occurs nowhere else in a message."""
    return struct.unpack("<d", struct.pack("<Q", 0x5A96_3C00_0000_0000 + 0x0001_0000_0101 * (i + 1)))[0]


class CdrTemplate:
    """A fixed-layout message: ``encode(stamp_ns, values)`` gives the real encoder's bytes.

    Args:
        build: ``build(stamp_ns, values)`` → CDR bytes with the real encoder; ``values`` is a list
            of ``n_values`` floats placed into the message (each exactly once).
        n_values: how many float64 values vary per message.
        stamped: the message carries the stamp (a header or a Time); False for e.g. Float64MultiArray.
        text_length: > 0: ``build(stamp_ns, values, text)`` also places an ASCII text of exactly this
            many characters (:meth:`encode`'s ``text``), e.g. a command's credential.
    """

    def __init__(self, build: Callable[..., bytes], n_values: int, stamped: bool = True,
                 text_length: int = 0) -> None:
        self.n_values = int(n_values)
        self.text_length = int(text_length)
        values = [_sentinel(i) for i in range(self.n_values)]
        if self.text_length > 0:
            sentinel_text = (_SENTINEL_TEXT * (self.text_length // len(_SENTINEL_TEXT) + 1))[:self.text_length]
            raw = build(_SENTINEL_STAMP, values, sentinel_text)
        else:
            raw = build(_SENTINEL_STAMP, values)
        self.template = bytes(raw)
        self._stamp_at = self._find(_TIME.pack(_SENTINEL_SEC, _SENTINEL_NSEC), "stamp") if stamped else None
        self._text_at = self._find(sentinel_text.encode("ascii"), "text") if self.text_length > 0 else None
        offsets = [self._find(struct.pack("<d", v), f"value {i}") for i, v in enumerate(values)]
        # the message = constant segments between the fields written per message: the stamp, the text and
        # each contiguous run of values (one pack each), joined in byte order
        fields: list[tuple[int, int, str, int, int, struct.Struct | None]] = []  # (offset, size, kind, values, packer)
        if self._stamp_at is not None:
            fields.append((self._stamp_at, _TIME.size, _STAMP, 0, 0, None))
        if self._text_at is not None:
            fields.append((self._text_at, self.text_length, _TEXT, 0, 0, None))
        i = 0
        while i < len(offsets):
            j = i + 1
            while j < len(offsets) and offsets[j] == offsets[j - 1] + 8:
                j += 1
            fields.append((offsets[i], 8 * (j - i), _RUN, i, j, struct.Struct(f"<{j - i}d")))
            i = j
        fields.sort(key=lambda f: f[0])
        self._segments: list[bytes] = []
        end = 0
        for off, size, *_ in fields:
            self._segments.append(self.template[end:off])
            end = off + size
        self._segments.append(self.template[end:])
        # per field: (kind, first value, end value, packer, the segment after it)
        self._plan = [(kind, first, stop, packer, self._segments[k + 1])
                      for k, (_, _, kind, first, stop, packer) in enumerate(fields)]
        # the common shapes, written without the loop: one run of values, after the stamp or alone
        kinds = [f[2] for f in fields]
        self._one_run = fields[-1][5] if kinds in ([_RUN], [_STAMP, _RUN]) else None
        self._stamped_run = kinds == [_STAMP, _RUN]

    def _find(self, pattern: bytes, what: str) -> int:
        at = self.template.find(pattern)
        if at < 0 or self.template.find(pattern, at + 1) >= 0:
            raise ProtocolError(f"CDR template: the {what} is not found exactly once in the message")
        return at

    def encode(self, stamp_ns: int, values: Sequence[float] = (), text: str = "") -> bytes:
        """The message of ``stamp_ns`` [ns] (>= 0) with ``values`` (``n_values`` floats) and, for a template
        with a text field, ``text`` (ASCII, exactly ``text_length`` characters).

        Raises:
            ProtocolError: a text of another length, not ASCII or with a NUL (a CDR string cannot hold one).
            struct.error: another number of values, or a value that is not a number.
        """
        seg, packer = self._segments, self._one_run
        if packer is not None:
            if self._stamped_run:
                sec, nsec = divmod(stamp_ns, NS_PER_S)
                return b"".join((seg[0], _TIME.pack(sec, nsec), seg[1], packer.pack(*values), seg[2]))
            return b"".join((seg[0], packer.pack(*values), seg[1]))
        if self.n_values and len(values) != self.n_values:  # (a template without values ignores them)
            raise struct.error(f"CDR template: {self.n_values} values expected, got {len(values)}")
        parts = [seg[0]]
        for kind, first, stop, run, after in self._plan:
            if run is not None:
                parts.append(run.pack(*values[first:stop]))
            elif kind is _STAMP:
                sec, nsec = divmod(stamp_ns, NS_PER_S)
                parts.append(_TIME.pack(sec, nsec))
            else:
                if len(text) != self.text_length or not text.isascii() or "\x00" in text:
                    raise ProtocolError(f"CDR template: a text of {self.text_length} ASCII characters "
                                        f"(no NUL) expected, got {text!r}")
                parts.append(text.encode("ascii"))
            parts.append(after)
        return b"".join(parts)
