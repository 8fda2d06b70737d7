"""ROS 2 plant node: a thin adapter around :class:`Plant`, run by a timing driver.

It simulates every joint of a robot (``robot``: a description, whose joints start at 0 rad
with their links' loads, or one joint of the per-joint parameters) in one process, one
exchange per step. Publishes ``plant_state`` (PlantState: every joint, in the robot's order),
``joint_states`` (sensor_msgs/JointState with the joints' names, decimated),
``/diagnostics`` (the stepping: missed and late commands) and, in lockstep, ``/clock``;
subscribes ``valve_command`` (ValveCommand: every joint's flows). All names are relative, so
``--ros-args -r __ns:=/wrist`` moves a whole joint stack under its own prefix (``/clock`` is
global by nature: one lockstep plant per domain owns simulated time). Service ``~/reset``
(std_srvs/Trigger): the joints back to their initial state, a new ``epoch`` in the states (a
controller ends the run in progress). Each state names the controller whose commands the
plant follows (``controller``), so that another controller refuses to run. The streams are
signed and verified with the stack's key (``member_topics``). Parameters:
``plant_parameters`` (docs/parameters.md).

The node implements the plant's step once
(:class:`~pneumatic_joint_runtime.stepped_system.SteppedPlant`: a command in, the next state
out); the ``mode`` parameter picks the driver that runs it:

- ``lockstep`` (``LockstepPlantDriver``): the plant owns simulated time. It publishes the state
  of step k, waits for the command answering step k, then integrates to k+1. Until a
  controller is connected it only repeats the current state; a connected controller that stays
  silent for ``command_timeout`` seconds (wall time) gets the step done with the valves closed.
- ``realtime`` (``RealtimePlantDriver``): a 1 kHz wall-clock loop sets the pace of the stack,
  like the cycle of a synchronous fieldbus; step n -> n+1 is integrated with the command that
  answers the state of step n + 1 - ``command_delay_steps`` (a late one is replaced by the
  newest older command and counted). No command for ``command_timeout``: valves closed. Loop
  timing is published on ``loop_timing``.

A lifecycle node: configure loads the robot and builds the simulator, activate starts the
driver, deactivate stops it (the joint holds its state).
"""

from __future__ import annotations

import math
import secrets
import sys

from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pneumatic_joint_description.profile import ProfileError
from pneumatic_joint_description.robot_node_parameters import node_robot
from pneumatic_joint_msgs.msg import LoopTiming, PlantState, ValveCommand
from pneumatic_joint_runtime import lockstep_driver, realtime_driver
from pneumatic_joint_runtime.diagnostics import Diagnostics
from pneumatic_joint_runtime.lockstep_driver import LockstepPlantDriver
from pneumatic_joint_runtime.managed_node import ManagedNode
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.node_main import run_node
from pneumatic_joint_runtime.realtime_driver import RealtimePlantDriver
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.topic_qos import SERVICE_QOS, STREAM_PUBLISHER_QOS
from pneumatic_joint_sim.plant_parameters import plant_parameters
from pneumatic_joint_sim.sensor_noise import NoiseLevels
from pneumatic_joint_sim.simulator import Plant

#: The default of ``command_timeout`` (its value 0), by mode, s.
DEFAULT_COMMAND_TIMEOUT = {"lockstep": lockstep_driver.DEFAULT_INPUT_TIMEOUT,
                           "realtime": realtime_driver.DEFAULT_INPUT_TIMEOUT}


class PlantNode(ManagedNode):
    CONFIG_ERRORS = (ProfileError, ValueError)

    def __init__(self) -> None:
        super().__init__("plant")
        self.param_listener = declare_parameters(self, plant_parameters())
        self.mode = self.param_listener.params.mode
        self._timing_mode = (PlantState.TIMING_LOCKSTEP if self.mode == "lockstep"
                             else PlantState.TIMING_REALTIME)
        self.driver = None

    # --- lifecycle ---------------------------------------------------------------------------
    def configure(self) -> None:
        p = self.param_listener.params
        noise = NoiseLevels()
        if p.noise:
            noise = NoiseLevels(angle_std=math.radians(p.noise_angle_std_deg),
                                velocity_std=p.noise_velocity_std,
                                pressure_std=p.noise_pressure_std_pa)
        self.dt = 1.0 / p.rate_hz
        what = self._build_simulator(p, noise)
        self.decimation = p.joint_state_decimation
        # This plant's id in its states: a controller follows one source (message_source).
        self.source = secrets.randbits(64)
        # Steps (and sim time) keep counting across a reset, so /clock never runs backwards;
        # the epoch counts the resets, so that a controller sees one.
        self._step_offset = 0
        self.epoch = 0
        # The stream messages carry the stack's MAC (member_topics).
        self.membership = StackMembership.of_parameters(p, self.get_logger())
        self.state_pub = self.membership.publisher(self, PlantState, "plant_state",
                                                   STREAM_PUBLISHER_QOS)
        # One state message, refilled every step: rclpy copies it on publish, and building
        # a message costs more than the step's physics.
        self._state_msg = PlantState(source=self.source, timing_mode=self._timing_mode,
                                     name=self.names)
        self._state_msg.header.frame_id = self.hardware_id
        self.joint_pub = self.create_publisher(JointState, "joint_states", STREAM_PUBLISHER_QOS)
        if self.mode == "lockstep":
            self.driver = LockstepPlantDriver(
                self, self, ValveCommand, "valve_command", self.state_pub, self.dt,
                self._command_timeout, p.clock_decimation)
        else:
            self.driver = RealtimePlantDriver(
                self, self, ValveCommand, "valve_command", self.dt, self._command_timeout,
                p.command_delay_steps, p.realtime_priority, p.timing_report_period,
                LoopTiming)
        self.create_service(Trigger, "~/reset", self._on_reset, qos_profile=SERVICE_QOS)
        diagnostics = Diagnostics(self, self.hardware_id)
        diagnostics.add("stepping", self.driver.status)
        diagnostics.add("membership", self.membership.status)
        self.get_logger().info(
            f"plant {what} in {self.mode} mode at {p.rate_hz:.0f} Hz, "
            f"friction {'on' if self.friction else 'off'}, "
            f"noise {'on' if p.noise else 'off'}")

    def _build_simulator(self, p, noise: NoiseLevels) -> str:
        """Build ``sim``, ``names`` and ``hardware_id``; say what it simulates.

        Sets ``friction`` too: whether a simulated joint has friction. The one joint of an
        empty ``robot`` starts where the per-joint parameters say; a robot's joints at 0 rad.
        """
        robot = node_robot(p)
        initial = {} if p.robot else {
            "initial_angles": [math.radians(p.initial_angle_deg)],
            "initial_pressures": [(p.initial_pressure_1_pa or None,
                                   p.initial_pressure_2_pa or None)]}
        # The plant the offline path steps too.
        self.sim = Plant(robot, dt=self.dt, noise=noise, seed=p.seed, friction=p.friction,
                         **initial)
        self.names = robot.joint_names
        self.hardware_id = robot.name if p.robot else p.joint_name
        self.friction = any(joint.profile.friction.enabled for joint in self.sim.joints)
        self._v_spec = [joint.profile.v_spec for joint in robot.joints]
        self._closed = [(0.0, 0.0)] * len(robot.joints)
        # An external load on the one joint of an empty robot (a parameter, settable at run
        # time); a robot's joints carry their links' loads.
        self._external_load = not p.robot
        if not p.robot:
            return f"'{robot.joints[0].profile.name}'"
        return f"'{robot.name}' ({len(robot.joints)} joints)"

    def activate(self) -> None:
        self.driver.start()

    def deactivate(self) -> None:
        self.driver.stop()
        self.get_logger().info(self.driver.summary())

    def cleanup(self) -> None:
        self.driver = None

    # --- the plant's step (SteppedPlant) -------------------------------------------------------
    @property
    def step(self) -> int:
        return self._step_offset + self.sim.step_index

    def update(self, command: ValveCommand | None) -> None:
        n = len(self.names)
        if command is None or len(command.mass_flow_1) != n or len(command.mass_flow_2) != n:
            if command is not None:  # a command of another size is not one for this robot
                self.get_logger().warning(
                    f"a valve command without a flow of every joint at step {self.step}: the "
                    "step is done with the valves closed", throttle_duration_sec=5.0)
            flows = self._closed
        else:
            flows = list(zip(command.mass_flow_1, command.mass_flow_2, strict=True))
        self.sim.advance(flows, (self.param_listener.params.load_torque,)
                         if self._external_load else None)

    def publish(self, stamp, command_age: int) -> None:
        angle, velocity, p1, p2 = (list(column) for column in zip(*self.sim.measure(),
                                                                   strict=True))
        k = self.step
        msg = self._state_msg
        msg.step, msg.epoch, msg.controller = k, self.epoch, self.followed_controller()
        msg.angle, msg.velocity, msg.pressure_1, msg.pressure_2 = angle, velocity, p1, p2
        msg.command_age = command_age
        msg.header.stamp = stamp
        self.state_pub.publish(msg)
        if k % self.decimation == 0:
            js = JointState(name=self.names, position=angle, velocity=velocity,
                            effort=[v * (a - b) for v, a, b in zip(self._v_spec, p1, p2,
                                                                    strict=True)])
            js.header.stamp = stamp
            js.header.frame_id = self.hardware_id
            self.joint_pub.publish(js)

    def restart(self, first_step: int) -> None:
        self.sim.reset()
        self._step_offset = first_step
        self.epoch += 1  # a controller in a run sees the reset and ends the run
        self.get_logger().debug(f"reset: the initial state is step {first_step}, epoch "
                                f"{self.epoch}")

    def followed_controller(self) -> int:
        """The source of the controller whose commands are followed (0: none yet)."""
        source = self.driver.sources.source
        return 0 if source is None else source

    def _command_timeout(self) -> float:
        # Read every step: the typed parameters' attribute, not get_parameter (a lookup).
        return (self.param_listener.params.command_timeout
                or DEFAULT_COMMAND_TIMEOUT[self.mode])

    # --- services ----------------------------------------------------------------------------
    def _on_reset(self, _request, response: Trigger.Response) -> Trigger.Response:
        self.driver.restart()
        response.success = True
        response.message = "joints returned to their initial state"
        self.get_logger().info(response.message)
        return response


def main(args=None) -> int:
    return run_node(PlantNode, "plant", args)


if __name__ == "__main__":
    sys.exit(main())
