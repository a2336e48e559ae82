"""An unbuffered append-only file for the MCAP writer that knows its last good offset.

The mcap ``Writer`` buffers records itself (one chunk at a time) and writes each
finished chunk with a few ``write`` calls; going straight to ``os.write`` means a
finished chunk is in the kernel the moment ``add_message`` returns, so a SIGKILL
loses only the chunk being built. After a failed write (e.g. ENOSPC) the file is
truncated back to the last offset at which every record was complete.
"""

from __future__ import annotations

import os


class DirectFile:
    """Minimal binary stream (``write``, ``tell``, ``flush``, ``close``) over an OS file descriptor."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.position = 0
        self.good_offset = 0
        self.closed = False

    def write(self, data: bytes | bytearray | memoryview) -> int:
        """Write all of ``data`` or raise OSError (partial writes are retried)."""
        view = memoryview(data)
        total = len(view)
        while view:
            written = os.write(self.fd, view)
            if written <= 0:  # pragma: no cover - os.write raises instead on Linux
                raise OSError("write returned 0 bytes")
            self.position += written
            view = view[written:]
        return total

    def tell(self) -> int:
        """Current end-of-file offset [bytes]."""
        return self.position

    def flush(self) -> None:
        """Nothing is buffered here."""

    def commit(self) -> None:
        """Mark the current offset as a record boundary (all bytes so far form complete records)."""
        self.good_offset = self.position

    def rollback(self) -> None:
        """Cut the file back to the last committed record boundary (best effort)."""
        try:
            os.ftruncate(self.fd, self.good_offset)
            os.lseek(self.fd, self.good_offset, os.SEEK_SET)
            self.position = self.good_offset
        except OSError:
            pass

    def sync(self) -> None:
        """fsync (best effort)."""
        try:
            os.fsync(self.fd)
        except OSError:
            pass

    def close(self) -> None:
        """Close the descriptor (idempotent)."""
        if not self.closed:
            self.closed = True
            os.close(self.fd)
