"""reindex: a bag that a killed recorder left (MCAP files cut anywhere, no metadata.yaml)
is read again by rosbags and mcap's indexed reader, and metadata.yaml counts what is there."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from test_bag_writer import fill, metadata_of, text_messages, typestore

from pneumatic_joint_recorder import reindex
from pneumatic_joint_recorder.bag_writer import Rosbag2McapWriter


def read_back(bag: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of every message, with rosbags; mcap's indexed reader agrees."""
    with AnyReader([bag], default_typestore=typestore()) as reader:
        rows = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    by_mcap = []
    for name in metadata_of(bag)["relative_file_paths"]:
        with (bag / name).open("rb") as f:
            mcap = make_reader(f)
            assert mcap.get_summary() is not None
            by_mcap += [(ch.topic, m.log_time, m.data)
                        for _, ch, m in mcap.iter_messages(log_time_order=False)]
    assert by_mcap == rows
    return rows


def file_paths(writer: Rosbag2McapWriter) -> list[str]:
    """The files of the bag ``writer`` writes, as its metadata.yaml lists them."""
    return writer.metadata()["rosbag2_bagfile_information"]["relative_file_paths"]


def killed_copy(writer: Rosbag2McapWriter, to: Path, cut: int) -> Path:
    """What a SIGKILL leaves of the open bag: its files as on disk now, the last one ``cut``
    bytes shorter (a partial record at the end), metadata.yaml.tmp and no metadata.yaml."""
    shutil.copytree(writer.path, to)
    last = to / file_paths(writer)[-1]
    data = last.read_bytes()
    last.write_bytes(data[:len(data) - cut])
    assert not (to / "metadata.yaml").exists() and (to / "metadata.yaml.tmp").exists()
    return to


@pytest.mark.parametrize("cut", [0, 1, 77, 3000])
def test_a_killed_recorders_bag_is_read_again_after_reindex(tmp_path, capsys, cut):
    messages = text_messages(3000)
    writer = Rosbag2McapWriter(tmp_path / "open", chunk_size=16 * 1024,
                               max_bag_size_bytes=200_000)
    assert fill(writer, messages) == (len(messages), None)
    bag = killed_copy(writer, tmp_path / "killed", cut)
    with pytest.raises(Exception):  # noqa: B017 (rosbags refuses it, whatever the reason)
        AnyReader([bag], default_typestore=typestore()).open()

    assert reindex.main([str(bag)]) == 0
    assert f"{file_paths(writer)[-1]}: no summary, written again" \
        in capsys.readouterr().out
    rows = read_back(bag)
    written = [(topic, t, data) for topic, t, data in messages]
    assert rows == written[:len(rows)]  # a prefix: the complete chunks on disk
    assert len(rows) > len(messages) // 2
    meta = metadata_of(bag)
    assert meta["message_count"] == len(rows)
    assert [f["path"] for f in meta["files"]] == file_paths(writer)
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts == {topic: sum(r[0] == topic for r in rows) for topic in ("/a", "/b")}
    assert meta["starting_time"]["nanoseconds_since_epoch"] == rows[0][1]
    assert meta["duration"]["nanoseconds"] == rows[-1][1] - rows[0][1]
    writer.close()


def test_reindex_writes_the_metadata_the_writer_writes(tmp_path):
    writer = Rosbag2McapWriter(tmp_path / "bag", chunk_size=16 * 1024, max_bag_size_bytes=100_000)
    fill(writer, text_messages(2000))
    writer.close()
    bag = writer.path
    written = (bag / "metadata.yaml").read_text()
    files = {p.name: p.read_bytes() for p in bag.glob("*.mcap")}
    assert len(files) > 1
    (bag / "metadata.yaml").unlink()
    assert reindex.reindex(bag)[1] == []  # complete files: kept
    assert (bag / "metadata.yaml").read_text() == written
    assert {p.name: p.read_bytes() for p in bag.glob("*.mcap")} == files


def test_what_is_no_bag_is_refused(tmp_path, capsys):
    assert reindex.main([str(tmp_path / "missing")]) == 2
    assert "is not a bag directory" in capsys.readouterr().err
    assert reindex.main([str(tmp_path)]) == 2
    assert "holds no .mcap file" in capsys.readouterr().err
