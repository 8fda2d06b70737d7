"""A bag's ``metadata.yaml`` and QoS profiles in rosbag2's (Jazzy) spelling.

``metadata.yaml`` (rosbag2_storage/yaml.hpp and qos.cpp, metadata version 9): top key
``rosbag2_bagfile_information``; ``offered_qos_profiles`` a YAML list of mappings whose policies
are strings (``reliable``, ``transient_local``, ``unknown`` …) and durations ``{sec, nsec}``;
``custom_data: ~`` when empty. An empty bag has the start time ``2**63 - 1`` as in rosbag2.
The same profile list, dumped as a YAML string, is each MCAP channel's
``offered_qos_profiles``.

The writer keeps room for ``metadata.yaml`` from the start: ``metadata.yaml.tmp`` holds
:data:`METADATA_RESERVE` bytes until the bag is closed (a killed recorder leaves it behind) and
is overwritten in place by the metadata, then renamed, so that a full disk still takes them.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from pneumatic_joint_recorder.message_definitions import MessageDefinition

METADATA_VERSION = 9  # rosbag2 Jazzy
STORAGE_IDENTIFIER = "mcap"
SERIALIZATION_FORMAT = "cdr"
# The time_point rosbag2 writes as the start of a bag or file without messages.
NO_MESSAGE_START = 2**63 - 1
# rmw's RMW_DURATION_INFINITE as rosbag2 writes it ({sec, nsec}).
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}
# Bytes kept on disk for metadata.yaml while the bag is open (a bag of the stack's nine topics
# and a hundred split files needs about a third of it).
METADATA_RESERVE = 64 * 1024
METADATA_FILE = "metadata.yaml"
METADATA_TMP = "metadata.yaml.tmp"  # holds the reserve while the bag is open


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


@dataclass
class BagTopic:
    """A topic of a bag: its channel and the messages of it on disk.

    ``definition`` is the schema the writer registers in each file (None for a bag read back).
    """

    name: str
    type_name: str
    offered_qos_profiles: list[dict]
    type_description_hash: str
    message_count: int = 0
    definition: MessageDefinition | None = None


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


def write_metadata_yaml(bag_dir: Path, metadata: Mapping) -> None:
    """Write ``bag_dir``/metadata.yaml.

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
