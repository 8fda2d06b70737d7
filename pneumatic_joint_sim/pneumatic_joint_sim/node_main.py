"""The ``main`` of every node executable of the stack.

It spins the node on rclpy's EventsExecutor: the lockstep handshake is one message round trip
per simulated step, and the events executor costs several times less per callback than the
wait-set based SingleThreadedExecutor (it is experimental in Jazzy; the nodes use no coroutine
callbacks and no QoS event callbacks, which it does not support). A configuration error (bad
profile, gains or parameter) ends the process with exit code 2 and a one-line message instead
of a traceback; SIGINT ends it cleanly with 0.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


def run_node(factory: Callable[[], Node], name: str,
             config_errors: tuple[type[BaseException], ...] = (ValueError,),
             args=None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = EventsExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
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
