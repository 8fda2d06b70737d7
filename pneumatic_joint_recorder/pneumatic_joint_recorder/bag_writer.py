"""Write rosbag2 (ROS 2 Jazzy) bags in MCAP storage without rosbag2 and without ROS.

``rosbag2`` is not on PyPI, so the recorder writes its bags with the plain ``mcap`` writer and
reproduces what ``ros2 bag record -s mcap`` of Jazzy writes, so that ``ros2 bag info/play``,
Foxglove, ``rosbags`` and ``mcap_ros2`` read them. The reference is rosbag2's own sources:

- the bag directory (``SequentialWriter``, rosbag2_cpp/writers/sequential_writer.cpp): a new
  directory ``<name>/`` (refused when it exists) with ``<name>_0.mcap``, ``<name>_1.mcap`` … (a
  new file when the current one has reached the split size, checked before a message is written,
  every topic registered again in the new file) and ``metadata.yaml``, written on close;
- ``metadata.yaml`` (rosbag2_storage/yaml.hpp and qos.cpp, metadata version 9): top key
  ``rosbag2_bagfile_information``; ``offered_qos_profiles`` a YAML list of mappings whose policies
  are strings (``reliable``, ``transient_local``, ``unknown`` …) and durations ``{sec, nsec}``;
  ``custom_data: ~`` when empty. An empty bag has the start time ``2**63 - 1`` as in rosbag2;
- the MCAP file (rosbag2_storage_mcap/src/mcap_storage.cpp): profile ``ros2``, chunked without
  compression by default, one schema per type (name ``pkg/msg/T``, encoding ``ros2msg``), one
  channel per topic (message encoding ``cdr``, metadata ``offered_qos_profiles`` = the same list
  dumped as a YAML string, and ``topic_type_hash``), log time = receive time, publish time = send
  time, a ``rosbag2`` metadata record ``{ROS_DISTRO: jazzy}`` after opening and before closing each
  file (``update_metadata``), and a summary with schemas, channels, statistics and indexes;
- the schema text (rosbag2_cpp/message_definitions/local_message_definition_source.cpp): the
  installed ``share/<pkg>/msg/<T>.msg`` verbatim, then for each dependency (sorted, depth first,
  each once) a newline, a line of 80 ``=``, ``MSG: pkg/T`` and that definition. Falls back to the
  ``.idl`` files (``IDL:`` sections, encoding ``ros2idl``) like rosbag2.

The type hash (``RIHS01_…``) comes from the ``.json`` type description rosidl installs beside
the ``.msg``. Packages are found with ``ament_index_python`` (``AMENT_PREFIX_PATH``).

When the file system refuses a write (any ``OSError``: ENOSPC, EDQUOT, EFBIG, EIO …) the bag
keeps what is on disk and is closed at once (:class:`BagStorageError` says what it holds): the
MCAP file is cut back to the end of its last complete record (a record the mcap ``Writer``
buffered, such as the open chunk, is lost whole, never half written), then ended with a footer
without summary if that still fits (a valid MCAP file that readers scan linearly; otherwise a
linear read reaches its last record), and ``metadata.yaml`` counts exactly the messages in the
files. Its room is kept from the start: ``metadata.yaml.tmp`` holds :data:`METADATA_RESERVE`
bytes until the bag is closed (a killed recorder leaves it behind) and is overwritten in place
by the metadata, then renamed, so that a full disk still takes them.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import re
import threading
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NoReturn

import yaml
from mcap.writer import CompressionType, IndexType, Writer

try:
    from mcap.writer import LIBRARY_IDENTIFIER as _MCAP_LIBRARY
except ImportError:  # pragma: no cover - older mcap
    _MCAP_LIBRARY = "mcap-python"

METADATA_VERSION = 9  # rosbag2 Jazzy
STORAGE_IDENTIFIER = "mcap"
SERIALIZATION_FORMAT = "cdr"
PROFILE = "ros2"
LIBRARY = f"pneumatic_joint_recorder rosbag2-compatible recorder; {_MCAP_LIBRARY}"
DEFAULT_ROS_DISTRO = "jazzy"
# rosbag2_storage_mcap's get_minimum_split_file_size(): smaller split sizes are refused.
MINIMUM_SPLIT_SIZE = 1024
# mcap C++ DefaultChunkSize, which rosbag2 keeps unless a storage config overrides it.
DEFAULT_CHUNK_SIZE = 768 * 1024
# The time_point rosbag2 writes as the start of a bag or file without messages.
NO_MESSAGE_START = 2**63 - 1
# rmw's RMW_DURATION_INFINITE as rosbag2 writes it ({sec, nsec}).
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}
MAX_DEFINITION_DEPTH = 50  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH
# Bytes kept on disk for metadata.yaml while the bag is open (a bag of the stack's nine topics
# and a hundred split files needs about a third of it).
METADATA_RESERVE = 64 * 1024
METADATA_FILE = "metadata.yaml"
METADATA_TMP = "metadata.yaml.tmp"  # holds the reserve while the bag is open
# What the bag file hands the OS at a time (the size of Python's own file buffer).
WRITE_BUFFER_SIZE = io.DEFAULT_BUFFER_SIZE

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


# rosbag2's MSG_FIELD_TYPE_REGEX and PRIMITIVE_TYPES (local_message_definition_source.cpp).
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_IDL_INCLUDE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")
_PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string"})
_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")
DELIMITER = "=" * 80 + "\n"


class BagWriterError(RuntimeError):
    """The bag cannot be written as asked (unknown topic, closed bag, bad option)."""


# How the last file of a bag the file system stopped ends (BagStorageError.ending).
ENDS_WITH_SUMMARY = "summary"  # closed as usual (summary, footer)
ENDS_WITH_FOOTER = "footer"  # a valid MCAP file without summary: readers scan it linearly
ENDS_WITH_RECORD = "record"  # its last complete record: a linear read reaches it, then EOF
ENDS_UNKNOWN = "unknown"  # not cut back or not synced: it may end in a partial record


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


class DefinitionNotFoundError(LookupError):
    """No installed interface definition for a type."""


@dataclass(frozen=True)
class MessageDefinition:
    """A schema as rosbag2 stores it: its encoding and the concatenated definition text."""

    type_name: str
    encoding: str  # "ros2msg", "ros2idl" or "unknown" (no definition found; empty text)
    text: str


# --- interface definitions ---------------------------------------------------------------------
def _split_type(type_name: str) -> tuple[str, str, str]:
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f"not a ROS interface type name: {type_name!r}")
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def _share_dir(package: str) -> Path:
    from ament_index_python.packages import (
        PackageNotFoundError,
        get_package_share_directory,
    )
    try:
        return Path(get_package_share_directory(package))
    except (PackageNotFoundError, LookupError, ValueError) as exc:
        raise DefinitionNotFoundError(f"package {package!r} not found: {exc}") from None


def _interface_file(type_name: str, extension: str) -> Path:
    package, namespace, name = _split_type(type_name)
    return _share_dir(package) / namespace / f"{name}{extension}"


def _read_definition(type_name: str, extension: str) -> str:
    path = _interface_file(type_name, extension)
    try:
        return path.read_text(encoding="utf-8")
    except OSError:
        raise DefinitionNotFoundError(f"no {extension} file for {type_name} ({path})") from None


def _dependencies(text: str, package: str, extension: str) -> list[str]:
    deps: set[str] = set()
    if extension == ".msg":
        for match in _MSG_FIELD_TYPE.finditer(text):
            name = match.group(1)
            if name in _PRIMITIVE_TYPES:
                continue
            deps.add(name if "/" in name else f"{package}/{name}")
    else:
        deps.update(m.group(1) for m in _IDL_INCLUDE.finditer(text))
    return sorted(deps)  # rosbag2 keeps them in a std::set


def _full_text(root: str, extension: str) -> str:
    tag = "MSG: " if extension == ".msg" else "IDL: "
    seen: set[str] = set()

    def append(type_name: str, depth: int) -> str:
        if depth <= 0:
            raise BagWriterError(f"max recursion depth reached resolving {root}")
        text = _read_definition(type_name, extension)
        result = text
        for dep in _dependencies(text, _split_type(type_name)[0], extension):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + DELIMITER + tag + dep + "\n" + append(dep, depth - 1)
        return result

    body = append(root, MAX_DEFINITION_DEPTH)
    return body if extension == ".msg" else DELIMITER + tag + root + "\n" + body


def message_definition(type_name: str) -> MessageDefinition:
    """The schema rosbag2 Jazzy would store for ``type_name`` ('pkg/msg/T')."""
    _split_type(type_name)
    for extension, encoding in ((".msg", "ros2msg"), (".idl", "ros2idl")):
        try:
            return MessageDefinition(type_name, encoding, _full_text(type_name, extension))
        except DefinitionNotFoundError:
            continue
    return MessageDefinition(type_name, "unknown", "")


def type_description_hash(type_name: str) -> str:
    """The RIHS01 type hash of ``type_name`` from its installed type description (.json)."""
    import json

    try:
        path = _interface_file(type_name, ".json")
        description = json.loads(path.read_text(encoding="utf-8"))
    except (DefinitionNotFoundError, OSError, ValueError):
        return ""
    for entry in description.get("type_hashes", []):
        if entry.get("type_name") == type_name:
            return entry.get("hash_string", "")
    return ""


_installed_type_hash = type_description_hash  # add_topic's parameter shadows the name


# --- QoS and YAML in rosbag2's spelling --------------------------------------------------------
def qos_profile_dict(history: str = "unknown", depth: int = 0, reliability: str = "reliable",
                     durability: str = "volatile", deadline: Mapping | None = None,
                     lifespan: Mapping | None = None, liveliness: str = "automatic",
                     liveliness_lease_duration: Mapping | None = None,
                     avoid_ros_namespace_conventions: bool = False) -> dict:
    """One offered QoS profile in rosbag2's version-9 layout (Rosbag2QoS encode, qos.cpp).

    Policies are rmw's strings (``keep_last``, ``reliable``, ``transient_local``, ``automatic``,
    ``unknown`` …); durations ``{sec, nsec}``. A recorder that learned a profile from the graph
    sees ``history: unknown, depth: 0`` (DDS discovery does not carry the history).
    """
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(deadline or INFINITE_DURATION),
        "lifespan": dict(lifespan or INFINITE_DURATION),
        "liveliness": liveliness,
        "liveliness_lease_duration": dict(liveliness_lease_duration or INFINITE_DURATION),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


class _Rosbag2Dumper(yaml.SafeDumper):
    """PyYAML in yaml-cpp's block style: indented sequences, ``""`` and ``~``."""

    def increase_indent(self, flow: bool = False, indentless: bool = False):
        return super().increase_indent(flow, False)


def _represent_str(dumper: yaml.SafeDumper, value: str):
    style = '"' if value == "" else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


def _represent_none(dumper: yaml.SafeDumper, _value):
    return dumper.represent_scalar("tag:yaml.org,2002:null", "~")


_Rosbag2Dumper.add_representer(str, _represent_str)
_Rosbag2Dumper.add_representer(type(None), _represent_none)


def dump_yaml(data) -> str:
    return yaml.dump(data, Dumper=_Rosbag2Dumper, default_flow_style=False, sort_keys=False,
                     allow_unicode=True, width=1 << 30)


def serialize_qos_profiles(profiles: Iterable[Mapping]) -> str:
    """The ``offered_qos_profiles`` channel metadata string (serialize_rclcpp_qos_vector).

    yaml-cpp's ``YAML::Dump`` of the profile list: a block sequence, no trailing newline.
    """
    return dump_yaml([dict(p) for p in profiles]).rstrip("\n")


# --- the writer --------------------------------------------------------------------------------
@dataclass
class BagTopic:
    """A topic of a bag: its channel and the messages of it on disk."""

    name: str
    type_name: str
    offered_qos_profiles: list[dict]
    type_description_hash: str
    definition: MessageDefinition
    message_count: int = 0


@dataclass
class BagFile:
    """A file of a bag: its path relative to the bag and its messages' count and log times."""

    path: str
    message_count: int = 0
    start: int | None = None
    end: int | None = None

    def add(self, t: int) -> None:
        self.message_count += 1
        self.start = t if self.start is None else min(self.start, t)
        self.end = t if self.end is None else max(self.end, t)

    def info(self) -> dict:
        return {"path": self.path,
                "starting_time": {"nanoseconds_since_epoch":
                                  NO_MESSAGE_START if self.start is None else self.start},
                "duration": {"nanoseconds": 0 if self.start is None else self.end - self.start},
                "message_count": self.message_count}


def bag_metadata(topics: Iterable[BagTopic], files: list[BagFile],
                 custom_data: Mapping[str, str] | None, ros_distro: str) -> dict:
    """The content of a bag's metadata.yaml (rosbag2 Jazzy, version 9)."""
    topics = list(topics)
    starts = [f.start for f in files if f.start is not None]
    ends = [f.end for f in files if f.end is not None]
    start = min(starts) if starts else NO_MESSAGE_START
    duration = max(ends) - start if starts else 0
    return {"rosbag2_bagfile_information": {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(t.message_count for t in topics),
        "topics_with_message_count": [{
            "topic_metadata": {
                "name": t.name,
                "type": t.type_name,
                "serialization_format": SERIALIZATION_FORMAT,
                "offered_qos_profiles": [dict(p) for p in t.offered_qos_profiles],
                "type_description_hash": t.type_description_hash,
            },
            "message_count": t.message_count,
        } for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [f.info() for f in files],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ros_distro,
    }}


def write_metadata_yaml(bag_dir: Path, metadata: Mapping) -> Path:
    """Write ``bag_dir``/metadata.yaml; returns its path.

    Over ``metadata.yaml.tmp`` (the writer's reserve: no new room needed while the text fits
    in it), synced, then renamed.
    """
    bag_dir = Path(bag_dir)
    temporary, path = bag_dir / METADATA_TMP, bag_dir / METADATA_FILE
    text = dump_yaml(metadata).encode("utf-8")
    with os.fdopen(os.open(temporary, os.O_WRONLY | os.O_CREAT, 0o666), "wb") as f:
        f.write(text)
        f.truncate()
        f.flush()
        os.fsync(f.fileno())
    temporary.replace(path)
    return path


class _RecordFile:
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
            self._advance()

    def _advance(self) -> None:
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


@dataclass
class _OpenFile:
    stream: _RecordFile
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
                 custom_data: Mapping[str, str] | None = None,
                 ros_distro: str | None = None) -> None:
        if storage_preset not in STORAGE_PRESETS:
            raise BagWriterError(f"unknown MCAP storage preset {storage_preset!r} (valid: "
                                 f"{', '.join(STORAGE_PRESETS)})")
        max_bag_size_bytes = int(max_bag_size_bytes)
        if max_bag_size_bytes < 0 or 0 < max_bag_size_bytes < MINIMUM_SPLIT_SIZE:
            raise BagWriterError(f"invalid bag split size {max_bag_size_bytes}: 0 (no split) "
                                 f"or at least {MINIMUM_SPLIT_SIZE} bytes")
        options = dict(STORAGE_PRESETS[storage_preset])
        options.setdefault("chunk_size", DEFAULT_CHUNK_SIZE)
        if chunk_size is not None:
            options["chunk_size"] = int(chunk_size)
        self._options = options
        self.storage_preset = storage_preset
        self.max_bag_size_bytes = max_bag_size_bytes
        self.custom_data = dict(custom_data) if custom_data else None
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or DEFAULT_ROS_DISTRO
        self.path = Path(bag_dir)
        if self.path.exists():
            raise FileExistsError(f"bag directory already exists ({self.path}), "
                                  "can't overwrite an existing bag")
        self.path.mkdir(parents=True)
        self.name = self.path.name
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
    def closed(self) -> bool:
        return self._closed

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    @property
    def relative_file_paths(self) -> list[str]:
        return [f.path for f in self._files]

    @property
    def metadata_path(self) -> Path:
        return self.path / METADATA_FILE

    def has_topic(self, name: str) -> bool:
        return name in self._topics

    def topic_message_count(self, name: str) -> int:
        return self._topics[name].message_count

    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: Iterable[Mapping] = (),
                  type_description_hash: str | None = None,
                  definition: MessageDefinition | None = None) -> None:
        """Register a topic (channel) of type ``pkg/msg/T``; a second call for it is ignored.

        ``offered_qos_profiles`` are the publishers' profiles (see :func:`qos_profile_dict`).
        The type hash and the schema are looked up in the installed interfaces when not given.
        """
        with self._lock:
            self._check_open()
            if name in self._topics:
                return
            _split_type(type_name)
            if type_description_hash is None:
                type_description_hash = _installed_type_hash(type_name)
            topic = BagTopic(name=name, type_name=type_name,
                           offered_qos_profiles=[dict(p) for p in offered_qos_profiles],
                           type_description_hash=type_description_hash or "",
                           definition=definition or message_definition(type_name))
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
                    and self._current_size() >= self.max_bag_size_bytes:
                self._split()
            current = self._open
            data = bytes(cdr_bytes)
            current.unplaced.append((info, log_time_ns))
            current.accepted += 1
            # Sequence 0, as rosbag2 Jazzy writes it.
            self._mcap(current.writer.add_message,
                       channel_id=current.channel_ids[topic], log_time=log_time_ns, data=data,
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
                self._write_metadata_yaml()
            except OSError as exc:
                raise BagStorageError(exc, self.metadata_path, self.message_count, 0,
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

    def _current_size(self) -> int:
        """Bytes of the current file on disk: written records and chunks, as stored."""
        return self._open.stream.tell()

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
        if current.placed and current.placed[0][0] <= stream.complete:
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
        relative = f"{self.name}_{len(self._files)}.mcap"
        try:
            stream = _RecordFile(self.path / relative)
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

    def _split(self) -> None:
        self._close_current_file()
        self._open_next_file()

    def _fail(self, error: OSError, path: Path) -> NoReturn:
        """Close the bag with what is on disk: the file system refused a write to ``path``."""
        current, self._open = self._open, None
        self._closed = True
        ending = ENDS_WITH_SUMMARY  # no file open: the last one on disk was closed
        if current is not None:
            self._confirm(current)
            ending = _end_after_failure(current)
            if len(self._files) > 1 and not self._files[-1].message_count:
                with contextlib.suppress(OSError):  # a split file without a message
                    (self.path / self._files[-1].path).unlink(missing_ok=True)
                    self._files.pop()
                    ending = ENDS_WITH_SUMMARY
        try:
            self._write_metadata_yaml()
            metadata_error = None
        except OSError as exc:
            metadata_error = exc
        raise BagStorageError(error, path, self.message_count,
                              self._accepted - self.message_count, ending,
                              metadata_error) from error

    def _write_metadata_yaml(self) -> None:
        write_metadata_yaml(self.path, self.metadata())


def _end_after_failure(current: _OpenFile) -> str:
    """Cut the file back to its last complete record on disk, end it with a footer, close it.

    The footer only if it fits. Returns how the file ends (``ENDS_WITH_FOOTER`` …).
    """
    stream = current.stream
    try:
        if current.finished:  # summary and footer written, then the sync failed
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
