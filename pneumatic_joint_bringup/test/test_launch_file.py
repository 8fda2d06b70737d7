"""The launch file for full installs builds the stack module's nodes from its arguments.

``launch`` is not on PyPI, so here the node list is checked through the launch file's own
:func:`nodes_for`; building the LaunchDescription itself is skipped unless launch is installed.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import GAINS_FILE, config_file, learning_file
from pneumatic_joint_bringup.live_view import HOST, default_port
from pneumatic_joint_bringup.stack_nodes import stack_nodes

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "pneumatic_joint_bringup" / "launch" / \
    "joint_stack.launch.py"


def launch_module():
    spec = importlib.util.spec_from_file_location("joint_stack_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def defaults(module, **changes) -> dict[str, str]:
    return {**{name: default for name, (default, _) in module.ARGUMENTS.items()}, **changes}


def test_the_launch_file_loads_without_launch_and_has_the_documented_arguments():
    before = set(sys.modules)
    module = launch_module()
    assert not {m for m in set(sys.modules) - before if m.split(".")[0] in ("launch",
                                                                           "launch_ros")}
    assert {"mode", "law", "namespace", "record", "profile", "table_dir", "live_view"} <= set(
        module.ARGUMENTS)


def test_the_default_nodes_are_the_stack_modules_nodes():
    module = launch_module()
    nodes = module.nodes_for(defaults(module))
    assert [n.executable for n in nodes] == ["plant", "controller", "ilc"]
    assert nodes == stack_nodes(ExperimentConfig(mode="lockstep"), config_file(GAINS_FILE),
                                learning_file())
    ilc = nodes[2].parameters
    assert ilc["law"] == "feedback" and ilc["disturbance_ratio"] == 0.0
    assert ilc["gains_file"] == nodes[1].parameters["gains_file"]  # the same loop


def test_arguments_reach_the_nodes(tmp_path):
    module = launch_module()
    nodes = module.nodes_for(defaults(module, mode="realtime", law="p", profile="hand_axis",
                                      record=str(tmp_path / "bag"),
                                      table_dir=str(tmp_path / "tables")))
    by_name = {n.executable: n.parameters for n in nodes}
    assert nodes[0].executable == "recorder"  # first: it sees the run from its first message
    assert by_name["recorder"]["output"] == str(tmp_path / "bag")
    assert by_name["plant"]["mode"] == by_name["controller"]["mode"] == "realtime"
    assert "disturbance_ratio" not in by_name["ilc"]  # realtime keeps the disturbed-trial rule
    assert by_name["ilc"]["law"] == "p" and by_name["ilc"]["profile"] == "hand_axis"
    assert by_name["ilc"]["table_dir"] == str(tmp_path / "tables")
    with pytest.raises(ValueError, match="mode"):
        module.nodes_for(defaults(module, mode="fast"))


def test_live_view_adds_the_foxglove_bridge_on_its_default_port():
    module = launch_module()
    nodes = module.nodes_for(defaults(module, live_view="true"))
    assert [n.executable for n in nodes] == ["plant", "controller", "ilc", "live_view"]
    bridge = nodes[-1]
    assert bridge.package == "pneumatic_joint_bringup" and bridge.parameters == {}
    assert bridge.niceness > 0  # off the loop's critical path
    assert f"ws://{HOST}:{default_port()}" in module.ARGUMENTS["live_view"][1]
    assert nodes == stack_nodes(ExperimentConfig(mode="lockstep"), config_file(GAINS_FILE),
                                learning_file(), live_view=True)


def test_the_launch_description_declares_the_arguments():
    pytest.importorskip("launch", reason="launch is not on PyPI; a full ROS 2 install has it")
    pytest.importorskip("launch_ros")
    description = launch_module().generate_launch_description()
    declared = {a.name for a in description.get_launch_arguments()}
    assert declared == set(launch_module().ARGUMENTS)


def test_a_robot_launches_the_same_nodes_for_all_its_joints():
    module = launch_module()
    nodes = module.nodes_for(defaults(module, robot="cobot6"))
    assert [n.executable for n in nodes] == ["plant", "controller", "ilc"]
    assert all(n.parameters["robot"] == "cobot6" and "profile" not in n.parameters
               for n in nodes)
