"""ROS 2 node ``live_view``: a joint stack's topics live in Foxglove, over its WebSocket protocol.

Subscribes ``joint_states`` (sensor_msgs/JointState), ``trial_sample``, ``trial_result``,
``run_event`` and ``feedforward_table``; all names are relative, so ``-r __ns:=/wrist`` views
the stack under ``/wrist``. Serves them with the Foxglove SDK's WebSocket server on 127.0.0.1
only (the stack keeps all its traffic on loopback), port ``port``, as JSON channels named as the
resolved topics (``/trial_result``, ``/wrist/trial_result``) with the messages' own field names
(``live_view_channels``): the layout ``share/pneumatic_joint_bringup/foxglove/
pneumatic_joint.layout.json`` fits a live stack of the root namespace as well as its bag.

In Foxglove: Open connection > Foxglove WebSocket > ``ws://127.0.0.1:8765``.

- ``trial_sample`` comes in chunks of the controller's ``sample_chunk`` samples, up to one
  per control step (1 kHz): only the chunks that hold a sample whose index k is a multiple of
  ``trial_sample_decimation`` are forwarded, whole. They are taken by a thread of their own
  (``message_loop``), not one executor callback each.
- The streams (``joint_states``, ``trial_sample``) are subscribed best effort: a viewer that
  falls behind loses samples instead of making the stack's publishers resend them.
- A message is converted only while a Foxglove client subscribes to its channel.
- SIGINT, SIGTERM and SIGHUP stop the server and the node cleanly (exit 0); a port that cannot
  be bound ends it with exit code 2 and a one-line message.
"""

from __future__ import annotations

import functools
import sys
from functools import cache
from pathlib import Path

import foxglove
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from pneumatic_joint_bringup.live_view_channels import LIVE_TOPICS
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialResult, TrialSample
from pneumatic_joint_runtime.diagnostics import OK, Diagnostics, Status
from pneumatic_joint_runtime.managed_node import ManagedNode, managed_node_parameters
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.node_main import run_node
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.topic_qos import LATCHED_QOS, TRIAL_QOS

#: The only address the server listens on.
HOST = "127.0.0.1"
#: The Foxglove layout the package installs, in its share directory.
LAYOUT = Path("foxglove") / "pneumatic_joint.layout.json"
# The streams, best effort: a live view may lose a sample; it never holds a publisher back.
LIVE_STREAM_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)

@cache
def live_view_parameters() -> ParameterSchema:
    """The schema of the live view node (``params/live_view_parameters.yaml``)."""
    return package_schema("pneumatic_joint_bringup", "params/live_view_parameters.yaml").including(
        managed_node_parameters())


def default_port() -> int:
    """The server's port unless the ``port`` parameter says otherwise."""
    return live_view_parameters().defaults()["port"]


class LiveViewNode(ManagedNode):
    """The bridge: each live topic's messages, as JSON, on its channel of the server.

    A lifecycle node: configure starts the server, activate subscribes to the stack's topics,
    deactivate unsubscribes, cleanup stops the server.
    """

    def __init__(self) -> None:
        super().__init__("live_view")
        self.param_listener = declare_parameters(self, live_view_parameters())
        self.decimation = self.param_listener.params.trial_sample_decimation
        self.server = None

    def configure(self) -> None:
        port = self.param_listener.params.port
        # This node's channels go to this node's server only. The context is kept: once it is
        # gone, the server advertises no channel to a client (foxglove-sdk 0.30).
        self.sinks = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=self.get_fully_qualified_name(),
                                                host=HOST, port=port, context=self.sinks)
        except RuntimeError as exc:  # the port is taken
            raise ValueError(f"cannot serve on {HOST}:{port}: {exc}") from None
        self.channels = {topic: foxglove.Channel(self.resolve_topic_name(topic),
                                                 schema=fmt.schema(), context=self.sinks)
                         for topic, fmt in LIVE_TOPICS.items()}
        Diagnostics(self, "").add("server", lambda: Status(
            OK, f"serving ws://{HOST}:{self.server.port}",
            {"port": self.server.port, "channels": len(self.channels)}))

    def activate(self) -> None:
        for msg_type, topic, qos in ((JointState, "joint_states", LIVE_STREAM_QOS),
                                     (TrialResult, "trial_result", TRIAL_QOS),
                                     (RunEvent, "run_event", LATCHED_QOS),
                                     (FeedforwardTable, "feedforward_table", LATCHED_QOS)):
            self.create_subscription(msg_type, topic, functools.partial(self.forward, topic),
                                     qos)
        self.sample_loop = MessageLoop(self, TrialSample, "trial_sample", LIVE_STREAM_QOS,
                                       self._on_sample)
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{HOST}:{self.server.port} (channels "
            f"{', '.join(c.topic() for c in self.channels.values())}; the trial sample "
            f"chunks that hold a k that is a multiple of {self.decimation})")
        self.sample_loop.start()

    def deactivate(self) -> None:
        self.sample_loop.stop()

    def cleanup(self) -> None:
        self.server.stop()
        self.server = None

    def forward(self, topic: str, msg) -> None:
        """Log ``msg`` of ``topic`` on its channel, if a client subscribes to it."""
        channel = self.channels[topic]
        if channel.has_sinks():
            channel.log(LIVE_TOPICS[topic].to_dict(msg))

    def _on_sample(self, msg: TrialSample) -> None:
        """(Loop thread.) Forward a chunk if a sample of it has a k that ``decimation`` divides.

        Of chunks of one sample, one in ``decimation``; of chunks of that many or more, all.
        """
        if -msg.k_first % self.decimation < msg.count:
            self.forward("trial_sample", msg)


def main(args=None) -> int:
    return run_node(LiveViewNode, "live_view", args)


if __name__ == "__main__":
    sys.exit(main())
