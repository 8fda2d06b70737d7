"""The rosbag2 (Jazzy) MCAP bag writer alone: layout, schema text, metadata, size splitting,
and a bag on a storage that refuses writes."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import random
import resource
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from small_filesystem import mounted_tmpfs

from pneumatic_joint_msgs.msg import PlantState
from pneumatic_joint_recorder.bag_metadata import (
    NO_MESSAGE_START,
    qos_profile_dict,
    serialize_qos_profiles,
)
from pneumatic_joint_recorder.bag_writer import BagStorageError, BagWriterError, Rosbag2McapWriter
from pneumatic_joint_recorder.message_definitions import (
    DELIMITER,
    message_definition,
    type_description_hash,
)
from pneumatic_joint_recorder.record_file import (
    ENDS_WITH_FOOTER,
    ENDS_WITH_RECORD,
    ENDS_WITH_SUMMARY,
)

STRING = "std_msgs/msg/String"
PLANT_STATE = "pneumatic_joint_msgs/msg/PlantState"
T0 = 1_700_000_000_000_000_000
_os_write = os.write
END_RECORDS = 13 + 29 + 8  # bytes of an MCAP file's data end, footer and closing magic


def installed(type_name: str, ext: str) -> Path:
    package, namespace, name = type_name.split("/")
    return Path(get_package_share_directory(package)) / namespace / f"{name}{ext}"


def typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(installed(PLANT_STATE, ".msg").read_text(), PLANT_STATE))
    return store


def metadata_of(bag: Path) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def mcap_summary(path: Path):
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        records = list(reader.iter_metadata())
        messages = [(ch.topic, msg.log_time, msg.publish_time, msg.data, decoded)
                    for _, ch, msg, decoded in reader.iter_decoded_messages(log_time_order=False)]
    return header, summary, records, messages


def test_schema_is_the_installed_msg_then_each_dependency_once():
    definition = message_definition(PLANT_STATE)
    assert definition.encoding == "ros2msg"
    root = installed(PLANT_STATE, ".msg").read_text()
    header = installed("std_msgs/msg/Header", ".msg").read_text()
    time_msg = installed("builtin_interfaces/msg/Time", ".msg").read_text()
    # rosbag2's LocalMessageDefinitionSource: root text, then per dependency "\n", 80 "=",
    # "MSG: pkg/Type" and the text, depth first.
    assert definition.text == (root + "\n" + DELIMITER + "MSG: std_msgs/Header\n" + header
                               + "\n" + DELIMITER + "MSG: builtin_interfaces/Time\n" + time_msg)
    assert DELIMITER == "=" * 80 + "\n"
    # A dependency used twice (JointState has none; Header is used once) appears once.
    joint_state = message_definition("sensor_msgs/msg/JointState").text
    assert joint_state.count("MSG: std_msgs/Header\n") == 1
    assert joint_state.count("MSG: builtin_interfaces/Time\n") == 1


def test_type_hash_comes_from_the_installed_type_description():
    description = json.loads(installed(PLANT_STATE, ".json").read_text())
    expected = next(e["hash_string"] for e in description["type_hashes"]
                    if e["type_name"] == PLANT_STATE)
    assert type_description_hash(PLANT_STATE) == expected
    assert expected.startswith("RIHS01_")
    assert type_description_hash("pneumatic_joint_msgs/msg/NoSuchType") == ""


def test_qos_profiles_are_serialized_like_rosbag2():
    text = serialize_qos_profiles([qos_profile_dict(durability="transient_local")])
    assert text == (
        "- history: unknown\n  depth: 0\n  reliability: reliable\n"
        "  durability: transient_local\n"
        "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"
        "  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
        "  liveliness: automatic\n"
        "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
        "  avoid_ros_namespace_conventions: false")


def test_size_splitting_writes_numbered_files_listed_in_the_metadata(tmp_path):
    store = typestore()
    bag = tmp_path / "split"
    writer = Rosbag2McapWriter(bag, max_bag_size_bytes=4096, chunk_size=1024)
    writer.add_topic("/text", STRING, [qos_profile_dict()])
    writer.add_topic("/plant_state", PLANT_STATE, [qos_profile_dict(depth=10)])
    sent = []
    for i in range(300):
        if i % 3:
            msg = store.types[STRING](data=f"message {i} " + "x" * 60)
            topic, type_name = "/text", STRING
        else:
            header_type = store.types["std_msgs/msg/Header"]
            time_type = store.types["builtin_interfaces/msg/Time"]
            msg = store.types[PLANT_STATE](
                header=header_type(stamp=time_type(sec=i, nanosec=7), frame_id="joint"), step=i,
                name=["joint"], angle=np.array([i * 1e-3]), velocity=np.array([-i * 1e-2]),
                pressure_1=np.array([4e5 + i]), pressure_2=np.array([4e5 - i]),
                command_age=i % 5, timing_mode=1, source=7, epoch=1, controller=9,
                mac=np.arange(16, dtype=np.uint8))
            topic, type_name = "/plant_state", PLANT_STATE
        data = bytes(store.serialize_cdr(msg, type_name))
        t = T0 + i * 1_000_000
        writer.write(topic, data, t, t - 500)
        sent.append((topic, t, data))
    writer.close()

    files = sorted(p.name for p in bag.glob("*.mcap"))
    meta = metadata_of(bag)
    assert len(files) >= 3
    assert meta["relative_file_paths"] == [f"split_{i}.mcap" for i in range(len(files))]
    assert sorted(meta["relative_file_paths"]) == files
    assert [f["path"] for f in meta["files"]] == meta["relative_file_paths"]
    assert sum(f["message_count"] for f in meta["files"]) == meta["message_count"] == 300
    assert meta["starting_time"]["nanoseconds_since_epoch"] == T0
    assert meta["duration"]["nanoseconds"] == 299 * 1_000_000

    read_back = []
    for info in meta["files"]:
        path = bag / info["path"]
        header, summary, records, messages = mcap_summary(path)
        assert header.profile == "ros2"
        stats = summary.statistics
        assert stats.message_count == info["message_count"]
        assert stats.message_start_time == info["starting_time"]["nanoseconds_since_epoch"]
        assert stats.message_end_time - stats.message_start_time \
            == info["duration"]["nanoseconds"]
        # Every file is self-contained: all topics registered again, rosbag2 record present.
        assert {c.topic for c in summary.channels.values()} == {"/text", "/plant_state"}
        assert {s.name: s.encoding for s in summary.schemas.values()} \
            == {STRING: "ros2msg", PLANT_STATE: "ros2msg"}
        assert [(r.name, r.metadata) for r in records] == [("rosbag2", {"ROS_DISTRO": "jazzy"})] * 2
        if info is not meta["files"][-1]:
            # Split before the message that found the file's bytes on disk at or above the
            # limit; the file then also holds the chunk open at the split and the summary.
            assert 4096 <= path.stat().st_size < 3 * 4096
        read_back += [(topic, t, data) for topic, t, _, data, _ in messages]
        assert all(p == t - 500 for _, t, p, _, _ in messages)
    assert read_back == sent

    # rosbags reads the split bag as one, with the per-topic counts of metadata.yaml.
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {"/text": 200, "/plant_state": 100}
        rows = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    assert sorted(rows, key=lambda r: r[1]) == sent


def test_close_is_idempotent_and_final(tmp_path):
    bag = tmp_path / "once"
    writer = Rosbag2McapWriter(bag)
    writer.add_topic("/text", STRING)
    store = typestore()
    writer.write("/text", bytes(store.serialize_cdr(store.types[STRING](data="hi"), STRING)), T0)
    writer.close()
    first = (bag / "metadata.yaml").read_text()
    mcap_bytes = (bag / "once_0.mcap").read_bytes()
    writer.close()
    assert (bag / "metadata.yaml").read_text() == first
    assert (bag / "once_0.mcap").read_bytes() == mcap_bytes
    with pytest.raises(BagWriterError, match="is closed"):
        writer.write("/text", b"\x00\x01\x00\x00", T0 + 1)
    with pytest.raises(BagWriterError, match="is closed"):
        writer.add_topic("/other", STRING)
    # Context manager closes too.
    with Rosbag2McapWriter(tmp_path / "ctx") as ctx:
        ctx.add_topic("/text", STRING)
    assert (tmp_path / "ctx" / "metadata.yaml").exists()
    with pytest.raises(BagWriterError, match="is closed"):
        ctx.add_topic("/other", STRING)


def test_metadata_yaml_fields_match_rosbag2_jazzy(tmp_path):
    bag = tmp_path / "fields"
    with Rosbag2McapWriter(bag, custom_data={"run": "42"}) as writer:
        writer.add_topic("/plant_state", PLANT_STATE,
                         [qos_profile_dict(durability="transient_local")])
        writer.write("/plant_state", serialize_message(PlantState()), T0, T0 - 3)
    text = (bag / "metadata.yaml").read_text()
    assert text.startswith("rosbag2_bagfile_information:\n  version: 9\n"
                           "  storage_identifier: mcap\n")
    assert 'compression_format: ""' in text and 'compression_mode: ""' in text
    meta = metadata_of(bag)
    assert list(meta) == ["version", "storage_identifier", "duration", "starting_time",
                          "message_count", "topics_with_message_count", "compression_format",
                          "compression_mode", "relative_file_paths", "files", "custom_data",
                          "ros_distro"]
    (topic,) = meta["topics_with_message_count"]
    assert topic["message_count"] == 1
    tm = topic["topic_metadata"]
    assert list(tm) == ["name", "type", "serialization_format", "offered_qos_profiles",
                        "type_description_hash"]
    assert tm["serialization_format"] == "cdr"
    assert tm["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert tm["type_description_hash"] == type_description_hash(PLANT_STATE)
    assert meta["custom_data"] == {"run": "42"}
    assert meta["ros_distro"] == "jazzy"
    _, summary, _, _ = mcap_summary(bag / "fields_0.mcap")
    (channel,) = summary.channels.values()
    assert channel.message_encoding == "cdr"
    assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == tm["offered_qos_profiles"]
    assert channel.metadata["topic_type_hash"] == tm["type_description_hash"]


def test_empty_bag_is_what_rosbag2_writes(tmp_path):
    bag = tmp_path / "empty"
    Rosbag2McapWriter(bag).close()
    meta = metadata_of(bag)
    assert meta["message_count"] == 0 and meta["topics_with_message_count"] == []
    assert meta["starting_time"]["nanoseconds_since_epoch"] == NO_MESSAGE_START
    assert meta["files"] == [{"path": "empty_0.mcap",
                              "starting_time": {"nanoseconds_since_epoch": NO_MESSAGE_START},
                              "duration": {"nanoseconds": 0}, "message_count": 0}]
    assert meta["custom_data"] is None
    _, summary, _, messages = mcap_summary(bag / "empty_0.mcap")
    assert summary.statistics.message_count == 0 and messages == []


@pytest.mark.parametrize("preset", ["none", "fastwrite", "zstd_fast", "zstd_small"])
def test_storage_presets_are_readable(tmp_path, preset):
    store = typestore()
    bag = tmp_path / preset
    with Rosbag2McapWriter(bag, storage_preset=preset) as writer:
        writer.add_topic("/text", STRING)
        for i in range(20):
            writer.write("/text", bytes(store.serialize_cdr(store.types[STRING](data=str(i)),
                                                            STRING)), T0 + i)
    _, summary, _, messages = mcap_summary(bag / f"{preset}_0.mcap")
    assert [decoded.data for *_, decoded in messages] == [str(i) for i in range(20)]
    assert summary.statistics.message_count == 20


def test_a_compressed_bag_splits_on_the_bytes_on_disk(tmp_path):
    """rosbag2 splits on the file's size on disk: compressed chunks count as stored, and what
    is still in the open chunk (in memory) does not count."""
    store = typestore()
    bag = tmp_path / "zstd"
    writer = Rosbag2McapWriter(bag, storage_preset="zstd_fast", max_bag_size_bytes=4096,
                               chunk_size=16384)
    writer.add_topic("/text", STRING, [qos_profile_dict()])
    raw = 0
    for i in range(400):  # compressible text: each chunk shrinks to a small share
        data = bytes(store.serialize_cdr(store.types[STRING](data=f"{i:04d}" + "x" * 200),
                                         STRING))
        raw += len(data)
        writer.write("/text", data, T0 + i)
    writer.close()
    meta = metadata_of(bag)
    sizes = [(bag / f["path"]).stat().st_size for f in meta["files"]]
    assert raw > 4 * 4096 * len(sizes)  # far more raw bytes than the files hold
    assert len(sizes) >= 2
    assert all(size >= 4096 for size in sizes[:-1]), sizes  # never split below the limit
    assert sum(f["message_count"] for f in meta["files"]) == 400


def test_refuses_what_rosbag2_refuses(tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(FileExistsError):
        Rosbag2McapWriter(tmp_path / "exists")
    with pytest.raises(BagWriterError, match="split size"):
        Rosbag2McapWriter(tmp_path / "small", max_bag_size_bytes=100)
    with pytest.raises(BagWriterError, match="preset"):
        Rosbag2McapWriter(tmp_path / "preset", storage_preset="fast")
    with Rosbag2McapWriter(tmp_path / "unknown") as writer, \
            pytest.raises(BagWriterError, match="add_topic"):
        writer.write("/never_added", b"", T0)


# --- a storage that refuses writes ---------------------------------------------------------------
def text_messages(count: int, size: int = 150, seed: int = 3) -> list[tuple[str, int, bytes]]:
    """(topic, log time, CDR) of ``count`` std_msgs/String of random letters on two topics, log
    times increasing (rosbags reads an unindexed file only in time order)."""
    store, rng = typestore(), random.Random(seed)
    rows = []
    for i in range(count):
        text = "".join(rng.choices("abcdefghijklmnopqrstuvwxyz0123456789", k=size))
        rows.append(("/a" if i % 3 else "/b", T0 + 1000 * i,
                     bytes(store.serialize_cdr(store.types[STRING](data=text), STRING))))
    return rows


def fill(writer: Rosbag2McapWriter, messages) -> tuple[int, BagStorageError | None]:
    """Write ``messages`` until the storage refuses: (messages given to write(), the error),
    or (all of them, None)."""
    writer.add_topic("/a", STRING)
    writer.add_topic("/b", STRING)
    for i, (topic, t, data) in enumerate(messages):
        try:
            writer.write(topic, data, t, t - 7)
        except BagStorageError as failure:
            return i + 1, failure
    return len(messages), None


def read_file(path: Path, ending: str) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of a bag file in file order: indexed when it has a summary,
    else a linear scan (which, without a footer, runs into the end of the file)."""
    with path.open("rb") as f:
        if ending == ENDS_WITH_RECORD:
            rows = []
            with pytest.raises(EndOfFile):  # no footer: the read runs into the file's end
                for _, channel, message in NonSeekingReader(f).iter_messages(
                        log_time_order=False):
                    rows.append((channel.topic, message.log_time, message.data))
            return rows
        reader = make_reader(f)
        assert (reader.get_summary() is None) == (ending == ENDS_WITH_FOOTER)
        return [(channel.topic, message.log_time, message.data)
                for _, channel, message in reader.iter_messages(log_time_order=False)]


def check_bag_holds_a_prefix(writer: Rosbag2McapWriter, messages, given: int,
                             failure: BagStorageError) -> int:
    """The closed bag's files hold exactly the first N messages written, metadata.yaml says
    so, and the error counts them; returns N."""
    bag = writer.path
    with pytest.raises(BagWriterError, match="is closed"):
        writer.write("/a", messages[0][2], T0)
    writer.close()  # nothing more to do
    assert failure.metadata_error is None and "metadata.yaml written" in str(failure)
    assert failure.ending in (ENDS_WITH_SUMMARY, ENDS_WITH_FOOTER, ENDS_WITH_RECORD)
    meta = metadata_of(bag)
    n = meta["message_count"]
    assert n == failure.messages_on_disk == writer.message_count
    assert failure.messages_lost == given - n
    assert sorted(p.name for p in bag.iterdir()) \
        == sorted([*meta["relative_file_paths"], "metadata.yaml"])
    read = []
    for info in meta["files"]:
        last = info is meta["files"][-1]
        rows = read_file(bag / info["path"], failure.ending if last else ENDS_WITH_SUMMARY)
        assert len(rows) == info["message_count"]
        if rows:
            times = [t for _, t, _ in rows]
            assert info["starting_time"]["nanoseconds_since_epoch"] == min(times)
            assert info["duration"]["nanoseconds"] == max(times) - min(times)
        read += rows
    assert read == messages[:n]  # exactly what was written, up to a point
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]} \
        == {"/a": 0, "/b": 0} | dict(Counter(topic for topic, _, _ in messages[:n]))
    if n:
        assert meta["starting_time"]["nanoseconds_since_epoch"] == messages[0][1]
        assert meta["duration"]["nanoseconds"] == messages[n - 1][1] - messages[0][1]
    if failure.ending != ENDS_WITH_RECORD:  # every file a valid MCAP file: rosbags reads it
        with AnyReader([bag]) as reader:
            assert {c.topic: c.msgcount for c in reader.connections if c.msgcount} \
                == dict(Counter(topic for topic, _, _ in messages[:n]))
            assert [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()] \
                == messages[:n]
    return n


class LimitedDisk:
    """``os.write`` for a bag's .mcap files as on a file system with room for ``capacity``
    bytes of them: a write that does not fit is short (what fits), the next one is refused with
    ENOSPC, as Linux does; truncating a file gives its room back, unless ``keeps_full`` (another
    process takes it): then every write after the first refusal is refused."""

    def __init__(self, bag: Path, capacity: int, keeps_full: bool) -> None:
        self.bag, self.capacity, self.keeps_full = bag, capacity, keeps_full
        self.refused = False

    def __call__(self, fd: int, data) -> int:
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            target = ""
        if not (target.startswith(str(self.bag)) and target.endswith(".mcap")):
            return _os_write(fd, data)
        free = self.capacity - sum(p.stat().st_size for p in self.bag.glob("*.mcap"))
        if free <= 0 or (self.refused and self.keeps_full):
            self.refused = True
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return _os_write(fd, bytes(data[:free]))


def mcap_bytes(bag: Path) -> int:
    return sum(p.stat().st_size for p in bag.glob("*.mcap"))


@pytest.mark.parametrize("keeps_full", [False, True], ids=["room_freed", "kept_full"])
@pytest.mark.parametrize("where", [0.3, 0.75, "close"])
@pytest.mark.parametrize(("preset", "split"), [("none", 0), ("none", 8192), ("fastwrite", 0),
                                               ("fastwrite", 8192), ("zstd_fast", 0)])
def test_a_full_disk_leaves_a_readable_prefix_and_its_metadata(tmp_path, monkeypatch, preset,
                                                               split, where, keeps_full):
    """The disk fills up at a point of the bag (30 % or 75 % into the bag's bytes, or at
    close, in the summary): the writer cuts the file back to its last complete record (the
    chunk or buffer in the refused write is lost whole), ends it with a footer when there is
    room, closes the bag and writes metadata.yaml with exactly what is on disk."""
    messages = text_messages(400)
    options = {"storage_preset": preset, "max_bag_size_bytes": split, "chunk_size": 2048}
    reference = Rosbag2McapWriter(tmp_path / "reference", **options)
    fill(reference, messages)
    reference.close()
    size = mcap_bytes(tmp_path / "reference")
    capacity = size - 20 if where == "close" else int(size * where)
    bag = tmp_path / "bag"
    disk = LimitedDisk(bag, capacity, keeps_full)
    monkeypatch.setattr(os, "write", disk)
    writer = Rosbag2McapWriter(bag, **options)
    given, failure = fill(writer, messages)
    if where == "close":
        assert given == len(messages) and failure is None
        with pytest.raises(BagStorageError) as refused:
            writer.close()
        failure = refused.value
    monkeypatch.undo()
    assert failure is not None and failure.error.errno == errno.ENOSPC
    assert "ENOSPC" in str(failure) and str(bag) in str(failure)
    if keeps_full and failure.ending != ENDS_WITH_SUMMARY:  # the last file was refused
        assert failure.ending == ENDS_WITH_RECORD  # the footer was refused too
    if failure.ending == ENDS_WITH_RECORD and not keeps_full:
        assert capacity - mcap_bytes(bag) < END_RECORDS  # the cut freed too little for it
    n = check_bag_holds_a_prefix(writer, messages, given, failure)
    assert 0 < n < len(messages) or where == "close"
    if where == "close" and not split:
        assert n == len(messages) and failure.messages_lost == 0  # all chunks were on disk


def test_metadata_that_cannot_be_written_is_reported(tmp_path, monkeypatch):
    """When even metadata.yaml is refused (its reserve gone), the error says so."""
    messages = text_messages(50)
    bag = tmp_path / "bag"
    writer = Rosbag2McapWriter(bag, storage_preset="fastwrite")
    fill(writer, messages[:10])
    (bag / "metadata.yaml.tmp").unlink()
    real_open = os.open

    def refuse_metadata(path, flags, *args):
        if str(path).endswith("metadata.yaml.tmp"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "write", LimitedDisk(bag, mcap_bytes(bag) + 10, keeps_full=True))
    monkeypatch.setattr(os, "open", refuse_metadata)
    with pytest.raises(BagStorageError) as refused:
        for topic, t, data in messages[10:]:
            writer.write(topic, data, t)
        writer.close()
    monkeypatch.undo()
    failure = refused.value
    assert failure.metadata_error is not None and failure.metadata_error.errno == errno.ENOSPC
    assert "metadata.yaml NOT written" in str(failure)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagWriterError, match="is closed"):
        writer.write("/a", messages[0][2], T0)


@contextlib.contextmanager
def file_size_limit(limit: int):
    """RLIMIT_FSIZE (soft) on this process while the block runs: a write past ``limit`` bytes
    of a file fails with EFBIG (Python ignores SIGXFSZ)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


@pytest.mark.parametrize("preset", ["none", "fastwrite", "zstd_fast"])
@pytest.mark.parametrize("storage", ["tmpfs", "fsize"])
def test_a_really_full_storage_leaves_a_readable_bag(tmp_path, preset, storage):
    """A real refusal: "tmpfs", a 1 MiB tmpfs mounted for the test (ENOSPC; root only, the
    test skips where mounting is not permitted); "fsize", a 1 MiB RLIMIT_FSIZE on this process
    while the bag is written (EFBIG; possible anywhere). 4 MiB of messages go to a bag there,
    which keeps a prefix of them that mcap and rosbags read, and its metadata.yaml."""
    messages = text_messages(16_000, size=250)
    if storage == "tmpfs":
        place, limit, expected = mounted_tmpfs(tmp_path / "disk", 1 << 20), \
            contextlib.nullcontext(), errno.ENOSPC
    else:
        place, limit, expected = contextlib.nullcontext(tmp_path), file_size_limit(1 << 20), \
            errno.EFBIG
    with place as directory:
        with limit:
            writer = Rosbag2McapWriter(directory / "bag", storage_preset=preset)
            given, failure = fill(writer, messages)
        assert failure is not None and failure.error.errno == expected
        assert failure.ending in (ENDS_WITH_FOOTER, ENDS_WITH_RECORD)
        n = check_bag_holds_a_prefix(writer, messages, given, failure)
        assert 0 < n < len(messages)
        with pytest.raises(BagWriterError):  # nothing more is recorded
            writer.add_topic("/c", STRING)
