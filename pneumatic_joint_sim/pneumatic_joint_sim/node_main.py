"""The ``main`` of every node executable of the stack.

It spins the node on the SingleThreadedExecutor. (rclpy's experimental EventsExecutor would
cost less per callback, but with the 7.1.6 wheel here its timers did not fire and the process
ignored SIGINT and SIGTERM, so it is not used.) A configuration error at start (bad profile,
gains or parameter) ends the process with exit code 2 and a one-line message instead of a
traceback; SIGINT ends it cleanly with 0. Once running, nothing a message or a request brings
ends the node: a message rclpy fails to take is logged and lost, a callback that raises is
logged with its traceback, and the node spins on.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def run_node(factory: Callable[[], Node], name: str,
             config_errors: tuple[type[BaseException], ...] = (ValueError,),
             args=None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = factory()
        except config_errors as exc:  # only start-up configuration ends the process with 2
            print(f"{name}: {exc}", file=sys.stderr)
            return 2
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT shut the context down while the node was still being built (seen on a loaded
        # machine: "RCLError: context is invalid" from a create_* call): a clean stop.
    finally:
        if node is not None:
            shutdown = getattr(node, "shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def spin(node: Node) -> None:
    """Spin until shutdown; a callback that raises is logged and the node spins on."""
    while True:
        try:
            rclpy.spin(node)
            return
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except RuntimeError as exc:
            # rclpy failed to take one message (seen in CI when the publisher was SIGKILLed
            # mid-write, and when a take races the SIGINT shutdown; also
            # ros/joint_state_publisher#117). One lost message is not worth the node: say so
            # and spin on, unless the context is already shut down.
            if not node.context.ok():
                return
            node.get_logger().warning(f"a message could not be taken and is lost: {exc}")
        except Exception as exc:  # a message or request handler failed: not worth the node
            if not node.context.ok():
                return
            node.get_logger().error("a callback failed and was skipped: "
                                    + "".join(traceback.format_exception(exc)).rstrip())
