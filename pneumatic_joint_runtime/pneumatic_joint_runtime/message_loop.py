"""A thread that handles every message of one subscription, woken by the middleware.

Used by the plant and the controller in ``lockstep`` mode, where each step is one message
each way, and by the controller in ``realtime`` mode, where it answers each of the plant's
states as it arrives (the plant's wall-clock loop sets the pace).
The executor rebuilds a wait set of every timer, service, parameter service and guard condition
of the node for each callback and runs it as a task; this loop waits on a wait set of its one
subscription only and takes the messages itself, which costs a fraction of the executor's
Python per message (the lockstep benchmark sets the loop against a ping-pong). The executor
keeps serving services, parameters and timers on the main thread.

rclpy has no public wait-set API; this uses the one its executors are built on
(``_rclpy.WaitSet``, the same calls as ``rclpy.executors.Executor._wait_for_ready_callbacks``).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable

from rclpy.exceptions import InvalidHandle
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from pneumatic_joint_runtime.realtime_loop import LoopThread, loop_subscription

WAKE_PERIOD = 0.1  # s: by default the loop checks for stop() and shutdown every 0.1 s


class MessageLoop(LoopThread):
    """Calls ``handle(msg)`` for every message of ``topic`` in arrival order, on its own thread.

    The subscription is a :func:`~pneumatic_joint_runtime.realtime_loop.loop_subscription` (no
    executor serves it). A message rclpy fails to take (a publisher killed mid-write) is
    logged and lost; an exception of ``handle`` is logged with its traceback and the loop goes
    on: no node dies of one message. Once the node's context is shut down (SIGINT) the loop
    ends quietly.

    ``on_wake()``, if given, is called after every wake-up, with or without messages, at
    least every ``wake_period`` seconds: a watchdog for a silent publisher.

    ``receive``, if given, sees each message first; one it returns None for is refused, not
    handled (``member_topics.Receiver``: the MAC).

    ``batch_period`` > 0: after handling what a wake-up brought, the loop pauses that long
    (s) before it waits again, so that a stream is taken in batches of what queued meanwhile
    instead of one wake-up per message. For a receiver that need not answer each message at
    once (the ILC's trial samples): it saves the wake-up's cost per message (the thread's
    wake, the wait set) at the price of that much latency. The subscription's queue must
    hold a period's messages.
    """

    def __init__(self, node, msg_type, topic: str, qos, handle: Callable[[object], None],
                 wake_period: float = WAKE_PERIOD,
                 on_wake: Callable[[], None] | None = None,
                 receive: Callable[[object], object] | None = None,
                 batch_period: float = 0.0) -> None:
        if not 0 < wake_period <= WAKE_PERIOD:
            raise ValueError(f"wake_period must be in (0, {WAKE_PERIOD}] s, got {wake_period!r}")
        if not 0 <= batch_period <= WAKE_PERIOD:
            raise ValueError(f"batch_period must be in [0, {WAKE_PERIOD}] s, got "
                             f"{batch_period!r}")
        self._batch_period = batch_period
        self._node = node
        self._handle = handle
        self._wake_ns = round(wake_period * 1e9)
        self._on_wake = on_wake
        self._receive = receive
        self.subscription = loop_subscription(node, msg_type, topic, qos)
        super().__init__(f"message-loop {topic}")  # stop() waits one wake period at most

    def _alive(self) -> bool:
        return not self._stop.is_set() and self._node.context.ok()

    def _run(self) -> None:
        sub, context = self.subscription, self._node.context
        wait_set = None
        while self._alive():
            messages = []
            try:
                with sub.handle, context.handle:
                    if wait_set is None:
                        wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context.handle)
                    wait_set.clear_entities()
                    wait_set.add_subscription(sub.handle)
                    wait_set.wait(self._wake_ns)
                    while (taken := sub.handle.take_message(sub.msg_type, False)) is not None:
                        messages.append(taken[0])
            except InvalidHandle:
                return  # the subscription or the context was destroyed: nothing to wait for
            except RuntimeError as exc:
                if not self._alive():
                    return  # shutting down: the context went away under the wait
                # One message rclpy could not take (a publisher killed mid-write); those
                # taken before it are handled below. Pause a wake period, in case it repeats.
                self._node.get_logger().warning(f"waiting for or taking a message failed, "
                                                f"one is lost: {exc}")
                time.sleep(self._wake_ns / 1e9)
            if self._receive is not None:
                messages = [msg for msg in messages if self._receive(msg) is not None]
            for msg in messages:
                if not self._call(self._handle, msg):
                    return
            if self._on_wake is not None and not self._call(self._on_wake):
                return
            if messages and self._batch_period:
                self._stop.wait(self._batch_period)

    def _call(self, function: Callable, *args) -> bool:
        """Run one callback; an exception is logged (the loop goes on). False: shutting down."""
        try:
            function(*args)
        except Exception:
            if not self._alive():
                return False
            what = "handling a message" if args else "on_wake"
            self._node.get_logger().error(f"{what} failed:\n{traceback.format_exc()}")
        return True
