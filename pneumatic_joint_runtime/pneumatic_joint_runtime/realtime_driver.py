"""The realtime drivers: the plant's 1 kHz wall-clock loop is the cycle of the stack.

Like the cycle of a synchronous fieldbus: the plant's loop (``realtime_loop``, absolute
deadlines) takes the commands that arrived, integrates one step and publishes the state; the
controller answers each state as it arrives, on a thread of its own (``message_loop``). Both
take their 1 kHz input themselves, not through the executor, and run under SCHED_FIFO when the
process may (``make_process_realtime``). Both publish their timing on ``loop_timing``, as the
message type their node passes (``loop_timing_message``).

- :class:`RealtimePlantDriver` runs a :class:`~pneumatic_joint_runtime.stepped_system.SteppedPlant`:
  step n -> n+1 is integrated with the command that answers the state of step
  n + 1 - ``delay_steps`` (``answer_buffer``): a command that has not arrived in time is
  replaced by the newest older one and counted late, so the loop's delay is the same for
  every step and a trial repeats as long as the commands keep their deadline (with a delay of
  1 the integration is that of lockstep). No command for ``input_timeout``: the safe input.
- :class:`RealtimeControllerDriver` runs a
  :class:`~pneumatic_joint_runtime.stepped_system.SteppedController`: the time step and the
  time are those of the plant's steps, so states lost in a stall make the controller see a
  longer step. No fresh state for ``input_timeout``: the safe command, and the run in
  progress ends; the next state starts afresh (a new plant, or the old one back). The silence
  is counted in the controller's own waking time (``silence_watchdog``), so a pause of the
  controller's process is not taken for the plant's. A state that shows the plant reset or
  following another controller ends the run in progress (``SteppedController.run_problem``).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from builtin_interfaces.msg import Time

from pneumatic_joint_runtime.answer_buffer import AnswerBuffer
from pneumatic_joint_runtime.diagnostics import ERROR, OK, WARN, Status
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.message_source import MessageSource
from pneumatic_joint_runtime.realtime_loop import (
    PeriodRecorder,
    RealtimeLoop,
    loop_subscription,
    loop_timing_message,
    make_process_realtime,
    take_all,
    wall_stamp,
)
from pneumatic_joint_runtime.silence_watchdog import SilenceWatchdog
from pneumatic_joint_runtime.steady_timer import steady_timer
from pneumatic_joint_runtime.stepped_system import (
    Driver,
    SteppedController,
    SteppedPlant,
    safe_answer,
)
from pneumatic_joint_runtime.topic_qos import STREAM_SUBSCRIPTION_QOS

#: Default of the plant's input timeout, s: the age of the latest command after which the
#: safe input is applied.
DEFAULT_INPUT_TIMEOUT = 0.02
#: Share of a report period's steps integrated with a late command above which it warns.
LATE_SHARE_WARN = 0.01
#: One wake-up of the controller's watchdog counts at most this many periods of the plant's
#: silence (a longer gap between wake-ups is a pause of this process, not the plant's).
OWN_PAUSE_PERIODS = 5


def refuse_sim_time(node) -> None:
    """Refuse ``use_sim_time`` for a realtime node: its loop runs on the wall clock.

    Under sim time its stamps would be zero (nothing publishes ``/clock`` in realtime).

    Raises:
        ValueError: ``use_sim_time`` is true (a configuration error).
    """
    if node.get_parameter("use_sim_time").value:
        raise ValueError("use_sim_time is for lockstep mode: a realtime node runs on the wall "
                         "clock (its stamps would be zero); start it without use_sim_time")


class _TimingReport:
    """The ``loop_timing`` publisher and the timer that publishes a window's statistics."""

    def __init__(self, node, timing_type, loop: str, report_period: float,
                 window: Callable[[], tuple[object, dict]]) -> None:
        self._node, self._type, self._loop, self._window = node, timing_type, loop, window
        self._pub = node.create_publisher(timing_type, "loop_timing", 10)
        steady_timer(node, report_period, self._publish)

    def _publish(self) -> None:
        stats, counts = self._window()
        self._pub.publish(loop_timing_message(self._type, self._loop, stats,
                                              self._node.get_clock().now().to_msg(), **counts))


class RealtimePlantDriver(Driver):
    """Steps ``plant`` every ``period`` s of wall time with the command due.

    Args:
        node: The plant's node.
        plant: What is stepped.
        command_type: The message type of the commands, taken from ``topic``.
        topic: The command topic.
        period: The loop period, s.
        input_timeout: The current age of the latest command after which the safe input
            applies, s.
        delay_steps: Steps between a state and the integration that uses its answer (>= 1).
        priority: SCHED_FIFO priority of the process's threads (0: normal scheduling).
        report_period: Period of the ``loop_timing`` report, s.
        timing_type: The message type of the ``loop_timing`` report (``loop_timing_message``).
    """

    def __init__(self, node, plant: SteppedPlant, command_type, topic: str, period: float,
                 input_timeout: Callable[[], float], delay_steps: int, priority: int,
                 report_period: float, timing_type) -> None:
        super().__init__()  # the loop thread and the executor share the plant
        refuse_sim_time(node)
        self.commands = AnswerBuffer(delay_steps)
        self.sources = MessageSource(input_timeout, lambda: node.count_publishers(topic) > 1,
                                     "command", node.get_logger())
        self._node, self._plant, self._period = node, plant, period
        self._command_type, self._topic = command_type, topic
        self._input_timeout = input_timeout
        self._priority, self._report_period = priority, report_period
        self._timing_type = timing_type
        self._reported = (0,) * 6  # the counts of the last status

    def start(self) -> None:
        """Run the loop (the node's entities are its own)."""
        self._node.get_logger().info(make_process_realtime(self._priority))
        self._receive = self._node.membership.receiver(self._command_type, "command")
        self._subscription = loop_subscription(self._node, self._command_type, self._topic,
                                               STREAM_SUBSCRIPTION_QOS)
        self._loop = RealtimeLoop(self._period, self._cycle, self._node.context.ok)
        _TimingReport(self._node, self._timing_type, "plant", self._report_period,
                      self._window)
        self._loop.start()

    def restart(self) -> None:
        """Return the plant to its initial state; the next state is the first of it."""
        with self.lock:
            step = self._plant.step
            self.commands.restart(step + 1)
            self._plant.restart(step)

    def _cycle(self, now: float, _period: float) -> None:
        arrived = [m for m in take_all(self._subscription, self._receive)
                   if self.sources.accept(m.source, now)]
        with self.lock:
            step = self._plant.step
            self.commands.receive(arrived, now, step)
            self._plant.update(self.commands.due(step, now, self._input_timeout()))
            self._plant.publish(wall_stamp(), self.commands.last_lateness)

    def _window(self):
        return self._loop.recorder.take_stats(), {"missed_commands": self.commands.missed,
                                                  "late_commands": self.commands.late}

    def status(self) -> Status:
        """The diagnostics of the loop: late (over 1 %) or foreign (WARN), missed (ERROR).

        Late: loop cycles and commands; missed: steps without any command.
        """
        recorder = self._loop.recorder if self._loop is not None else PeriodRecorder(1.0)
        with self.lock:
            counts = (self._plant.step, self.commands.late, self.commands.missed,
                      self.sources.foreign, recorder.cycles, recorder.late_cycles)
        new = dict(zip(("steps", "late", "missed", "foreign", "cycles", "late_cycles"),
                       (now - before for now, before in zip(counts, self._reported, strict=True)),
                       strict=True))
        self._reported = counts
        values = dict(zip(("step", "late_commands", "missed_commands", "foreign_commands",
                           "cycles", "late_cycles"), counts, strict=True), mode="realtime")
        if new["missed"] and new["late_cycles"]:  # this process may have been paused
            return Status(ERROR, f"{new['missed']} steps with the safe input since the last "
                                 f"report, with {new['late_cycles']} late cycles of the plant's "
                                 "own loop: this process paused, or the controller gone",
                          values)
        if new["missed"]:
            return Status(ERROR, f"{new['missed']} steps with the safe input since the last "
                                 "report: no command (controller gone?)", values)
        if new["steps"] and new["late"] > LATE_SHARE_WARN * new["steps"]:
            return Status(WARN, f"{new['late']} of {new['steps']} steps integrated with a late "
                                "command", values)
        if new["cycles"] and new["late_cycles"] > LATE_SHARE_WARN * new["cycles"]:
            return Status(WARN, f"{new['late_cycles']} of {new['cycles']} loop cycles late",
                          values)
        if new["foreign"]:
            return Status(WARN, f"{new['foreign']} commands of a foreign source ignored",
                          values)
        return Status(OK, f"realtime, at step {counts[0]}", values)

    def summary(self) -> str:
        """What the driver counted, for the node's closing log line."""
        c = self.commands
        return (f"{self._plant.step} steps: {c.late} with a late command (the newest older one "
                f"held; steps late: {c.lateness_summary()}), {c.missed} with the safe input "
                "(no command)")


class RealtimeControllerDriver(Driver):
    """Answers each state of the plant as it arrives, with a watchdog on the plant's silence.

    Args:
        node: The controller's node.
        controller: What answers.
        state_type: The message type of the states, taken from ``topic``.
        topic: The state topic.
        command_publisher: Where the commands go.
        period: The plant's step, s.
        input_timeout: The current longest silence of the plant, s.
        priority: SCHED_FIFO priority of the process's threads (0: normal scheduling).
        report_period: Period of the ``loop_timing`` report, s.
        timing_type: The message type of the ``loop_timing`` report (``loop_timing_message``).
        input_status: The diagnostics of the states: (the last state or None, its arrival
            in monotonic time or None, the input timeout, whether the controller is idle).
    """

    def __init__(self, node, controller: SteppedController, state_type, topic: str,
                 command_publisher, period: float, input_timeout: Callable[[], float],
                 priority: int, report_period: float, timing_type,
                 input_status: Callable[[object, float | None, float, bool], Status]) -> None:
        super().__init__()  # the loop thread and the executor share the controller
        refuse_sim_time(node)
        self.last_state = None
        self._node, self._controller, self._period = node, controller, period
        self._state_type, self._topic = state_type, topic
        self._command_pub = command_publisher
        self._input_timeout = input_timeout
        self._priority, self._report_period = priority, report_period
        self._timing_type, self._input_status = timing_type, input_status
        self._arrivals = PeriodRecorder(period)
        self._last_arrival: float | None = None  # wall time the last state came
        self._plant_lost = False  # the watchdog fired since the last state
        self._silence = SilenceWatchdog(max_step=OWN_PAUSE_PERIODS * period)
        self.plants = MessageSource(input_timeout, lambda: node.count_publishers(topic) > 1,
                                    "plant state", node.get_logger())

    def start(self) -> None:
        """Answer the plant's states (the node's entities are its own)."""
        self._node.get_logger().info(make_process_realtime(self._priority))
        # The watchdog looks every period, also when no state comes.
        self._loop = MessageLoop(self._node, self._state_type, self._topic,
                                 STREAM_SUBSCRIPTION_QOS, self._on_state,
                                 wake_period=self._period, on_wake=self._watch_plant,
                                 receive=self._node.membership.receiver(self._state_type,
                                                                        "plant state"))
        _TimingReport(self._node, self._timing_type, "controller", self._report_period,
                      self._window)
        self._loop.start()

    def release(self) -> None:
        """Nothing is held in realtime: the plant's loop does not wait (lock held)."""

    def safe_command(self):
        """The controller's safe command, answering the newest state (lock held)."""
        return safe_answer(self.stamp(), self._controller, self.last_state)

    def stamp(self) -> Time:
        """The controller's time now: the wall clock (a realtime node's clock)."""
        return wall_stamp()

    def status(self) -> Status:
        """The diagnostics of the plant's states: ERROR while the watchdog holds the valves."""
        with self.lock:
            if self._plant_lost:
                return Status(ERROR, "watchdog: the plant is silent, zero flow commanded",
                              {"last_step": self.last_state.step})
            status = self._input_status(self.last_state, self._last_arrival,
                                        self._input_timeout(), self._controller.idle())
            arrivals = self._arrivals
        status.values.update(state_arrivals=arrivals.cycles,
                             late_arrivals=arrivals.late_cycles)
        return status

    def _on_state(self, msg) -> None:
        """(Loop thread.) Answer a state at once, in the plant's time."""
        now = time.monotonic()
        with self.lock:  # also over the publishing: it reads the controller's run
            if not self.plants.accept(msg.source, now):
                return  # not the plant this controller follows
            reason = self._controller.run_problem(msg)
            if reason is not None:
                self._controller.input_lost(reason)
            last = None if self._plant_lost else self.last_state
            if last is not None and msg.step == last.step:
                return  # a repeated state: answered already
            if last is not None and msg.step < last.step:
                last = None  # steps only grow: a restarted plant, counting from 0 again
            if last is not None:  # not across a restart or a silence: no period of seconds
                self._arrivals.record(now - self._last_arrival)
            self._plant_lost = False
            self.last_state, self._last_arrival = msg, now
            self._silence.heard(now)
            steps = 1 if last is None else msg.step - last.step
            command = self._controller.update(msg, steps * self._period,
                                              msg.step * self._period)
            command.step = msg.step
            command.header.stamp = wall_stamp()
            self._command_pub.publish(command)
            self._controller.publish_outputs()

    def _watch_plant(self) -> None:
        """(Loop thread, every wake-up.) The safe command when no state came for the timeout."""
        now = time.monotonic()
        with self.lock:
            silent = self._silence.wake(now)
            if self._last_arrival is None or silent <= self._input_timeout():
                return
            age = now - self._last_arrival
            self._plant_lost = True
            self._command_pub.publish(self.safe_command())  # the valves first
            self._controller.input_lost(
                f"watchdog: no plant state for {age * 1e3:.0f} ms" + (
                    f" ({silent * 1e3:.0f} ms of it awake: this process was paused too)"
                    if age - silent > OWN_PAUSE_PERIODS * self._period else ""))

    def _window(self):
        with self.lock:
            return self._arrivals.take_stats(), {}
