r"""Launch one joint stack on a full ROS 2 install: plant, controller, ILC, optionally recorder.

``robot:=cobot6`` launches a robot's stack instead: the same nodes serve all its joints.

``record:=DIR`` adds the recorder, ``live_view:=true`` the Foxglove bridge. The nodes and their
parameters are those the stack module starts as processes (``pneumatic_joint_bringup.stack_nodes``).

    ros2 launch pneumatic_joint_bringup joint_stack.launch.py mode:=lockstep law:=feedback \
        profile:=default_joint namespace:=/wrist record:=runs/bag table_dir:=runs/tables

``launch`` is imported only inside :func:`generate_launch_description`, so that the node list
(:func:`nodes_for`) can be built, and tested, where launch is not installed.
"""

from __future__ import annotations

from pathlib import Path

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import GAINS_FILE, config_file, learning_file
from pneumatic_joint_bringup.stack_nodes import NodeSpec, stack_nodes
from pneumatic_joint_ilc.law_config import DEFAULT_LAW

#: The launch arguments: name -> (default, description).
ARGUMENTS = {
    "mode": ("lockstep", "Timing mode: lockstep (the plant owns time) or realtime (1 kHz)."),
    "law": (DEFAULT_LAW, "Learning law of the ILC (feedback, p, pd, norm_optimal)."),
    "profile": ("default_joint", "Joint profile (a name in pneumatic_joint_description)."),
    "robot": ("", "A robot (cobot6, or a robot file): the nodes serve all its joints; "
              "profile is then unused. Empty: the one joint of profile."),
    "namespace": ("", "Namespace of the whole stack (empty: the root)."),
    "record": ("", "Bag directory of the recorder (empty: no recorder)."),
    "table_dir": ("", "Directory of the ILC's persisted tables (empty: the ILC's default)."),
    "live_view": ("false", "true: the Foxglove bridge too (ws://127.0.0.1:8765)."),
}


def nodes_for(values: dict[str, str]) -> list[NodeSpec]:
    """The stack's nodes for the launch arguments ``values`` (name -> text)."""
    config = ExperimentConfig(mode=values["mode"], law=values["law"], profile=values["profile"],
                              robot=values["robot"] or None)
    return stack_nodes(config, config_file(GAINS_FILE), learning_file(),
                       table_dir=Path(values["table_dir"]) if values["table_dir"] else None,
                       bag=Path(values["record"]) if values["record"] else None,
                       live_view=values["live_view"].lower() == "true")


def generate_launch_description():
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    def nodes(context):
        values = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
        namespace = values["namespace"] or None
        # /clock is global by nature; a namespaced lockstep stack keeps its time to itself.
        remaps = [("/clock", f"{namespace.rstrip('/')}/clock")] if namespace else []
        return [Node(package=n.package, executable=n.executable, name=n.executable,
                     namespace=namespace, parameters=[n.parameters], remappings=remaps,
                     prefix=f"nice -n {n.niceness}" if n.niceness else None, output="screen")
                for n in nodes_for(values)]

    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, (default, description) in ARGUMENTS.items()]
        + [OpaqueFunction(function=nodes)])
