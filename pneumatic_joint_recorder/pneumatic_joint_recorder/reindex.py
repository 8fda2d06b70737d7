"""``python -m pneumatic_joint_recorder.reindex BAG``: make a cut bag readable again.

What ``ros2 bag reindex`` does for a rosbag2 bag, for the bags of this recorder: a recorder
killed (SIGKILL, power loss) leaves MCAP files without summary and footer, ending in a partial
record, and only ``metadata.yaml.tmp``, so that no reader opens the bag. Each ``*.mcap`` file
of ``BAG`` is read from its start with the mcap library's non-seeking reader up to its last
complete record (a truncated tail, the chunk the recorder held in memory, is lost); a file
without summary is written again, the same records in the same order, with chunks, indexes,
statistics and summary (chunked, uncompressed: rosbag2_storage_mcap's default), through a
temporary file renamed over it. Then ``metadata.yaml`` is written in the format the writer
writes (:func:`~pneumatic_joint_recorder.bag_metadata.bag_metadata`), counting what the files
hold; ``custom_data`` is not in the files and is left out.

Exit codes: 0 done; 2 ``BAG`` is no bag directory, has no MCAP file, or a file could not be
read or written (metadata.yaml is then not written; a file rewritten before is complete).
"""

from __future__ import annotations

import argparse
import os
import re
import struct
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from pneumatic_joint_recorder.bag_metadata import (
    BagFile,
    BagTopic,
    bag_metadata,
    write_metadata_yaml,
)
from pneumatic_joint_recorder.bag_writer import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_ROS_DISTRO,
    DEFAULT_STORAGE_PRESET,
    LIBRARY,
    PROFILE,
    STORAGE_PRESETS,
)

ROSBAG2_RECORD = "rosbag2"  # the metadata record that names the ROS distribution
_FILE_INDEX = re.compile(r"_(\d+)\.mcap$")


class ReindexError(RuntimeError):
    """The bag cannot be reindexed (why, in a sentence)."""


@dataclass
class McapContent:
    """The complete records of one MCAP file, in file order."""

    header: Header | None = None
    records: list = field(default_factory=list)  # Schema, Channel, Message, Metadata
    summary: bool = False  # the file ends with a footer that points to a summary


def read_mcap(path: Path) -> McapContent:
    """Every complete record of ``path``, read linearly (chunks are opened)."""
    content = McapContent()
    with path.open("rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Header):
                    content.header = record
                elif isinstance(record, Schema | Channel | Message | Metadata):
                    content.records.append(record)
                elif isinstance(record, Footer):
                    content.summary = record.summary_start != 0
                    return content
        except (McapError, struct.error, ValueError):
            # The data ended without footer, in a partial record or after one: the reader
            # yields no record it could not read whole (EndOfFile), what came before stays.
            pass
    return content


def rewrite_with_summary(path: Path, content: McapContent) -> None:
    """Write ``content`` to ``path`` as a complete MCAP file (chunks, indexes, summary)."""
    temporary = path.with_name(path.name + ".reindex.tmp")
    header = content.header
    with temporary.open("wb") as f:
        writer = Writer(f, **{"chunk_size": DEFAULT_CHUNK_SIZE,
                              **STORAGE_PRESETS[DEFAULT_STORAGE_PRESET]})
        writer.start(profile=header.profile if header else PROFILE,
                     library=header.library if header else LIBRARY)
        schema_ids: dict[int, int] = {0: 0}
        channel_ids: dict[int, int] = {}
        for record in content.records:
            if isinstance(record, Schema):
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding,
                                                               record.data)
            elif isinstance(record, Channel):
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids[record.schema_id],
                    record.metadata)
            elif isinstance(record, Message):
                writer.add_message(channel_ids[record.channel_id], record.log_time,
                                   record.data, record.publish_time, record.sequence)
            else:
                writer.add_metadata(record.name, record.metadata)
        writer.finish()
        f.flush()
        os.fsync(f.fileno())
    temporary.replace(path)


def bag_files(bag: Path) -> list[Path]:
    """The bag's MCAP files, in the order the writer numbered them (<name>_<i>.mcap)."""
    def index(path: Path) -> tuple[int, str]:
        match = _FILE_INDEX.search(path.name)
        return (int(match.group(1)) if match else -1, path.name)

    return sorted(bag.glob("*.mcap"), key=index)


def _topics_and_files(bag: Path, contents: dict[Path, McapContent]):
    topics: dict[str, BagTopic] = {}
    files: list[BagFile] = []
    ros_distro = None
    for path, content in contents.items():
        schemas = {r.id: r for r in content.records if isinstance(r, Schema)}
        channels = {r.id: r for r in content.records if isinstance(r, Channel)}
        for channel in channels.values():
            if channel.topic in topics:
                continue
            schema = schemas.get(channel.schema_id)
            qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]")
            topics[channel.topic] = BagTopic(
                name=channel.topic, type_name=schema.name if schema else "",
                offered_qos_profiles=list(qos) if isinstance(qos, list) else [],
                type_description_hash=channel.metadata.get("topic_type_hash", ""))
        file = BagFile(path=path.relative_to(bag).as_posix())
        for record in content.records:
            if isinstance(record, Message):
                topics[channels[record.channel_id].topic].message_count += 1
                file.add(record.log_time)
            elif isinstance(record, Metadata) and record.name == ROSBAG2_RECORD:
                ros_distro = record.metadata.get("ROS_DISTRO") or ros_distro
        files.append(file)
    return list(topics.values()), files, ros_distro or DEFAULT_ROS_DISTRO


def reindex(bag: Path | str) -> tuple[dict, list[str]]:
    """Reindex the bag directory ``bag``.

    Returns the metadata written (metadata.yaml) and the files written again (those without
    summary).
    """
    bag = Path(bag)
    if not bag.is_dir():
        raise ReindexError(f"{bag} is not a bag directory")
    paths = bag_files(bag)
    if not paths:
        raise ReindexError(f"{bag} holds no .mcap file")
    try:
        contents = {path: read_mcap(path) for path in paths}
        rewritten = [path for path, content in contents.items() if not content.summary]
        for path in rewritten:
            rewrite_with_summary(path, contents[path])
        topics, files, ros_distro = _topics_and_files(bag, contents)
        metadata = bag_metadata(topics, files, None, ros_distro)
        write_metadata_yaml(bag, metadata)
    except OSError as exc:
        raise ReindexError(f"{bag}: {exc}") from exc
    return metadata, [path.name for path in rewritten]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m pneumatic_joint_recorder.reindex",
        description="Rebuild the MCAP summaries and metadata.yaml of a bag a killed recorder "
                    "left (as ros2 bag reindex).")
    parser.add_argument("bag", type=Path, help="the bag directory")
    args = parser.parse_args(argv)
    try:
        metadata, rewritten = reindex(args.bag)
    except ReindexError as exc:
        print(f"reindex: {exc}", file=sys.stderr)
        return 2
    for name in rewritten:
        print(f"{name}: no summary, written again with its index and summary")
    info = metadata["rosbag2_bagfile_information"]
    print(f"{args.bag}: {info['message_count']} messages in "
          f"{len(info['relative_file_paths'])} file(s), metadata.yaml written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
