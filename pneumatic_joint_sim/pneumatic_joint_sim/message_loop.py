"""A thread that handles every message of one subscription, woken by the middleware.

Used by the plant and the controller in ``lockstep`` mode, where each step is one message
each way: the lockstep counterpart of :class:`~pneumatic_joint_sim.realtime_loop.RealtimeLoop`.
The executor rebuilds a wait set of every timer, service, parameter service and guard condition
of the node for each callback and runs it as a task; this loop waits on a wait set of its one
subscription only and takes the messages itself. Measured on this 2-core VM: an rclpy echo
(ping-pong) went from 1.7-2.3 k to 2.7-4.4 k round trips/s when the echoing side used such a
loop. The executor keeps serving services, parameters and timers on the main thread.

rclpy has no public wait-set API; this uses the one its executors are built on
(``_rclpy.WaitSet``, the same calls as ``rclpy.executors.Executor._wait_for_ready_callbacks``).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable

from rclpy.exceptions import InvalidHandle
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from pneumatic_joint_sim.realtime_loop import LoopThread, loop_subscription

WAKE_PERIOD_NS = 100_000_000  # the loop checks for stop() and shutdown every 0.1 s


class MessageLoop(LoopThread):
    """Calls ``handle(msg)`` for every message of ``topic`` in arrival order, on its own thread.

    The subscription is a :func:`~pneumatic_joint_sim.realtime_loop.loop_subscription` (no
    executor serves it). A message rclpy fails to take (a publisher killed mid-write) is
    logged and lost; an exception of ``handle`` is logged with its traceback and the loop goes
    on: no node dies of one message. Once the node's context is shut down (SIGINT) the loop
    ends quietly.
    """

    def __init__(self, node, msg_type, topic: str, qos, handle: Callable[[object], None]) -> None:
        self._node = node
        self._handle = handle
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
                    wait_set.wait(WAKE_PERIOD_NS)
                    while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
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
                time.sleep(WAKE_PERIOD_NS / 1e9)
            for msg in messages:
                try:
                    self._handle(msg)
                except Exception:  # logged; the loop serves the next message
                    if not self._alive():
                        return
                    self._node.get_logger().error(
                        f"handling a message failed:\n{traceback.format_exc()}")
