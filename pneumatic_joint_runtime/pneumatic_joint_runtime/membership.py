"""Run membership: a per-stack secret key and a MAC on every stream message (ROS-free).

The stack's own processes are the members of a run: each reads the stack's key file and
signs every message it publishes on the stack's streams; each receiver verifies the MAC and
ignores (and counts) a message that fails it. A process without the key cannot command the
plant, feed the controller states, give it a table, teach the ILC a trial or appear in a
recorded run, even if it copies every field it reads (the ``source`` ids included).

The MAC is the last field of every stream message, ``uint8[16] mac``: over the message's CDR
bytes it is their last 16 bytes (a fixed array of bytes has neither length nor alignment) —
as sent: Fast DDS pads the payload it delivers to another process to a multiple of 4 bytes
with zeros, which the receiver allows for.
It is HMAC-SHA256, truncated to 16 bytes, over the bytes before it, keyed by the message
type's own key (HMAC of the stack key and the type's name): a message signed as one type does
not verify as another whose bytes it happens to parse as.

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
import hmac
import os
import secrets
import stat
import tempfile
from pathlib import Path

#: Bytes of the stack's secret key.
KEY_BYTES = 32
#: Bytes of the MAC at the end of every stream message.
MAC_BYTES = 16
#: The CDR encapsulation header every serialized message starts with.
CDR_HEADER_BYTES = 4
#: Zero bytes the middleware may append to a message (its payload padded to 4 bytes).
MAX_PADDING = 3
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
    """Signs and verifies the serialized messages of one message type.

    Args:
        key: The stack's key (``KEY_BYTES``).
        type_name: The message type's full name (``pneumatic_joint_msgs/msg/PlantState``).
    """

    def __init__(self, key: bytes, type_name: str) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"a key has {KEY_BYTES} bytes, got {len(key)}")
        self._key = hmac.digest(key, type_name.encode(), "sha256")

    def mac(self, content: bytes) -> bytes:
        """The MAC of ``content`` (the serialized message before its MAC)."""
        return hmac.digest(self._key, content, "sha256")[:MAC_BYTES]

    def sign(self, data: bytes) -> bytes:
        """``data`` (a serialized message, its MAC the last bytes) with its MAC filled in."""
        if len(data) < CDR_HEADER_BYTES + MAC_BYTES:
            raise ValueError(f"{len(data)} bytes: too short for a message with a MAC")
        content = data[:-MAC_BYTES]
        return content + self.mac(content)

    def verify(self, data: bytes) -> bool:
        """Whether ``data`` (a serialized message as received) carries its valid MAC.

        The MAC ends the message as sent; the middleware may pad what it delivers to a
        multiple of 4 bytes with up to ``MAX_PADDING`` zero bytes after it, so each such end is
        tried, the longest padding first (a MAC that ends in a zero byte is rare).
        """
        n = len(data)
        zeros = 0
        while zeros < MAX_PADDING and n - zeros > 0 and data[n - zeros - 1] == 0:
            zeros += 1
        for pad in range(zeros, -1, -1):
            end = n - pad
            if end < CDR_HEADER_BYTES + MAC_BYTES:
                continue
            if hmac.compare_digest(self.mac(data[:end - MAC_BYTES]), data[end - MAC_BYTES:end]):
                return True
        return False
