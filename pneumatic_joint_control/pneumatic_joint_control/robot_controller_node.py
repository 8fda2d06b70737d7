"""ROS 2 robot controller node: a joint controller per joint of a robot, one exchange per step.

The controller node (``controller_node``) for a robot: a thin adapter around
:class:`RobotSequencer`, run by the same timing drivers. Subscribes ``robot_state``
(RobotState) and ``robot_feedforward_table`` (RobotFeedforwardTable); publishes
``robot_valve_command`` (RobotValveCommand: every joint's flows, answering each state),
``robot_trial_sample`` (RobotTrialSample), ``robot_trial_result`` (RobotTrialResult),
``run_event`` (RunEvent, the robot trajectory's id), ``/diagnostics``. Service
``run_trajectory`` (RunTrajectory: a robot trajectory file's text as ``definition``, a
JointTrajectory with the robot's joint names, or a preset that every joint runs for its own
profile), the action ``run_trajectory`` (RobotRunTrajectory: the controller's action with
every joint's trial results) and ``~/stop``.
Parameters: the controller's (``controller_parameters``) with ``robot`` for the per-joint
ones; each joint's gains are those of ``gains_file`` for its profile (or the built-in ones).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from pneumatic_joint_control.controller_node import ControllerNode
from pneumatic_joint_control.controller_parameters import robot_controller_parameters
from pneumatic_joint_control.gain_parameters import profile_gains
from pneumatic_joint_control.joint_controller import JointController, Measurement
from pneumatic_joint_control.robot_sequencer import RobotSequencer
from pneumatic_joint_control.robot_trajectory import robot_trajectory_of_request
from pneumatic_joint_control.run_action import RunAction
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_description.robot import load_robot
from pneumatic_joint_msgs.action import RobotRunTrajectory
from pneumatic_joint_msgs.msg import (
    RobotFeedforwardTable,
    RobotState,
    RobotTrialResult,
    RobotTrialSample,
    RobotValveCommand,
    RunEvent,
)
from pneumatic_joint_runtime.node_main import run_node


class RobotControllerNode(ControllerNode):
    STATE, COMMAND, SAMPLE, RESULT, TABLE = (RobotState, RobotValveCommand, RobotTrialSample,
                                             RobotTrialResult, RobotFeedforwardTable)
    STATE_TOPIC, COMMAND_TOPIC, SAMPLE_TOPIC, RESULT_TOPIC, TABLE_TOPIC = (
        "robot_state", "robot_valve_command", "robot_trial_sample", "robot_trial_result",
        "robot_feedforward_table")

    def __init__(self) -> None:
        super().__init__("robot_controller", robot_controller_parameters())

    def _build_sequencer(self, p) -> str:
        self.robot = robot = load_robot(p.robot)
        self.hardware_id, self.names = robot.name, robot.joint_names
        catch_up = p.catch_up_limit if self.mode == "realtime" else 0
        self.joint_gains = [profile_gains(p.gains_file, joint.profile.name)
                            for joint in robot.joints]
        self.sequencer = RobotSequencer([
            TrialSequencer(JointController(joint.profile, gains, self.dt),
                           self.dt, rest_time=p.rest_time, catch_up_limit=catch_up,
                           return_hold=p.return_hold)
            for joint, gains in zip(robot.joints, self.joint_gains, strict=True)])
        self._zeros = [0.0] * len(robot.joints)
        return f"'{robot.name}' ({len(robot.joints)} joints: {', '.join(self.names)})"

    def _run_action(self) -> RunAction:
        return RunAction(self, lambda request: self._run_refusal(request)[0], self._start_run,
                         self._stop_run, RobotRunTrajectory, len(self.names))

    def _trajectory_of(self, request, max_duration: float):
        return robot_trajectory_of_request(request, self.robot, self.dt, max_duration)

    @staticmethod
    def _angles(state: RobotState) -> list[float]:
        return list(state.angle)

    def _state_problem(self, state: RobotState) -> str | None:
        if list(state.name) != self.names:
            return (f"the plant's joints are {list(state.name)}, this controller's robot "
                    f"'{self.robot.name}' has {self.names}: start both with the same robot")
        if not self._sized(state):
            return "the last plant state does not have a value of every joint"
        bad = [name for name, angle in zip(self.names, state.angle, strict=True)
               if not math.isfinite(angle)]
        if bad:
            return f"the last plant state's angle of {bad} is not finite: no run starts from a " \
                   "failed sensor"
        return None

    # --- the step -------------------------------------------------------------------------
    def _sized(self, state: RobotState) -> bool:
        """Whether ``state`` has a value of every joint in each of its arrays."""
        n = len(self.names)
        return all(len(values) == n for values in (state.angle, state.velocity,
                                                   state.pressure_1, state.pressure_2))

    def update(self, state: RobotState, dt: float | None, now: float | None):
        if not self._sized(state):
            # Not this robot's state: the joints get the safe input, the run goes on.
            self.get_logger().warning(
                f"a plant state of step {state.step} without a value of every joint: the "
                "valves get zero flow", throttle_duration_sec=5.0)
            self._outputs, self._outputs_stamp = None, state.header.stamp
            return self.safe_command()
        out = self.sequencer.step(
            [Measurement(*m) for m in zip(state.angle, state.velocity, state.pressure_1,
                                          state.pressure_2, strict=True)], dt=dt, now=now)
        if out.samples is not None:
            first = out.caught_up[0][0] if out.caught_up else out.samples[0]
            if first.k == 0:
                self._late_in_trial = 0
            self._late_in_trial += state.command_age > 0
        self._outputs, self._outputs_stamp = out, state.header.stamp
        command = self._command  # refilled every cycle (see ControllerNode)
        command.mass_flow_1 = [flow[0] for flow in out.flows]
        command.mass_flow_2 = [flow[1] for flow in out.flows]
        return command

    def publish_outputs(self) -> None:
        out, self._outputs = self._outputs, None
        if out is None:
            return
        for samples in (*out.caught_up, out.samples):
            if samples is None:
                continue
            s0 = samples[0]
            sample = self._sample  # refilled every cycle (see ControllerNode)
            sample.trial, sample.k = s0.trial, s0.k
            sample.trajectory_id = self.sequencer.trajectory.trajectory_id
            sample.reference = [s.reference for s in samples]
            sample.angle = [s.angle for s in samples]
            sample.error = [s.error for s in samples]
            sample.feedforward_torque = [s.feedforward_torque for s in samples]
            sample.feedback_torque = [s.feedback_torque for s in samples]
            sample.header.stamp = self._outputs_stamp
            self.sample_pub.publish(sample)
        if out.results is not None:
            self._publish_result(out.results)
            if self.sequencer.phase is Phase.DONE:
                self._publish_event(RunEvent.FINISHED)

    def safe_command(self) -> RobotValveCommand:
        return RobotValveCommand(source=self.source, mass_flow_1=self._zeros,
                                 mass_flow_2=self._zeros)

    # --- tables ---------------------------------------------------------------------------
    def _on_table(self, msg: RobotFeedforwardTable) -> None:
        n, samples = len(self.names), msg.samples
        torque = np.asarray(msg.torque, dtype=float)
        if list(msg.name) != self.names or torque.size != n * samples:
            self.get_logger().warning(
                f"robot feedforward table for trial {msg.trial} ignored: it is for joints "
                f"{list(msg.name)} with {torque.size} values, this robot's are {self.names} "
                f"with {samples} samples each")
            return
        with self.driver.lock:
            problem = self.sequencer.offer_table(msg.trajectory_id, msg.trial,
                                                 torque.reshape(n, samples))
            if problem is None:
                self.driver.release()  # a state held for these tables
        if problem is None:
            self.get_logger().debug(f"tables for trial {msg.trial} of {msg.trajectory_id} "
                                    "taken")
        elif not (self.sequencer.phase is Phase.DONE
                  and msg.trial == self.sequencer.repetitions + 1):
            self.get_logger().warning(f"robot feedforward table for trial {msg.trial} "
                                      f"ignored: {problem}")

    # --- publishing -----------------------------------------------------------------------
    def _publish_result(self, results) -> None:
        r0, traj = results[0], self.sequencer.trajectory
        result = RobotTrialResult(
            source=self.source, trial=r0.trial, trajectory_id=traj.trajectory_id,
            name=self.names, joint_trajectory_id=[c.trajectory_id for c in traj.joints],
            learning=self.sequencer.learning, samples=r0.samples,
            expected_samples=r0.expected_samples, complete=all(r.complete for r in results),
            abort_reason=next((r.abort_reason for r in results if r.abort_reason), ""),
            e_max=[r.e_max for r in results], e_rms=[r.e_rms for r in results],
            table_trial=[r.table_trial for r in results],
            table_source=[r.table_source for r in results],
            start_angle_error=[r.start_angle_error for r in results],
            start_velocity=[r.start_velocity for r in results],
            foreign_messages=self._foreign_in_trial())
        result.header.stamp = self.driver.stamp()
        self.result_pub.publish(result)
        if self.run_action is not None:
            self.run_action.trial_ended(result)
        worst = max(range(len(results)), key=lambda i: results[i].e_max)
        self.get_logger().info(
            f"trial {r0.trial}: e_max {math.degrees(results[worst].e_max):.4f} deg at its "
            f"largest ({self.names[worst]}), "
            f"{'complete' if result.complete else result.abort_reason}"
            + (f", {self._late_in_trial} states integrated with a late command"
               if self._late_in_trial else ""))


def main(args=None) -> int:
    return run_node(RobotControllerNode, "robot_controller", args)


if __name__ == "__main__":
    sys.exit(main())
