"""The ``main`` of every node executable of the stack.

It spins the node on the SingleThreadedExecutor. (rclpy's experimental EventsExecutor would
cost less per callback, but with the 7.1.6 wheel here its timers did not fire and the process
ignored SIGINT and SIGTERM, so it is not used.) A configuration error at start (bad profile,
gains or parameter) ends the process with exit code 2 and a one-line message instead of a
traceback; SIGINT, SIGTERM and SIGHUP (a closed terminal) stop it cleanly with 0, its
``shutdown`` running while the middleware still works (a second signal changes nothing). Once
running, nothing a message or a request brings ends the node: a message rclpy fails to take
is logged and lost, a callback that raises is logged with its traceback, and the node spins
on.
"""

from __future__ import annotations

import signal
import sys
import threading
import traceback
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

#: Signals that stop a node cleanly: its ``shutdown`` runs while the middleware still works
#: (the controller commands zero flow and ends the run, the plant closes its loop).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: Longest wait for reliable messages published at shutdown to be acknowledged, s.
SHUTDOWN_ACK_TIMEOUT = 1.0


def run_node(factory: Callable[[], Node], name: str,
             config_errors: tuple[type[BaseException], ...] = (ValueError,),
             args=None) -> int:
    stop = threading.Event()
    # Our own handlers: rclpy's would shut the context down before the node's shutdown ran.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in STOP_SIGNALS}
    node = None
    try:
        try:
            node = factory()
        except config_errors as exc:  # only start-up configuration ends the process with 2
            print(f"{name}: {exc}", file=sys.stderr)
            return 2
        spin(node, stop)
    finally:
        if node is not None:
            shutdown = getattr(node, "shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def spin(node: Node, stop: threading.Event) -> None:
    """Spin until ``stop`` is set; a callback that raises is logged and the node spins on."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    while not stop.is_set() and node.context.ok():
        try:
            executor.spin_once(timeout_sec=0.1)
        except RuntimeError as exc:
            # rclpy failed to take one message (seen in CI when the publisher was SIGKILLed
            # mid-write; also ros/joint_state_publisher#117). One lost message is not worth
            # the node: say so and spin on.
            node.get_logger().warning(f"a message could not be taken and is lost: {exc}")
        except Exception as exc:  # a message or request handler failed: not worth the node
            node.get_logger().error("a callback failed and was skipped: "
                                    + "".join(traceback.format_exception(exc)).rstrip())
    executor.remove_node(node)
    executor.shutdown()


def wait_for_acks(*publishers) -> None:
    """Give reliable messages published just before shutdown the time to be delivered."""
    for publisher in publishers:
        publisher.wait_for_all_acked(Duration(seconds=SHUTDOWN_ACK_TIMEOUT))
