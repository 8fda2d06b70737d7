"""ROS parameter files, one per joint profile, rendered from the bringup's per-joint configuration.

    python -m pneumatic_joint_bringup.joint_params_files [--output-dir DIR]

``config/params/<profile>.yaml`` is for ``--params-file``: it sets, for every node of the
joint's stack (``/**``), the joint ``profile``, the gains of the shipped loop for that joint
(``config/controller.yaml`` with its overrides for the profile: the gain parameters of the
controller and of the ILC) and the ILC's ``learning_file`` (``config/learning.yaml``, the
per-joint law tuning). The per-joint values stay in those two files, which the offline
experiment, the suite and the node stacks read too; the parameter files are derived from them,
and a unit test checks that the committed ones are what this renders.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from pneumatic_joint_bringup.joint_config import GAINS_FILE, LEARNING_FILE, joint_gains
from pneumatic_joint_control.gain_parameters import gain_values
from pneumatic_joint_description.profile import load_profile, profile_directory
from pneumatic_joint_runtime.package_files import PACKAGE_SCHEME

#: Where the files go in the bringup package, and the default output of the command.
PARAMS_DIR = Path("config") / "params"
DEFAULT_OUTPUT_DIR = Path("pneumatic_joint_bringup") / PARAMS_DIR
LEARNING_FILE_URL = f"{PACKAGE_SCHEME}pneumatic_joint_bringup/config/{LEARNING_FILE}"


def joint_profiles() -> list[str]:
    """The names of the installed joint profiles."""
    return sorted(load_profile(path.stem).name for path in profile_directory().glob("*.yaml"))


def render(profile_name: str) -> str:
    """The parameter file of joint ``profile_name``."""
    parameters = {"profile": profile_name, **gain_values(joint_gains(profile_name)),
                  "learning_file": LEARNING_FILE_URL}
    header = (f"# ROS parameters of the {profile_name} joint's nodes (--params-file): its "
              f"profile, its gains\n# (config/{GAINS_FILE}) and its learning-law tuning "
              f"(config/{LEARNING_FILE}). Rendered from those\n# files by `python -m "
              "pneumatic_joint_bringup.joint_params_files`: edit them, not this file.\n")
    return header + yaml.safe_dump({"/**": {"ros__parameters": parameters}}, sort_keys=False)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="joint_params_files",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--output-dir", type=Path, default=DEFAULT_OUTPUT_DIR,
                        help=f"directory of the files (default {DEFAULT_OUTPUT_DIR})")
    args = parser.parse_args(argv)
    args.output_dir.mkdir(parents=True, exist_ok=True)
    for name in joint_profiles():
        path = args.output_dir / f"{name}.yaml"
        path.write_text(render(name))
        print(f"parameter file: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
