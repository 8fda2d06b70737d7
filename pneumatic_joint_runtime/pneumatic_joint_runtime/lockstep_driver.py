"""The lockstep drivers: one message each way per step, the plant owning simulated time.

The plant publishes the state of step k, waits for the command that answers step k, then
integrates to k+1. Results do not depend on the machine's speed: a slow controller (or one
that waits for the ILC's table of the next trial) makes simulated time wait, not the plant
run on. Both sides take the 1 kHz messages on a thread of their own (``message_loop``); the
executor serves the rest. Timeouts and repeats are counted in steady wall time: under
``use_sim_time`` the node clock is the plant's own ``/clock``, which stands still while the
plant waits.

- :class:`LockstepPlantDriver` runs a :class:`~pneumatic_joint_runtime.stepped_system.SteppedPlant`:
  until a controller is connected it only repeats the current state; a connected controller
  that stays silent for ``input_timeout`` gets the step done with the safe input, counted and
  logged. It publishes ``/clock`` (one lockstep plant per domain owns simulated time).
- :class:`LockstepControllerDriver` runs a
  :class:`~pneumatic_joint_runtime.stepped_system.SteppedController`: each state of step k is
  answered by one command stamped k; a repeated state gets the same command again; a state
  that goes back by more than one step (a restarted or reset plant) ends the run in progress
  and is served from there on; while the controller is not ready the state is held (at most
  ``hold_timeout``). A state that shows the plant reset or following another controller ends
  the run in progress (``SteppedController.run_problem``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

from pneumatic_joint_runtime.diagnostics import OK, WARN, Status
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.message_source import MessageSource
from pneumatic_joint_runtime.steady_timer import steady_timer
from pneumatic_joint_runtime.stepped_system import (
    Driver,
    SteppedController,
    SteppedPlant,
    safe_answer,
)
from pneumatic_joint_runtime.topic_qos import STREAM_PUBLISHER_QOS, STREAM_SUBSCRIPTION_QOS

#: s wall: how often a stalled lockstep plant repeats its state (discovery, a lost message).
REPEAT_PERIOD = 0.05
#: s wall: how often the controller side looks at the plant's silence and its own hold.
WAIT_CHECK_PERIOD = 0.01
#: Default of the plant's input timeout, s wall: generous, the controller may hold a step for
#: a few seconds while it waits for the ILC's table of the next trial.
DEFAULT_INPUT_TIMEOUT = 10.0


def sim_stamp(seconds: float) -> Time:
    """``seconds`` of simulated time as a message stamp."""
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=round((seconds - sec) * 1e9) % 1_000_000_000)


class LockstepPlantDriver(Driver):
    """Steps ``plant`` once per command that answers its current state.

    Args:
        node: The plant's node (subscriptions, timers, logging).
        plant: What is stepped.
        command_type: The message type of the commands, taken from ``topic``.
        topic: The command topic.
        state_publisher: The plant's state publisher: a controller is connected when it has a
            subscriber.
        period: The step, s of simulated time.
        input_timeout: The current timeout for a connected controller's answer, s wall.
        clock_decimation: ``/clock`` is published every this many steps.
    """

    def __init__(self, node, plant: SteppedPlant, command_type, topic: str, state_publisher,
                 period: float, input_timeout: Callable[[], float],
                 clock_decimation: int) -> None:
        super().__init__()  # the loop thread and the executor share the plant
        self.missed = 0  # steps done with the safe input: the controller stayed silent
        self._node, self._plant, self._period = node, plant, period
        self._command_type, self._topic = command_type, topic
        self._state_publisher = state_publisher
        self._input_timeout = input_timeout
        self._clock_decimation = clock_decimation
        self._clock_pub = node.create_publisher(Clock, "/clock", STREAM_PUBLISHER_QOS)
        self.sources = MessageSource(input_timeout, lambda: node.count_publishers(topic) > 1,
                                     "command", node.get_logger())
        self._last_published: tuple[int, float] | None = None  # (step, wall time)
        self._reported = (0, 0)  # missed and foreign commands at the last status
        self.clock_shared = False  # another node publishes this plant's /clock

    def start(self) -> None:
        """Publish the current state and answer commands (the node's entities are its own)."""
        steady_timer(self._node, REPEAT_PERIOD, self._watch)
        self._loop = MessageLoop(self._node, self._command_type, self._topic,
                                 STREAM_SUBSCRIPTION_QOS, self._on_command,
                                 receive=self._node.membership.receiver(self._command_type,
                                                                        "command"))
        with self.lock:
            self._publish()
        self._loop.start()

    def restart(self) -> None:
        """Return the plant to its initial state as a new step, and publish it."""
        with self.lock:
            self._plant.restart(self._plant.step + 1)  # a new step: no cached answer applies
            self._publish()

    def _publish(self) -> None:
        k = self._plant.step
        stamp = sim_stamp(k * self._period)
        if k % self._clock_decimation == 0:
            self._clock_pub.publish(Clock(clock=stamp))
        self._plant.publish(stamp, 0)
        self._last_published = (k, time.monotonic())

    def _watch_clock(self) -> None:
        """Warn once while another node publishes this plant's ``/clock``.

        Two lockstep stacks on one domain without their own ``/clock`` mix their simulated
        times: every node of either jumps back and forth between them.
        """
        topic = self._clock_pub.topic_name
        shared = self._node.count_publishers(topic) > 1
        if shared and not self.clock_shared:
            self._node.get_logger().warning(
                f"another node publishes {topic}: each lockstep stack on a domain needs a "
                f"clock of its own: remap it on every node of the stack (-r /clock:=/<stack "
                f"namespace>/clock)")
        self.clock_shared = shared

    def _on_command(self, msg) -> None:
        """(Loop thread.) The answer to the state last published: the next step."""
        with self.lock:
            if not self.sources.accept(msg.source, time.monotonic()):
                return  # not this plant's controller
            if msg.step != self._plant.step:
                return  # answers an older step (a repeated state); the step was done already
            self._plant.update(msg)
            self._publish()

    def _watch(self) -> None:
        """Repeat a state nobody answered (discovery, lost start); time out a silent controller."""
        self._watch_clock()
        connected = self._state_publisher.get_subscription_count() > 0
        with self.lock:
            if self._last_published is None:
                return
            k, published = self._last_published
            waited = time.monotonic() - published
            if connected and waited > self._input_timeout():
                self.missed += 1
                self._node.get_logger().warning(
                    f"no command for step {k} within {waited:.2f} s: step done with the safe "
                    f"input ({self.missed} missed)")
                self._plant.update(None)
                self._publish()
            elif waited >= REPEAT_PERIOD:
                self._publish()
                self._last_published = (k, published)  # a repeat does not restart the timeout

    def summary(self) -> str:
        """What the driver counted, for the node's closing log line."""
        return (f"{self._plant.step} steps, {self.missed} done with the safe input (no "
                "command)")

    def status(self) -> Status:
        """The diagnostics of the stepping: WARN for steps without command, foreign commands."""
        with self.lock:
            step, missed, foreign = self._plant.step, self.missed, self.sources.foreign
        new_missed, new_foreign = missed - self._reported[0], foreign - self._reported[1]
        self._reported = (missed, foreign)
        notes = ([f"{new_missed} steps done with the safe input (no command)"] * bool(new_missed)
                 + [f"{new_foreign} commands of a foreign source ignored"] * bool(new_foreign))
        message = f"lockstep, at step {step}" + (
            f"; since the last report {', '.join(notes)}" if notes else "")
        return Status(WARN if notes else OK, message,
                      {"mode": "lockstep", "step": step, "missed_commands": missed,
                       "foreign_commands": foreign})


class LockstepControllerDriver(Driver):
    """Answers each state of the plant with one command of ``controller``, stamped its step.

    Args:
        node: The controller's node.
        controller: What answers.
        state_type: The message type of the states, taken from ``topic``.
        topic: The state topic.
        command_publisher: Where the commands go.
        period: The step, s.
        input_timeout: The current longest silence of the plant in a run, s wall (a waiting
            lockstep plant repeats its state every ``REPEAT_PERIOD``: this long a silence is a
            plant gone).
        hold_timeout: The current longest hold of a state while the controller is not ready,
            s wall.
        input_status: The diagnostics of the states: (the last state or None, its arrival
            in monotonic time or None, the input timeout, whether the controller is idle).
    """

    def __init__(self, node, controller: SteppedController, state_type, topic: str,
                 command_publisher, period: float, input_timeout: Callable[[], float],
                 hold_timeout: Callable[[], float],
                 input_status: Callable[[object, float | None, float, bool], Status]) -> None:
        super().__init__()  # the loop thread and the executor share the controller
        self.last_state = None
        self._node, self._controller, self._period = node, controller, period
        self._state_type, self._topic = state_type, topic
        self._command_pub = command_publisher
        self._input_timeout, self._hold_timeout = input_timeout, hold_timeout
        self._input_status = input_status
        self._last_arrival: float | None = None  # wall time the last state came
        self._answered: tuple[int, object] | None = None  # the last step answered, its command
        self._pending = None  # a state held until the controller is ready
        self._hold_started = 0.0
        self._last_answer_time = 0.0
        self._next_check = 0.0  # monotonic time of the next look at the waits
        self.plants = MessageSource(input_timeout, lambda: node.count_publishers(topic) > 1,
                                    "plant state", node.get_logger())

    def start(self) -> None:
        """Answer the plant's states (the node's entities are its own)."""
        self._loop = MessageLoop(self._node, self._state_type, self._topic,
                                 STREAM_SUBSCRIPTION_QOS, self._on_state,
                                 on_wake=self._check_waits,
                                 receive=self._node.membership.receiver(self._state_type,
                                                                        "plant state"))
        self._loop.start()

    def stop(self) -> None:
        """Stop answering (the loop thread ends); a held state is dropped."""
        super().stop()
        with self.lock:
            self._pending = None

    def release(self) -> None:
        """Answer the held state if the controller is ready now (lock held)."""
        msg = self._pending
        if msg is None:
            return
        if not self._controller.ready():
            if self._hold_started == 0.0:
                self._hold_started = time.monotonic()
                self._node.get_logger().debug(f"holding the plant at step {msg.step} until "
                                              "the controller is ready")
            return
        self._pending = None
        self._hold_started = 0.0
        if self._controller.idle():
            # Nothing to learn or record: let simulated time pass at the wall-clock pace
            # instead of spinning both processes flat out between runs.
            time.sleep(max(0.0, self._last_answer_time + self._period - time.monotonic()))
        self._last_answer_time = time.monotonic()
        command = self._controller.update(msg, None, None)  # one nominal step
        command.step = msg.step
        command.header.stamp = msg.header.stamp
        self._answered = (msg.step, command)
        self._command_pub.publish(command)
        self._controller.publish_outputs()

    def safe_command(self):
        """The controller's safe command, answering the newest state (lock held)."""
        return safe_answer(self.stamp(), self._controller, self.last_state)

    def stamp(self) -> Time:
        """The controller's time now: the newest state's, the plant's simulated time.

        The controller takes its time from the states it answers, not from ``/clock``: a
        ``/clock`` subscription would wake the executor at the step rate (docs/design.md).
        """
        state = self.last_state
        return Time() if state is None else state.header.stamp

    def status(self) -> Status:
        """The diagnostics of the plant's states: ERROR when the plant is gone in a run."""
        with self.lock:
            return self._input_status(self.last_state, self._last_arrival,
                                      self._input_timeout(), self._controller.idle())

    def _on_state(self, msg) -> None:
        """(Loop thread.) Answer a state of the plant."""
        now = time.monotonic()
        with self.lock:
            if not self.plants.accept(msg.source, now):
                return  # not the plant this controller follows
            reason = self._controller.run_problem(msg)
            if reason is not None:
                self._controller.input_lost(reason)
            self.last_state, self._last_arrival = msg, now
            if self._answered is not None and msg.step == self._answered[0]:
                self._command_pub.publish(self._answered[1])  # the plant repeated the state
                return
            if self._answered is not None and msg.step < self._answered[0]:
                if msg.step + 1 >= self._answered[0]:
                    return  # an old state, overtaken
                # The plant went back (a new plant, or its reset): serve it from here on; a
                # run cannot go on across it.
                reason = (f"the plant went back from step {self._answered[0]} to {msg.step} "
                          "(restarted or reset)")
                self._node.get_logger().warning(reason)
                self._answered = None
                self._controller.input_lost(reason)
            self._pending = msg
            self.release()

    def _check_waits(self) -> None:
        """(Loop thread, every wake-up.) The plant's silence and the hold of a state.

        Looked at every ``WAIT_CHECK_PERIOD`` at most; the loop wakes at least every
        ``message_loop.WAKE_PERIOD``. On the loop thread, not on an executor timer: the
        executor's wake-up costs more than a step.
        """
        now = time.monotonic()
        if now < self._next_check:
            return
        self._next_check = now + WAIT_CHECK_PERIOD
        with self.lock:
            if self._last_arrival is not None and not self._controller.idle():
                silent = now - self._last_arrival
                if silent > self._input_timeout():
                    self._controller.input_lost(f"no plant state for {silent:.1f} s (lockstep)")
                    self._pending = None
            if self._pending is None or self._hold_started == 0.0:
                return
            waited = time.monotonic() - self._hold_started
            if waited > self._hold_timeout():
                self._controller.proceed_unready(waited)
                self.release()
