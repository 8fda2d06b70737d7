"""The robot benchmarks' node pair, plant + controller serving a robot, and their robots.

The pair (the ``plant`` and ``controller`` nodes with their ``robot`` parameter set) serves
every joint of a robot in one process each, with one message exchange a step (``plant_state``
and ``valve_command``, one array element a joint); it is a robot's joint stack without its ILC,
driven by the joint stack's client for a robot (``StackClient``).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import yaml

from bench.machine import ProcessCpu
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack


def robot_file(joints: int, directory: Path, profile: str = "default_joint") -> Path:
    """A robot of ``joints`` joints ``j1``, ``j2``, … of ``profile`` without loads, as a file.

    Such a robot's joints are what a single-joint stack of that profile runs, so that a robot
    and as many joint stacks compare alike.

    Returns:
        The robot YAML file, written to ``directory``.
    """
    path = Path(directory) / f"bench_robot_{joints}.yaml"
    path.write_text(yaml.safe_dump({
        "name": f"bench_robot_{joints}",
        "joints": [{"name": f"j{i + 1}", "profile": profile} for i in range(joints)]},
        sort_keys=False))
    return path


def robot_stack(robot: str | Path, mode: str, log_dir: Path,
                rest_time: float | None = None) -> JointStack:
    """The plant and the controller (no ILC) serving every joint of ``robot``, started.

    Args:
        robot: The robot's name (``cobot6``) or the path of its YAML file.
        mode: ``lockstep`` or ``realtime``.
        log_dir: Where the processes' output goes.
        rest_time: The controller's rest before a trial, s; None: the default.
    """
    config = ExperimentConfig(mode=mode, robot=str(robot))
    if rest_time is not None:
        config = replace(config, rest_time=rest_time)
    return JointStack(config, log_dir, ilc=False)


def process_cpu(stack: JointStack) -> ProcessCpu:
    """The CPU shares of ``stack``'s node processes from now on (by executable name)."""
    return ProcessCpu({p.name: p.pid for p in stack.processes})
