"""Timers that pace a node's plumbing on the steady clock, never on the node's clock.

Under ``use_sim_time`` a node's clock stands still until ``/clock`` runs, and it stops with the
clock's publisher. A timer that must fire whether simulated time runs or not (discovery,
repeats, watchdogs, diagnostics, the ILC's ordering grace) is made here: steady time is
monotonic wall time, never paused and never set back.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.clock import Clock, ClockType


def steady_timer(node, period: float, callback: Callable[[], None]):
    """A timer of ``node`` that calls ``callback`` every ``period`` seconds of steady time."""
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))
