"""The one sender of a stream a node follows, by the ``source`` id its messages carry.

The plant and the controller each draw a random 64-bit ``source`` at configure and put it in
every message of their streams: the plant in its states, the controller in its commands, run
events, trial samples and results. A receiver takes one source per stream: the first it
hears, until that one is gone, which is either silent for longer than the receiver's timeout
for it, or silent for ``MIN_SILENCE`` while the topic has no other publisher (its node left
the graph, as a stopped node does at once and a killed one when its lease ends). Messages of
any other source are counted and ignored, so a second controller, a script answering the
states or a replayed bag cannot drive the joint, teach the ILC or break lockstep's
determinism while the followed sender lives.

Not a security measure: a publisher that copies the source id of the messages it reads is
taken, and one heard before the real sender is followed (the PyPI wheels have no DDS
security; rclpy does not give a message's publisher).

ROS-free (the graph query is a callable), so the rule is tested on its own.
"""

from __future__ import annotations

from collections.abc import Callable

#: A foreign message is logged the first time and then every this many.
LOG_EVERY = 1000
#: The shortest silence of the followed source before another may take over, s: a realtime
#: timeout of tens of ms is a stall of this machine, not a sender gone.
MIN_SILENCE = 1.0


class MessageSource:
    """Which source's messages a receiver takes.

    Args:
        silence: The current longest silence of the followed source before another may take
            over, s (at least ``MIN_SILENCE``).
        others_present: True while the topic has more than one publisher.
        what: What the messages are, for the log ("command", "plant state").
        logger: Has ``info`` (a new source followed) and ``warning`` (foreign messages), as
            a node's logger.

    Attributes:
        source: The source followed (None before the first command).
        foreign: Messages of other sources ignored so far.
    """

    def __init__(self, silence: Callable[[], float], others_present: Callable[[], bool],
                 what: str, logger) -> None:
        self._silence, self._others_present, self._logger = silence, others_present, logger
        self._what = what
        self.source: int | None = None
        self.foreign = 0
        self._heard = 0.0

    def follows(self, source: int, now: float) -> bool:
        """Whether ``source`` is the one followed (heard at ``now``); never a takeover.

        For the messages that must not make a sender followed (an ILC's trial samples: only a
        run's start does); another source's are counted as foreign.
        """
        if source == self.source:
            self._heard = now
            return True
        self._ignore(source)
        return False

    def accept(self, source: int, now: float) -> bool:
        """Whether to take a message of ``source`` received at ``now`` (s, monotonic)."""
        silent = now - self._heard
        # The graph's word alone is not enough: a new publisher's first messages can come
        # before the graph shows it, so a lone publisher must also have been silent a while.
        if source != self.source and (
                self.source is None or silent > max(self._silence(), MIN_SILENCE)
                or (silent > MIN_SILENCE and not self._others_present())):
            if self.source is not None:
                self._logger.info(f"following the {self._what}s of source {source:016x} "
                                  f"(source {self.source:016x} is gone)")
            self.source = source
        return self.follows(source, now)

    def _ignore(self, source: int) -> None:
        self.foreign += 1
        if self.foreign % LOG_EVERY == 1:
            followed = "none yet" if self.source is None else f"{self.source:016x}"
            self._logger.warning(
                f"ignored a {self._what} of source {source:016x}: following {followed} "
                f"({self.foreign} foreign so far; a second publisher on the topic?)")
