"""Small file systems for the tests of a full disk: a tmpfs mounted for the test.

Mounting needs root (CAP_SYS_ADMIN) in the machine's mount namespace, as a loop-mounted image
would, so a loop mount is no way out where tmpfs is refused; those tests then fill a file up
to an ``RLIMIT_FSIZE`` instead (EFBIG), or skip.
"""

from __future__ import annotations

import contextlib
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest


@contextlib.contextmanager
def mounted_tmpfs(directory: Path, size_bytes: int) -> Iterator[Path]:
    """A tmpfs of ``size_bytes`` (rounded up to pages) mounted on ``directory`` (created)
    while the block runs; skips the test where it cannot be mounted, saying why."""
    directory.mkdir(parents=True, exist_ok=True)
    if shutil.which("mount") is None:
        pytest.skip("no mount command: cannot mount a small tmpfs to fill up")
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_bytes}", "tmpfs",
                             str(directory)], capture_output=True, text=True, check=False)
    if result.returncode:
        pytest.skip(f"cannot mount a small tmpfs to fill up (root only): "
                    f"{result.stderr.strip() or result.returncode}")
    try:
        yield directory
    finally:
        # Lazy: a test that failed with a file still open there leaves no mount behind.
        subprocess.run(["umount", "--lazy", str(directory)], check=True)
