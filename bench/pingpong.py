"""The rclpy ping-pong baseline: round trips between this process and a pong process.

``python -m bench.pingpong`` is the pong side: it echoes ``ping`` on ``pong``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt64

from pneumatic_joint_bringup.processes import dies_with_parent

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def ping_pong_rate(context, seconds: float) -> float:
    """Round trips per second between this process and a pong process."""
    pong = subprocess.Popen([sys.executable, "-m", "bench.pingpong"], env=os.environ.copy(),
                            preexec_fn=dies_with_parent(), cwd=Path(__file__).resolve().parents[1])
    node = rclpy.create_node("bench_ping", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    pub = node.create_publisher(UInt64, "ping", QOS)
    count = [0]

    def on_pong(msg: UInt64) -> None:
        count[0] += 1
        pub.publish(UInt64(data=msg.data + 1))

    node.create_subscription(UInt64, "pong", on_pong, QOS)
    try:
        while count[0] == 0:  # until matched both ways
            pub.publish(UInt64(data=0))
            executor.spin_once(timeout_sec=0.1)
        start, t0 = count[0], time.monotonic()
        while time.monotonic() - t0 < seconds:
            executor.spin_once(timeout_sec=0.1)
        return (count[0] - start) / (time.monotonic() - t0)
    finally:
        executor.shutdown()
        node.destroy_node()
        pong.send_signal(signal.SIGINT)
        pong.wait(10)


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
