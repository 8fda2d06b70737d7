"""The stack's streams with a MAC on every message: the rclpy side of ``membership``.

A node publishes through :meth:`StackMembership.publisher` (the message's MAC is filled in,
then rclpy publishes it) and receives through :meth:`StackMembership.receiver` (the MAC of
each message taken is checked): a message that fails it is dropped before any handler sees
it, is counted and logged (the first, then every ``LOG_EVERY``-th) and shows in the node's
diagnostics.

With ``authenticate`` false (benchmarks, trusted single-user setups) the publishers and
subscriptions are rclpy's own: no MAC is sent and every message is taken.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from rclpy.serialization import deserialize_message

from pneumatic_joint_runtime.diagnostics import OK, WARN, Status
from pneumatic_joint_runtime.membership import (
    Signer,
    default_key_file,
    load_or_create_key,
)
from pneumatic_joint_runtime.message_source import LOG_EVERY
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema


@cache
def membership_parameters() -> ParameterSchema:
    """The shared group ``membership``: ``key_file`` and ``authenticate``."""
    return package_schema("pneumatic_joint_runtime", "params/membership_parameters.yaml")


class SignedPublisher:
    """An rclpy publisher whose messages go out signed (the rest is the publisher's)."""

    def __init__(self, publisher, signer: Signer) -> None:
        self.publisher, self._signer = publisher, signer

    def publish(self, msg) -> None:
        self.publisher.publish(self._signer.sign(msg))

    def __getattr__(self, name: str):
        return getattr(self.publisher, name)


def verify_serialized(signer: Signer, data: bytes, msg_type) -> bool:
    """Whether the serialized message ``data`` of ``msg_type`` carries its valid MAC.

    For a reader that keeps the bytes (the recorder); bytes that do not deserialize fail.
    """
    try:
        msg = deserialize_message(data, msg_type)
    except Exception:  # rclpy raises several kinds for malformed bytes
        return False
    return signer.verify(msg)


class Receiver:
    """Passes a message of one topic on, or None if its MAC fails.

    Attributes:
        refused: Messages refused so far.
    """

    def __init__(self, what: str, signer: Signer, logger) -> None:
        self._what, self._signer, self._logger = what, signer, logger
        self.refused = 0

    def __call__(self, msg):
        if self._signer.verify(msg):
            return msg
        self.refused += 1
        if self.refused % LOG_EVERY == 1:
            self._logger.warning(
                f"ignored a {self._what} without a valid MAC: not a member of this stack (a "
                f"process without its key file, or another stack's) ({self.refused} so far)")
        return None


class StackMembership:
    """The key of a node's stack, and the node's signed publishers and verified receivers.

    Args:
        key: The stack's key; None: ``authenticate`` is off.
        logger: The node's logger.
        key_file: Where the key came from, for the log ("" when off).
    """

    def __init__(self, key: bytes | None, logger, key_file: str = "") -> None:
        self.key, self.key_file, self._logger = key, key_file, logger
        self._receivers: list[Receiver] = []
        self._reported = 0

    @classmethod
    def of_parameters(cls, p, logger) -> StackMembership:
        """The membership the ``membership`` parameters in ``p`` give.

        Raises:
            membership.KeyFileError: The key file cannot be used (a configuration error).
        """
        if not p.authenticate:
            logger.warning("authenticate is false: stream messages are neither signed nor "
                           "verified; any process on the domain is taken as a member")
            return cls(None, logger)
        path = p.key_file or str(default_key_file())
        key = load_or_create_key(path)
        logger.info(f"stream messages signed and verified with the key of {path}")
        return cls(key, logger, path)

    @property
    def authenticated(self) -> bool:
        return self.key is not None

    def signer(self, msg_type) -> Signer:
        return Signer(self.key, msg_type)

    def publisher(self, node, msg_type, topic: str, qos):
        """A publisher of ``node`` whose messages are signed."""
        publisher = node.create_publisher(msg_type, topic, qos)
        return SignedPublisher(publisher, self.signer(msg_type)) if self.authenticated \
            else publisher

    def receiver(self, msg_type, what: str) -> Receiver | None:
        """The verifier of messages of ``msg_type`` (None when off: take them as they are)."""
        if not self.authenticated:
            return None
        receiver = Receiver(what, self.signer(msg_type), self._logger)
        self._receivers.append(receiver)
        return receiver

    def subscription(self, node, msg_type, topic: str, callback: Callable, qos, what: str,
                     **kwargs):
        """A subscription of ``node`` whose ``callback`` gets only verified messages."""
        receive = self.receiver(msg_type, what)
        if receive is None:
            return node.create_subscription(msg_type, topic, callback, qos, **kwargs)

        def verified(msg) -> None:
            if receive(msg) is not None:
                callback(msg)

        return node.create_subscription(msg_type, topic, verified, qos, **kwargs)

    def refused(self) -> int:
        """Messages refused so far, on every receiver of the node."""
        return sum(r.refused for r in self._receivers)

    def status(self) -> Status:
        """The diagnostics: WARN when messages were refused since the last report."""
        refused = self.refused()
        new, self._reported = refused - self._reported, refused
        values = {"authenticate": self.authenticated, "key_file": self.key_file,
                  "refused_messages": refused}
        if not self.authenticated:
            return Status(WARN, "authenticate is false: every message is taken", values)
        if new:
            return Status(WARN, f"{new} messages without a valid MAC ignored since the last "
                                "report (not members of this stack)", values)
        return Status(OK, "every message taken was a member's", values)

