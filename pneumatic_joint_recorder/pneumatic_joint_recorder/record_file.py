"""A bag file written through a buffer that is cut back to a complete record on a full disk.

When the file system refuses a write (any ``OSError``: ENOSPC, EDQUOT, EFBIG, EIO …) the file
is cut back to the end of its last complete record (a record the mcap ``Writer`` buffered,
such as the open chunk, is lost whole, never half written), then ended with a footer without
summary if that still fits (a valid MCAP file that readers scan linearly; otherwise a linear
read reaches its last record).
"""

from __future__ import annotations

import contextlib
import io
import os
from collections import deque
from pathlib import Path

from mcap.writer import CompressionType, IndexType, Writer

# What the bag file hands the OS at a time (the size of Python's own file buffer).
WRITE_BUFFER_SIZE = io.DEFAULT_BUFFER_SIZE

# How the last file of a bag the file system stopped ends (BagStorageError.ending).
ENDS_WITH_SUMMARY = "summary"  # closed as usual (summary, footer)
ENDS_WITH_FOOTER = "footer"  # a valid MCAP file without summary: readers scan it linearly
ENDS_WITH_RECORD = "record"  # its last complete record: a linear read reaches it, then EOF
ENDS_UNKNOWN = "unknown"  # not cut back or not synced: it may end in a partial record


class RecordFile:
    """The file an mcap ``Writer`` writes a bag file into, buffered.

    It is cut back to a complete record when the file system refuses a write.

    The writer marks the end of each of its mcap calls (:meth:`mark`), where the file holds
    whole records. ``complete`` is the last mark up to which the OS has taken every byte;
    after an ``OSError`` :meth:`cut` truncates the file there (a short write leaves part of a
    record on disk, and a later record would not make it readable again).

    Attributes:
        path: The file.
        complete: Bytes from the file's start up to the end of its last complete record on
            disk (taken by the OS; :meth:`sync` makes them durable).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self._buffer = bytearray()
        self._written = 0  # bytes the OS has taken
        self._marks: deque[int] = deque()  # marks beyond ``complete``, in order
        self.complete = 0

    def write(self, data: bytes) -> int:
        self._buffer += data
        if len(self._buffer) >= WRITE_BUFFER_SIZE:
            self.flush()
        return len(data)

    def tell(self) -> int:
        return self._written + len(self._buffer)

    def mark(self) -> int:
        """The file holds whole records up to here: returns this offset."""
        end = self._written + len(self._buffer)
        if not self._buffer:  # the OS has it all
            self.complete = end
        elif end > (self._marks[-1] if self._marks else self.complete):
            self._marks.append(end)
        return end

    def flush(self) -> None:
        """Hand what is buffered to the OS (no fsync). Raises the OSError of a refused write."""
        try:
            while self._buffer:
                taken = os.write(self._fd, self._buffer)  # may be short: a full disk
                del self._buffer[:taken]
                self._written += taken
        finally:
            while self._marks and self._marks[0] <= self._written:
                self.complete = self._marks.popleft()

    def cut(self) -> None:
        """Drop what is buffered and truncate the file to ``complete``."""
        self._buffer.clear()
        self._marks.clear()
        os.ftruncate(self._fd, self.complete)
        os.lseek(self._fd, self.complete, os.SEEK_SET)
        self._written = self.complete

    def sync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            os.close(fd)


def end_after_failure(stream: RecordFile, finished: bool) -> str:
    """Cut ``stream`` back to its last complete record on disk, end it with a footer, close it.

    The footer only if it fits. ``finished``: the mcap Writer has written the summary and the
    footer. Returns how the file ends (``ENDS_WITH_FOOTER`` …).
    """
    try:
        if finished:  # summary and footer written, then the sync failed
            return ENDS_UNKNOWN
        stream.cut()
        try:
            # Data end, an empty summary, the footer and the closing magic.
            Writer(stream, compression=CompressionType.NONE, use_chunking=False,
                   index_types=IndexType.NONE,
                   repeat_channels=False, repeat_schemas=False, use_statistics=False,
                   use_summary_offsets=False).finish()
            stream.mark()
            stream.flush()
            ending = ENDS_WITH_FOOTER
        except OSError:
            stream.cut()
            ending = ENDS_WITH_RECORD
        stream.sync()
        return ending
    except OSError:
        return ENDS_UNKNOWN
    finally:
        with contextlib.suppress(OSError):
            stream.close()
