"""The ``main`` of every lifecycle node executable of the stack.

It builds the node (a :class:`~pneumatic_joint_runtime.managed_node.ManagedNode`), configures
and activates it unless its ``managed`` parameter says to wait for a lifecycle manager, and
spins it on the SingleThreadedExecutor. (rclpy's experimental EventsExecutor would cost less
per callback, but with the 7.1.6 wheel here its timers did not fire and the process ignored
SIGINT and SIGTERM, so it is not used.) A configuration error at start (a bad profile, gains
file, learning law or parameter) ends an unmanaged node's process with exit code 2 and a
one-line message instead of a traceback; a managed node answers it as a failed configure and
stays up. SIGINT, SIGTERM and SIGHUP (a closed terminal) stop it cleanly with 0, its
lifecycle shutdown (the deactivate of an active node) running while the middleware still
works (a second signal changes nothing); a shutdown transition asked for by a lifecycle
manager ends the process the same way. Once running, nothing a message or a request brings
ends the node: a message rclpy fails to take is logged and lost, a callback that raises is
logged with its traceback, and the node spins on.
"""

from __future__ import annotations

import signal
import sys
import threading
import traceback

import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.signals import SignalHandlerOptions

from pneumatic_joint_runtime.managed_node import MANAGED, ManagedNode

#: Signals that stop a node cleanly: its lifecycle shutdown runs while the middleware still
#: works (the controller commands zero flow and ends the run, the plant closes its loop).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: Longest wait for reliable messages published at shutdown to be acknowledged, s.
SHUTDOWN_ACK_TIMEOUT = 1.0


def run_node(node_class: type[ManagedNode], name: str, args=None) -> int:
    """Run a ``node_class`` node until a stop signal or its lifecycle shutdown.

    Returns:
        The exit code: 0, or 2 when the node could not be built or (unmanaged) configured.
    """
    stop = threading.Event()
    # Our own handlers: rclpy's would shut the context down before the node's shutdown ran.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in STOP_SIGNALS}
    node = None
    try:
        try:
            node = node_class()
        except node_class.CONFIG_ERRORS as exc:  # a parameter given at start-up
            print(f"{name}: {exc}", file=sys.stderr)
            return 2
        if not node.get_parameter(MANAGED).value:
            if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                print(f"{name}: {node.configure_error or 'configure failed (see the log)'}",
                      file=sys.stderr)
                return 2
            node.trigger_activate()
        spin(node, stop)
    finally:
        if node is not None:
            if not node.finalized:
                node.trigger_shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def spin(node: ManagedNode, stop: threading.Event) -> None:
    """Spin until ``stop`` is set or the node is finalized; a failing callback is logged."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    while not stop.is_set() and node.context.ok() and not node.finalized:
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
