"""The rosbag2 (Jazzy) MCAP bag writer alone: layout, schema text, metadata, size splitting."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pneumatic_joint_msgs.msg import PlantState
from pneumatic_joint_recorder.bag_writer import (
    DELIMITER,
    NO_MESSAGE_START,
    BagWriterError,
    Rosbag2McapWriter,
    message_definition,
    qos_profile_dict,
    serialize_qos_profiles,
    type_description_hash,
)

STRING = "std_msgs/msg/String"
PLANT_STATE = "pneumatic_joint_msgs/msg/PlantState"
T0 = 1_700_000_000_000_000_000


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
                angle=i * 1e-3, velocity=-i * 1e-2, pressure_1=4e5 + i, pressure_2=4e5 - i,
                command_age=i % 5, timing_mode=1)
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
            # Split before the message that found the file at or above the limit.
            assert 4096 <= path.stat().st_size < 4096 + 4096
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
    assert writer.closed
    assert (bag / "metadata.yaml").read_text() == first
    assert (bag / "once_0.mcap").read_bytes() == mcap_bytes
    with pytest.raises(BagWriterError):
        writer.write("/text", b"\x00\x01\x00\x00", T0 + 1)
    with pytest.raises(BagWriterError):
        writer.add_topic("/other", STRING)
    # Context manager closes too.
    with Rosbag2McapWriter(tmp_path / "ctx") as ctx:
        ctx.add_topic("/text", STRING)
    assert ctx.closed and (tmp_path / "ctx" / "metadata.yaml").exists()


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
