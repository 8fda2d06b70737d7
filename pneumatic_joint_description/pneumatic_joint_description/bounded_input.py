"""Bounded input: the stack's one YAML loader, bounded file reads and bounded echoes.

Every YAML file and text the stack reads (joint profiles, robot descriptions, gains, law
tuning, parameter schemas, suites, trajectory files and the ``definition`` of a run request)
goes through :func:`load_yaml` or :func:`read_yaml_file`, which

- refuse a text longer than ``MAX_YAML_BYTES`` before parsing it (a pure-Python parse of
  that bound takes well under a second);
- refuse aliases and anchors: a few hundred bytes of nested aliases expand into gigabytes
  once a value is copied, compared or printed (a "billion laughs" document), and no file of
  the stack needs them;
- refuse nesting deeper than ``MAX_YAML_DEPTH`` (the composer recurses per level);
- build plain data only (``yaml.SafeLoader``'s types).

:func:`read_regular_file` reads a regular file of bounded size without blocking: a FIFO, a
device or a directory under a file's name is refused, never waited on or read forever.
:func:`shortened` is what a service answer, a log line or an error message echoes of a text
that came from outside. ROS-free.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import AliasEvent, CollectionStartEvent
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

try:
    from yaml.cyaml import CParser
except ImportError:  # PyYAML built without libyaml
    CParser = None


class _PyParser(Reader, Scanner, Parser):
    """PyYAML's pure-Python reader, scanner and parser (what SafeLoader parses with)."""

    def __init__(self, stream) -> None:
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)


#: The parser: libyaml's (C, about 5x faster) when PyYAML has it; the composer is this module's.
_Parser = CParser or _PyParser

#: Longest YAML text or file, bytes (UTF-8). The stack's own files are a few KB; a trajectory
#: file of this size has ~5,000 waypoint segments.
MAX_YAML_BYTES = 256 * 1024
#: Deepest nesting of mappings and sequences in a YAML text (the stack's files nest < 10).
MAX_YAML_DEPTH = 32
#: Longest text an answer, a log line or an error message echoes of an input, characters.
MAX_ECHO = 1000


class InputError(ValueError):
    """An input refused before any work.

    Too large, not a regular file, or YAML that the stack does not read (aliases, anchors,
    too deep).
    """


def shortened(text: object, limit: int = MAX_ECHO) -> str:
    """``text`` (``str()`` of it) cut to ``limit`` characters, saying how long it was."""
    text = text if isinstance(text, str) else str(text)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


class _BoundedComposer(Composer):
    """A composer that refuses aliases, anchors and deep nesting (``MAX_YAML_DEPTH``)."""

    def __init__(self) -> None:
        super().__init__()
        self._depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, AliasEvent) or event.anchor is not None:
            mark = event.start_mark
            raise InputError(f"{'an alias' if isinstance(event, AliasEvent) else 'an anchor'} "
                             f"({shortened(event.anchor, 40)}) at line {mark.line + 1}, column "
                             f"{mark.column + 1}: aliases and anchors are not read")
        if not isinstance(event, CollectionStartEvent):
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            mark = event.start_mark
            raise InputError(f"nesting deeper than {MAX_YAML_DEPTH} levels at line "
                             f"{mark.line + 1}, column {mark.column + 1}")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _Loader(_BoundedComposer, _Parser, SafeConstructor, Resolver):
    """``yaml.SafeLoader``'s types, parsed by ``_Parser``, composed by ``_BoundedComposer``."""

    def __init__(self, stream) -> None:
        _Parser.__init__(self, stream)
        _BoundedComposer.__init__(self)
        SafeConstructor.__init__(self)
        Resolver.__init__(self)


def _size_problem(size: int, what: str) -> str | None:
    if size > MAX_YAML_BYTES:
        return f"{what} has {size} bytes, more than the {MAX_YAML_BYTES} a YAML input may have"
    return None


def load_yaml(text: str | bytes, what: str = "the YAML text"):
    """The data of a YAML document, its size and form bounded (module docstring).

    Args:
        text: The document (a ``str``, or UTF-8 ``bytes``).
        what: What it is, for the errors ("trajectory definition", a file's path).

    Raises:
        InputError: too long, not UTF-8, not valid YAML, or YAML with aliases, anchors or
            nesting deeper than ``MAX_YAML_DEPTH``; the message names ``what``.
    """
    # A str has at least as many UTF-8 bytes as characters: the cheap check first.
    problem = _size_problem(len(text), what) or (
        _size_problem(len(text.encode()), what) if isinstance(text, str) else None)
    if problem is not None:
        raise InputError(problem)
    loader = None
    try:
        loader = _Loader(text)
        return loader.get_single_data()
    except InputError as exc:
        raise InputError(f"{what}: {exc}") from None
    except (yaml.YAMLError, ValueError) as exc:
        # ValueError: not UTF-8, or an integer of more digits than Python converts.
        raise InputError(f"{what} is not valid YAML: {shortened(exc, 1000)}") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_regular_file(path: str | os.PathLike, limit: int, *, follow_symlinks: bool = True,
                      dir_fd: int | None = None) -> bytes:
    """The contents of the regular file at ``path``, at most ``limit`` bytes.

    The file is opened without blocking (a FIFO opens at once) and its type is checked on the
    open descriptor, so a FIFO, a device, a socket or a directory is refused, never waited on
    or read without end; the size is checked before reading.

    Args:
        path: The file.
        limit: Largest size, bytes.
        follow_symlinks: False: a symbolic link at ``path`` is refused too.
        dir_fd: A directory's descriptor that a relative ``path`` is in (``os.open``'s).

    Raises:
        InputError: not a regular file, a symbolic link (``follow_symlinks`` False), or larger
            than ``limit``.
        OSError: the file cannot be opened or read (FileNotFoundError: there is none).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | (0 if follow_symlinks else os.O_NOFOLLOW)
    try:
        fd = os.open(path, flags, dir_fd=dir_fd)
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow_symlinks:
            raise InputError(f"{path} is a symbolic link, not a regular file") from None
        raise
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{path} is not a regular file ({_kind(info.st_mode)})")
        if info.st_size > limit:
            raise InputError(f"{path} has {info.st_size} bytes, more than {limit}")
        chunks, size = [], 0
        while size <= limit and (chunk := os.read(fd, limit + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:  # it grew while being read
        raise InputError(f"{path} has more than {limit} bytes")
    return data


def _kind(mode: int) -> str:
    for test, kind in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return f"mode {stat.S_IFMT(mode):o}"


def read_yaml_file(path: str | os.PathLike):
    """The data of a YAML file, read as :func:`load_yaml` reads a text.

    The file must be a regular file of at most ``MAX_YAML_BYTES``.

    Raises:
        InputError: the file or its YAML is refused; the message names the file.
        OSError: the file cannot be opened or read (FileNotFoundError: there is none).
    """
    return load_yaml(read_regular_file(path, MAX_YAML_BYTES), str(Path(path)))
