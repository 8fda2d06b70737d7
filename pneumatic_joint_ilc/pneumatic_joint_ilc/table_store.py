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
system. Saving is atomic: the file is written under a temporary name in the same directory,
fsynced and renamed over the old one, so a crash leaves either the old or the new table.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT = "pneumatic_joint_ilc.table"
VERSION = 1
_ID = re.compile(r"[0-9a-f]{1,64}")
_SUFFIX = ".json"
_TEMP_SUFFIX = ".tmp"
_HISTORY_KEYS = ("trial", "e_max", "e_rms", "convergence_bound")


class TableStoreError(Exception):
    """The table directory or a table file cannot be written or read."""


def check_trajectory_id(trajectory_id: str) -> str:
    """Return ``trajectory_id`` if it is 1-64 lower-case hex digits, else raise ValueError."""
    if not (isinstance(trajectory_id, str) and _ID.fullmatch(trajectory_id)):
        raise ValueError(f"trajectory id must be 1-64 lower-case hex digits, "
                         f"got {trajectory_id!r}")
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
        directory: Table directory; created on the first save.
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)

    def path_of(self, trajectory_id: str) -> Path:
        """File of a trajectory's table (the id is validated)."""
        return self.directory / (check_trajectory_id(trajectory_id) + _SUFFIX)

    def save(self, record: TableRecord) -> Path:
        """Write ``record`` atomically, replacing the trajectory's previous table.

        Returns:
            The file written.

        Raises:
            TableStoreError: The directory or file cannot be written; nothing was replaced.
        """
        if not isinstance(record, TableRecord):
            raise TypeError(f"save takes a TableRecord, got {type(record).__name__}")
        target = self.path_of(record.trajectory_id)
        content = record.to_json().encode()
        temp = None
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            fd, temp = tempfile.mkstemp(dir=self.directory, prefix=f".{record.trajectory_id}.",
                                        suffix=_TEMP_SUFFIX)
            with os.fdopen(fd, "wb") as f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
            os.replace(temp, target)
            temp = None
            self._sync_directory()
        except OSError as exc:
            raise TableStoreError(f"cannot save the table of trajectory {record.trajectory_id} "
                                  f"in {self.directory}: {exc}") from exc
        finally:
            if temp is not None:
                # The save already failed; a temp file that cannot be removed is reported
                # (not loaded) by load_all.
                with contextlib.suppress(OSError):
                    os.unlink(temp)
        return target

    def _sync_directory(self) -> None:
        """Flush the directory with fsync so that the rename itself survives a power loss.

        Best effort: the new table is already in place, and some file systems refuse to
        fsync a directory; that must not turn a completed save into an error.
        """
        with contextlib.suppress(OSError):
            fd = os.open(self.directory, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)

    def load_all(self) -> tuple[dict[str, TableRecord], list[TableProblem]]:
        """Load every table in the directory.

        A file that cannot be read or parsed, or whose content names another trajectory than
        its file name, is reported in the problem list and left on disk; the others load.
        Leftover temporary files of an interrupted save are reported too. Other files are
        ignored. A missing directory means no tables.

        Returns:
            (tables by trajectory id, problems).

        Raises:
            TableStoreError: The directory exists but cannot be listed.
        """
        tables: dict[str, TableRecord] = {}
        problems: list[TableProblem] = []
        if not self.directory.exists():
            return tables, problems
        try:
            entries = sorted(self.directory.iterdir())
        except OSError as exc:
            raise TableStoreError(f"cannot list the table directory {self.directory}: "
                                  f"{exc}") from exc
        for path in entries:
            name = path.name
            if name.startswith(".") and name.endswith(_TEMP_SUFFIX):
                problems.append(TableProblem(path, "leftover temporary file of an "
                                             "interrupted save (ignored)"))
                continue
            stem = name[:-len(_SUFFIX)] if name.endswith(_SUFFIX) else None
            if stem is None or not _ID.fullmatch(stem):
                continue
            try:
                record = TableRecord.from_json(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, ValueError, TypeError) as exc:
                problems.append(TableProblem(path, f"cannot load: {exc}"))
                continue
            if record.trajectory_id != stem:
                problems.append(TableProblem(path, f"holds the table of trajectory "
                                             f"{record.trajectory_id}, not {stem}"))
                continue
            tables[stem] = record
        return tables, problems

    def forget(self, trajectory_id: str) -> bool:
        """Delete a trajectory's table file.

        Returns:
            True if there was one.

        Raises:
            ValueError: The id is not 1-64 lower-case hex digits.
            TableStoreError: The file exists but cannot be deleted.
        """
        path = self.path_of(trajectory_id)
        try:
            path.unlink()
        except FileNotFoundError:
            return False
        except OSError as exc:
            raise TableStoreError(f"cannot delete {path}: {exc}") from exc
        return True
