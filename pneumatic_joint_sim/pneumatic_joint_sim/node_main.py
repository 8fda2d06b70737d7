"""The ``main`` of every node executable of the stack.

It spins the node on the SingleThreadedExecutor. (rclpy's experimental EventsExecutor would
cost less per callback, but with the 7.1.6 wheel here its timers did not fire and the process
ignored SIGINT and SIGTERM, so it is not used.) A configuration error (bad profile, gains or
parameter) ends the process with exit code 2 and a one-line message instead of a traceback;
SIGINT ends it cleanly with 0. A message rclpy fails to take is logged and lost; the node
spins on.
"""

from __future__ import annotations

import sys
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
        node = factory()
        while True:
            try:
                rclpy.spin(node)
                break
            except RuntimeError as exc:
                # rclpy failed to take one message (seen in CI when the publisher was
                # SIGKILLed mid-write, and when a take races the SIGINT shutdown; also
                # ros/joint_state_publisher#117). One lost message is not worth the node:
                # say so and spin on, unless the context is already shut down.
                if not node.context.ok():
                    break
                node.get_logger().warning(f"a message could not be taken and is lost: {exc}")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except config_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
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
