"""The per-joint configuration the bringup ships: controller gains and learning-law tuning.

The controller and the ILC know only their built-in defaults (those of the default joint). A
robot's own values live here, under ``config/``, the way a ros2_control robot's controller
parameters live in its bringup package: ``controller.yaml`` (gain overrides per joint profile),
``controller_paper.yaml`` (the paper-like PI loop) and ``learning.yaml`` (law tuning per joint
profile). The experiment, the suite and the stack hand them to the nodes; ``config/params/``
holds them as ROS parameter files per joint, rendered from them (``joint_params_files``).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from pneumatic_joint_control.joint_controller import ControllerGains, load_gains
from pneumatic_joint_runtime.package_files import package_directory

#: The gains file of the shipped loop, in ``config/``.
GAINS_FILE = "controller.yaml"
#: The learning-law tuning file, in ``config/``.
LEARNING_FILE = "learning.yaml"


def share_dir() -> Path:
    """The installed ``share/pneumatic_joint_bringup`` (or the source package's folder)."""
    return package_directory("pneumatic_joint_bringup")


def config_file(name: str) -> Path:
    """``name`` if it is an existing path, else the file of that name in ``config/``."""
    path = Path(name)
    return path if path.is_file() else share_dir() / "config" / name


def joint_gains(profile_name: str, gains_file: str | None = None,
                overrides: dict | None = None) -> ControllerGains:
    """The gains of joint ``profile_name`` from ``gains_file``, then ``overrides`` applied.

    ``gains_file`` is a path or a name in ``config/`` (None: :data:`GAINS_FILE`); its per-profile
    overrides apply first, then ``overrides``.

    Raises:
        GainsError: unreadable file, unknown keys or invalid values.
    """
    gains = load_gains(config_file(gains_file or GAINS_FILE), profile_name)
    return ControllerGains.from_dict({**asdict(gains), **(overrides or {})})


def learning_file() -> Path:
    """The shipped learning-law tuning file."""
    return config_file(LEARNING_FILE)
