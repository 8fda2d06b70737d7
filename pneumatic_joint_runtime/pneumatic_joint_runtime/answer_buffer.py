"""A realtime plant's commands, applied by the step they answer (a synchronous bus).

In realtime mode the plant's wall-clock loop is the cycle of the stack: it publishes the state
of step n, the controller answers it with a command stamped n, and the plant integrates
step n -> n+1 with the answer to the state of step ``n + 1 - delay_steps``. Applying commands by
step, not "the latest that arrived", makes the loop's delay the same for every step, so a
trial repeats from one to the next (the learning needs that) as long as the answers keep their
deadline; with ``delay_steps`` = 1 the integration is the lockstep one. An answer that has not
arrived in time is replaced by the newest older command and counted late, by how many steps.

ROS-free (duck-typed answers with a ``step``), so it is tested on its own; the
:class:`~pneumatic_joint_runtime.realtime_driver.RealtimePlantDriver` feeds it.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Iterable
from typing import Protocol


class Answer(Protocol):
    """An answer to the state of ``step`` (a valve command)."""

    step: int


class AnswerBuffer:
    """Answers received and not yet due, and the one in use.

    Args:
        delay_steps: Steps between a state and the integration that uses its answer (>= 1).

    Attributes:
        late: Steps integrated with an older command than the one due.
        last_lateness: Steps by which the command of the last :meth:`due` was older than the
            one due (0: on time, or the valves closed for want of any).
        missed: Steps integrated with the valves closed because no command had come for
            longer than the timeout (after the first command; none before it).
        lateness: Late steps by how many steps the command used was older than due.
    """

    def __init__(self, delay_steps: int) -> None:
        if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or delay_steps < 1:
            raise ValueError(f"delay_steps must be an integer >= 1, got {delay_steps!r}")
        self.delay_steps = delay_steps
        self.late = 0
        self.missed = 0
        self.lateness: Counter[int] = Counter()
        self._queued: deque[Answer] = deque(maxlen=1000)
        self._held: Answer | None = None
        self._last_arrival = -math.inf
        self._first_step = 0  # answers to earlier states are not taken (see restart)
        self.last_lateness = 0

    def receive(self, commands: Iterable[Answer], now: float, step: int) -> None:
        """Take the commands received at wall time ``now`` (s), in arrival order.

        ``step`` is the plant's current step (the last state published).

        A command answers a published state, so one for a later step answers another plant's
        states (this plant restarted and counts from 0 again, the old controller's answers
        are still in flight) and is ignored, as is one for a state before the newest
        answered (out of order) or before a :meth:`restart`. A second answer to the same
        state replaces the first: the newest answer counts (the controller's watchdog closes
        the valves that way).
        """
        for command in commands:
            if not self._first_step <= command.step <= step:
                continue
            self._last_arrival = now
            newest = self._queued[-1] if self._queued else self._held
            if newest is None or command.step > newest.step:
                self._queued.append(command)
            elif command.step == newest.step:
                if self._queued:
                    self._queued[-1] = command
                else:
                    self._held = command

    def due(self, step: int, now: float, timeout: float) -> Answer | None:
        """The answer to integrate ``step`` -> ``step + 1`` with at wall time ``now``.

        The answer to the state of ``step + 1 - delay_steps``; if it has not arrived, the
        newest older command (counted late); no command for longer than ``timeout`` (s):
        None, the safe input (valves closed; counted missed), and what was held is dropped (a
        command from before a silence is never applied after it). None too before the first
        answer.
        """
        self.last_lateness = 0
        if now - self._last_arrival > timeout:
            if self._last_arrival > -math.inf:
                self.missed += 1
            self._held = None
            self._queued.clear()
            return None
        wanted = step + 1 - self.delay_steps
        while self._queued and self._queued[0].step <= wanted:
            self._held = self._queued.popleft()
        if self._held is None:
            return None  # no answer yet to a state up to the one wanted (start-up)
        if self._held.step != wanted:
            self.last_lateness = wanted - self._held.step
            self.late += 1
            self.lateness[self.last_lateness] += 1
        return self._held

    def restart(self, first_step: int) -> None:
        """Forget every command, and take none that answers a state before ``first_step``.

        The plant was reset: answers to its old states must not drive the new one; the valves stay
        closed until a new state is answered.
        """
        self._queued.clear()
        self._held = None
        self._first_step = first_step

    def lateness_summary(self, limit: int = 8) -> str:
        """E.g. "112 by 1, 38 by 2" (late steps by steps late, the first ``limit``)."""
        return ", ".join(f"{n} by {steps}" for steps, n in sorted(self.lateness.items())[:limit]) \
            or "none"
