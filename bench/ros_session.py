"""The node-level benchmarks' ROS session and the learning-free run they measure."""

from __future__ import annotations

import tempfile
from contextlib import contextmanager
from pathlib import Path

import rclpy

from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.srv import RunTrajectory


@contextmanager
def ros_session():
    """A ROS domain, a log directory and an rclpy context of their own: yields (context, path).

    The domain is set in the environment, for the node processes; the temporary directory is for
    their logs; the rclpy context is on the domain.
    """
    with own_domain(), tempfile.TemporaryDirectory() as tmp:
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            yield context, Path(tmp)
        finally:
            rclpy.shutdown(context=context)


def start_sine(stack: JointStack, client: StackClient, ilc: bool, repetitions: int = 1) -> None:
    """Wait for the stack, then start a learning-free 100 s sine (longer than any measurement)."""
    client.wait_ready(ilc=ilc, timeout=120, check=stack.check_running)
    response = client.start_run(RunTrajectory.Request(
        preset="sine", parameters=[0.3, 0.2, 20.0], repetitions=repetitions, learning=False),
        check=stack.check_running)
    if not response.accepted:
        raise RuntimeError(f"run_trajectory rejected: {response.message}")
