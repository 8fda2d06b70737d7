"""Messages into the bag in log-time order: a reorder buffer between the recorder and the writer.

The recorder takes its subscriptions' queues one after the other, so the messages of two
topics come out in another order than they were received (all of one queue, then all of the
next). A bag file with a summary is read in log-time order through its index, but a file that
was cut (a full disk, a killed recorder) has none, and a linear reader such as ``rosbags``
refuses one whose messages are not in log-time order. So the messages wait here and go to the
writer sorted by log time, each with its own log time (the receive time), once no earlier one
can still come: after a round of takes that emptied every queue, every message received before
the round began has been taken (:meth:`LogTimeOrder.release` with that time).

A message taken after later ones were released (received just before a round began but not
yet in its queue when the round looked; or, under ``use_sim_time``, a ``/clock`` set back) is
released with the last released log time instead of its own, so that each file stays in order;
:attr:`LogTimeOrder.moved` counts those.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterator
from dataclasses import dataclass, field


@dataclass(order=True, frozen=True)
class Pending:
    """A message taken and not yet written."""

    log_time: int
    order: int  # taking order: equal log times keep it
    topic: str = field(compare=False)
    data: bytes = field(compare=False)
    publish_time: int = field(compare=False)


class LogTimeOrder:
    """Messages held until they can be written in log-time order.

    Attributes:
        moved: Messages released with a later log time than their own (they came too late).
        moved_by_max: The most a log time was moved, ns.
    """

    def __init__(self) -> None:
        self._heap: list[Pending] = []
        self._taken = 0
        self._last: int | None = None  # log time of the last message released
        self.moved = 0
        self.moved_by_max = 0

    def __len__(self) -> int:
        return len(self._heap)

    def push(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Hold a message taken now."""
        if self._last is not None and log_time < self._last:
            self.moved += 1
            self.moved_by_max = max(self.moved_by_max, self._last - log_time)
            log_time = self._last
        heapq.heappush(self._heap, Pending(log_time, self._taken, topic, data, publish_time))
        self._taken += 1

    def release(self, before: int) -> Iterator[Pending]:
        """The messages logged before ``before`` (every one of them has been taken), in order."""
        while self._heap and self._heap[0].log_time < before:
            yield self._pop()

    def drain(self) -> Iterator[Pending]:
        """Every message held, in order (nothing more will be taken)."""
        while self._heap:
            yield self._pop()

    def clear(self) -> int:
        """Forget every message held (they cannot be written); returns how many."""
        count = len(self._heap)
        self._heap.clear()
        return count

    def _pop(self) -> Pending:
        pending = heapq.heappop(self._heap)
        self._last = pending.log_time
        return pending
