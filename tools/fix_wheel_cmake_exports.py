"""Repair the CMake exports of the ROS 2 message wheels inside this virtual environment.

The PyPI wheels' ``share/*/cmake/*rosidl_generator_pyExport.cmake`` files name the include
directories of the machine that built the wheels (``/opt/python/cp311-cp311/...`` for Python.h
and numpy). CMake refuses an exported target whose include directory does not exist, so building
any interface package that depends on those messages fails. This rewrites the paths to this
venv's own Python and numpy include directories. It edits files under ``sys.prefix`` only and is
idempotent (a second run finds nothing to change).
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

WHEEL_BUILDER_PREFIX = re.compile(r"/opt/python/cp\d+-cp\d+")


def _replacement_for(path_in_builder: str) -> str:
    if "numpy" in path_in_builder:
        return numpy.get_include()
    if "/include/python" in path_in_builder:
        return sysconfig.get_paths()["include"]
    raise ValueError(f"unexpected wheel-builder path {path_in_builder!r}")


def fix_exports(prefix: Path) -> list[Path]:
    """Rewrite the builder's include paths in every pyExport file below ``prefix``/share."""
    pattern = re.compile(WHEEL_BUILDER_PREFIX.pattern + r"[^;\"\s]*")
    changed = []
    for export in sorted(prefix.glob("share/*/cmake/*rosidl_generator_pyExport.cmake")):
        text = export.read_text()
        fixed = pattern.sub(lambda m: _replacement_for(m.group(0)), text)
        if fixed != text:
            export.write_text(fixed)
            changed.append(export)
    return changed


if __name__ == "__main__":
    venv = Path(sys.prefix)
    if venv == Path(sys.base_prefix):
        sys.exit("fix_wheel_cmake_exports: run this with the virtual environment's python")
    files = fix_exports(venv)
    if files:
        print(f"fixed the include paths of {len(files)} CMake export file(s) in {venv}")
