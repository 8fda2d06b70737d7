"""A periodic loop on absolute wall-clock deadlines, with honest timing statistics.

Used by the plant in ``realtime`` mode (its clock sets the pace of the stack: the controller
answers each state as it arrives). A best-effort ROS timer drifts and hides late cycles; this
loop sleeps to absolute deadlines (``time.sleep`` on Python >= 3.11 uses ``clock_nanosleep``
and releases the GIL, so the executor thread keeps serving callbacks), so a late cycle does not
shift the ones after it. If the loop falls behind by more than a few periods it skips the
missed deadlines instead of bursting to catch up, and counts them as late.

The 1 kHz input of the loop (the plant's commands) is taken by the loop thread itself
(:func:`take_all` on a :func:`loop_subscription`), not by the executor: rclpy's executor
spends several hundred µs of Python per message (it rebuilds its wait set and runs a task each
time), holding the GIL, so at 1 kHz its thread used about half a core in each process and
delayed the loop thread's wake-ups. With the input taken in the loop, the executor only serves
services, parameters and the timing report.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.callback_groups import CallbackGroup

LATE_FACTOR = 1.5  # a period longer than 1.5 x the target counts as a late cycle
MAX_PRIORITY = 99  # the highest SCHED_FIFO priority of Linux


def make_process_realtime(priority: int) -> str:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (0: leave them).

    A SCHED_FIFO thread runs before every normally scheduled thread on its core as soon as it
    wakes. All threads, not only the 1 kHz loop: the middleware's own threads receive the
    loop's messages and wake the loop, and under normal scheduling the other processes (the
    ILC, a recorder, a build) delay them. Threads started later
    (the node's loops, new middleware threads) inherit the policy from the thread that starts
    them. What is left is the time the host takes from the guest.

    Returns:
        What the process runs under, for the node's log: "SCHED_FIFO priority N (k threads)",
        or "normal scheduling ..." with the reason when the policy could not be set (no
        CAP_SYS_NICE and no rtprio limit, or not Linux): the node then runs, less punctually.
    """
    if isinstance(priority, bool) or not isinstance(priority, int) \
            or not 0 <= priority <= MAX_PRIORITY:
        raise ValueError(f"priority must be an integer in [0, {MAX_PRIORITY}], got {priority!r}")
    if priority == 0:
        return "normal scheduling (realtime priority 0)"
    try:
        threads = [int(tid) for tid in os.listdir("/proc/self/task")]
        for tid in threads:
            with contextlib.suppress(ProcessLookupError):  # the thread ended meanwhile
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as exc:
        return (f"normal scheduling: SCHED_FIFO priority {priority} refused ({exc}); grant "
                "CAP_SYS_NICE or an rtprio limit (ulimit -r) for punctual cycles")
    return f"SCHED_FIFO priority {priority} ({len(threads)} threads)"


@dataclass(frozen=True)
class LoopStats:
    """Timing of the cycles in one reporting window. Periods in seconds."""

    target_period: float
    cycles: int
    late_cycles: int
    period_mean: float
    period_p50: float
    period_p99: float
    period_max: float
    jitter_std: float


class PeriodRecorder:
    """Fixed-size record of loop periods (no allocation per cycle), summarised on demand.

    Attributes:
        cycles: Periods recorded since the start (all windows).
        late_cycles: Of them, those longer than ``LATE_FACTOR`` times the target.
    """

    def __init__(self, target_period: float, capacity: int = 200_000) -> None:
        self.target_period = target_period
        self._periods = np.zeros(capacity)
        self._count = 0
        self.cycles = 0
        self.late_cycles = 0

    def record(self, period: float) -> None:
        self.cycles += 1
        self.late_cycles += period > LATE_FACTOR * self.target_period
        if self._count < self._periods.size:
            self._periods[self._count] = period
            self._count += 1

    def periods(self) -> np.ndarray:
        """The periods recorded so far in this window, s (a copy)."""
        return self._periods[: self._count].copy()

    def take_stats(self) -> LoopStats:
        """Statistics of the window so far; starts a new window."""
        p = self._periods[: self._count]
        self._count = 0
        if p.size == 0:
            return LoopStats(self.target_period, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return LoopStats(
            target_period=self.target_period,
            cycles=int(p.size),
            late_cycles=int(np.count_nonzero(p > LATE_FACTOR * self.target_period)),
            period_mean=float(p.mean()),
            period_p50=float(np.percentile(p, 50)),
            period_p99=float(np.percentile(p, 99)),
            period_max=float(p.max()),
            jitter_std=float(p.std()),
        )


def loop_timing_message(timing_type, loop: str, stats: LoopStats, stamp, **counts):
    """The ``loop_timing`` report of one window, a ``timing_type`` message.

    ``timing_type`` is the node's timing message: a header, ``loop`` (which loop), the fields
    of LoopStats and those of ``counts`` (the plant's command counters).
    """
    msg = timing_type(loop=loop, **asdict(stats), **counts)
    msg.header.stamp = stamp
    return msg


class LoopThread:
    """A daemon thread that runs ``_run`` from :meth:`start` until :meth:`stop`.

    :meth:`stop` waits for it; ``_run`` checks ``_stop``. The base of the nodes' loops.
    """

    STOP_WAIT = 2.0  # s: the longest stop() waits for the thread

    def __init__(self, name: str) -> None:
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=self.STOP_WAIT)

    def _run(self) -> None:
        raise NotImplementedError


class RealtimeLoop(LoopThread):
    """Calls ``cycle(now, period)`` every ``period`` seconds on a dedicated thread.

    ``now`` is the monotonic time of the cycle's start, ``period`` the measured time since the
    previous cycle's start. ``alive`` (a node's
    ``context.ok``): when a cycle raises while it is false (SIGINT shut the context down before
    the node stopped its loop), the loop ends quietly.
    """

    MAX_BEHIND_PERIODS = 5

    def __init__(self, period: float, cycle: Callable[[float, float], None],
                 alive: Callable[[], bool] = lambda: True) -> None:
        if not period > 0:
            raise ValueError("period must be > 0")
        self.period = period
        self._cycle = cycle
        self._alive = alive
        self.recorder = PeriodRecorder(period)
        super().__init__("realtime-loop")

    def _run(self) -> None:
        period = self.period
        deadline = time.monotonic()
        previous = None
        while not self._stop.is_set():
            now = time.monotonic()
            if previous is not None:
                self.recorder.record(now - previous)
            measured = period if previous is None else now - previous
            previous = now
            try:
                self._cycle(now, measured)
            except Exception:
                if self._alive():
                    raise
                return
            deadline += period
            behind = time.monotonic() - deadline
            if behind > self.MAX_BEHIND_PERIODS * period:
                deadline += (int(behind / period)) * period  # skip, do not burst
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)


class TakenByLoop(CallbackGroup):
    """Callback group of subscriptions that a loop thread reads itself (:func:`take_all`).

    No executor waits on them or runs their callbacks.
    """

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


def wall_stamp() -> Time:
    """The wall clock now as a message stamp: what a realtime node's clock reads.

    A realtime node refuses ``use_sim_time``, so its ROS clock is the system clock; this reads
    it without rclpy's ``Clock.now().to_msg()``, which costs about ten times more per cycle.
    """
    ns = time.time_ns()
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _never_called(_msg) -> None:
    """The callback of a loop subscription (no executor runs it)."""


def loop_subscription(node, msg_type, topic: str, qos):
    """A subscription of ``node`` that only a loop thread reads (:func:`take_all`)."""
    return node.create_subscription(msg_type, topic, _never_called, qos,
                                    callback_group=TakenByLoop())


def take_all(subscription, receive: Callable[[object], object] | None = None) -> list:
    """Every message queued on ``subscription``, oldest first (empty if none).

    ``receive``: what each message goes through first; the messages it returns None for are
    left out (``member_topics.Receiver``: the MAC).
    """
    messages = []
    handle, msg_type = subscription.handle, subscription.msg_type
    with handle:
        while (taken := handle.take_message(msg_type, False)) is not None:
            messages.append(taken[0])
    if receive is None:
        return messages
    return [msg for msg in messages if receive(msg) is not None]
