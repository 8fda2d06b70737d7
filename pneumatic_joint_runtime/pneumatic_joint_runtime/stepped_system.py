"""What a timing driver runs: a plant's step and a controller's step, each written once.

The stack's two timing modes differ only in who sets the pace and how the 1 kHz exchange is
carried; the plant and the controller do the same thing in both. So each node implements one
of these protocols and a driver of the mode runs it (ros2_control's split of a controller's
``update(time, period)`` from the loop that calls it):

- lockstep (``lockstep_driver``): the plant owns simulated time, one message each way per step.
- realtime (``realtime_driver``): the plant's wall-clock loop is the cycle of the stack, the
  controller answers each state as it arrives.

The messages are duck-typed: a state and a command carry the ``step`` of the state (a command
answers the state of its step) and a ``header``; the drivers fill in a command's step and
stamp. Every call is made with the driver's ``lock`` held. The drivers take their 1 kHz
input through the node's ``membership`` (``member_topics.StackMembership``): only messages
with the stack's MAC reach the plant or the controller.
"""

from __future__ import annotations

import threading
from typing import Protocol


class SteppedPlant(Protocol):
    """A plant: one step of its state per command."""

    @property
    def step(self) -> int:
        """The step of the current state (it never goes back, also across a restart)."""

    def update(self, command) -> None:
        """Integrate the current step to the next with ``command`` (None: the safe input)."""

    def publish(self, stamp, command_age: int) -> None:
        """Publish the current state, stamped ``stamp``.

        ``command_age``: by how many steps the command of the last update was older than the
        one due (0 in lockstep).
        """

    def restart(self, first_step: int) -> None:
        """Return to the initial state, which is the state of step ``first_step``."""


class SteppedController(Protocol):
    """A controller: one command per state, and the outputs of the step."""

    def update(self, state, dt: float | None, now: float | None):
        """The command answering ``state``.

        ``dt``: the time since the last state, s, and ``now``: the state's time, s, both
        measured in the plant's steps (realtime, where states can be lost); None: one nominal
        step after the last (lockstep, where none is).

        The trial outputs of the step are kept for :meth:`publish_outputs`, published after the
        command (the plant waits for the command, nobody for the outputs).
        """

    def publish_outputs(self) -> None:
        """Publish the trial outputs of the last update."""

    def safe_command(self):
        """The command that brings the plant to its safe state (zero flow)."""

    def input_lost(self, reason: str) -> None:
        """The plant fell silent, went back or was reset, or follows another: end a run."""

    def run_problem(self, state) -> str | None:
        """Why a run in progress cannot go on with ``state``, or None.

        The plant was reset (a new epoch), or it follows another controller.
        """

    def idle(self) -> bool:
        """True when no run is in progress (lockstep then paces simulated time at wall time)."""

    def ready(self) -> bool:
        """False while the next step must wait (lockstep: for the next trial's table)."""

    def proceed_unready(self, waited: float) -> None:
        """Waited ``waited`` s wall time for :meth:`ready` in vain: go on without it."""


def safe_answer(stamp, controller: SteppedController, last_state):
    """``controller``'s safe command answering ``last_state`` (step 0 before any)."""
    command = controller.safe_command()
    command.step = last_state.step if last_state is not None else 0
    command.header.stamp = stamp
    return command


class Driver:
    """What every driver has: the ``lock`` its node shares and a loop thread it stops."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self._loop = None  # the loop thread while the driver runs

    def stop(self) -> None:
        """Stop the driver: its loop thread ends."""
        if self._loop is not None:
            self._loop.stop()
            self._loop = None
