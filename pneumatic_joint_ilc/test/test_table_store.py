"""Table persistence: round trip, atomic writes, corrupted files, ids, unwritable directory."""

import json
import math
import os

import numpy as np
import pytest

from pneumatic_joint_ilc import table_store
from pneumatic_joint_ilc.table_store import (
    TableRecord,
    TableStore,
    TableStoreError,
    check_trajectory_id,
)

ID = "3fa2b4c5d6e7f809"


def _record(trajectory_id=ID, trial=5, n=7000, scale=1.0):
    torque = scale * np.sin(np.linspace(0, 7, n)) / 3
    history = [{"trial": j, "e_max": 0.03 / j, "e_rms": 0.01 / j, "convergence_bound": 0.9876}
               for j in range(1, trial)]
    history.append({"trial": trial, "e_max": 1e-4, "e_rms": 3e-5,
                    "convergence_bound": math.nan})
    return TableRecord(trajectory_id=trajectory_id, trial=trial, sample_period=1e-3, delay=35,
                       law="p", torque=torque, history=history)


def _same(a, b):
    assert (a.trajectory_id, a.trial, a.sample_period, a.delay, a.law) == \
           (b.trajectory_id, b.trial, b.sample_period, b.delay, b.law)
    np.testing.assert_array_equal(a.torque, b.torque)
    assert json.dumps(a.history) == json.dumps(b.history)  # NaN == NaN here


def test_round_trip_is_exact(tmp_path):
    store = TableStore(tmp_path / "tables")
    record = _record()
    path = store.save(record)
    assert path == tmp_path / "tables" / f"{ID}.json"
    tables, problems = TableStore(tmp_path / "tables").load_all()
    assert problems == []
    assert list(tables) == [ID]
    _same(tables[ID], record)
    assert math.isnan(tables[ID].history[-1]["convergence_bound"])
    assert not tables[ID].torque.flags.writeable


def test_save_replaces_the_previous_table(tmp_path):
    store = TableStore(tmp_path)
    store.save(_record(trial=2))
    store.save(_record(trial=3, scale=2.0))
    tables, _ = store.load_all()
    _same(tables[ID], _record(trial=3, scale=2.0))
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{ID}.json"]


@pytest.mark.parametrize("crash", [OSError("disk full"), KeyboardInterrupt()],
                         ids=["os_error", "interrupt"])
def test_a_crash_between_write_and_rename_leaves_the_old_table(tmp_path, monkeypatch, crash):
    store = TableStore(tmp_path)
    old = _record(trial=2)
    store.save(old)

    def failing_replace(src, dst, *, src_dir_fd=None, dst_dir_fd=None):
        # The new content was written and synced first.
        assert os.stat(src, dir_fd=src_dir_fd).st_size > 0
        raise crash

    monkeypatch.setattr(table_store.os, "replace", failing_replace)
    expected = TableStoreError if isinstance(crash, OSError) else KeyboardInterrupt
    with pytest.raises(expected):
        store.save(_record(trial=3, scale=2.0))
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{ID}.json"]  # no partial file
    tables, problems = store.load_all()
    assert problems == []
    _same(tables[ID], old)


def test_a_leftover_temporary_file_is_reported_not_loaded(tmp_path):
    store = TableStore(tmp_path)
    store.save(_record())
    leftover = tmp_path / f".{ID}.abc123.tmp"
    leftover.write_text('{"format": "pneumatic_joint_ilc.table", "vers')  # killed mid-write
    tables, problems = store.load_all()
    assert list(tables) == [ID]
    assert [p.path for p in problems] == [leftover]
    assert "interrupted save" in problems[0].reason
    assert leftover.exists()


def test_corrupted_files_are_reported_kept_and_the_others_load(tmp_path):
    store = TableStore(tmp_path)
    good = "0123abcd"
    store.save(_record(good))
    bad = {
        "aa": "not json at all",
        "bb": json.dumps({"format": "something else"}),
        "cc": json.dumps({**json.loads(_record("cc").to_json()), "torque": [1.0, "x"]}),
        "dd": json.dumps({**json.loads(_record("dd").to_json()), "delay": -3}),
        "ee": _record("ff").to_json(),  # content of another trajectory
    }
    for name, text in bad.items():
        (tmp_path / f"{name}.json").write_text(text)
    (tmp_path / "ab.json").write_bytes(b"\xff\xfe\x00garbage")
    (tmp_path / "README.txt").write_text("not a table")  # ignored
    tables, problems = store.load_all()
    assert list(tables) == [good]
    reported = sorted(p.path.name for p in problems)
    assert reported == sorted([f"{n}.json" for n in bad] + ["ab.json"])
    assert all(p.reason for p in problems)
    assert "ff" in next(str(p) for p in problems if p.path.name == "ee.json")
    for name in [*bad, "ab"]:
        assert (tmp_path / f"{name}.json").exists()  # never deleted


@pytest.mark.parametrize("bad_id", ["../etc/passwd", "/tmp/x", "..", "", "ABC", "a" * 65,
                                    "12 34", "1f\n", "1f/..", "trajectory 7 failed", None, 17])
def test_ids_that_are_not_hex_are_refused(tmp_path, bad_id):
    store = TableStore(tmp_path)
    with pytest.raises(ValueError, match="hex"):
        _record(bad_id)
    with pytest.raises(ValueError, match="hex"):
        store.forget(bad_id)
    with pytest.raises(ValueError, match="hex"):
        store.path_of(bad_id)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_directory_gives_a_clear_error(tmp_path):
    blocker = tmp_path / "not_a_directory"
    blocker.write_text("x")
    store = TableStore(blocker / "tables")
    record = _record()
    with pytest.raises(TableStoreError, match=f"cannot save the table of trajectory {ID}"):
        store.save(record)
    assert record.torque.size == 7000  # the caller's table is untouched


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes to read-only directories")
def test_read_only_directory_gives_a_clear_error(tmp_path):
    store = TableStore(tmp_path)
    store.save(_record(trial=2))
    tmp_path.chmod(0o500)
    try:
        with pytest.raises(TableStoreError, match="cannot save"):
            store.save(_record(trial=3))
    finally:
        tmp_path.chmod(0o700)
    _same(store.load_all()[0][ID], _record(trial=2))


def test_forget(tmp_path):
    store = TableStore(tmp_path)
    store.save(_record())
    assert store.forget(ID) is True
    assert store.forget(ID) is False
    assert store.load_all() == ({}, [])


def test_missing_directory_holds_no_tables(tmp_path):
    assert TableStore(tmp_path / "nowhere").load_all() == ({}, [])


@pytest.mark.parametrize(("field", "value"), [("trial", 0), ("delay", 1.5), ("sample_period", 0),
                                              ("law", ""), ("torque", []),
                                              ("torque", [0.0, math.inf]),
                                              ("history", [{"trial": 1}])])
def test_invalid_records_are_refused(field, value):
    kwargs = {"trajectory_id": ID, "trial": 2, "sample_period": 1e-3, "delay": 3, "law": "p",
              "torque": [0.0, 1.0], "history": []}
    kwargs[field] = value
    with pytest.raises(ValueError):
        TableRecord(**kwargs)


OTHER = "0123456789abcdef"


@pytest.mark.timeout(60)  # a FIFO opened for reading blocks until a writer comes: never here
def test_a_fifo_under_a_table_name_is_refused_at_once_and_the_others_load(tmp_path):
    store = TableStore(tmp_path)
    store.save(_record())
    os.mkfifo(tmp_path / f"{OTHER}.json")
    tables, problems = store.load_all()
    _same(tables[ID], _record())
    assert [(p.path.name, "a FIFO" in p.reason) for p in problems] == [(f"{OTHER}.json", True)]


def test_a_symbolic_link_under_a_table_name_is_not_followed(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    TableStore(outside).save(_record(trajectory_id=OTHER))  # a valid table, but elsewhere
    tables_dir = tmp_path / "tables"
    store = TableStore(tables_dir)
    store.save(_record())
    (tables_dir / f"{OTHER}.json").symlink_to(outside / f"{OTHER}.json")
    (tables_dir / "0000.json").symlink_to("/dev/zero")
    tables, problems = store.load_all()
    assert list(tables) == [ID]
    assert sorted((p.path.name, "symbolic link" in p.reason) for p in problems) == \
        [("0000.json", True), (f"{OTHER}.json", True)]


def test_a_table_file_over_the_size_bound_is_refused_before_it_is_read(tmp_path, monkeypatch):
    store = TableStore(tmp_path)
    store.save(_record(trajectory_id=OTHER, n=10))
    store.save(_record(n=7000))
    size = (tmp_path / f"{ID}.json").stat().st_size
    monkeypatch.setattr(table_store, "MAX_TABLE_BYTES", size - 1)
    tables, problems = store.load_all()
    assert list(tables) == [OTHER]
    assert [p.path.name for p in problems] == [f"{ID}.json"]
    assert f"{size} bytes, more than {size - 1}" in problems[0].reason


def test_a_store_directory_that_is_a_symbolic_link_is_neither_read_nor_written(tmp_path):
    # A robot joint's directory (table_dir/<joint>) pointing out of the table directory.
    outside = tmp_path / "outside"
    TableStore(outside).save(_record(trial=2))
    before = (outside / f"{ID}.json").read_bytes()
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "elbow").symlink_to(outside)
    store = TableStore(tmp_path / "tables" / "elbow")
    tables, problems = store.load_all()
    assert tables == {}
    assert [(p.path, "symbolic link" in p.reason) for p in problems] == [(store.directory, True)]
    with pytest.raises(TableStoreError, match="symbolic link"):
        store.save(_record(trial=3, scale=2.0))
    with pytest.raises(TableStoreError, match="symbolic link"):
        store.forget(ID)
    assert sorted(p.name for p in outside.iterdir()) == [f"{ID}.json"]
    assert (outside / f"{ID}.json").read_bytes() == before


def test_the_longest_id_makes_file_names_within_the_file_system_limit(tmp_path):
    store = TableStore(tmp_path)
    longest = "f" * 64
    store.save(_record(trajectory_id=longest))
    assert list(store.load_all()[0]) == [longest]
    assert os.pathconf(tmp_path, "PC_NAME_MAX") >= len(f".{longest}.01234567.tmp")
    with pytest.raises(ValueError, match=r"1-64 lower-case hex digits, got 'fff.*\(\d+ characters"):
        check_trajectory_id("f" * 100_000)
