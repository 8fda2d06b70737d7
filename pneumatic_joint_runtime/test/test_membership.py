"""The stack's key file and the MAC of its stream messages (on message objects, no rclpy)."""

import copy
import multiprocessing
import os
import stat

import pytest

from pneumatic_joint_msgs.msg import LoopTiming, PlantState, ValveCommand
from pneumatic_joint_runtime.membership import (
    KEY_BYTES,
    MAC_BYTES,
    KeyFileError,
    Signer,
    create_key_file,
    default_key_file,
    load_or_create_key,
    new_key_file,
    read_key_file,
)


def plant_state() -> PlantState:
    state = PlantState(source=3, step=7, epoch=2, controller=9, name=["joint"], angle=[0.25],
                       velocity=[-1.5], pressure_1=[4e5], pressure_2=[3e5], command_age=1,
                       timing_mode=1)
    state.header.frame_id = "default_joint"
    state.header.stamp.sec, state.header.stamp.nanosec = 12, 345
    return state


def test_a_signed_message_verifies_and_an_unsigned_one_does_not(tmp_path):
    signer = Signer(create_key_file(tmp_path / "k"), PlantState)
    state = plant_state()
    assert not signer.verify(state)  # the MAC zeroed
    assert signer.sign(state) is state and state.mac.tobytes() != bytes(MAC_BYTES)
    assert signer.verify(state)
    assert signer.verify(copy.deepcopy(state))


@pytest.mark.parametrize("change", [
    lambda m: setattr(m, "source", 4), lambda m: setattr(m, "step", 8),
    lambda m: setattr(m, "epoch", 3), lambda m: setattr(m, "controller", 0),
    lambda m: setattr(m, "angle", [0.25000000000000006]),
    lambda m: setattr(m, "velocity", [1.5]), lambda m: setattr(m, "pressure_1", [4.1e5]),
    lambda m: setattr(m, "pressure_2", [0.0]), lambda m: setattr(m, "name", ["join"]),
    lambda m: setattr(m, "angle", [0.25, 0.0]),
    lambda m: setattr(m, "command_age", 0), lambda m: setattr(m, "timing_mode", 0),
    lambda m: setattr(m.header, "frame_id", "default_join"),
    lambda m: setattr(m.header.stamp, "sec", 13), lambda m: setattr(m.header.stamp, "nanosec", 0),
    lambda m: m.mac.__setitem__(0, m.mac[0] ^ 1),
])
def test_any_changed_field_fails_the_mac(tmp_path, change):
    signer = Signer(create_key_file(tmp_path / "k"), PlantState)
    state = signer.sign(plant_state())
    change(state)
    assert not signer.verify(state)


class TwinState(PlantState):
    """PlantState's fields under another type's name."""


def test_another_key_or_another_type_does_not_verify(tmp_path):
    key = create_key_file(tmp_path / "k")
    command = Signer(key, ValveCommand).sign(ValveCommand(step=5, source=2, mass_flow_1=[1e-4],
                                                          mass_flow_2=[0.0]))
    assert not Signer(create_key_file(tmp_path / "other"), ValveCommand).verify(command)
    assert Signer(read_key_file(tmp_path / "k"), ValveCommand).verify(command)
    # The same field values under another type's key do not verify.
    signer = Signer(key, PlantState)
    state = signer.sign(plant_state())
    twin = TwinState(source=3, step=7, epoch=2, controller=9, name=["joint"], angle=[0.25],
                     velocity=[-1.5], pressure_1=[4e5], pressure_2=[3e5], command_age=1,
                     timing_mode=1)
    twin.header = state.header
    twin.mac = state.mac
    assert not Signer(key, TwinState).verify(twin)


def test_a_key_of_the_wrong_size_or_a_type_without_a_mac_is_refused():
    with pytest.raises(ValueError, match=f"{KEY_BYTES} bytes"):
        Signer(b"short", PlantState)
    with pytest.raises(ValueError, match="no uint8\\[16\\] mac field"):
        Signer(bytes(KEY_BYTES), LoopTiming)


def test_a_new_key_file_is_its_owners_only_and_whole(tmp_path):
    path = tmp_path / "dir" / "stack.key"
    key = create_key_file(path)
    info = path.stat()
    assert stat.S_IMODE(info.st_mode) == 0o600 and info.st_size == KEY_BYTES
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert read_key_file(path) == key
    assert [p.name for p in path.parent.iterdir()] == ["stack.key"]  # no temporary left


def test_an_existing_key_file_is_never_replaced(tmp_path):
    path = tmp_path / "stack.key"
    key = create_key_file(path)
    with pytest.raises(FileExistsError):
        create_key_file(path)
    assert load_or_create_key(path) == key
    assert [p.name for p in tmp_path.iterdir()] == ["stack.key"]


def test_load_or_create_creates_a_missing_key_file(tmp_path):
    path = tmp_path / "a" / "b.key"
    key = load_or_create_key(path)
    assert read_key_file(path) == key


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660, 0o644, 0o700])
def test_a_key_file_open_to_others_is_refused_with_the_reason(tmp_path, mode):
    path = tmp_path / "stack.key"
    create_key_file(path)
    path.chmod(mode)
    if not mode & 0o077:
        assert len(read_key_file(path)) == KEY_BYTES  # 0700: still the owner's only
        return
    with pytest.raises(KeyFileError, match=f"mode {mode:04o}.*chmod 600"):
        read_key_file(path)
    with pytest.raises(KeyFileError):
        load_or_create_key(path)  # refused, not replaced


def test_a_key_file_of_the_wrong_size_is_refused(tmp_path):
    path = tmp_path / "stack.key"
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.write(fd, b"x" * (KEY_BYTES - 1))
    os.close(fd)
    with pytest.raises(KeyFileError, match=f"{KEY_BYTES - 1} bytes, a key has {KEY_BYTES}"):
        read_key_file(path)


def test_a_key_file_that_is_not_a_regular_file_is_refused(tmp_path):
    directory = tmp_path / "stack.key"
    directory.mkdir(mode=0o700)
    with pytest.raises(KeyFileError, match="not a regular file"):
        read_key_file(directory)
    fifo = tmp_path / "fifo.key"
    os.mkfifo(fifo, 0o600)
    with pytest.raises(KeyFileError, match="not a regular file"):
        read_key_file(fifo)
    target = tmp_path / "real.key"
    create_key_file(target)
    link = tmp_path / "link.key"
    link.symlink_to(target)
    with pytest.raises(KeyFileError, match="not a link"):
        read_key_file(link)


def test_a_missing_key_file_is_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_key_file(tmp_path / "none.key")


def _load(path, queue):
    queue.put(load_or_create_key(path))


def test_processes_racing_to_create_the_key_file_all_read_one_key(tmp_path):
    path = tmp_path / "race" / "stack.key"
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    processes = [context.Process(target=_load, args=(path, queue)) for _ in range(8)]
    for process in processes:
        process.start()
    keys = [queue.get(timeout=30) for _ in processes]
    for process in processes:
        process.join(timeout=30)
        assert process.exitcode == 0
    assert len(set(keys)) == 1 and keys[0] == read_key_file(path)
    assert [p.name for p in path.parent.iterdir()] == ["stack.key"]


def test_new_key_files_of_stacks_sharing_a_directory_differ(tmp_path):
    first, second = new_key_file(tmp_path), new_key_file(tmp_path)
    assert first != second and read_key_file(first) != read_key_file(second)


def test_the_default_key_file_is_under_ros_home(monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    assert default_key_file() == tmp_path / "pneumatic_joint" / "stack.key"
    monkeypatch.delenv("ROS_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert default_key_file() == tmp_path / ".ros" / "pneumatic_joint" / "stack.key"
