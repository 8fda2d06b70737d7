"""ROS 2 controller node: a thin adapter around :class:`RobotSequencer`, run by a timing driver.

It controls every joint of a robot (``robot``: a description, or one joint of the per-joint
parameters), each with its own joint controller and tables, on one time base. Subscribes
``plant_state`` (PlantState) and ``feedforward_table`` (FeedforwardTable, reliable + transient
local); publishes ``valve_command`` (ValveCommand: every joint's flows), ``trial_sample``
(TrialSample: a chunk of ``sample_chunk`` consecutive samples of a trial, and the trial's last
chunk before its result), ``trial_result`` (TrialResult: every joint's figures),
``run_event`` (RunEvent, transient local), ``/diagnostics`` (the plant's states, the run) and,
in realtime mode, ``loop_timing`` (LoopTiming). Action ``run_trajectory`` (``run_action``).
Services: ``run_trajectory`` (RunTrajectory: a preset every joint runs for its own profile, a
trajectory file's text, or a JointTrajectory with the robot's joint names) and ``~/stop``
(std_srvs/Trigger; node-scoped,
``controller/stop``, so that it collides with no other software's ``stop``). All names are
relative: ``-r __ns:=/wrist`` namespaces a whole stack. The streams are signed and verified
with the stack's key (``member_topics``); a result counts the messages refused in its trial
(``foreign_messages``). A run does not start, and one in progress ends, when the plant follows
another controller's commands or was reset (a new ``epoch``). Parameters: ``controller_parameters``
(docs/parameters.md); a robot's joints take the gains of ``gains_file`` for their profiles,
the one joint of an empty ``robot`` its gain parameters (or ``gains_file``'s).

The node implements the controller's step once
(:class:`~pneumatic_joint_runtime.stepped_system.SteppedController`: a state in, a command
and the trial outputs out); the ``mode`` parameter picks the driver that runs it:

- ``lockstep`` (``LockstepControllerDriver``): each PlantState of step k is answered by one
  ValveCommand stamped k. When learning is on and the next trial is due, the answer waits
  until the ILC's table for that trial arrives (at most ``table_wait_timeout`` s wall time,
  then the trial runs on the previous table and says so), so lockstep results do not depend on
  the machine's speed. No state for ``plant_timeout`` in a run: the run is aborted.
- ``realtime`` (``RealtimeControllerDriver``): the plant's 1 kHz wall-clock loop sets the
  pace: each state is answered as it arrives, on the driver's thread (SCHED_FIFO by default).
  The measured time step and the trial time are those of the plant's steps, so states lost in
  a stall make the trial play late or skip the samples passed. No fresh state for
  ``watchdog_timeout``: zero flow, the run aborted.

A lifecycle node: configure loads the robot and the gains and builds the sequencer,
activate starts the driver, deactivate ends a run in progress ("stopped", with the result of
the trial cut short) and commands zero flow.
"""

from __future__ import annotations

import math
import secrets
import sys
import time

import numpy as np
from std_srvs.srv import Trigger

from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.gain_parameters import node_gains, profile_gains
from pneumatic_joint_control.gain_values import GAIN_NAMES, gain_values
from pneumatic_joint_control.joint_controller import GainsError, JointController, Measurement
from pneumatic_joint_control.robot_sequencer import RobotSequencer, RobotStepOutput
from pneumatic_joint_control.robot_trajectory import robot_trajectory_of_request
from pneumatic_joint_control.run_action import RunAction
from pneumatic_joint_control.sample_chunk import COLUMNS, SampleChunk
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_control.trajectory import TrajectoryError
from pneumatic_joint_description.bounded_input import shortened
from pneumatic_joint_description.profile import ProfileError
from pneumatic_joint_description.robot_node_parameters import node_robot
from pneumatic_joint_msgs.msg import (
    FeedforwardTable,
    LoopTiming,
    PlantState,
    RunEvent,
    TrialResult,
    TrialSample,
    ValveCommand,
)
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.diagnostics import ERROR, OK, WARN, Diagnostics, Status
from pneumatic_joint_runtime.lockstep_driver import LockstepControllerDriver
from pneumatic_joint_runtime.managed_node import ManagedNode
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.node_main import run_node, wait_for_acks
from pneumatic_joint_runtime.realtime_driver import RealtimeControllerDriver
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.steady_timer import steady_timer
from pneumatic_joint_runtime.topic_qos import (
    LATCHED_QOS,
    LATCHED_SUBSCRIPTION_QOS,
    SERVICE_QOS,
    STREAM_PUBLISHER_QOS,
    TRIAL_QOS,
)

MAX_REPETITIONS = 10_000
#: How often the graph is looked at for a second node of a role of this stack, s (wall).
DUPLICATE_CHECK_PERIOD = 1.0


class ControllerNode(ManagedNode):
    CONFIG_ERRORS = (ProfileError, GainsError, ValueError)

    def __init__(self) -> None:
        super().__init__("controller")
        self.schema = controller_parameters()
        self.param_listener = declare_parameters(self, self.schema.without(GAIN_NAMES))
        self.mode = self.param_listener.params.mode
        self._plant_timing = (PlantState.TIMING_LOCKSTEP if self.mode == "lockstep"
                              else PlantState.TIMING_REALTIME)
        self.driver = None

    # --- lifecycle ---------------------------------------------------------------------------
    def configure(self) -> None:
        p = self.param_listener.params
        self.dt = 1.0 / p.rate_hz
        what = self._build_sequencer(p)
        self._outputs: RobotStepOutput | None = None  # of the last update, published after it
        # This controller's id in its commands: the plant follows one source (command_source).
        self.source = secrets.randbits(64)
        self._late_in_trial = 0  # realtime: states of this trial integrated with a late command
        self._run_epoch = 0  # the plant's epoch when the run started: a reset ends the run
        # The stream messages carry the stack's MAC (member_topics); those refused until the
        # last result or the run's start (a result counts those of its trial).
        self.membership = StackMembership.of_parameters(p, self.get_logger())
        self._refused_before = 0

        publisher = self.membership.publisher
        self.command_pub = publisher(self, ValveCommand, "valve_command", STREAM_PUBLISHER_QOS)
        self.sample_pub = publisher(self, TrialSample, "trial_sample", TRIAL_QOS)
        # One command message, refilled every cycle: rclpy copies a message on publish, and
        # building one costs more than the controller's step. The samples go out in chunks
        # (sample_chunk): a message per step would cost the loop more than the step.
        self._command = ValveCommand(source=self.source)
        self._sample = TrialSample(source=self.source)
        self._chunk = SampleChunk(len(self.names), p.sample_chunk)
        self._chunk_stamp = None  # that of the chunk's last sample
        self._zeros = [0.0] * len(self.names)
        self.result_pub = publisher(self, TrialResult, "trial_result", TRIAL_QOS)
        # Transient local: an ILC that joins (or matches) late still sees the run start.
        self.event_pub = publisher(self, RunEvent, "run_event", LATCHED_QOS)
        if self.mode == "lockstep":
            self.driver = LockstepControllerDriver(
                self, self, PlantState, "plant_state", self.command_pub, self.dt,
                lambda: self.param_listener.params.plant_timeout,
                lambda: self.param_listener.params.table_wait_timeout, plant_status)
        else:
            self.driver = RealtimeControllerDriver(
                self, self, PlantState, "plant_state", self.command_pub, self.dt,
                lambda: self.param_listener.params.watchdog_timeout,
                p.realtime_priority, p.timing_report_period, LoopTiming, plant_status)
        self.membership.subscription(self, FeedforwardTable, "feedforward_table", self._on_table,
                                     LATCHED_SUBSCRIPTION_QOS, "feedforward table")
        self.create_service(RunTrajectory, "run_trajectory", self._on_run,
                            qos_profile=SERVICE_QOS)
        self.run_action = RunAction(self, lambda request: self._run_refusal(request)[0],
                                    self._start_run, self._stop_run, len(self.names))
        self._last_abort: str | None = None  # why the last run was aborted, until the next
        diagnostics = Diagnostics(self, self.hardware_id)
        diagnostics.add("plant", self.driver.status)
        diagnostics.add("run", self._run_status)
        diagnostics.add("membership", self.membership.status)
        self.create_service(Trigger, "~/stop", self._on_stop, qos_profile=SERVICE_QOS)
        # A second plant, controller or ILC on this stack's topics (a node started twice, two
        # stacks in one namespace) would drive or teach the joint twice: looked for in the graph
        # and reported loudly (an error in the log, a warning in run_trajectory's answer).
        self._duplicates_seen: str | None = None
        steady_timer(self, DUPLICATE_CHECK_PERIOD, self._warn_of_duplicates)
        self.get_logger().info(f"controller for {what} in {self.mode} mode at "
                               f"{p.rate_hz:.0f} Hz")

    def _build_sequencer(self, p) -> str:
        """Build ``sequencer``, ``robot``, ``names`` and ``hardware_id``; say what is controlled.

        Sets ``joint_gains`` too: the gains every joint runs with (the run events carry them):
        a robot's joints those of ``gains_file`` for their profiles, the one joint of an empty
        ``robot`` its gain parameters (``gains_file``'s, when set).
        """
        self.robot = robot = node_robot(p)
        self.hardware_id, self.names = robot.name if p.robot else p.joint_name, robot.joint_names
        if p.robot:
            self.joint_gains = [profile_gains(p.gains_file, joint.profile.name)
                                for joint in robot.joints]
        else:
            self.joint_gains = [node_gains(self, self.schema, p.gains_file,
                                           robot.joints[0].profile.name)]
        # Lockstep never passes a sample (one step per state): only realtime catches up.
        catch_up = p.catch_up_limit if self.mode == "realtime" else 0
        self.sequencer = RobotSequencer([
            TrialSequencer(JointController(joint.profile, gains, self.dt), self.dt,
                           rest_time=p.rest_time, catch_up_limit=catch_up,
                           return_hold=p.return_hold)
            for joint, gains in zip(robot.joints, self.joint_gains, strict=True)])
        if not p.robot:  # the one joint of the parameters: its profile and gains
            g = self.joint_gains[0]
            return (f"'{robot.joints[0].profile.name}' (kp {g.kp}, ki {g.ki}, kd {g.kd}, k_p "
                    f"{g.pressure_gain} 1/s)")
        return f"'{robot.name}' ({len(robot.joints)} joints: {', '.join(self.names)})"

    def activate(self) -> None:
        self.driver.start()

    def deactivate(self) -> None:
        """As a ros2_control controller's: the run ends and zero flow is commanded.

        The run in progress ends ("stopped", with the result of a trial cut short), then the
        valves get zero flow, answering the newest state of the plant.
        """
        self.driver.stop()
        with self.driver.lock:
            self.command_pub.publish(self.driver.safe_command())  # first: nothing delays it
            running = self.sequencer.phase.running
            result = self.sequencer.stop("the controller was deactivated")
            if result is not None:  # the cut trial first, as the stop service has it
                self._publish_result(result)
            if running:
                self._publish_event(RunEvent.STOPPED, "the controller was deactivated")
                self.get_logger().info("deactivated in a run: run stopped, valves closed")
        wait_for_acks(self.command_pub, self.event_pub, self.result_pub)

    def cleanup(self) -> None:
        self.driver = None

    # --- the controller's step (SteppedController) ---------------------------------------------
    def _sized(self, state: PlantState) -> bool:
        """Whether ``state`` has a value of every joint in each of its arrays."""
        n = len(self.names)
        return all(len(values) == n for values in (state.angle, state.velocity,
                                                   state.pressure_1, state.pressure_2))

    def update(self, state: PlantState, dt: float | None, now: float | None) -> ValveCommand:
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
        if out.samples is not None:  # a trial step: count its state's late command
            first = out.caught_up[0][0] if out.caught_up else out.samples[0]
            if first.k == 0:
                self._late_in_trial = 0
            self._late_in_trial += state.command_age > 0
        self._outputs, self._outputs_stamp = out, state.header.stamp
        command = self._command
        command.mass_flow_1 = [flow[0] for flow in out.flows]
        command.mass_flow_2 = [flow[1] for flow in out.flows]
        return command

    def publish_outputs(self) -> None:
        out, self._outputs = self._outputs, None
        if out is None:
            return
        chunk = self._chunk
        for samples in (*out.caught_up, out.samples):
            if samples is None:
                continue
            if not chunk.follows(samples[0]):  # realtime: samples skipped after a stall
                self._publish_chunk()
            self._chunk_stamp = self._outputs_stamp
            if chunk.add(samples):
                self._publish_chunk()
        if out.results is not None:
            self._publish_result(out.results)
            if self.sequencer.phase is Phase.DONE:
                self._publish_event(RunEvent.FINISHED)

    def safe_command(self) -> ValveCommand:
        """Zero flow for every joint: valves closed."""
        return ValveCommand(source=self.source, mass_flow_1=self._zeros, mass_flow_2=self._zeros)

    def input_lost(self, reason: str) -> None:
        """End a run in progress with ``reason``: the cut trial's result, the run event, the log."""
        if not self.sequencer.phase.running:
            return
        result = self.sequencer.abort(reason)
        self._last_abort = reason
        if result is not None:  # before the event: a goal's result holds its cut trial
            self._publish_result(result)
        self._publish_event(RunEvent.ABORTED, reason)
        where = f"trial {self.sequencer.trial}" if result else "approach or rest"
        self.get_logger().error(f"run aborted in its {where}: {reason}")

    def run_problem(self, state: PlantState) -> str | None:
        """Why the run in progress cannot go on with ``state``, or None.

        A reset of the plant (a new epoch) puts the joint elsewhere mid-trial; a plant that
        follows another controller's commands is not driven by this run.
        """
        if not self.sequencer.phase.running:
            return None
        if state.epoch != self._run_epoch:
            return f"the plant was reset (epoch {self._run_epoch} -> {state.epoch})"
        return self._follows_other(state)

    def _follows_other(self, state: PlantState) -> str | None:
        if state.controller not in (0, self.source):
            return (f"the plant follows another controller {state.controller:016x} (this "
                    f"one is {self.source:016x}): stop the other one")
        return None

    def idle(self) -> bool:
        return not self.sequencer.phase.running

    def ready(self) -> bool:
        return not self.sequencer.waiting_for_table()

    def proceed_unready(self, waited: float) -> None:
        self.get_logger().warning(
            f"no feedforward table for trial {self.sequencer.trial + 1} after {waited:.1f} s: "
            "running it with the last valid table (or none)")
        self.sequencer.proceed_without_table()

    # --- services ----------------------------------------------------------------------------
    def _on_run(self, request: RunTrajectory.Request, response: RunTrajectory.Response):
        reason, message = self._start_run(request)
        response.accepted = reason is None
        response.message = message if reason is None else reason
        if reason is None:
            response.trajectory_id = self.sequencer.trajectory.trajectory_id
            response.samples = self.sequencer.trajectory.samples
        return response

    def _run_refusal(self, request: RunTrajectory.Request) -> tuple[str | None, object]:
        """Why ``request`` cannot run now and None, or None and its trajectory."""
        reason = self._check_request(request)
        if reason is None:  # cheap first: a flood of calls during a run builds nothing
            with self.driver.lock:
                reason = self._refusal()
        if reason is not None:
            return reason, None
        try:
            return None, self._trajectory_of(request, self.get_parameter("max_duration").value)
        except TrajectoryError as exc:
            return shortened(exc), None  # a request's text may be echoed in it

    def _start_run(self, request: RunTrajectory.Request, started=None) -> tuple[str | None, str]:
        """Start a run of ``request`` (the service's and the action's path).

        ``started(trajectory_id, samples)``, if given, is called once the run started, before
        any of its trials can end.

        Returns:
            (None, what runs) or (the reason it does not start, "").
        """
        reason, traj = self._run_refusal(request)
        if reason is None:
            with self.driver.lock:
                reason = self._refusal()
                if reason is None:
                    self.sequencer.start(traj, request.repetitions, request.learning,
                                         list(self.driver.last_state.angle))
                    self._last_abort = None
                    self._run_epoch = self.driver.last_state.epoch
                    self._refused_before = self.membership.refused()
                    cycle = self.sequencer.trajectory
                    self._publish_event(RunEvent.STARTED)
                    if started is not None:
                        started(cycle.trajectory_id, cycle.samples)
        if reason is not None:
            self.get_logger().warning(f"run_trajectory rejected: {reason}")
            return reason, ""
        message = (f"running '{cycle.name}' ({cycle.samples} samples, {cycle.duration:.3f} s) "
                   f"x {request.repetitions}, learning {'on' if request.learning else 'off'}")
        self.get_logger().info(message)
        # Warned, not refused: a node killed a moment ago stays in the graph for a while.
        duplicates = self._duplicates()
        if duplicates is not None:
            message += f"; WARNING: {duplicates}"
            self.get_logger().error(duplicates)
        return None, message

    def _refusal(self) -> str | None:
        """Why no run can start now, or None (driver lock held)."""
        last = self.driver.last_state
        if not self.active:
            return "the controller is not active: activate it first"
        if last is None:
            return "no plant state received yet: is the plant running?"
        problem = self._state_problem(last) or self._follows_other(last)
        if problem is not None:
            return problem
        if last.timing_mode != self._plant_timing:
            plant = "lockstep" if last.timing_mode == PlantState.TIMING_LOCKSTEP else "realtime"
            return (f"the plant runs in {plant} mode, this controller in {self.mode}: start "
                    "both with the same mode parameter")
        if self.sequencer.phase.running:
            return (f"a run is in progress (trial {self.sequencer.trial} of "
                    f"{self.sequencer.repetitions}): call stop first")
        return None

    def _trajectory_of(self, request: RunTrajectory.Request, max_duration: float):
        """The validated trajectory ``request`` asks for (a TrajectoryError if none)."""
        return robot_trajectory_of_request(request, self.robot, self.dt, max_duration)

    def _state_problem(self, state: PlantState) -> str | None:
        """Why no run can start from ``state``, or None."""
        if list(state.name) != self.names:
            return (f"the plant's joints are {list(state.name)}, this controller's are "
                    f"{self.names}: start both with the same robot")
        if not self._sized(state):
            return "the last plant state does not have a value of every joint"
        bad = [name for name, angle in zip(self.names, state.angle, strict=True)
               if not math.isfinite(angle)]
        if bad:
            return (f"the last plant state's angle of {bad} is not finite: no run starts from "
                    "a failed sensor")
        return None

    def _run_status(self) -> Status:
        """The diagnostics of the runs: WARN while inactive and after an aborted run."""
        with self.driver.lock:
            seq = self.sequencer
            traj = seq.trajectory
            values = {"lifecycle": "active" if self.active else "inactive",
                      "phase": seq.phase.value, "trial": seq.trial,
                      "repetitions": seq.repetitions,
                      "trajectory_id": traj.trajectory_id if traj is not None else "",
                      "learning": seq.learning}
            if not self.active:
                return Status(WARN, "inactive: the plant is not answered", values)
            if self._last_abort is not None:
                return Status(WARN, f"the last run was aborted: {self._last_abort}", values)
            if seq.phase.running:
                return Status(OK, f"running '{traj.name}': {seq.phase.value}, trial "
                                  f"{seq.trial} of {seq.repetitions}", values)
            return Status(OK, "idle" if traj is None else f"'{traj.name}' done", values)

    def _duplicates(self) -> str | None:
        """Why the graph shows more than one node of a role of this stack, or None."""
        found = [f"{count} publishers of {topic} ({role})"
                 for topic, role in (("valve_command", "controllers"),
                                     ("plant_state", "plants"), ("feedforward_table", "ILCs"))
                 if (count := self.count_publishers(topic)) > 1]
        if not found:
            return None
        return (f"more than one node of a role in this namespace: {', '.join(found)}; two "
                "would drive or teach the joint at once: stop the extra one")

    def _warn_of_duplicates(self) -> None:
        reason = self._duplicates()
        if reason is not None and reason != self._duplicates_seen:
            self.get_logger().error(reason)
        self._duplicates_seen = reason

    @staticmethod
    def _check_request(request: RunTrajectory.Request) -> str | None:
        if request.repetitions < 1:
            return "repetitions must be at least 1"
        if request.repetitions > MAX_REPETITIONS:
            return f"repetitions must be at most {MAX_REPETITIONS}, got {request.repetitions}"
        return None

    def _on_stop(self, _request, response: Trigger.Response) -> Trigger.Response:
        result = self._stop_run("stopped by the stop service")
        response.success = True
        response.message = "stopped: valves closed" + (
            f", trial {self.sequencer.trial} aborted" if result is not None else "")
        self.get_logger().info(response.message)
        return response

    def _stop_run(self, reason: str):
        """End the run in progress, if any, with ``reason``; the cut trial's result or None."""
        with self.driver.lock:
            running = self.sequencer.phase.running
            result = self.sequencer.stop(reason)
            self.driver.release()
            if result is not None:  # under the lock: the cut trial's last chunk goes first
                self._publish_result(result)
        if running:
            self._publish_event(RunEvent.STOPPED, reason)
        return result

    # --- tables ------------------------------------------------------------------------------
    def _on_table(self, msg: FeedforwardTable) -> None:
        n, samples = len(self.names), msg.samples
        torque = np.asarray(msg.torque, dtype=float)
        if list(msg.name) != self.names or torque.size != n * samples:
            self.get_logger().warning(
                f"feedforward table for trial {msg.trial} ignored: it is for joints "
                f"{list(msg.name)} with {torque.size} values ({samples} per joint, it says), "
                f"this robot's joints are {self.names}")
            return
        with self.driver.lock:
            problem = self.sequencer.offer_table(msg.trajectory_id, msg.trial,
                                                 torque.reshape(n, samples))
            if problem is None:
                self.driver.release()  # a state held for these tables
        if problem is None:
            self.get_logger().debug(
                f"tables for trial {msg.trial} of {msg.trajectory_id} taken ({samples} "
                f"samples, law {msg.law}, max |u| {np.max(np.abs(torque), initial=0.0):.3f} N m)")
            return
        traj = self.sequencer.trajectory
        if (self.sequencer.phase is Phase.DONE and traj is not None
                and msg.trajectory_id == traj.trajectory_id
                and msg.trial == self.sequencer.repetitions + 1):
            # What the ILC learned from the run's last trial: persisted there for a next run.
            self.get_logger().debug(f"tables for trial {msg.trial} after the run's last trial")
        else:
            self.get_logger().warning(f"feedforward table for trial {msg.trial} ignored: "
                                      f"{problem}")

    # --- publishing --------------------------------------------------------------------------
    def _foreign_in_trial(self) -> int:
        """Messages refused for their MAC since the last result (or the run's start)."""
        refused = self.membership.refused()
        foreign, self._refused_before = refused - self._refused_before, refused
        return foreign

    def _publish_event(self, event: str, message: str = "") -> None:
        traj = self.sequencer.trajectory
        msg = RunEvent(source=self.source, event=event, trajectory_id=traj.trajectory_id,
                       repetitions=self.sequencer.repetitions, samples=traj.samples,
                       tracked_samples=traj.tracked, sample_period=self.dt,
                       learning=self.sequencer.learning, message=message)
        values = [gain_values(gains) for gains in self.joint_gains]
        for name in GAIN_NAMES:
            setattr(msg, name, [joint[name] for joint in values])
        msg.header.stamp = self.driver.stamp()
        self.event_pub.publish(msg)
        if event != RunEvent.STARTED:
            self.run_action.run_ended(msg)

    def _publish_chunk(self) -> None:
        """Publish the samples of the chunk, if any, and empty it (driver lock held)."""
        chunk, msg = self._chunk, self._sample
        if chunk.count == 0:
            return
        msg.trial, msg.k_first, msg.count = chunk.trial, chunk.k_first, chunk.count
        msg.trajectory_id = self.sequencer.trajectory.trajectory_id
        for name, column in zip(COLUMNS, chunk.columns(), strict=True):
            setattr(msg, name, column)
        msg.header.stamp = self._chunk_stamp
        self.sample_pub.publish(msg)
        chunk.clear()

    def _publish_result(self, results) -> None:
        """Publish the trial's result: ``results``, every joint's ``TrialResultData``.

        The trial's last chunk of samples goes out first (driver lock held), so that every
        sample of the trial is published before its result.
        """
        self._publish_chunk()
        r0, traj = results[0], self.sequencer.trajectory
        result = TrialResult(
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
        self.run_action.trial_ended(result)
        worst = max(range(len(results)), key=lambda i: results[i].e_max)
        r, caught_up = results[worst], max(r.caught_up for r in results)
        joint = f" ({self.names[worst]})" if self.param_listener.params.robot else ""
        self.get_logger().info(
            f"trial {r0.trial}: e_max {math.degrees(r.e_max):.4f} deg{joint}, e_rms "
            f"{math.degrees(r.e_rms):.4f} deg, start off by "
            f"{math.degrees(r.start_angle_error):.4f} deg, "
            f"{'complete' if result.complete else result.abort_reason}, "
            f"table {r.table_source}"
            + (f", {caught_up} samples played late (caught up)" if caught_up else "")
            + (f", {self._late_in_trial} states integrated with a late command"
               if self._late_in_trial else ""))


def plant_status(last_state, last_arrival: float | None, timeout: float, idle: bool) -> Status:
    """The controller's view of the plant: its last state, and how long ago it came.

    WARN before the first state and for a silence longer than ``timeout`` s between runs;
    ERROR for such a silence in a run.
    """
    if last_state is None:
        return Status(WARN, "no plant state received yet")
    silent = time.monotonic() - last_arrival
    values = {"last_step": last_state.step, "silent_s": silent}
    if silent > timeout:
        return Status(WARN if idle else ERROR, f"no plant state for {silent:.1f} s", values)
    return Status(OK, f"plant at step {last_state.step}", values)


def main(args=None) -> int:
    return run_node(ControllerNode, "controller", args)


if __name__ == "__main__":
    sys.exit(main())
