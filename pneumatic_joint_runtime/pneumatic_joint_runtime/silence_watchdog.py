"""How long a listener has heard nothing, counted in the time it was awake to listen.

The realtime controller's watchdog decides that the plant is gone when no state has come for
``watchdog_timeout``. Measured on the wall clock alone, that also fires when the controller's
own process was paused (on a shared machine the host takes the CPUs for tens of ms now and
then): its loop wakes up from its 1 ms wait before the plant, paused too, has published again,
and sees the whole pause as the plant's silence. A pause of the listener is no evidence
against the talker, so here each wake-up adds the time since the previous one, but at most
``max_step``; a plant that has died is still noticed at the listener's wake rate, within the
timeout plus a wake period.

ROS-free (plain wall-clock numbers in, seconds out), so the rule is tested on its own.
"""

from __future__ import annotations

import math


class SilenceWatchdog:
    """Silence of a talker, as seen by a listener that wakes up periodically.

    Args:
        max_step: The most one wake-up adds to the silence, s (> 0); a few wake periods.
    """

    def __init__(self, max_step: float) -> None:
        if not (math.isfinite(max_step) and max_step > 0):
            raise ValueError(f"max_step must be > 0, got {max_step!r}")
        self.max_step = float(max_step)
        self.silent = 0.0  # s
        self._last: float | None = None

    def heard(self, now: float) -> None:
        """A message came at wall time ``now`` (s): the silence is over."""
        self.silent, self._last = 0.0, now

    def wake(self, now: float) -> float:
        """The listener woke at wall time ``now`` (s); returns the silence so far, s."""
        if self._last is not None:
            self.silent += min(max(now - self._last, 0.0), self.max_step)
        self._last = now
        return self.silent
