"""Write rosbag2 (ROS 2 Jazzy) bags in MCAP storage without rosbag2 and without ROS.

``rosbag2`` is not on PyPI, so the recorder writes its bags with the plain ``mcap`` writer and
reproduces what ``ros2 bag record -s mcap`` of Jazzy writes, so that ``ros2 bag info/play``,
Foxglove, ``rosbags`` and ``mcap_ros2`` read them. The reference is rosbag2's own sources:

- the bag directory (``SequentialWriter``, rosbag2_cpp/writers/sequential_writer.cpp): a new
  directory ``<name>/`` (refused when it exists) with ``<name>_0.mcap``, ``<name>_1.mcap`` … (a
  new file when the current one has reached the split size, checked before a message is written,
  every topic registered again in the new file) and ``metadata.yaml``, written on close
  (:mod:`~pneumatic_joint_recorder.bag_metadata`);
- the MCAP file (rosbag2_storage_mcap/src/mcap_storage.cpp): profile ``ros2``, chunked without
  compression by default, one schema per type (name ``pkg/msg/T``, encoding ``ros2msg``,
  :mod:`~pneumatic_joint_recorder.message_definitions`), one channel per topic (message
  encoding ``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``), log time =
  receive time, publish time = send time, a ``rosbag2`` metadata record
  ``{ROS_DISTRO: jazzy}`` after opening and before closing each file (``update_metadata``),
  and a summary with schemas, channels, statistics and indexes.

When the file system refuses a write (any ``OSError``: ENOSPC, EDQUOT, EFBIG, EIO …) the bag
keeps what is on disk and is closed at once (:class:`BagStorageError` says what it holds): the
file is cut back to its last complete record and ended with a footer if that fits
(:mod:`~pneumatic_joint_recorder.record_file`), and ``metadata.yaml`` counts exactly the
messages in the files (its room was kept from the start).
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NoReturn

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from pneumatic_joint_recorder.bag_metadata import (
    METADATA_FILE,
    METADATA_RESERVE,
    METADATA_TMP,
    SERIALIZATION_FORMAT,
    BagFile,
    BagTopic,
    bag_metadata,
    serialize_qos_profiles,
    write_metadata_yaml,
)
from pneumatic_joint_recorder.message_definitions import message_definition, type_description_hash
from pneumatic_joint_recorder.record_file import (
    ENDS_UNKNOWN,
    ENDS_WITH_FOOTER,
    ENDS_WITH_RECORD,
    ENDS_WITH_SUMMARY,
    RecordFile,
    end_after_failure,
)

PROFILE = "ros2"
LIBRARY = f"pneumatic_joint_recorder rosbag2-compatible recorder; {LIBRARY_IDENTIFIER}"
DEFAULT_ROS_DISTRO = "jazzy"
# rosbag2_storage_mcap's get_minimum_split_file_size(): smaller split sizes are refused.
MINIMUM_SPLIT_SIZE = 1024
# mcap C++ DefaultChunkSize, which rosbag2 keeps unless a storage config overrides it.
DEFAULT_CHUNK_SIZE = 768 * 1024

# rosbag2_storage_mcap's storage presets (SetOptionsForPreset). The Python mcap writer cannot
# choose a zstd level nor switch the chunk and summary CRCs separately, so the presets map to the
# nearest options it has.
STORAGE_PRESETS: dict[str, dict] = {
    "none": {"compression": CompressionType.NONE, "use_chunking": True},
    "fastwrite": {"compression": CompressionType.NONE, "use_chunking": False,
                  "enable_crcs": False},
    "zstd_fast": {"compression": CompressionType.ZSTD, "use_chunking": True},
    "zstd_small": {"compression": CompressionType.ZSTD, "use_chunking": True,
                   "chunk_size": 4 * 1024 * 1024},
}
#: The preset of a writer given none: rosbag2_storage_mcap's default options.
DEFAULT_STORAGE_PRESET = "none"


class BagWriterError(RuntimeError):
    """The bag cannot be written as asked (unknown topic, closed bag, bad option)."""


class BagStorageError(BagWriterError):
    """The file system refused a write: the bag was closed with what is on disk.

    Attributes:
        error: The ``OSError`` of the file system (ENOSPC, EDQUOT, EFBIG, EIO …).
        path: The file it refused.
        messages_on_disk: Messages in the bag's files, as ``metadata.yaml`` counts them.
        messages_lost: Messages given to :meth:`Rosbag2McapWriter.write` (the one that met
            the refusal included) that are not on disk: in the refused write, the open chunk or
            the buffer.
        reason: The error in a few words: strerror, errno name and number.
        ending: How the bag's last file ends: ``ENDS_WITH_SUMMARY``, ``ENDS_WITH_FOOTER``,
            ``ENDS_WITH_RECORD`` or ``ENDS_UNKNOWN``.
        metadata_error: Why ``metadata.yaml`` could not be written, or None when it was.
    """

    def __init__(self, error: OSError, path: Path, messages_on_disk: int, messages_lost: int,
                 ending: str, metadata_error: OSError | None) -> None:
        self.error, self.path = error, path
        self.messages_on_disk, self.messages_lost = messages_on_disk, messages_lost
        self.ending, self.metadata_error = ending, metadata_error
        name = errno.errorcode.get(error.errno, "?")
        self.reason = f"{error.strerror or error} ({name}, errno {error.errno})"
        file_end = {ENDS_WITH_SUMMARY: "is complete",
                    ENDS_WITH_FOOTER: "ends with a footer (no summary: readers scan it)",
                    ENDS_WITH_RECORD: "ends with its last complete record (no footer: read "
                                      "it linearly)",
                    ENDS_UNKNOWN: "may end in a partial record (it could not be cut back "
                                  "or synced)"}[ending]
        metadata = "metadata.yaml written" if metadata_error is None else \
            f"metadata.yaml NOT written ({metadata_error.strerror or metadata_error})"
        super().__init__(f"{path}: {self.reason}: the bag holds "
                         f"{messages_on_disk} messages ({messages_lost} lost with the refused "
                         f"write), its last file {file_end}; {metadata}")


# --- the writer --------------------------------------------------------------------------------
@dataclass
class _OpenFile:
    stream: RecordFile
    writer: Writer
    channel_ids: dict[str, int] = field(default_factory=dict)
    schema_ids: dict[str, int] = field(default_factory=dict)
    accepted: int = 0  # messages handed to the mcap Writer for this file
    # Messages in the open chunk, in the Writer's memory: (topic, log time).
    unplaced: list[tuple[BagTopic, int]] = field(default_factory=list)
    # Messages in the stream not yet known to be on disk: (end of their record(s), topic, time).
    placed: deque[tuple[int, BagTopic, int]] = field(default_factory=deque)
    finished: bool = False  # the Writer has written the summary and the footer


class Rosbag2McapWriter:
    """A rosbag2 (Jazzy) bag directory in MCAP storage.

    ``bag_dir`` must not exist; it is created with ``<name>_0.mcap``. With
    ``max_bag_size_bytes`` > 0 a new file ``<name>_<i>.mcap`` starts before a message once the
    current file holds that many bytes on disk (its written records and chunks, compressed as
    stored; not the open chunk in memory), as ``ros2 bag record --max-bag-size`` measures
    a file of rosbag2's MCAP storage. ``close()`` finishes the MCAP file (summary with
    statistics and indexes) and writes ``metadata.yaml``; it is idempotent. Thread-safe.

    Every call that writes (``add_topic``, ``write``, ``close``) raises
    :class:`BagStorageError` when the file system refuses a write; the bag is then closed
    with what is on disk (see the module's docstring), and later writes raise
    :class:`BagWriterError`. ``message_count`` and ``metadata()`` count the messages on disk:
    while the bag is open, not those still buffered or in the open chunk.
    """

    def __init__(self, bag_dir: Path | str, storage_preset: str = DEFAULT_STORAGE_PRESET,
                 max_bag_size_bytes: int = 0, *, chunk_size: int | None = None,
                 custom_data: Mapping[str, str] | None = None) -> None:
        if storage_preset not in STORAGE_PRESETS:
            raise BagWriterError(f"unknown MCAP storage preset {storage_preset!r} (valid: "
                                 f"{', '.join(STORAGE_PRESETS)})")
        max_bag_size_bytes = int(max_bag_size_bytes)
        if max_bag_size_bytes < 0 or 0 < max_bag_size_bytes < MINIMUM_SPLIT_SIZE:
            raise BagWriterError(f"invalid bag split size {max_bag_size_bytes}: 0 (no split) "
                                 f"or at least {MINIMUM_SPLIT_SIZE} bytes")
        self._options = {"chunk_size": DEFAULT_CHUNK_SIZE, **STORAGE_PRESETS[storage_preset]}
        if chunk_size is not None:
            self._options["chunk_size"] = int(chunk_size)
        self.max_bag_size_bytes = max_bag_size_bytes
        self.custom_data = dict(custom_data) if custom_data else None
        self.ros_distro = os.environ.get("ROS_DISTRO") or DEFAULT_ROS_DISTRO
        self.path = Path(bag_dir)
        if self.path.exists():
            raise FileExistsError(f"bag directory already exists ({self.path}), "
                                  "can't overwrite an existing bag")
        self.path.mkdir(parents=True)
        self._lock = threading.RLock()
        self._topics: dict[str, BagTopic] = {}
        self._files: list[BagFile] = []
        self._open: _OpenFile | None = None
        self._closed = False
        self._accepted = 0  # messages write() has taken
        (self.path / METADATA_TMP).write_bytes(b"\n" * METADATA_RESERVE)
        self._open_next_file()

    # -- public API -----------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: Iterable[Mapping] = (),
                  type_hash: str | None = None) -> None:
        """Register a topic (channel) of type ``pkg/msg/T``; a second call for it is ignored.

        ``offered_qos_profiles`` are the publishers' profiles (see
        :func:`~pneumatic_joint_recorder.bag_metadata.qos_profile_dict`). The schema, and the
        type hash when not given, are looked up in the installed interfaces.
        """
        with self._lock:
            self._check_open()
            if name in self._topics:
                return
            topic = BagTopic(name=name, type_name=type_name,
                           offered_qos_profiles=[dict(p) for p in offered_qos_profiles],
                           type_description_hash=type_description_hash(type_name)
                           if type_hash is None else type_hash,
                           definition=message_definition(type_name))
            self._topics[name] = topic
            self._register(topic)

    def write(self, topic: str, cdr_bytes: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Write one serialized (CDR) message; log time = receive time, ns since the epoch."""
        with self._lock:
            self._check_open()
            info = self._topics.get(topic)
            if info is None:
                raise BagWriterError(f"unknown topic {topic!r}: call add_topic() first")
            log_time_ns = int(log_time_ns)
            if log_time_ns < 0:
                raise BagWriterError(f"negative log time {log_time_ns}")
            self._accepted += 1
            if self.max_bag_size_bytes and self._open.accepted \
                    and self._open.stream.tell() >= self.max_bag_size_bytes:
                # The bytes of the file on disk: written records and chunks, as stored.
                self._close_current_file()
                self._open_next_file()
            current = self._open
            current.unplaced.append((info, log_time_ns))
            current.accepted += 1
            # Sequence 0, as rosbag2 Jazzy writes it.
            self._mcap(current.writer.add_message,
                       channel_id=current.channel_ids[topic], log_time=log_time_ns,
                       data=bytes(cdr_bytes),
                       publish_time=log_time_ns if publish_time_ns is None
                       else int(publish_time_ns), sequence=0)

    def close(self) -> None:
        """Finish the current file and write metadata.yaml. Calling it again does nothing."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._close_current_file()
            try:
                write_metadata_yaml(self.path, self.metadata())
            except OSError as exc:
                raise BagStorageError(exc, self.path / METADATA_FILE, self.message_count, 0,
                                      ENDS_WITH_SUMMARY, exc) from exc

    def metadata(self) -> dict:
        """The content of metadata.yaml (as of now)."""
        with self._lock:
            return bag_metadata(self._topics.values(), self._files, self.custom_data,
                                self.ros_distro)

    def __enter__(self) -> Rosbag2McapWriter:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    # -- internals ------------------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise BagWriterError(f"bag {self.path} is closed")

    def _mcap(self, call: Callable, *args, **kwargs):
        """``call`` (a method of the open file's mcap Writer), then what it put on disk.

        A call that moved the stream on has written the open chunk, if there is one: every
        call but ``add_metadata``, which is only made while no message waits in a chunk.
        """
        current = self._open
        stream = current.stream
        before = stream.tell()
        try:
            result = call(*args, **kwargs)
        except OSError as exc:
            self._fail(exc, stream.path)
        after = stream.mark()
        if current.unplaced and after != before:
            current.placed.extend((after, topic, t) for topic, t in current.unplaced)
            current.unplaced.clear()
        self._confirm(current)
        return result

    def _confirm(self, current: _OpenFile) -> None:
        """Count the messages whose records are on disk now."""
        file = self._files[-1]
        while current.placed and current.placed[0][0] <= current.stream.complete:
            _, topic, log_time = current.placed.popleft()
            topic.message_count += 1
            file.add(log_time)

    def _open_next_file(self) -> None:
        relative = f"{self.path.name}_{len(self._files)}.mcap"
        try:
            stream = RecordFile(self.path / relative)
        except OSError as exc:
            if not self._files:  # the bag's first file: an error at the start
                raise
            self._fail(exc, self.path / relative)
        self._files.append(BagFile(path=relative))
        writer = Writer(stream, **self._options)
        self._open = _OpenFile(stream=stream, writer=writer)
        self._mcap(writer.start, profile=PROFILE, library=LIBRARY)
        self._write_rosbag2_record()
        for topic in self._topics.values():
            self._register(topic)

    def _write_rosbag2_record(self) -> None:
        # rosbag2_storage_mcap update_metadata(): a "rosbag2" metadata record with ROS_DISTRO.
        self._mcap(self._open.writer.add_metadata, "rosbag2", {"ROS_DISTRO": self.ros_distro})

    def _register(self, topic: BagTopic) -> None:
        current = self._open
        schema_id = current.schema_ids.get(topic.type_name)
        if schema_id is None:
            schema_id = self._mcap(
                current.writer.register_schema, name=topic.type_name,
                encoding=topic.definition.encoding, data=topic.definition.text.encode("utf-8"))
            current.schema_ids[topic.type_name] = schema_id
        current.channel_ids[topic.name] = self._mcap(
            current.writer.register_channel, topic=topic.name,
            message_encoding=SERIALIZATION_FORMAT, schema_id=schema_id,
            metadata={"offered_qos_profiles": serialize_qos_profiles(topic.offered_qos_profiles),
                      "topic_type_hash": topic.type_description_hash})

    def _close_current_file(self) -> None:
        current = self._open
        if current is None:
            return
        # The open chunk first, so that the last messages are on disk (and counted) even if
        # the summary then finds the disk full.
        self._mcap(current.writer.flush)
        self._write_rosbag2_record()
        self._mcap(current.writer.finish)
        self._mcap(current.stream.flush)
        current.finished = True
        try:
            current.stream.sync()
            current.stream.close()
        except OSError as exc:
            self._fail(exc, current.stream.path)
        self._open = None

    def _fail(self, error: OSError, path: Path) -> NoReturn:
        """Close the bag with what is on disk: the file system refused a write to ``path``."""
        current, self._open = self._open, None
        self._closed = True
        ending = ENDS_WITH_SUMMARY  # no file open: the last one on disk was closed
        if current is not None:
            self._confirm(current)
            ending = end_after_failure(current.stream, current.finished)
            if len(self._files) > 1 and not self._files[-1].message_count:
                with contextlib.suppress(OSError):  # a split file without a message
                    (self.path / self._files[-1].path).unlink(missing_ok=True)
                    self._files.pop()
                    ending = ENDS_WITH_SUMMARY
        try:
            write_metadata_yaml(self.path, self.metadata())
            metadata_error = None
        except OSError as exc:
            metadata_error = exc
        raise BagStorageError(error, path, self.message_count,
                              self._accepted - self.message_count, ending,
                              metadata_error) from error
