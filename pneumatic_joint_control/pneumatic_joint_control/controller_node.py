"""ROS 2 controller node: a thin adapter around :class:`TrialSequencer`.

Subscribes ``plant_state`` (PlantState) and ``feedforward_table`` (FeedforwardTable, reliable +
transient local); publishes ``valve_command`` (ValveCommand), ``trial_sample`` (TrialSample,
one per control step of a trial), ``trial_result`` (TrialResult), ``run_event`` (RunEvent,
transient local) and, in realtime mode,
``loop_timing`` (LoopTiming). Services: ``run_trajectory`` (RunTrajectory) and ``~/stop``
(std_srvs/Trigger; node-scoped, ``controller/stop``, so that it collides with no other
software's ``stop``). All names are relative: ``-r __ns:=/wrist`` namespaces a whole stack.
Parameters: ``controller_parameters`` (docs/parameters.md); the gains are parameters, or come
from ``gains_file``.

Modes:
- ``lockstep``: each PlantState of step k is answered by one ValveCommand stamped k. A state
  repeated by the plant is answered with the same command again. When learning is on and the
  next trial is due, the answer waits until the ILC's table for that trial arrives (at most
  ``table_wait_timeout`` s wall time, then the trial runs on the previous table and says so),
  so lockstep results do not depend on the machine's speed. The states are taken by a thread
  of their own (``message_loop``), not by the executor.
- ``realtime``: the plant's 1 kHz wall-clock loop sets the pace (the cycle of a synchronous
  bus): each state is answered as it arrives, on the message loop's thread (SCHED_FIFO by
  default), and the plant integrates with that answer if it arrives within
  ``command_delay_steps`` periods. The measured time step and the trial time are those of
  the plant's steps, so states lost in a stall (more than the subscription's depth) make the
  trial play late or skip the samples passed. The arrival periods are published on
  ``loop_timing``. No fresh state for ``watchdog_timeout`` -> zero flow, the run aborted;
  the next state then starts afresh (a new plant, or the old one back). The silence is
  counted in the controller's own waking time (``silence_watchdog``), so a pause of the
  controller's process is not taken for the plant's.
"""

from __future__ import annotations

import math
import sys
import threading
import time

import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import Trigger

from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.gain_parameters import GAIN_NAMES, file_gain_values, gains_of
from pneumatic_joint_control.joint_controller import GainsError, JointController, Measurement
from pneumatic_joint_control.sequencer import Phase, StepOutput, TrialSequencer
from pneumatic_joint_control.silence_watchdog import SilenceWatchdog
from pneumatic_joint_control.trajectory import TrajectoryError
from pneumatic_joint_control.trajectory_request import trajectory_of_request
from pneumatic_joint_description.profile import ProfileError, load_profile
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
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.node_main import run_node, wait_for_acks
from pneumatic_joint_runtime.realtime_loop import (
    PeriodRecorder,
    loop_timing_message,
    make_process_realtime,
)
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.topic_qos import (
    LATCHED_QOS,
    STREAM_PUBLISHER_QOS,
    STREAM_SUBSCRIPTION_QOS,
    TRIAL_QOS,
)

MAX_REPETITIONS = 10_000
# Realtime watchdog: one wake-up counts at most this many periods of the plant's silence (a
# longer gap between wake-ups is a pause of this process, not the plant's).
OWN_PAUSE_PERIODS = 5
#: How often the graph is looked at for a second node of a role of this stack, s (wall).
DUPLICATE_CHECK_PERIOD = 1.0


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__("controller")
        schema = controller_parameters()
        p = declare_parameters(self, schema.without(GAIN_NAMES))
        # In lockstep the plant owns time and publishes /clock: the node runs on it, unless
        # use_sim_time was given explicitly (rclpy has no public way to ask), which is honoured.
        if p["mode"] == "lockstep":
            if "use_sim_time" not in self._parameter_overrides:
                self.set_parameters([rclpy.parameter.Parameter("use_sim_time", value=True)])
            elif not self.get_parameter("use_sim_time").value:
                self.get_logger().warning("lockstep with use_sim_time:=false as given: the "
                                          "node's stamps are wall time, not the plant's /clock")
        self.profile = load_profile(p["profile"])
        from_file = file_gain_values(p["gains_file"], self.profile.name)
        gains = gains_of(declare_parameters(self, schema.select(GAIN_NAMES), from_file))
        if from_file is not None:
            self.get_logger().info(f"the gain parameters take the gains of {p['gains_file']} "
                                   f"for '{self.profile.name}'")
        self.mode = p["mode"]
        self._plant_timing = (PlantState.TIMING_LOCKSTEP if self.mode == "lockstep"
                              else PlantState.TIMING_REALTIME)
        self.joint_name = p["joint_name"]
        self.dt = 1.0 / p["rate_hz"]
        # Lockstep never passes a sample (one step per state): only realtime catches up.
        self.sequencer = TrialSequencer(
            JointController(self.profile, gains, self.dt), self.dt, rest_time=p["rest_time"],
            catch_up_limit=p["catch_up_limit"] if p["mode"] == "realtime" else 0,
            return_hold=p["return_hold"])
        # The loop thread and the executor (services, tables, timers) share the sequencer.
        self._lock = threading.Lock()
        self._answered: tuple[int, ValveCommand] | None = None  # lockstep: last step answered
        self._pending: PlantState | None = None  # lockstep: a state held for a table
        self._wait_started = 0.0
        self._last_state: PlantState | None = None
        self._last_arrival: float | None = None  # wall time the last state came
        self._plant_lost = False  # realtime: the watchdog fired since the last state
        # realtime: the plant's silence, not counting pauses of this process (a few periods)
        self._silence = SilenceWatchdog(max_step=OWN_PAUSE_PERIODS * self.dt)
        self._late_in_trial = 0  # realtime: states of this trial integrated with a late command
        self._last_answer_time = 0.0

        self.command_pub = self.create_publisher(ValveCommand, "valve_command",
                                                 STREAM_PUBLISHER_QOS)
        self.sample_pub = self.create_publisher(TrialSample, "trial_sample", TRIAL_QOS)
        self.result_pub = self.create_publisher(TrialResult, "trial_result", TRIAL_QOS)
        # Transient local: an ILC that joins (or matches) late still sees the run start.
        self.event_pub = self.create_publisher(RunEvent, "run_event", LATCHED_QOS)
        if self.mode == "lockstep":
            self.state_loop = MessageLoop(self, PlantState, "plant_state",
                                          STREAM_SUBSCRIPTION_QOS, self._on_state)
        else:  # the watchdog looks every period, also when no state comes
            self.arrivals = PeriodRecorder(self.dt)
            self.state_loop = MessageLoop(
                self, PlantState, "plant_state", STREAM_SUBSCRIPTION_QOS,
                self._on_realtime_state, wake_period=self.dt, on_wake=self._watch_plant)
        self.create_subscription(FeedforwardTable, "feedforward_table", self._on_table,
                                 LATCHED_QOS)
        self.create_service(RunTrajectory, "run_trajectory", self._on_run)
        self.create_service(Trigger, "~/stop", self._on_stop)
        if self.mode == "lockstep":
            # Wall time: simulated time stands still while the plant waits for us.
            self.create_timer(0.01, self._check_lockstep_waits,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self.get_logger().info(make_process_realtime(p["realtime_priority"]))
            self.timing_pub = self.create_publisher(LoopTiming, "loop_timing", 10)
            self.create_timer(p["timing_report_period"], self._publish_timing)
        # A second plant, controller or ILC on this stack's topics (a node started twice, two
        # stacks in one namespace) would drive or teach the joint twice: looked for in the graph
        # and reported loudly (an error in the log, a warning in run_trajectory's answer).
        self._duplicates_seen: str | None = None
        self.create_timer(DUPLICATE_CHECK_PERIOD, self._warn_of_duplicates,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.state_loop.start()
        self.get_logger().info(
            f"controller for '{self.profile.name}' in {self.mode} mode at {p['rate_hz']:.0f} Hz "
            f"(kp {gains.kp}, ki {gains.ki}, kd {gains.kd}, k_p {gains.pressure_gain} 1/s)")

    # --- services ----------------------------------------------------------------------------
    def _on_run(self, request: RunTrajectory.Request, response: RunTrajectory.Response):
        reason = self._check_request(request)
        traj = None
        if reason is None:
            try:
                traj = trajectory_of_request(request, self.joint_name, self.profile, self.dt,
                                             self.get_parameter("max_duration").value)
            except TrajectoryError as exc:
                reason = str(exc)
        if reason is None:
            with self._lock:
                current = None if self._last_state is None else self._last_state.angle
                if current is None:
                    reason = "no plant state received yet: is the plant running?"
                elif not math.isfinite(current):
                    reason = (f"the last plant state's angle is {current}: no run starts from "
                              "a failed sensor")
                elif self._last_state.timing_mode != self._plant_timing:
                    plant = ("lockstep" if self._last_state.timing_mode
                             == PlantState.TIMING_LOCKSTEP else "realtime")
                    reason = (f"the plant runs in {plant} mode, this controller in "
                              f"{self.mode}: start both with the same mode parameter")
                elif self.sequencer.phase.running:
                    reason = (f"a run is in progress (trial {self.sequencer.trial} of "
                              f"{self.sequencer.repetitions}): call stop first")
                else:
                    self.sequencer.start(traj, request.repetitions, request.learning, current)
                    cycle = self.sequencer.trajectory
                    self._publish_event(RunEvent.STARTED)
        response.accepted = reason is None
        if reason is None:
            response.trajectory_id = cycle.trajectory_id
            response.samples = cycle.samples
            response.message = (f"running '{cycle.name}' ({cycle.samples} samples, "
                                f"{cycle.duration:.3f} s) x {request.repetitions}, learning "
                                f"{'on' if request.learning else 'off'}")
            self.get_logger().info(response.message)
            # Warned, not refused: a node killed a moment ago stays in the graph for a while.
            duplicates = self._duplicates()
            if duplicates is not None:
                response.message += f"; WARNING: {duplicates}"
                self.get_logger().error(duplicates)
        else:
            response.message = reason
            self.get_logger().warning(f"run_trajectory rejected: {reason}")
        return response

    def _duplicates(self) -> str | None:
        """Why the graph shows more than one node of a role of this stack, or None."""
        found = [f"{count} publishers of {topic} ({role})"
                 for topic, role in (("valve_command", "controllers"), ("plant_state", "plants"),
                                     ("feedforward_table", "ILCs"))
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
        with self._lock:
            running = self.sequencer.phase.running
            result = self.sequencer.stop("stopped by the stop service")
            self._release_pending()
        if result is not None:
            self._publish_result(result)
        if running:
            self._publish_event(RunEvent.STOPPED, "stopped by the stop service")
        response.success = True
        response.message = "stopped: valves closed" + (
            f", trial {result.trial} aborted" if result is not None else "")
        self.get_logger().info(response.message)
        return response

    # --- tables ------------------------------------------------------------------------------
    def _on_table(self, msg: FeedforwardTable) -> None:
        torque = np.asarray(msg.torque, dtype=float)
        with self._lock:
            problem = self.sequencer.offer_table(msg.trajectory_id, msg.trial, torque)
            if problem is None and self.mode == "lockstep":
                self._release_pending()
        if problem is None:
            return
        traj = self.sequencer.trajectory
        if (self.sequencer.phase is Phase.DONE and traj is not None
                and msg.trajectory_id == traj.trajectory_id
                and msg.trial == self.sequencer.repetitions + 1):
            # What the ILC learned from the run's last trial: persisted there for a next run.
            self.get_logger().debug(f"table for trial {msg.trial} after the run's last trial")
        else:
            self.get_logger().warning(f"feedforward table for trial {msg.trial} ignored: "
                                      f"{problem}")

    # --- lockstep ----------------------------------------------------------------------------
    def _on_state(self, msg: PlantState) -> None:
        """(Loop thread.) Answer a state of the plant."""
        with self._lock:
            self._last_state, self._last_arrival = msg, time.monotonic()
            if self._answered is not None and msg.step == self._answered[0]:
                self.command_pub.publish(self._answered[1])  # the plant repeated the state
                return
            if self._answered is not None and msg.step < self._answered[0]:
                if msg.step + 1 >= self._answered[0]:
                    return  # an old state, overtaken
                # The plant went back (a new plant, or its reset): serve it from here on; a
                # run cannot go on across it.
                reason = (f"the plant went back from step {self._answered[0]} to {msg.step} "
                          "(restarted or reset)")
                self.get_logger().warning(reason)
                self._answered = None
                result = self._abort_run(reason)
                if result is not None:
                    self._publish_result(result)
            self._pending = msg
            self._release_pending()

    def _release_pending(self) -> None:
        """Answer the held state unless the next trial still waits for its table (lock held)."""
        msg = self._pending
        if msg is None:
            return
        if self.sequencer.waiting_for_table():
            if self._wait_started == 0.0:
                self._wait_started = time.monotonic()
            return
        self._pending = None
        self._wait_started = 0.0
        if not self.sequencer.phase.running:
            # Nothing to learn or record: let simulated time pass at the wall-clock pace
            # instead of spinning both processes flat out between runs.
            time.sleep(max(0.0, self._last_answer_time + self.dt - time.monotonic()))
        self._last_answer_time = time.monotonic()
        out = self.sequencer.step(_measurement(msg))
        command = ValveCommand(step=msg.step, mass_flow_1=out.mass_flow_1,
                               mass_flow_2=out.mass_flow_2)
        command.header.stamp = msg.header.stamp
        self._answered = (msg.step, command)
        self.command_pub.publish(command)
        self._publish_step_outputs(out)

    def _check_lockstep_waits(self) -> None:
        """(Timer, wall time.) The plant's silence and the wait for a table."""
        with self._lock:
            silent = None if self._last_arrival is None else time.monotonic() - self._last_arrival
            limit = self.get_parameter("plant_timeout").value
            if silent is not None and silent > limit \
                    and self.sequencer.phase.running:
                # A waiting lockstep plant repeats its state every few tens of ms: this long a
                # silence is a plant gone.
                result = self._abort_run(f"no plant state for {silent:.1f} s (lockstep)")
                self._pending = None
                if result is not None:
                    self._publish_result(result)
        self._check_table_wait()

    def _check_table_wait(self) -> None:
        timeout = self.get_parameter("table_wait_timeout").value
        with self._lock:
            if self._pending is None or self._wait_started == 0.0:
                return
            waited = time.monotonic() - self._wait_started
            if waited > timeout:
                self.get_logger().warning(
                    f"no feedforward table for trial {self.sequencer.trial + 1} after "
                    f"{waited:.1f} s: running it with the last valid table (or none)")
                self.sequencer.proceed_without_table()
                self._release_pending()

    # --- realtime ----------------------------------------------------------------------------
    def _on_realtime_state(self, msg: PlantState) -> None:
        """(Loop thread.) Answer a state at once, in the plant's time."""
        now = time.monotonic()
        with self._lock:  # also over the publishing: it reads the sequencer's run
            last = None if self._plant_lost else self._last_state
            if last is not None and msg.step == last.step:
                return  # a repeated state: answered already
            if last is not None and msg.step < last.step:
                last = None  # steps only grow: a restarted plant, counting from 0 again
            if last is not None:  # not across a restart or a silence: no period of seconds
                self.arrivals.record(now - self._last_arrival)
            self._plant_lost = False
            self._last_state, self._last_arrival = msg, now
            self._silence.heard(now)
            steps = 1 if last is None else msg.step - last.step
            out = self.sequencer.step(_measurement(msg), dt=steps * self.dt,
                                      now=msg.step * self.dt)
            if out.sample is not None:  # a trial step: count its state's late command
                first = out.caught_up[0] if out.caught_up else out.sample
                if first.k == 0:
                    self._late_in_trial = 0
                self._late_in_trial += msg.command_age > 0
            command = ValveCommand(step=msg.step, mass_flow_1=out.mass_flow_1,
                                   mass_flow_2=out.mass_flow_2)
            command.header.stamp = self.get_clock().now().to_msg()
            self.command_pub.publish(command)
            self._publish_step_outputs(out)

    def _watch_plant(self) -> None:
        """Close the valves and abort a running trial when no state came for ``watchdog_timeout``.

        Runs in the loop thread, at every wake-up.
        """
        now = time.monotonic()
        with self._lock:
            silent = self._silence.wake(now)
            if self._last_arrival is None \
                    or silent <= self.get_parameter("watchdog_timeout").value:
                return
            age = now - self._last_arrival
            self._plant_lost = True
            reason = f"watchdog: no plant state for {age * 1e3:.0f} ms" + (
                f" ({silent * 1e3:.0f} ms of it awake: this process was paused too)"
                if age - silent > OWN_PAUSE_PERIODS * self.dt else "")
            result = self._abort_run(reason)
            command = ValveCommand(step=self._last_state.step)  # zero flow: valves closed
            command.header.stamp = self.get_clock().now().to_msg()
            self.command_pub.publish(command)
            if result is not None:
                self._publish_result(result)

    def _publish_timing(self) -> None:
        with self._lock:
            stats = self.arrivals.take_stats()
        self.timing_pub.publish(loop_timing_message("controller", stats,
                                                    self.get_clock().now().to_msg()))

    # --- helpers -----------------------------------------------------------------------------
    def _abort_run(self, reason: str):
        """End a run in progress with ``reason`` (lock held): the run event and the log.

        The caller publishes the returned result of the trial cut short, if any.
        """
        running = self.sequencer.phase.running
        result = self.sequencer.abort(reason)
        if running:
            self._publish_event(RunEvent.ABORTED, reason)
            where = f"trial {result.trial}" if result else "approach or rest"
            self.get_logger().error(f"run aborted in its {where}: {reason}")
        return result

    def _publish_step_outputs(self, out: StepOutput) -> None:
        for s in (*out.caught_up, out.sample):
            if s is None:
                continue
            self.sample_pub.publish(TrialSample(
                trial=s.trial, k=s.k, trajectory_id=s.trajectory_id, reference=s.reference,
                angle=s.angle, error=s.error, feedforward_torque=s.feedforward_torque,
                feedback_torque=s.feedback_torque))
        if out.result is not None:
            self._publish_result(out.result)
            if self.sequencer.phase is Phase.DONE:
                self._publish_event(RunEvent.FINISHED)

    def _publish_event(self, event: str, message: str = "") -> None:
        traj = self.sequencer.trajectory
        msg = RunEvent(event=event, trajectory_id=traj.trajectory_id,
                       repetitions=self.sequencer.repetitions, samples=traj.samples,
                       tracked_samples=traj.tracked, sample_period=self.dt,
                       learning=self.sequencer.learning, message=message)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.event_pub.publish(msg)

    def _publish_result(self, r) -> None:
        result = TrialResult(
            trial=r.trial, trajectory_id=r.trajectory_id, learning=self.sequencer.learning,
            samples=r.samples,
            expected_samples=r.expected_samples, complete=r.complete,
            abort_reason=r.abort_reason, e_max=r.e_max, e_rms=r.e_rms,
            table_trial=r.table_trial, table_source=r.table_source,
            start_angle_error=r.start_angle_error, start_velocity=r.start_velocity)
        result.header.stamp = self.get_clock().now().to_msg()
        self.result_pub.publish(result)
        self.get_logger().info(
            f"trial {r.trial}: e_max {math.degrees(r.e_max):.4f} deg, e_rms "
            f"{math.degrees(r.e_rms):.4f} deg, start off by "
            f"{math.degrees(r.start_angle_error):.4f} deg, "
            f"{'complete' if r.complete else r.abort_reason}, "
            f"table {r.table_source}"
            + (f", {r.caught_up} samples played late (caught up)" if r.caught_up else "")
            + (f", {self._late_in_trial} states integrated with a late command"
               if self.mode == "realtime" else ""))

    def shutdown(self) -> None:
        """Deactivate, as a ros2_control controller does.

        The run ends ("stopped", with the result of a trial cut short) and zero flow is
        commanded, then the loop thread stops.
        """
        self.state_loop.stop()
        with self._lock:
            running = self.sequencer.phase.running
            result = self.sequencer.stop("the controller was shut down")
            if running:
                self._publish_event(RunEvent.STOPPED, "the controller was shut down")
                self.get_logger().info("shut down in a run: run stopped, valves closed")
            if result is not None:
                self._publish_result(result)
            # Zero flow, the valves' safe state, answering the newest state of the plant.
            last = self._last_state
            command = ValveCommand(step=last.step if last is not None else 0)
            command.header.stamp = self.get_clock().now().to_msg()
            self.command_pub.publish(command)
        wait_for_acks(self.command_pub, self.event_pub, self.result_pub)


def _measurement(msg: PlantState) -> Measurement:
    return Measurement(msg.angle, msg.velocity, msg.pressure_1, msg.pressure_2)


def main(args=None) -> int:
    return run_node(ControllerNode, "controller", (ProfileError, GainsError, ValueError), args)


if __name__ == "__main__":
    sys.exit(main())
