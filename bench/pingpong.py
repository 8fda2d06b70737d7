"""The pong side of the rclpy ping-pong baseline: echoes ``ping`` on ``pong``."""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt64

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(UInt64, "pong", QOS)
    node.create_subscription(UInt64, "ping", pub.publish, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
