"""The ``main`` of every node executable of the stack.

It spins the node on the SingleThreadedExecutor. (rclpy's experimental EventsExecutor would
cost less per callback, but with the 7.1.6 wheel here its timers did not fire and the process
ignored SIGINT and SIGTERM, so it is not used.) A configuration error (bad profile, gains or
parameter) ends the process with exit code 2 and a one-line message instead of a traceback;
SIGINT ends it cleanly with 0 (also when rclpy fails in a take racing the shutdown).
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
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # Under load a take can race the SIGINT shutdown and fail inside rclpy ("Unable to
        # convert call argument", seen in CI; also ros/joint_state_publisher#117): a clean
        # stop all the same. The same error while the context is up is a real one.
        if node is None or node.context.ok():
            raise
    except config_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            shutdown = getattr(node, "shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
