"""ROS 2 plant node: a thin adapter around :class:`PlantSimulator`.

Publishes ``plant_state`` (PlantState), ``joint_states`` (sensor_msgs/JointState, decimated) and,
in lockstep, ``/clock``; subscribes ``valve_command`` (ValveCommand). All names are relative, so
``--ros-args -r __ns:=/wrist`` moves a whole joint stack under its own prefix (``/clock`` is
global by nature: one lockstep plant per domain owns simulated time). Parameters:
``plant_parameters`` (docs/parameters.md).

Modes:
- ``lockstep``: the plant owns simulated time. It publishes the state of step k, waits for the
  command answering step k, then integrates to k+1. Until a controller is connected it only
  repeats the current state; a connected controller that stays silent for ``command_timeout``
  seconds (wall time) gets the step done with the valves closed, counted and logged. The
  commands are taken by a thread of their own (``message_loop``), not by the executor.
- ``realtime``: a 1 kHz wall-clock loop (``realtime_loop``) sets the pace of the stack, like
  the cycle of a synchronous fieldbus. Each cycle it takes the commands that arrived (itself,
  not through the executor), integrates step n -> n+1 with the command that answers the state
  of step n + 1 - ``command_delay_steps`` and publishes the state of n+1. A command that has
  not arrived in time is replaced by the newest older one and counted late, so the loop's
  delay is the same for every step and a trial repeats as long as the commands keep their
  deadline (with a delay of 1 the integration is that of lockstep). No command for
  ``command_timeout`` means valves closed. Loop timing is published on ``loop_timing``.
"""

from __future__ import annotations

import math
import sys
import threading
import time

from builtin_interfaces.msg import Time
from rclpy.clock import Clock as NodeClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pneumatic_joint_description.profile import ProfileError, load_profile
from pneumatic_joint_msgs.msg import LoopTiming, PlantState, ValveCommand
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.node_main import run_node
from pneumatic_joint_runtime.realtime_loop import (
    RealtimeLoop,
    loop_subscription,
    loop_timing_message,
    make_process_realtime,
    take_all,
)
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.topic_qos import STREAM_PUBLISHER_QOS, STREAM_SUBSCRIPTION_QOS
from pneumatic_joint_sim.command_buffer import CommandBuffer
from pneumatic_joint_sim.plant_parameters import plant_parameters
from pneumatic_joint_sim.sensor_noise import NoiseLevels
from pneumatic_joint_sim.simulator import PlantSimulator

LOCKSTEP_REPEAT_PERIOD = 0.05  # s wall: how often a stalled lockstep plant repeats its state

# Defaults of command_timeout, s. Lockstep is generous: the controller may hold a step for a few
# seconds while it waits for the ILC's table of the next trial.
DEFAULT_COMMAND_TIMEOUT = {"realtime": 0.02, "lockstep": 10.0}


def _stamp(seconds: float) -> Time:
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=round((seconds - sec) * 1e9) % 1_000_000_000)


class PlantNode(Node):
    def __init__(self) -> None:
        super().__init__("plant")
        p = declare_parameters(self, plant_parameters())
        profile = load_profile(p["profile"])
        if not p["friction"]:
            profile = profile.without_friction()
        noise = NoiseLevels()
        if p["noise"]:
            noise = NoiseLevels(angle_std=math.radians(p["noise_angle_std_deg"]),
                                velocity_std=p["noise_velocity_std"],
                                pressure_std=p["noise_pressure_std_pa"])
        self.dt = 1.0 / p["rate_hz"]
        self.mode = p["mode"]
        self.sim = PlantSimulator(
            profile, dt=self.dt, noise=noise, seed=p["seed"],
            initial_angle=math.radians(p["initial_angle_deg"]),
            initial_p1=p["initial_pressure_1_pa"] or None,
            initial_p2=p["initial_pressure_2_pa"] or None)
        self.profile = profile
        self.decimation = p["joint_state_decimation"]
        self.joint_name = p["joint_name"]
        self.clock_decimation = p["clock_decimation"]
        self.missed_commands = 0  # lockstep: steps done with the valves closed
        self._lock = threading.Lock()  # the loop thread and the executor share the sim
        if self.mode == "realtime":
            self.commands = CommandBuffer(p["command_delay_steps"])
        self._last_published = None  # lockstep: (step, wall time) of the state last published
        # Steps (and sim time) keep counting across a reset, so /clock never runs backwards.
        self._step_offset = 0

        self._timing_mode = (PlantState.TIMING_LOCKSTEP if self.mode == "lockstep"
                             else PlantState.TIMING_REALTIME)
        self.state_pub = self.create_publisher(PlantState, "plant_state", STREAM_PUBLISHER_QOS)
        self.joint_pub = self.create_publisher(JointState, "joint_states", STREAM_PUBLISHER_QOS)
        if self.mode == "lockstep":
            self.command_loop = MessageLoop(self, ValveCommand, "valve_command",
                                            STREAM_SUBSCRIPTION_QOS, self._on_command)
        else:  # taken by the loop thread
            self._command_sub = loop_subscription(self, ValveCommand, "valve_command",
                                                  STREAM_SUBSCRIPTION_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.get_logger().info(
            f"plant '{profile.name}' in {self.mode} mode at {p['rate_hz']:.0f} Hz, "
            f"friction {'on' if profile.friction.enabled else 'off'}, "
            f"noise {'on' if p['noise'] else 'off'}")
        if self.mode == "lockstep":
            self.clock_pub = self.create_publisher(Clock, "/clock", STREAM_PUBLISHER_QOS)
            # Wall time: under use_sim_time the node clock is this plant's own /clock, which
            # stands still while the plant waits for a command.
            self.create_timer(LOCKSTEP_REPEAT_PERIOD, self._lockstep_watch,
                              clock=NodeClock(clock_type=ClockType.STEADY_TIME))
            self._publish_state()
            self.command_loop.start()
        else:
            self.get_logger().info(make_process_realtime(p["realtime_priority"]))
            self.timing_pub = self.create_publisher(LoopTiming, "loop_timing", 10)
            self.loop = RealtimeLoop(self.dt, self._realtime_cycle, self.context.ok)
            self.create_timer(p["timing_report_period"], self._publish_timing)
            self.loop.start()

    # --- publishing ------------------------------------------------------------------------
    @property
    def step(self) -> int:
        return self._step_offset + self.sim.step_index

    def _sim_time(self) -> float:
        return self.step * self.dt

    def _publish_state(self) -> None:
        angle, velocity, p1, p2 = self.sim.measure()
        k = self.step
        stamp = _stamp(self._sim_time()) if self.mode == "lockstep" \
            else self.get_clock().now().to_msg()
        if self.mode == "lockstep" and k % self.clock_decimation == 0:
            self.clock_pub.publish(Clock(clock=stamp))
        msg = PlantState(step=k, angle=angle, velocity=velocity, pressure_1=p1, pressure_2=p2,
                         command_age=self.commands.last_lateness if self.mode == "realtime"
                         else 0, timing_mode=self._timing_mode)
        msg.header.stamp = stamp
        msg.header.frame_id = self.joint_name
        self.state_pub.publish(msg)
        if k % self.decimation == 0:
            js = JointState(name=[self.joint_name], position=[angle], velocity=[velocity],
                            effort=[self.profile.v_spec * (p1 - p2)])
            js.header.stamp = stamp
            self.joint_pub.publish(js)
        self._last_published = (k, time.monotonic())

    def _load(self) -> float:
        return self.get_parameter("load_torque").value

    def _command_timeout(self) -> float:
        return self.get_parameter("command_timeout").value or DEFAULT_COMMAND_TIMEOUT[self.mode]

    # --- lockstep ----------------------------------------------------------------------------
    def _on_command(self, msg: ValveCommand) -> None:
        """(Loop thread.) The answer to the state last published: the next step."""
        with self._lock:
            if msg.step != self.step:
                return  # answers an older step (a repeated state); the step was done already
            self.sim.advance((msg.mass_flow_1, msg.mass_flow_2), self._load())
            self._publish_state()

    def _lockstep_watch(self) -> None:
        """Repeat a state nobody answered (discovery, lost start); time out a silent controller."""
        controller_connected = self.state_pub.get_subscription_count() > 0
        with self._lock:
            k, published = self._last_published
            waited = time.monotonic() - published
            if controller_connected and waited > self._command_timeout():
                self.missed_commands += 1
                self.get_logger().warning(
                    f"no command for step {k} within {waited:.2f} s: step done with valves "
                    f"closed ({self.missed_commands} missed)")
                self.sim.advance((0.0, 0.0), self._load())
                self._publish_state()
            elif waited >= LOCKSTEP_REPEAT_PERIOD:
                self._publish_state()
                self._last_published = (k, published)  # a repeat does not restart the timeout

    # --- realtime ----------------------------------------------------------------------------
    def _realtime_cycle(self, now: float, _period: float) -> None:
        arrived = take_all(self._command_sub)
        with self._lock:
            self.commands.receive(arrived, now, self.step)
            flows = self.commands.due(self.step, now, self._command_timeout())
            self.sim.advance(flows, self._load())
            self._publish_state()

    def _publish_timing(self) -> None:
        msg = loop_timing_message("plant", self.loop.recorder.take_stats(),
                                  self.get_clock().now().to_msg(),
                                  missed_commands=self.commands.missed,
                                  late_commands=self.commands.late)
        self.timing_pub.publish(msg)

    # --- services ----------------------------------------------------------------------------
    def _on_reset(self, _request, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            if self.mode == "lockstep":
                self._step_offset = self.step + 1  # a new step: no cached answer applies
            else:  # the next state (step + 1) is the first of the reset joint
                self.commands.restart(self.step + 1)
                self._step_offset = self.step
            self.sim.reset()
            if self.mode == "lockstep":
                self._publish_state()
        response.success = True
        response.message = "joint returned to its initial state"
        self.get_logger().info(response.message)
        return response

    def shutdown(self) -> None:
        if self.mode == "realtime":
            self.loop.stop()
            c = self.commands
            self.get_logger().info(
                f"{self.step} steps: {c.late} with a late command (the newest older one held; "
                f"steps late: {c.lateness_summary()}), {c.missed} with the valves closed (no "
                "command)")
        else:
            self.command_loop.stop()


def main(args=None) -> int:
    return run_node(PlantNode, "plant", (ProfileError, ValueError), args)


if __name__ == "__main__":
    sys.exit(main())
