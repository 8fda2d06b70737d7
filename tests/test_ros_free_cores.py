"""The tests of the ROS-free cores import no ROS: the joint description, the plant model, the
controllers and the learning laws are plain Python, testable without a ROS installation."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Packages whose tests exercise ROS-free cores only (their nodes are tested in integration).
ROS_FREE = ("pneumatic_joint_description", "pneumatic_joint_sim", "pneumatic_joint_control",
            "pneumatic_joint_ilc")
#: What a ROS-free test must not load (ament_index_python, a plain file lookup that finds the
#: installed profiles and configuration, is allowed).
ROS_MODULES = ("rclpy", "rosidl_runtime_py", "pneumatic_joint_msgs")

CHILD = """
import importlib.util, sys
sys.path[:0] = {paths!r}
for path in {files!r}:
    spec = importlib.util.spec_from_file_location(path.rsplit("/", 1)[-1][:-3], path)
    spec.loader.exec_module(importlib.util.module_from_spec(spec))
print(sorted({{m.split(".")[0] for m in sys.modules}} & set({ros!r})))
"""


@pytest.mark.parametrize("package", ROS_FREE)
def test_the_tests_of_a_ros_free_package_import_no_ros(package):
    files = sorted(str(p) for p in (ROOT / package / "test").glob("test_*.py"))
    assert files, f"{package} has no tests"
    paths = [str(ROOT / p) for p in ("pneumatic_joint_description", "pneumatic_joint_sim",
                                     "pneumatic_joint_control", "pneumatic_joint_ilc",
                                     "pneumatic_joint_bringup")]
    # A bare interpreter: no ROS environment on sys.path beyond what the tests import.
    done = subprocess.run([sys.executable, "-c", CHILD.format(paths=paths, files=files,
                                                               ros=ROS_MODULES)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]", f"{package}'s tests load {done.stdout.strip()}"
