"""ROS 2 node ``recorder``: records a joint stack's topics into a rosbag2 (Jazzy) MCAP bag.

A stand-in for ``ros2 bag record -s mcap`` where rosbag2 is not installed (PyPI ROS 2); the bag
is written by :class:`~pneumatic_joint_recorder.bag_writer.Rosbag2McapWriter` in rosbag2's layout.

- Topics (parameter ``topics``): by default the project's topics of one joint stack, relative to
  the node's namespace (``--ros-args -r __ns:=/wrist`` records ``/wrist/plant_state`` …), plus
  ``/clock``. A topic is subscribed once it has a publisher; the graph is polled every
  ``discovery_period`` s of steady time (also under ``use_sim_time``, whether ``/clock`` runs
  or not, as ``ros2 bag record --use-sim-time`` subscribes), so topics that appear later are
  picked up.
- Types: a stack topic (:data:`~pneumatic_joint_recorder.stack_topics.STACK_TOPIC_TYPES`, by
  name) is recorded with the stack's type only, whichever publisher appeared first; a
  publisher of another type on it is warned about (log and ``/diagnostics`` WARN) and not
  subscribed to. Another topic is recorded with the type of its publishers when first seen
  (several types then: not recorded, warned); a publisher of another type appearing later is
  warned about and not recorded.
- Each subscription is raw (``raw=True``): the CDR bytes go into the bag unchanged. Its QoS
  follows the publishers' offers like rosbag2's ``adapt_request_to_offers``: reliable when all
  publishers are reliable, transient local when all are (``feedforward_table``: a late recorder
  still gets the latest table), KEEP_LAST ``queue_depth``. The offers are stored as
  ``offered_qos_profiles``, the type hash from the installed type description.
- Times: log time = the DDS receive time (wall clock, ns since the epoch; the time of taking
  the message when the middleware gives none), publish time = the publisher's source
  timestamp. The messages go into each file in log-time order, so that a file cut without
  its summary (a full disk, a killed recorder) is still read by linear readers such as
  ``rosbags``: a reorder buffer (:mod:`~pneumatic_joint_recorder.log_order`) holds what is
  taken until no earlier message can come; a message that comes later still is written at the
  last log time written (counted, and logged when the bag is closed). Wall time by default,
  also in lockstep: simulated time is in the recorded ``/clock`` and the messages' header
  stamps, and wall time keeps the bag ordered the way it was received (the report reads such
  bags). Under ``use_sim_time`` the log time is the node
  clock's (``/clock``) at receipt, as ``ros2 bag record --use-sim-time`` writes it.
- Stop with SIGINT (or SIGTERM, or SIGHUP: a closed terminal): the node stops spinning, takes
  every message the middleware received before the signal (not those that keep arriving from
  a running stack), closes the bag (MCAP summary, metadata.yaml), logs its path and exits 0.
  rclpy's own signal handler is not installed (it would shut the context down before the bag is
  closed).
- A write the file system refuses (disk full, quota, file size limit, I/O error: any
  ``OSError``) stops the recording for good: the error is logged once (errno, file, the
  messages on disk and those lost with the refused write), the bag is closed at once with what
  is on disk (see :mod:`~pneumatic_joint_recorder.bag_writer`: the MCAP file cut back to its
  last complete record and ended with a footer if that fits, ``metadata.yaml`` counting
  exactly those messages; a bag whose metadata.yaml could not be written says so), and the
  subscriptions are dropped. The node stays up, answering the stop signals, until it is
  stopped, and then exits with ``STORAGE_FAILED_EXIT_CODE`` (3): a stack or launch file that
  treats an exited node as a failed run runs on, and whoever stops the recorder learns from
  the code that the bag is incomplete.
- Exit codes: 0 the bag is complete; 2 it could not be started (a bad parameter, the bag
  directory exists or cannot be created); 3 the storage refused a write (above).
- ``/diagnostics``: the recording (messages written, topics recorded; WARN while a publisher of
  another type is on a wanted topic, ERROR once the storage refused a write).
- The stack's streams (the types with a ``mac``) are recorded only with the stack's MAC
  (``key_file``; ``member_topics``): another process's messages on them are counted (in the
  log and ``/diagnostics``), never written.
- The bag path comes only from the ``output`` parameter, never from a message. Parameters:
  ``recorder_parameters`` (docs/parameters.md).
"""

from __future__ import annotations

import functools
import importlib
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterable
from datetime import datetime
from pathlib import Path
from typing import NoReturn

import rclpy
from rclpy.event_handler import QoSSubscriptionMatchedInfo, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.signals import SignalHandlerOptions

from pneumatic_joint_recorder.bag_metadata import qos_profile_dict
from pneumatic_joint_recorder.bag_writer import BagStorageError, BagWriterError, Rosbag2McapWriter
from pneumatic_joint_recorder.log_order import LogTimeOrder, Pending
from pneumatic_joint_recorder.message_definitions import type_description_hash
from pneumatic_joint_recorder.recorder_parameters import recorder_parameters
from pneumatic_joint_recorder.stack_topics import stack_type
from pneumatic_joint_runtime.diagnostics import ERROR, OK, WARN, Diagnostics, Status
from pneumatic_joint_runtime.member_topics import StackMembership, verify_serialized
from pneumatic_joint_runtime.message_source import LOG_EVERY
from pneumatic_joint_runtime.node_main import STOP_SIGNALS, teardown
from pneumatic_joint_runtime.ros_parameters import declare_parameters, misspelt_overrides
from pneumatic_joint_runtime.steady_timer import steady_timer

DRAIN_LIMIT_S = 5.0  # at most this long taking already received messages after a stop signal
STORAGE_FAILED_EXIT_CODE = 3  # the storage refused a write: the bag holds what was on disk
HELD_LIMIT = 20_000  # messages the reorder buffer holds at most while a queue is not emptied


def _duration(value) -> dict:
    ns = max(int(value.nanoseconds), 0)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def offered_qos(profile: QoSProfile) -> dict:
    """A publisher's QoS as rosbag2 stores it (policy names are rmw's strings)."""
    return qos_profile_dict(
        history=HistoryPolicy(profile.history).name.lower(),
        depth=profile.depth,
        reliability=ReliabilityPolicy(profile.reliability).name.lower(),
        durability=DurabilityPolicy(profile.durability).name.lower(),
        deadline=_duration(profile.deadline),
        lifespan=_duration(profile.lifespan),
        liveliness=LivelinessPolicy(profile.liveliness).name.lower(),
        liveliness_lease_duration=_duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def subscription_qos(offers: list[QoSProfile], depth: int) -> QoSProfile:
    """What to request so that every publisher connects (rosbag2 adapt_request_to_offers)."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offers)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def message_class(type_name: str):
    """The Python class of 'pkg/msg/T' (its type support is needed even for raw takes)."""
    package, namespace, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        p = declare_parameters(self, recorder_parameters()).params
        for warning in misspelt_overrides(self):
            self.get_logger().warning(warning)
        # Each wanted topic's full name and the stack's type of it (None: not a stack topic).
        self.expected: dict[str, str | None] = {}
        for name in p.topics:
            resolved = self.resolve_topic_name(name)
            self.expected.setdefault(resolved, stack_type(name, resolved))
        self.queue_depth = p.queue_depth
        output = Path(p.output or f"runs/bag_{datetime.now():%Y_%m_%d-%H_%M_%S}")
        self.writer = Rosbag2McapWriter(
            output.expanduser().absolute(), storage_preset=p.storage_preset,
            max_bag_size_bytes=round(p.max_bag_size_mb * 1e6))
        self.bag_path = self.writer.path
        self._recorded: dict[str, object] = {}
        # The stack's streams are recorded only with the stack's MAC (member_topics): per
        # topic of a type with one, its signer and type; the messages refused.
        self.membership = StackMembership.of_parameters(p, self.get_logger())
        self._signers: dict[str, tuple] = {}
        self.refused = 0
        self._recorded_types: dict[str, str] = {}
        # Per wanted topic, the types of its publishers that are not recorded (last discovery).
        self._foreign: dict[str, list[str]] = {}
        self._warned: set[tuple[str, str]] = set()
        # Under use_sim_time a message's log time is the node clock's (/clock) at receipt, as
        # `ros2 bag record --use-sim-time` writes it; the stop cut-off stays on wall time.
        self.sim_time = self.get_parameter("use_sim_time").value
        self.cutoff_ns: int | None = None  # wall time of the stop signal: nothing later
        self.order = LogTimeOrder()  # taken, not yet written
        self.failure: BagStorageError | None = None  # the refused write that ended recording
        try:
            Diagnostics(self, "").add("bag", self._bag_status)
            self._discovery_timer = steady_timer(self, p.discovery_period, self.discover)
            self.get_logger().info(f"recording {', '.join(self.expected)} into {self.bag_path}")
            self.discover()
        except BaseException:
            self.writer.close()  # main() never sees this node: leave a complete (empty) bag
            raise

    def _bag_status(self) -> Status:
        """The diagnostics of the recording.

        WARN while a wanted topic has a publisher of a type not recorded, ERROR once the
        storage refused a write.
        """
        values = {"bag": str(self.bag_path), "messages": self.writer.message_count,
                  "topics_recorded": len(self._recorded), "topics_wanted": len(self.expected),
                  "refused_messages": self.refused}
        if self.failure is not None:
            return Status(ERROR, f"recording stopped, the bag holds what is on disk: "
                                 f"{self.failure.reason}", values)
        if self._foreign:
            others = "; ".join(f"{topic} {', '.join(names)}"
                               for topic, names in self._foreign.items())
            return Status(WARN, f"publishers of types not recorded: {others}", values)
        return Status(OK, f"recording {len(self._recorded)} of {len(self.expected)} topics",
                      values)

    # --- discovery ---------------------------------------------------------------------------
    def _warn_once(self, topic: str, key: str, text: str) -> None:
        if (topic, key) not in self._warned:
            self._warned.add((topic, key))
            self.get_logger().warning(text)

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher of the type to record now."""
        types = dict(self.get_topic_names_and_types())
        foreign: dict[str, list[str]] = {}
        for topic in self.expected:
            if self.failure is not None:
                return
            if topic not in types:
                continue
            by_type: dict[str, list] = {}
            for info in self.get_publishers_info_by_topic(topic):
                by_type.setdefault(info.topic_type, []).append(info)
            if not by_type:
                continue
            type_name = self._type_to_record(topic, sorted(by_type))
            others = sorted(set(by_type) - {type_name})
            if others:
                foreign[topic] = others
                self._warn_foreign(topic, type_name, others)
            if type_name not in by_type:
                continue
            if topic in self._recorded:
                self._check_new_publishers(topic, by_type[type_name])
            else:
                self._subscribe(topic, type_name, by_type[type_name])
        self._foreign = foreign

    def _type_to_record(self, topic: str, names: list[str]) -> str | None:
        """The type ``topic`` is (to be) recorded with, its publishers being of ``names``.

        The stack's type for a stack topic; else the type recorded, or the one type of the
        publishers first seen (None for several: not recorded).
        """
        if self.expected[topic] is not None:
            return self.expected[topic]
        if topic in self._recorded_types:
            return self._recorded_types[topic]
        return names[0] if len(names) == 1 else None

    def _warn_foreign(self, topic: str, type_name: str | None, others: list[str]) -> None:
        if type_name is None:
            self._warn_once(topic, "types", f"{topic}: publishers of several types {others}, "
                            "not recorded")
            return
        for name in others:
            if self.expected[topic] is not None:
                text = f"{topic}: a publisher of {name}, not of the stack's {type_name}: " \
                       "not recorded"
            else:
                text = f"{topic}: a publisher of {name} appeared; the topic is recorded as " \
                       f"{type_name}, the other type is not"
            self._warn_once(topic, f"type {name}", text)

    def _subscribe(self, topic: str, type_name: str, publishers) -> None:
        try:
            msg_type = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as exc:
            self._warn_once(topic, "type", f"{topic}: type {type_name} not available here "
                            f"({exc}), not recorded")
            return
        offers = [info.qos_profile for info in publishers]
        type_hash = type_description_hash(type_name)
        advertised = {str(info.topic_type_hash) for info in publishers}
        if type_hash and advertised and advertised != {type_hash}:
            self._warn_once(topic, "hash", f"{topic}: publishers advertise type hash(es) "
                            f"{sorted(advertised)}, the installed {type_name} is {type_hash}")
        if not type_hash and len(advertised) == 1:
            type_hash = advertised.pop()
        try:
            self.writer.add_topic(topic, type_name, [offered_qos(q) for q in offers], type_hash)
        except BagStorageError as failure:  # registering can write the open chunk
            self._stop_recording(failure)
            return
        qos = subscription_qos(offers, self.queue_depth)
        self.get_logger().debug(
            f"{topic}: {len(publishers)} publisher(s) of {type_name}, offers "
            f"{[offered_qos(o) for o in offers]}")
        # A subscription in the graph is not yet connected to the publishers (discovery goes
        # on): what a publisher sent before that is not in the bag. Say when it is connected.
        matched = SubscriptionEventCallbacks(matched=functools.partial(self._on_matched, topic))
        self._recorded[topic] = self.create_subscription(
            msg_type, topic, functools.partial(self._on_message, topic), qos, raw=True,
            event_callbacks=matched)
        self._recorded_types[topic] = type_name
        if self.membership.authenticated and "mac" in msg_type.get_fields_and_field_types():
            self._signers[topic] = (self.membership.signer(msg_type), msg_type)
        self.get_logger().info(
            f"recording {topic} [{type_name}] ({ReliabilityPolicy(qos.reliability).name.lower()}"
            f", {DurabilityPolicy(qos.durability).name.lower()})")

    def _on_matched(self, topic: str, info: QoSSubscriptionMatchedInfo) -> None:
        if info.total_count_change > 0:  # a new match (a leave in the same event may hide it
            # from current_count_change)
            self.get_logger().info(f"{topic}: {info.current_count} publisher(s) connected")

    def _check_new_publishers(self, topic: str, publishers) -> None:
        qos = self._recorded[topic].qos_profile
        for policy, asked, offer, subscription in (
                ("reliability", ReliabilityPolicy.RELIABLE, "best-effort", "reliable"),
                ("durability", DurabilityPolicy.TRANSIENT_LOCAL, "volatile", "transient-local")):
            if getattr(qos, policy) == asked \
                    and any(getattr(info.qos_profile, policy) != asked for info in publishers):
                self._warn_once(topic, policy, f"{topic}: a {offer} publisher appeared after "
                                f"the {subscription} subscription; it is not recorded")

    # --- recording ---------------------------------------------------------------------------
    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        # ``info`` must stay a required parameter: rclpy passes the message info only to
        # callbacks that cannot be called with the message alone.
        if self.failure is not None:
            return False  # taken by the executor before the subscriptions were dropped
        received = info.get("received_timestamp") or time.time_ns()
        if self.cutoff_ns is not None and received > self.cutoff_ns:
            return False  # arrived after the stop signal
        signer = self._signers.get(topic)
        if signer is not None and not verify_serialized(signer[0], data, signer[1]):
            self.refused += 1  # not a member's: never in the bag
            if self.refused % LOG_EVERY == 1:
                self.get_logger().warning(f"{topic}: a message without this stack's MAC not "
                                          f"recorded ({self.refused} so far)")
            return True
        sent = info.get("source_timestamp") or received
        logged = self.get_clock().now().nanoseconds if self.sim_time else received
        self.order.push(topic, data, logged, sent)
        return True

    def _write(self, messages: Iterable[Pending]) -> None:
        """Write ``messages`` (released by the reorder buffer, in log-time order)."""
        for m in messages:
            try:
                self.writer.write(m.topic, m.data, m.log_time, m.publish_time)
            except BagStorageError as failure:
                self._stop_recording(failure)
                return

    def _stop_recording(self, failure: BagStorageError) -> None:
        """The storage refused a write: say so once, stop recording, stay up until stopped.

        The writer has closed the bag; the subscriptions and the discovery are dropped.
        """
        self.failure = failure
        held = self.order.clear()
        self.get_logger().error(f"recording stopped: {failure}; {held} more messages taken "
                                f"were not written; the node exits with "
                                f"{STORAGE_FAILED_EXIT_CODE} when it is stopped")
        self._discovery_timer.cancel()
        for subscription in self._recorded.values():
            self.destroy_subscription(subscription)
        self._recorded.clear()

    def take_queued(self) -> None:
        """Take and write what every subscription has queued now, at most ``queue_depth`` per topic.

        The executor runs one callback per turn and rebuilds its wait set of every entity for
        each; at a stack's 1.5 kHz x 8 topics that falls behind (a niced recorder of a lockstep
        stack loses runs of states: docs/design.md, known limits), so the main loop lets the
        executor wake it for one message and takes the rest here, in a batch. When every queue
        was emptied, what was received before the round began is written (in log-time order);
        also when more than ``HELD_LIMIT`` messages wait (a recorder that cannot keep up: a
        message still queued from before the round is then written at a later log time).
        Under ``use_sim_time`` the log time is the clock's at the take, the same for a whole
        round (only the executor moves the clock) and never less than before: every message
        is written at once (a clock that stands still would hold them all).
        """
        began = time.time_ns()
        emptied = True
        for topic, sub in list(self._recorded.items()):
            for _ in range(self.queue_depth):
                result = self._take(topic, sub)
                if result is None:
                    break
                self._on_message(topic, *result)
            else:
                emptied = False
        if self.sim_time:  # logged at the node clock's time, which no take moves: in order
            self._write(self.order.drain())
        elif emptied or len(self.order) > HELD_LIMIT:
            self._write(self.order.release(began))

    def _take(self, topic: str, sub):
        """The (raw message, info) of the next message queued on ``sub``, or None.

        None when none is queued, when rclpy cannot take it (a publisher killed mid-write;
        that one is logged and lost), or when recording has stopped (``sub`` is gone).
        """
        if self.failure is not None:
            return None
        try:
            with sub.handle:
                return sub.handle.take_message(sub.msg_type, sub.raw)
        except RuntimeError as exc:
            self.get_logger().warning(f"{topic}: a message could not be taken: {exc}")
            return None

    def drain(self, limit_s: float = DRAIN_LIMIT_S) -> int:
        """Take and write every message the middleware holds for our subscriptions.

        Up to ``cutoff_ns`` if set: a subscription is done at its first later message (a
        running stack keeps publishing, and a 1 kHz stream would otherwise keep the drain busy).
        """
        self._discovery_timer.cancel()
        deadline = time.monotonic() + limit_s
        taken = 0
        pending = dict(self._recorded)
        while pending and time.monotonic() < deadline:
            for topic, sub in list(pending.items()):
                result = self._take(topic, sub)
                if result is not None and self._on_message(topic, *result):
                    taken += 1
                else:
                    del pending[topic]
        self._write(self.order.drain())
        return taken

    def close(self) -> Path:
        self._write(self.order.drain())  # what drain() did not write (main() ended early)
        if self.order.moved:
            self.get_logger().warning(
                f"{self.order.moved} messages came after later ones had been written and were "
                f"written at the last log time (moved by up to "
                f"{self.order.moved_by_max / 1e6:.3f} ms)")
        try:
            self.writer.close()
        except BagStorageError as failure:  # the last chunk, the summary or metadata.yaml
            self._stop_recording(failure)
        return self.bag_path


def main(args=None) -> NoReturn:
    stop = threading.Event()
    stopped_at: list[int] = []
    node = None

    def on_signal(_signum, _frame) -> None:
        if not stopped_at:
            stopped_at.append(time.time_ns())
            if node is not None:  # from now on, what the loop still takes is checked
                node.cutoff_ns = stopped_at[0]
        stop.set()

    # Our own handlers: rclpy's would shut the context down (and raise in spin) before the bag
    # is closed; here SIGINT only ends the spin loop and the bag is closed below.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in STOP_SIGNALS:
        signal.signal(sig, on_signal)
    code = 0
    try:
        node = RecorderNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.1)
            except RuntimeError as exc:  # one message rclpy failed to take: not the recording
                node.get_logger().warning(f"a message could not be taken and is lost: {exc}")
            node.take_queued()
        if stopped_at:
            node.cutoff_ns = stopped_at[0]
            node.get_logger().info(f"stop signal at {node.cutoff_ns} ns (wall): nothing "
                                   "received later is recorded")
        taken = node.drain()
        if taken:
            node.get_logger().info(f"took {taken} messages received before the stop")
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except (ValueError, BagWriterError, FileExistsError, OSError) as exc:
        print(f"recorder: {exc}", file=sys.stderr)
        code = 2
    except BaseException:
        traceback.print_exc()
        code = 1
    finally:
        try:
            if node is not None:
                path = node.close()
                count = node.writer.message_count
                if node.failure is None:
                    node.get_logger().info(f"bag {path} ({count} messages)")
                else:
                    node.get_logger().error(f"bag {path} ({count} messages, incomplete: "
                                            f"{node.failure.reason})")
                    code = STORAGE_FAILED_EXIT_CODE
        except BaseException:
            traceback.print_exc()
            code = code or 1
        # The bag is closed (its close is file I/O, not bounded here: a deadline would cut
        # it): end the process within a bounded time.
        teardown(node, code)


if __name__ == "__main__":
    sys.exit(main())
