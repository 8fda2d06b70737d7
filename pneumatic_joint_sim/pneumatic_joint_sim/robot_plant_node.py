"""ROS 2 robot plant node: every joint of a robot in one process, one exchange per step.

The plant node (``plant_node``) for a robot: a thin adapter around :class:`Plant`, run
by the same timing drivers. Publishes ``robot_state`` (RobotState: every joint, in the robot
description's order), ``joint_states`` (sensor_msgs/JointState with the description's joint
names, decimated), ``/diagnostics`` and, in lockstep, ``/clock``; subscribes
``robot_valve_command`` (RobotValveCommand). Service ``~/reset``. Parameters: the plant's
(``plant_parameters``) with ``robot`` for the per-joint ones (the profiles, the loads and the
joint names come from the robot's description; every joint starts at 0 rad).
"""

from __future__ import annotations

import sys

from sensor_msgs.msg import JointState

from pneumatic_joint_description.robot import load_robot
from pneumatic_joint_msgs.msg import RobotState, RobotValveCommand
from pneumatic_joint_runtime.node_main import run_node
from pneumatic_joint_sim.plant_node import PlantNode
from pneumatic_joint_sim.plant_parameters import robot_plant_parameters
from pneumatic_joint_sim.sensor_noise import NoiseLevels
from pneumatic_joint_sim.simulator import Plant


class RobotPlantNode(PlantNode):
    STATE, COMMAND = RobotState, RobotValveCommand
    STATE_TOPIC, COMMAND_TOPIC = "robot_state", "robot_valve_command"

    def __init__(self) -> None:
        super().__init__("robot_plant", robot_plant_parameters())

    def _build_simulator(self, p, noise: NoiseLevels) -> str:
        robot = load_robot(p.robot)
        self.sim = Plant(robot, dt=self.dt, noise=noise, seed=p.seed,
                              friction=p.friction)
        self.robot, self.hardware_id = robot, robot.name
        self.friction = any(joint.profile.friction.enabled for joint in self.sim.joints)
        self.names = robot.joint_names
        self._v_spec = [joint.profile.v_spec for joint in robot.joints]
        self._zero = [(0.0, 0.0)] * len(robot.joints)
        return f"'{robot.name}' ({len(robot.joints)} joints)"

    def update(self, command: RobotValveCommand | None) -> None:
        n = len(self.names)
        if command is None or len(command.mass_flow_1) != n or len(command.mass_flow_2) != n:
            if command is not None:  # a command of another size is not one for this robot
                self.get_logger().warning(
                    f"a valve command without a flow of every joint at step {self.step}: the "
                    "step is done with the valves closed", throttle_duration_sec=5.0)
            self.sim.advance(self._zero)
            return
        self.sim.advance(list(zip(command.mass_flow_1, command.mass_flow_2, strict=True)))

    def publish(self, stamp, command_age: int) -> None:
        angle, velocity, p1, p2 = (list(column) for column in zip(*self.sim.measure(),
                                                                   strict=True))
        k = self.step
        msg = self._state_msg  # refilled every step (see PlantNode)
        msg.step, msg.epoch, msg.controller = k, self.epoch, self.followed_controller()
        msg.name, msg.angle, msg.velocity = self.names, angle, velocity
        msg.pressure_1, msg.pressure_2, msg.command_age = p1, p2, command_age
        msg.header.stamp = stamp
        msg.header.frame_id = self.robot.name
        self.state_pub.publish(msg)
        if k % self.decimation == 0:
            js = JointState(name=self.names, position=angle, velocity=velocity,
                            effort=[v * (a - b) for v, a, b in zip(self._v_spec, p1, p2,
                                                                    strict=True)])
            js.header.stamp = stamp
            js.header.frame_id = self.robot.name
            self.joint_pub.publish(js)


def main(args=None) -> int:
    return run_node(RobotPlantNode, "robot_plant", args)


if __name__ == "__main__":
    sys.exit(main())
