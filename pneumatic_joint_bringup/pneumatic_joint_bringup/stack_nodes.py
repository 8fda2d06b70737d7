"""The nodes of one joint stack and their parameters, as data, from one function.

The stack module starts them as processes, the launch file on a full ROS 2 install.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from pneumatic_joint_bringup.experiment_config import ExperimentConfig

# The recorder, the ILC and the live view are off the lockstep loop's critical path (plant <->
# controller; the ILC computes between trials, when the loop waits for it anyway): where the
# cores are fewer than the processes, a lower CPU priority keeps them from taking the loop's.
# The recorder's and the ILC's queues hold 10 s of samples; the live view may lose some.
OFF_PATH_NICENESS = 5


@dataclass(frozen=True)
class NodeSpec:
    """One node of a stack.

    Attributes:
        package: Its package.
        executable: Its executable in the package (also the node's name).
        parameters: Its ROS parameters (name -> value).
        niceness: CPU niceness of its process (0: normal priority).
    """

    package: str
    executable: str
    parameters: dict = field(default_factory=dict)
    niceness: int = 0


def stack_nodes(config: ExperimentConfig, gains_file: Path | str, learning_file: Path | str,
                table_dir: Path | None = None, bag: Path | None = None,
                bag_topics: list[str] | None = None, ilc: bool = True,
                controller_params: dict | None = None,
                live_view: bool = False, key_file: Path | None = None,
                authenticate: bool = True) -> list[NodeSpec]:
    """The nodes that run ``config`` (lockstep unless ``config.mode`` is realtime).

    The recorder (when ``bag`` is given) comes first so that it sees every message of the run.

    Args:
        config: The experiment (joint profile, law, noise, friction, seed, trial protocol).
        gains_file: Controller gains file for the controller and the ILC's model of its loop.
        learning_file: Learning-law tuning file of the ILC.
        table_dir: Directory of the ILC's persisted tables; None: the ILC's default.
        bag: Bag directory of the recorder; None: no recorder.
        bag_topics: Topics the recorder records; None: its default set.
        ilc: Whether the stack has an ILC.
        controller_params: Further controller parameters (they win).
        live_view: Whether the stack has the Foxglove bridge (``live_view``, on its default
            port).
        key_file: The stack's key file, for every node on its streams (``membership``); None:
            the nodes' default (``$ROS_HOME/pneumatic_joint/stack.key``).
        authenticate: False: no MAC is sent or checked (benchmarks, trusted single-user
            setups).
    """
    member = ({} if key_file is None else {"key_file": str(key_file)}) | (
        {} if authenticate else {"authenticate": False})
    mode = "realtime" if config.mode == "realtime" else "lockstep"
    # A robot's joints (profiles, loads) are its description's; one joint is its profile's.
    joint = {"robot": config.robot} if config.robot else {"profile": config.profile}
    nodes = []
    if bag is not None:
        params = {"output": str(bag), **member}
        if bag_topics:
            params["topics"] = "[" + ",".join(bag_topics) + "]"
        nodes.append(NodeSpec("pneumatic_joint_recorder", "recorder", params,
                              OFF_PATH_NICENESS))
    rate_hz = 1.0 / config.dt
    plant = {"mode": mode, **joint, "rate_hz": rate_hz, **member,
             "friction": config.friction, "noise": config.noise, "seed": config.seed}
    if config.noise:
        noise = config.noise_levels
        plant.update(noise_angle_std_deg=noise.angle_std * 180.0 / math.pi,
                     noise_pressure_std_pa=noise.pressure_std,
                     noise_velocity_std=noise.velocity_std)
    nodes.append(NodeSpec("pneumatic_joint_sim", "plant", plant))
    controller = {"mode": mode, **joint, "rate_hz": rate_hz, **member,
                  "rest_time": config.rest_time, "return_hold": config.return_hold,
                  "gains_file": str(gains_file)}
    if config.watchdog_timeout is not None:
        controller["watchdog_timeout"] = config.watchdog_timeout
    nodes.append(NodeSpec("pneumatic_joint_control", "controller",
                          {**controller, **(controller_params or {})}))
    if ilc:
        # The ILC's model is of the loop the controller runs.
        params = {**joint, "rate_hz": rate_hz, "law": config.law, **member,
                  **config.law_params,
                  "gains_file": str(gains_file), "learning_file": str(learning_file)}
        if mode == "lockstep":
            # Deterministic: a trial skipped as disturbed would rerun bit for bit.
            params["disturbance_ratio"] = 0.0
        if table_dir is not None:
            params["table_dir"] = str(table_dir)
        nodes.append(NodeSpec("pneumatic_joint_ilc", "ilc", params, OFF_PATH_NICENESS))
    if live_view:
        nodes.append(NodeSpec("pneumatic_joint_bringup", "live_view", {}, OFF_PATH_NICENESS))
    return nodes
