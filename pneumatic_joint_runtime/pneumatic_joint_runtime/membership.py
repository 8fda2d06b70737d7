"""Run membership: a per-stack secret key and a MAC on every stream message (ROS-free).

The stack's own processes are the members of a run: each reads the stack's key file and
signs every message it publishes on the stack's streams; each receiver verifies the MAC and
ignores (and counts) a message that fails it. A process without the key cannot command the
plant, feed the controller states, give it a table, teach the ILC a trial or appear in a
recorded run, even if it copies every field it reads (the ``source`` ids included).

The MAC is the last field of every stream message, ``uint8[16] mac``: keyed BLAKE2b
(``hashlib.blake2b``, 16 bytes) over the canonical encoding of every other field of the
message (``field_encoding``), keyed by the message type's own key (keyed BLAKE2b of the type's
name under the stack key): a message signed as one type does not verify as another. It is
computed on the message objects: a publisher fills it in before rclpy serializes the message,
a receiver checks it on the message rclpy took, so the stream stays on rclpy's typed path (a
MAC over the serialized bytes costs a serialization per publish and a deserialization per
take in Python, several times the MAC).

What it does not do: it authenticates, it does not encrypt (every member and every reader of
the domain sees the values), and it does not make a message fresh. A non-member can replay a
member's message verbatim; the receivers' own rules (the source followed, the step a command
answers, the trajectory id, trial and length a table must have, the plant's epoch) bound what
a replay can do. Every member holds the same key: a member is trusted as a member, and which
member drives is decided by the ``source`` ids (``message_source``).

The key file: ``KEY_BYTES`` random bytes, a regular file of its owner, mode 0600. It is
created whole before it is visible (written to a temporary file in the same directory, then
linked to its name, which fails if the name exists), so a process that races another to
create it reads either nothing or the whole key. A key file that is not a regular file, is
readable or writable by group or others, belongs to another user or has the wrong size is
refused with the reason.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import os
import secrets
import stat
import tempfile
from pathlib import Path

from pneumatic_joint_runtime.field_encoding import field_encoder

#: Bytes of the stack's secret key.
KEY_BYTES = 32
#: Bytes of the MAC, the last field of every stream message.
MAC_BYTES = 16
#: The key file of a stack started by hand, under ``$ROS_HOME`` (default ``~/.ros``).
DEFAULT_KEY_FILE = Path("pneumatic_joint") / "stack.key"


class KeyFileError(ValueError):
    """A key file that cannot be used (the reason is the message)."""


def default_key_file() -> Path:
    """``$ROS_HOME/pneumatic_joint/stack.key`` (``~/.ros`` when ROS_HOME is unset)."""
    ros_home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(ros_home) / DEFAULT_KEY_FILE


def create_key_file(path: Path | str) -> bytes:
    """Create the key file ``path`` with a new random key; its directory if need be (0700).

    Raises:
        FileExistsError: ``path`` exists (nothing is changed).
        KeyFileError: It cannot be written.
    """
    path = Path(path)
    key = secrets.token_bytes(KEY_BYTES)
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)  # mode 0600
    except OSError as exc:
        raise KeyFileError(f"cannot create the key file {path}: {exc}") from exc
    try:
        with os.fdopen(fd, "wb") as file:
            file.write(key)
            file.flush()
            os.fsync(file.fileno())
        os.link(temporary, path)  # atomic, and refused when the name exists
    except FileExistsError:
        raise
    except OSError as exc:
        raise KeyFileError(f"cannot create the key file {path}: {exc}") from exc
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
    return key


def read_key_file(path: Path | str) -> bytes:
    """The key of the key file ``path``, after checking what it is.

    Raises:
        FileNotFoundError: It does not exist.
        KeyFileError: It is not a regular file, is open to group or others, is another
            user's, has the wrong size, or cannot be read.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        raise
    except OSError as exc:  # ELOOP: a symbolic link
        raise KeyFileError(f"key file {path}: cannot open it ({exc.strerror}; a key file "
                           "is a regular file, not a link)") from exc
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise KeyFileError(f"key file {path} is not a regular file")
    with os.fdopen(fd, "rb") as file:
        if info.st_mode & 0o077:
            raise KeyFileError(f"key file {path} has mode {stat.S_IMODE(info.st_mode):04o}: "
                               "it must be readable by its owner only (chmod 600)")
        if info.st_uid != os.geteuid():
            raise KeyFileError(f"key file {path} belongs to user {info.st_uid}, not to this "
                               f"process's user {os.geteuid()}")
        if info.st_size != KEY_BYTES:
            raise KeyFileError(f"key file {path} has {info.st_size} bytes, a key has "
                               f"{KEY_BYTES}")
        key = file.read(KEY_BYTES + 1)
    if len(key) != KEY_BYTES:
        raise KeyFileError(f"key file {path}: read {len(key)} bytes, a key has {KEY_BYTES}")
    return key


def load_or_create_key(path: Path | str) -> bytes:
    """The key of ``path``, created first if it does not exist (by whichever process wins)."""
    try:
        return read_key_file(path)
    except FileNotFoundError:
        pass
    try:
        return create_key_file(path)
    except FileExistsError:  # another member created it meanwhile: it is whole
        return read_key_file(path)


def new_key_file(directory: Path | str, prefix: str = "stack") -> Path:
    """A new key file with a new key in ``directory``, under a name no other stack has."""
    while True:
        path = Path(directory) / f"{prefix}_{secrets.token_hex(4)}.key"
        try:
            create_key_file(path)
        except FileExistsError:
            continue
        return path


class Signer:
    """Signs and verifies the messages of one message type (its ``mac`` field).

    Args:
        key: The stack's key (``KEY_BYTES``).
        msg_type: The generated message class; it has a ``uint8[16] mac`` field.

    Raises:
        ValueError: A key of the wrong size, or a type without a ``mac`` field.
    """

    def __init__(self, key: bytes, msg_type) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"a key has {KEY_BYTES} bytes, got {len(key)}")
        if msg_type.get_fields_and_field_types().get("mac") != f"uint8[{MAC_BYTES}]":
            raise ValueError(f"{msg_type.__name__} has no uint8[{MAC_BYTES}] mac field")
        self._key = hashlib.blake2b(type_name(msg_type).encode(), key=key).digest()
        self._encode = field_encoder(msg_type, skip=("mac",))

    def mac(self, msg) -> bytes:
        """The MAC of ``msg``'s fields but ``mac``."""
        return hashlib.blake2b(self._encode(msg), key=self._key, digest_size=MAC_BYTES).digest()

    def sign(self, msg):
        """``msg`` with its ``mac`` filled in (in place)."""
        memoryview(msg.mac)[:] = self.mac(msg)  # into the array: no array of the MAC built
        return msg

    def verify(self, msg) -> bool:
        """Whether ``msg`` carries the valid MAC of its other fields."""
        return hmac.compare_digest(self.mac(msg), msg.mac.tobytes())


def type_name(msg_type) -> str:
    """``package/msg/Name`` of a message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"
