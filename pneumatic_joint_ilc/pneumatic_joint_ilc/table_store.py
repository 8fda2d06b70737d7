"""Persistence of learned feedforward tables, one file per trajectory.

Format: one JSON file ``<trajectory_id>.json`` per table (UTF-8), chosen over .npz because it
can be read and diffed by hand and by any tool; Python's float repr makes the float64 values
round-trip exactly. Layout::

    {"format": "pneumatic_joint_ilc.table", "version": 1,
     "trajectory_id": "3fa2...", "trial": 12, "sample_period": 0.001, "delay": 30,
     "law": "p", "torque": [0.0, 0.0012, ...],
     "history": [{"trial": 1, "e_max": 0.029, "e_rms": 0.008,
                  "convergence_bound": 0.99}, ...]}

NaN in the history (e.g. a bound that was not computed) is written as ``null``.

The store derives file names from the trajectory id, which must be lower-case hex of 1 to 64
digits; anything else (a path, a message string) is refused before it can reach the file
system; an id of 64 digits makes a file name of 69 bytes (78 for the temporary file), well
within a file system's 255. Saving is atomic: the file is written under a temporary name in
the same directory, fsynced and renamed over the old one, so a crash leaves either the old or
the new table.

Only regular files directly in the store's directory are read or written, and the directory
itself must be a real directory, not a symbolic link (a robot's joint directories are inside
the table directory, created by the store): every file is opened relative to the directory's
descriptor without following a link, a read never blocks (a FIFO under a table's name is
refused at once) and is bounded (``MAX_TABLE_BYTES``). What is refused is a ``TableProblem``
of ``load_all``, or a ``TableStoreError`` of a save, never a crash.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import secrets
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pneumatic_joint_control.trajectory import MAX_SAMPLES
from pneumatic_joint_description.bounded_input import read_regular_file, shortened

FORMAT = "pneumatic_joint_ilc.table"
VERSION = 1
_ID = re.compile(r"[0-9a-f]{1,64}")
_SUFFIX = ".json"
_TEMP_SUFFIX = ".tmp"
_HISTORY_KEYS = ("trial", "e_max", "e_rms", "convergence_bound")
#: Largest table file read, bytes: a table of ``MAX_SAMPLES`` values written by repr (at most
#: 25 bytes each) and a history of some 100,000 trials.
MAX_TABLE_BYTES = 25 * MAX_SAMPLES + 10_000_000


class TableStoreError(Exception):
    """The table directory or a table file cannot be written or read."""


def check_trajectory_id(trajectory_id: str) -> str:
    """Return ``trajectory_id`` if it is 1-64 lower-case hex digits, else raise ValueError."""
    if not (isinstance(trajectory_id, str) and _ID.fullmatch(trajectory_id)):
        raise ValueError(f"trajectory id must be 1-64 lower-case hex digits, "
                         f"got {shortened(repr(trajectory_id), 80)}")
    return trajectory_id


def _history_entry(entry: dict) -> dict:
    if not isinstance(entry, dict) or set(entry) != set(_HISTORY_KEYS):
        raise ValueError(f"a history entry needs exactly the keys {list(_HISTORY_KEYS)}, "
                         f"got {entry!r}")
    trial = entry["trial"]
    if isinstance(trial, bool) or not isinstance(trial, (int, np.integer)) or trial < 0:
        raise ValueError(f"history trial must be an integer >= 0, got {trial!r}")
    out = {"trial": int(trial)}
    for key in _HISTORY_KEYS[1:]:
        value = entry[key]
        if value is None:
            value = math.nan
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                             np.floating)):
            raise ValueError(f"history {key} must be a number, got {value!r}")
        out[key] = float(value)
    return out


@dataclass(frozen=True, eq=False)
class TableRecord:
    """A learned table and how it came about.

    Attributes:
        trajectory_id: The trajectory the table belongs to (1-64 lower-case hex digits).
        trial: The trial the table is for (the next trial to run), >= 1.
        sample_period: s.
        delay: ILC delay v used, samples.
        law: Name of the learning law that produced it.
        torque: τ_ILC[k], N m, shape (N,), read-only float64 copy.
        history: One dict per learned trial: trial, e_max (rad), e_rms (rad),
            convergence_bound (NaN if unknown).
    """

    trajectory_id: str
    trial: int
    sample_period: float
    delay: int
    law: str
    torque: np.ndarray
    history: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        check_trajectory_id(self.trajectory_id)
        for key, minimum in (("trial", 1), ("delay", 0)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or value < minimum:
                raise ValueError(f"{key} must be an integer >= {minimum}, got {value!r}")
            object.__setattr__(self, key, int(value))
        period = self.sample_period
        if isinstance(period, bool) or not isinstance(period, (int, float, np.floating)) \
                or not (math.isfinite(period) and period > 0):
            raise ValueError(f"sample_period must be a number > 0, got {period!r}")
        object.__setattr__(self, "sample_period", float(period))
        if not isinstance(self.law, str) or not self.law:
            raise ValueError(f"law must be a non-empty string, got {self.law!r}")
        torque = np.array(self.torque, dtype=float)
        if torque.ndim != 1 or torque.size == 0 or not np.all(np.isfinite(torque)):
            raise ValueError("torque must be a non-empty 1-D array of finite values")
        torque.setflags(write=False)
        object.__setattr__(self, "torque", torque)
        if not isinstance(self.history, (list, tuple)):
            raise ValueError("history must be a list of dicts")
        object.__setattr__(self, "history", [_history_entry(h) for h in self.history])

    def to_json(self) -> str:
        """The file content (see the module docstring)."""
        history = [{k: (None if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in h.items()} for h in self.history]
        return json.dumps({
            "format": FORMAT, "version": VERSION, "trajectory_id": self.trajectory_id,
            "trial": self.trial, "sample_period": self.sample_period, "delay": self.delay,
            "law": self.law, "torque": self.torque.tolist(), "history": history,
        }, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> TableRecord:
        """Parse file content; ValueError on anything malformed."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"not valid JSON: {exc}") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"not a table file (format is not {FORMAT!r})")
        if data.get("version") != VERSION:
            raise ValueError(f"unsupported table file version {data.get('version')!r}")
        keys = ("trajectory_id", "trial", "sample_period", "delay", "law", "torque", "history")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ValueError(f"missing key(s) {missing}")
        if not isinstance(data["torque"], list) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in data["torque"]):
            raise ValueError("torque must be a list of numbers")
        return cls(**{k: data[k] for k in keys})


@dataclass(frozen=True)
class TableProblem:
    """A file in the table directory that could not be loaded (it is left in place)."""

    path: Path
    reason: str

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


class TableStore:
    """Tables on disk, one JSON file per trajectory id, in ``directory``.

    The store holds no tables itself: the caller keeps the current ones in memory, and a
    failed save (``TableStoreError``) leaves them untouched.

    Args:
        directory: Table directory; created on the first save. It must be a real directory,
            not a symbolic link (the module docstring).
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)

    def path_of(self, trajectory_id: str) -> Path:
        """File of a trajectory's table (the id is validated)."""
        return self.directory / (check_trajectory_id(trajectory_id) + _SUFFIX)

    def _open_directory(self, create: bool) -> int | None:
        """A descriptor of the store's directory (the caller closes it).

        Args:
            create: Create the directory (and its parents) if there is none.

        Returns:
            The descriptor, or None: there is no directory (``create`` False).

        Raises:
            TableStoreError: the directory is a symbolic link or no directory, or cannot be
                created or opened.
        """
        try:
            if create:
                self.directory.parent.mkdir(parents=True, exist_ok=True)
                with contextlib.suppress(FileExistsError):
                    os.mkdir(self.directory)  # never through a link: mkdir does not follow one
            return os.open(self.directory, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW
                           | os.O_CLOEXEC)
        except FileNotFoundError as exc:
            if create:
                raise TableStoreError(f"cannot create the table directory {self.directory}: "
                                      f"{exc}") from exc
            return None
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                raise TableStoreError(
                    f"{self.directory} is a symbolic link or no directory: tables are read and "
                    "written only in a real directory") from None
            raise TableStoreError(f"cannot open the table directory {self.directory}: "
                                  f"{exc}") from exc

    def save(self, record: TableRecord) -> Path:
        """Write ``record`` atomically, replacing the trajectory's previous table.

        Returns:
            The file written.

        Raises:
            TableStoreError: The directory or file cannot be written, or the directory is a
                symbolic link; nothing was replaced.
        """
        if not isinstance(record, TableRecord):
            raise TypeError(f"save takes a TableRecord, got {type(record).__name__}")
        target = self.path_of(record.trajectory_id)
        content = record.to_json().encode()
        try:
            directory = self._open_directory(create=True)
        except TableStoreError as exc:
            raise TableStoreError(f"cannot save the table of trajectory {record.trajectory_id}: "
                                  f"{exc}") from None
        temp = None
        try:
            temp = f".{record.trajectory_id}.{secrets.token_hex(4)}{_TEMP_SUFFIX}"
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW
                         | os.O_CLOEXEC, 0o600, dir_fd=directory)
            with os.fdopen(fd, "wb") as f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
            os.replace(temp, target.name, src_dir_fd=directory, dst_dir_fd=directory)
            temp = None
            # Flush the directory so that the rename itself survives a power loss. Best
            # effort: some file systems refuse to fsync a directory, and the new table is in
            # place already.
            with contextlib.suppress(OSError):
                os.fsync(directory)
        except OSError as exc:
            raise TableStoreError(f"cannot save the table of trajectory {record.trajectory_id} "
                                  f"in {self.directory}: {exc}") from exc
        finally:
            if temp is not None:
                # The save already failed; a temp file that cannot be removed is reported
                # (not loaded) by load_all.
                with contextlib.suppress(OSError):
                    os.unlink(temp, dir_fd=directory)
            os.close(directory)
        return target

    def load_all(self) -> tuple[dict[str, TableRecord], list[TableProblem]]:
        """Load every table in the directory.

        A file that cannot be read or parsed, is no regular file (a symbolic link, a FIFO, a
        device), is larger than ``MAX_TABLE_BYTES``, or whose content names another trajectory
        than its file name, is reported in the problem list and left on disk; the others load.
        Leftover temporary files of an interrupted save are reported too, and so is a
        directory that is a symbolic link (nothing is read through it). Other files are
        ignored. A missing directory means no tables.

        Returns:
            (tables by trajectory id, problems).

        Raises:
            TableStoreError: The directory exists but cannot be listed.
        """
        tables: dict[str, TableRecord] = {}
        problems: list[TableProblem] = []
        try:
            directory = self._open_directory(create=False)
        except TableStoreError as exc:
            return tables, [TableProblem(self.directory, f"not loaded: {exc}")]
        if directory is None:
            return tables, problems
        try:
            try:
                names = sorted(os.listdir(directory))
            except OSError as exc:
                raise TableStoreError(f"cannot list the table directory {self.directory}: "
                                      f"{exc}") from exc
            for name in names:
                path = self.directory / name
                if name.startswith(".") and name.endswith(_TEMP_SUFFIX):
                    problems.append(TableProblem(path, "leftover temporary file of an "
                                                 "interrupted save (ignored)"))
                    continue
                stem = name[:-len(_SUFFIX)] if name.endswith(_SUFFIX) else None
                if stem is None or not _ID.fullmatch(stem):
                    continue
                try:
                    text = read_regular_file(name, MAX_TABLE_BYTES, follow_symlinks=False,
                                             dir_fd=directory).decode("utf-8")
                    record = TableRecord.from_json(text)
                except (OSError, ValueError, TypeError) as exc:
                    # ValueError: also a refused file (InputError) and one that is not UTF-8.
                    problems.append(TableProblem(path, f"cannot load: {exc}"))
                    continue
                if record.trajectory_id != stem:
                    problems.append(TableProblem(path, f"holds the table of trajectory "
                                                 f"{record.trajectory_id}, not {stem}"))
                    continue
                tables[stem] = record
        finally:
            os.close(directory)
        return tables, problems

    def forget(self, trajectory_id: str) -> bool:
        """Delete a trajectory's table file.

        Returns:
            True if there was one.

        Raises:
            ValueError: The id is not 1-64 lower-case hex digits.
            TableStoreError: The file exists but cannot be deleted, or the directory is a
                symbolic link.
        """
        path = self.path_of(trajectory_id)
        directory = self._open_directory(create=False)
        if directory is None:
            return False
        try:
            os.unlink(path.name, dir_fd=directory)
        except FileNotFoundError:
            return False
        except OSError as exc:
            raise TableStoreError(f"cannot delete {path}: {exc}") from exc
        finally:
            os.close(directory)
        return True
