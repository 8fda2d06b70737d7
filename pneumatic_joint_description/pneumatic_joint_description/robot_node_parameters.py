"""What a node that serves a whole robot takes from the robot's description, not parameters.

A single-joint node (plant, controller, ILC) has parameters for its joint (``PER_JOINT``); the
node of the same role for a robot has ``robot`` in their place (the group ``robot_node`` of
``params/robot_parameters.yaml``, ``ROBOT_NODE_SCHEMA``), and reads them per joint from the
robot's description. ROS-free: the nodes' parameter modules build the schemas.
"""

from __future__ import annotations

#: The single-joint nodes' parameters that a robot's description gives per joint.
PER_JOINT = ("profile", "joint_name", "initial_angle_deg", "initial_pressure_1_pa",
             "initial_pressure_2_pa", "load_torque")
#: The schema file (package, path) of the group ``robot_node``: ``robot``, which robot.
ROBOT_NODE_SCHEMA = ("pneumatic_joint_description", "params/robot_parameters.yaml")
