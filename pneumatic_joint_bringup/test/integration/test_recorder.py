"""The recorder executable records a lockstep run; two independent readers read the bag back.

The plant (lockstep) and the recorder run as separate processes; the test process acts as the
controller and publishes the learning topics itself with known values (signed with the key
file it gives the nodes: a member of their stack), counting everything it sends and receives.
After SIGINT the bag is read with ``rosbags`` (AnyReader, which also checks every schema
against its RIHS01 hash, plus our own typestore built from the installed .msg files) and with
``mcap`` + ``mcap_ros2``'s decoder.

Counting the plant's topics: until a controller answers, a lockstep plant repeats its step-0
state every 50 ms, and the test's and the recorder's subscriptions match the plant at slightly
different moments, so the step-0 preamble is seen a different number of times by each. The test
only starts answering after the recorder has subscribed to everything, so from step 1 on both
see the same stream: those messages must be in the bag exactly (count and values, in order);
of the preamble the bag must hold at least one copy. Every topic the test publishes itself
must be in the bag exactly.
"""

from __future__ import annotations

import contextlib
import errno
import math
import resource
import signal
import subprocess
import sys
import time
from functools import reduce
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from ament_index_python.packages import get_package_share_directory
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from small_filesystem import mounted_tmpfs
from std_msgs.msg import String

from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import JointStack, StackClient, recorder_connected
from pneumatic_joint_msgs.msg import (
    FeedforwardTable,
    LoopTiming,
    PlantState,
    TrialResult,
    TrialSample,
    ValveCommand,
)
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_recorder.bag_writer import DEFAULT_CHUNK_SIZE
from pneumatic_joint_recorder.recorder_node import STORAGE_FAILED_EXIT_CODE
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.membership import new_key_file, read_key_file
from ros_harness import new_context

pytestmark = pytest.mark.integration

STEPS = 300
SAMPLES = 250
CHUNK = 5  # samples per TrialSample chunk the probe sends (SAMPLES in 50 chunks)
JOINT = "joint"  # the plant's default joint_name: the one joint of a plant without a robot
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
CUSTOM_TYPES = ("FeedforwardTable", "LoopTiming", "PlantState", "TrialResult", "TrialSample",
                "ValveCommand")
STAMP = ("header.stamp.sec", "header.stamp.nanosec", "header.frame_id")
FIELDS = {  # per topic: the fields compared between what was sent/received and the bag
    "/plant_state": (*STAMP, "step", "name", "angle", "velocity", "pressure_1", "pressure_2"),
    "/joint_states": (*STAMP, "name", "position", "velocity", "effort"),
    "/clock": ("clock.sec", "clock.nanosec"),
    "/valve_command": (*STAMP, "step", "mass_flow_1", "mass_flow_2"),
    "/trial_sample": ("trial", "k_first", "count", "trajectory_id", "reference", "angle",
                      "error", "feedforward_torque", "feedback_torque"),
    "/trial_result": ("trial", "trajectory_id", "name", "joint_trajectory_id", "samples",
                      "expected_samples", "complete", "abort_reason", "e_max", "e_rms",
                      "table_trial", "table_source", "start_angle_error", "start_velocity"),
    "/feedforward_table": ("trajectory_id", "trial", "sample_period", "name", "delay", "law",
                           "convergence_bound", "samples", "torque"),
    "/loop_timing": (*STAMP, "loop", "target_period", "cycles", "late_cycles", "period_mean",
                     "period_p50", "period_p99", "period_max", "jitter_std", "missed_commands"),
}
PLANT_TOPICS = ("/plant_state", "/joint_states", "/clock")
TYPES = {
    "/plant_state": "pneumatic_joint_msgs/msg/PlantState",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/valve_command": "pneumatic_joint_msgs/msg/ValveCommand",
    "/trial_sample": "pneumatic_joint_msgs/msg/TrialSample",
    "/trial_result": "pneumatic_joint_msgs/msg/TrialResult",
    "/feedforward_table": "pneumatic_joint_msgs/msg/FeedforwardTable",
    "/loop_timing": "pneumatic_joint_msgs/msg/LoopTiming",
}


# --- helpers -----------------------------------------------------------------------------------
@pytest.fixture
def member(probe, tmp_path) -> StackMembership:
    """The test as a member of the stack it starts: a key file of its own, given to the nodes
    (``key_file``), and the signed publishers the test sends the stack's messages with (the
    recorder records on the stack's streams only messages with the stack's MAC)."""
    key_file = new_key_file(tmp_path)
    return StackMembership(read_key_file(key_file), probe.node.get_logger(), str(key_file))


def fields(topic: str, msg) -> tuple:
    """The compared fields of a message from rclpy, mcap_ros2 or rosbags, as plain values."""
    values = []
    for path in FIELDS[topic]:
        value = reduce(getattr, path.split("."), msg)
        if not isinstance(value, str | bytes | int | float | bool) and hasattr(value, "__len__"):
            value = tuple(v if isinstance(v, str) else float(v) for v in value)
        elif isinstance(value, float) or type(value).__name__.startswith("float"):
            value = float(value)
        values.append(value)
    return tuple(values)


def sim_time_ns(topic: str, row: tuple) -> int:
    """Sim time of a plant message (the first two compared fields are sec, nanosec)."""
    assert topic in PLANT_TOPICS
    return row[0] * 1_000_000_000 + row[1]


def installed_msg(type_name: str) -> str:
    package, namespace, name = type_name.split("/")
    return (Path(get_package_share_directory(package)) / namespace / f"{name}.msg").read_text()


def installed_hash(type_name: str) -> str:
    import json

    package, namespace, name = type_name.split("/")
    path = Path(get_package_share_directory(package)) / namespace / f"{name}.json"
    return next(e["hash_string"] for e in json.loads(path.read_text())["type_hashes"]
                if e["type_name"] == type_name)


def our_typestore():
    """ROS 2 Jazzy's standard types plus ours, from the installed .msg files."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for name in CUSTOM_TYPES:
        type_name = f"pneumatic_joint_msgs/msg/{name}"
        types.update(get_types_from_msg(installed_msg(type_name), type_name))
    store.register(types)
    return store


def recorder_subscribed(probe, topic: str) -> bool:
    return any(info.node_name == "recorder"
               for info in probe.node.get_subscriptions_info_by_topic(topic))


def spin_for(probe, seconds: float) -> None:
    end = time.monotonic() + seconds
    probe.spin_until(lambda: time.monotonic() >= end, seconds + 5.0, "time to pass")


def table(trial: int) -> FeedforwardTable:
    """The one joint's table (500 samples) for ``trial``."""
    return FeedforwardTable(
        trajectory_id="traj-7f3a", trial=trial, sample_period=1e-3, name=[JOINT],
        delay=[3 + trial], law="p_type", convergence_bound=[0.25 + 0.125 * trial], samples=500,
        torque=[math.sin(0.01 * k * trial) * 0.1 for k in range(500)])


def sample(i: int) -> TrialSample:
    """Chunk ``i`` of trial 2: the one joint's samples k = CHUNK·i .. CHUNK·i + CHUNK - 1."""
    ks = range(CHUNK * i, CHUNK * (i + 1))
    return TrialSample(trial=2, k_first=ks[0], count=CHUNK, trajectory_id="traj-7f3a",
                       reference=[math.sin(1e-3 * k) for k in ks],
                       angle=[math.sin(1e-3 * k) - 1e-5 * k for k in ks],
                       error=[1e-5 * k for k in ks], feedforward_torque=[-0.01 * k for k in ks],
                       feedback_torque=[math.pi * k for k in ks])


def result(trial: int) -> TrialResult:
    return TrialResult(trial=trial, trajectory_id="traj-7f3a", name=[JOINT],
                       joint_trajectory_id=["traj-7f3a"], samples=SAMPLES,
                       expected_samples=SAMPLES, complete=trial == 1,
                       abort_reason="" if trial == 1 else "stopped", e_max=[0.03 / trial],
                       e_rms=[0.01 / trial], table_trial=[trial - 1],
                       table_source=["none" if trial == 1 else "matched"],
                       start_angle_error=[1e-4 * trial], start_velocity=[-2e-3 * trial])


def timing(i: int) -> LoopTiming:
    msg = LoopTiming(loop="controller", target_period=1e-3, cycles=1000 + i, late_cycles=i,
                     period_mean=1.0001e-3, period_p50=1e-3, period_p99=1.26e-3,
                     period_max=4.8e-2 + i, jitter_std=3e-5, missed_commands=i)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i, 250_000_000
    msg.header.frame_id = "controller"
    return msg


class LockstepController:
    """Answers each new PlantState with a known command once ``driving``; records everything."""

    def __init__(self, probe, member: StackMembership) -> None:
        node = probe.node
        self.received: dict[str, list[tuple]] = {t: [] for t in PLANT_TOPICS}
        self.sent: list[tuple] = []
        self.driving = False
        self.answered = -1
        self.pub = member.publisher(node, ValveCommand, "valve_command", RELIABLE)
        self.subs = [
            node.create_subscription(PlantState, "plant_state", self._on_state, RELIABLE),
            node.create_subscription(JointState, "joint_states", self._keep("/joint_states"),
                                     RELIABLE),
            node.create_subscription(Clock, "/clock", self._keep("/clock"), RELIABLE),
        ]

    def _keep(self, topic: str):
        return lambda msg: self.received[topic].append(fields(topic, msg))

    def _on_state(self, msg: PlantState) -> None:
        self.received["/plant_state"].append(fields("/plant_state", msg))
        if not self.driving or msg.step <= self.answered or len(self.sent) >= STEPS:
            return
        k = len(self.sent)
        command = ValveCommand(step=msg.step, mass_flow_1=[2e-4 * math.sin(0.013 * k)],
                               mass_flow_2=[-1.5e-4 * math.cos(0.021 * k)])
        command.header.stamp = msg.header.stamp
        command.header.frame_id = "controller"
        self.pub.publish(command)
        self.answered = msg.step
        self.sent.append(fields("/valve_command", command))

    def last_step(self) -> int:
        states = self.received["/plant_state"]
        return states[-1][3] if states else -1


def read_with_mcap(bag: Path, files: list[str]):
    """Per file (header, summary); the metadata records; per topic (log time, fields) in file
    order; and all (log time, publish time) pairs."""
    summaries, records, messages, times = [], [], {}, []
    for name in files:
        with (bag / name).open("rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summaries.append((reader.get_header(), reader.get_summary()))
            records += [(r.name, r.metadata) for r in reader.iter_metadata()]
            for _, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=False):
                messages.setdefault(channel.topic, []).append(
                    (message.log_time, fields(channel.topic, decoded)))
                times.append((message.log_time, message.publish_time))
    return summaries, records, messages, times


# --- the test ----------------------------------------------------------------------------------
def test_recorded_lockstep_run_reads_back_with_rosbags_and_mcap(launch, probe, member,
                                                               tmp_path):
    node = probe.node
    bag = tmp_path / "run_bag"
    wall_start = time.time_ns()

    # Published before the recorder exists: transient local must still bring it into the bag.
    table_pub = member.publisher(node, FeedforwardTable, "feedforward_table", LATCHED)
    tables = [table(1)]
    table_pub.publish(tables[0])

    # The recorder first: it finds the plant's topics when they appear (and is stopped first).
    recorder = launch("pneumatic_joint_recorder", "recorder",
                      params={"output": str(bag), "discovery_period": 0.2,
                              "key_file": member.key_file})
    plant = launch("pneumatic_joint_sim", "plant",
                   params={"mode": "lockstep", "key_file": member.key_file})
    controller = LockstepController(probe, member)
    startup = ("/plant_state", "/joint_states", "/clock", "/valve_command", "/feedforward_table")
    probe.spin_until(
        lambda: all(recorder_subscribed(probe, t) for t in startup)
        and controller.pub.get_subscription_count() >= 2
        and table_pub.get_subscription_count() >= 1
        and bool(controller.received["/plant_state"]),
        30.0, f"the recorder to subscribe to {startup}")
    spin_for(probe, 0.5)  # the plant's writers match the recorder's readers as well

    controller.driving = True
    probe.spin_until(lambda: len(controller.sent) >= STEPS and controller.last_step() >= STEPS,
                     60.0, f"{STEPS} lockstep steps")
    assert plant.stop() == 0, plant.log_path.read_text(errors="replace")
    spin_for(probe, 0.5)  # what the plant published last is in flight to both subscribers

    # Topics that appear while the recorder runs are picked up by its periodic discovery.
    sample_pub = member.publisher(node, TrialSample, "trial_sample", RELIABLE)
    result_pub = member.publisher(node, TrialResult, "trial_result", RELIABLE)
    timing_pub = node.create_publisher(LoopTiming, "loop_timing", RELIABLE)
    late = {"/trial_sample": sample_pub, "/trial_result": result_pub, "/loop_timing": timing_pub}
    probe.spin_until(lambda: all(recorder_subscribed(probe, t) and pub.get_subscription_count()
                                 for t, pub in late.items()),
                     30.0, "the recorder to pick up the late topics")
    sent = {"/valve_command": controller.sent}
    sent["/trial_sample"] = [sample(i) for i in range(SAMPLES // CHUNK)]
    sent["/trial_result"] = [result(1), result(2)]
    sent["/loop_timing"] = [timing(i) for i in range(3)]
    tables += [table(2), table(3)]
    sent["/feedforward_table"] = tables
    for topic, pub in late.items():
        for msg in sent[topic]:
            pub.publish(msg)
    for msg in tables[1:]:
        table_pub.publish(msg)
    for topic, pub in {**late, "/feedforward_table": table_pub,
                       "/valve_command": controller.pub}.items():
        assert pub.wait_for_all_acked(Duration(seconds=10)), f"{topic} not acknowledged"
    sent.update({topic: [fields(topic, m) for m in msgs] for topic, msgs in sent.items()
                 if topic != "/valve_command"})

    code = recorder.stop()
    output = recorder.log_path.read_text(errors="replace")
    assert code == 0, output
    assert f"[recorder]: bag {bag}" in output
    wall_end = time.time_ns()

    # --- metadata.yaml ---------------------------------------------------------------------
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["ros_distro"] == "jazzy"
    assert meta["compression_format"] == "" and meta["compression_mode"] == ""
    assert meta["relative_file_paths"] == ["run_bag_0.mcap"]
    assert [f["path"] for f in meta["files"]] == meta["relative_file_paths"]
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert set(topics) == set(TYPES)
    for name, info in topics.items():
        tm = info["topic_metadata"]
        assert tm["type"] == TYPES[name] and tm["serialization_format"] == "cdr"
        assert tm["type_description_hash"] == installed_hash(TYPES[name])
        (offer,) = tm["offered_qos_profiles"]  # one publisher each
        assert offer["reliability"] == "reliable" and offer["history"] == "unknown"
        assert offer["durability"] == ("transient_local" if name == "/feedforward_table"
                                       else "volatile")
        assert set(offer) == {"history", "depth", "reliability", "durability", "deadline",
                              "lifespan", "liveliness", "liveliness_lease_duration",
                              "avoid_ros_namespace_conventions"}
    assert meta["message_count"] == sum(t["message_count"] for t in topics.values())

    # --- the MCAP file with mcap + mcap_ros2 --------------------------------------------------
    summaries, records, by_mcap, times = read_with_mcap(bag, meta["relative_file_paths"])
    ((header, summary),) = summaries
    assert header.profile == "ros2"
    assert ("rosbag2", {"ROS_DISTRO": "jazzy"}) in records
    stats = summary.statistics
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == set(topics)
    assert stats.message_count == meta["message_count"] == meta["files"][0]["message_count"]
    assert stats.message_start_time == meta["starting_time"]["nanoseconds_since_epoch"]
    assert stats.message_end_time - stats.message_start_time == meta["duration"]["nanoseconds"]
    assert meta["files"][0]["starting_time"] == meta["starting_time"]
    assert meta["files"][0]["duration"] == meta["duration"]
    assert wall_start <= stats.message_start_time <= stats.message_end_time <= wall_end, \
        "log time is the receive wall time"
    # publish time = the publisher's source timestamp, before the reception (the latched table
    # was even published before the recorder started).
    assert all(wall_start <= sent <= received for received, sent in times)
    assert sum(sent < received for received, sent in times) > len(times) // 2
    for name, channel in channels.items():
        schema = summary.schemas[channel.schema_id]
        assert schema.name == TYPES[name] and schema.encoding == "ros2msg"
        assert channel.message_encoding == "cdr"
        assert stats.channel_message_counts.get(channel.id, 0) == topics[name]["message_count"]
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) \
            == topics[name]["topic_metadata"]["offered_qos_profiles"]
        assert channel.metadata["topic_type_hash"] \
            == topics[name]["topic_metadata"]["type_description_hash"]
    plant_schema = summary.schemas[channels["/plant_state"].schema_id].data.decode()
    assert plant_schema.startswith(installed_msg(TYPES["/plant_state"]))
    assert "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n" in plant_schema
    assert "\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\n" in plant_schema

    # --- the same bag with rosbags -----------------------------------------------------------
    store = our_typestore()
    by_rosbags: dict[str, list[tuple]] = {}
    with AnyReader([bag], default_typestore=store) as reader:  # checks schemas vs. hashes
        assert {c.topic: c.msgcount for c in reader.connections} \
            == {n: t["message_count"] for n, t in topics.items()}
        assert {c.topic: c.digest for c in reader.connections} \
            == {n: installed_hash(TYPES[n]) for n in topics}
        assert reader.start_time == stats.message_start_time
        assert reader.end_time == stats.message_end_time + 1  # rosbags' end is exclusive
        for connection, log_time, raw in reader.messages():
            from_bag = fields(connection.topic, reader.deserialize(raw, connection.msgtype))
            independent = fields(connection.topic, store.deserialize_cdr(raw, connection.msgtype))
            assert from_bag == independent
            by_rosbags.setdefault(connection.topic, []).append((log_time, from_bag))
    for topic in topics:
        assert sorted(by_rosbags[topic]) == sorted(by_mcap[topic]), topic

    # --- counts and values against what the test sent and received ---------------------------
    recorded = {topic: [row for _, row in rows] for topic, rows in by_mcap.items()}
    for topic, expected in sent.items():
        assert len(recorded[topic]) == len(expected), topic
        assert recorded[topic] == expected, topic
    for topic in PLANT_TOPICS:
        seen = controller.received[topic]
        preamble = [r for r in recorded[topic] if sim_time_ns(topic, r) == 0]
        assert preamble and set(preamble) <= {r for r in seen if sim_time_ns(topic, r) == 0}
        driven = [r for r in recorded[topic] if sim_time_ns(topic, r) > 0]
        expected = [r for r in seen if sim_time_ns(topic, r) > 0]
        assert len(driven) == len(expected), topic
        assert driven == expected, topic
    steps = sorted({r[3] for r in recorded["/plant_state"]})
    assert steps == list(range(STEPS + 1))
    # A plant of one joint: its name as the frame and the joint, one value per array.
    assert {(r[2], r[4]) for r in recorded["/plant_state"]} == {(JOINT, (JOINT,))}
    assert all(len(value) == 1 for r in recorded["/plant_state"] for value in r[5:])
    assert len(recorded["/joint_states"]) >= STEPS // 10
    assert recorded["/feedforward_table"][0] == fields("/feedforward_table", table(1))


def test_recorder_follows_its_namespace(launch, probe, member, tmp_path):
    bag = tmp_path / "wrist_bag"
    recorder = launch("pneumatic_joint_recorder", "recorder", namespace="/wrist",
                      params={"output": str(bag), "discovery_period": 0.2,
                              "key_file": member.key_file})
    ours = member.publisher(probe.node, TrialSample, "/wrist/trial_sample", RELIABLE)
    other = member.publisher(probe.node, TrialSample, "/trial_sample", RELIABLE)
    probe.spin_until(lambda: recorder_subscribed(probe, "/wrist/trial_sample")
                     and ours.get_subscription_count() >= 1, 30.0, "the recorder to subscribe")
    for k in range(5):
        ours.publish(sample(k))
        other.publish(sample(100 + k))
    assert ours.wait_for_all_acked(Duration(seconds=10))
    assert not recorder_subscribed(probe, "/trial_sample")
    assert recorder.stop() == 0, recorder.log_path.read_text(errors="replace")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert [(t["topic_metadata"]["name"], t["message_count"])
            for t in meta["topics_with_message_count"]] == [("/wrist/trial_sample", 5)]
    with AnyReader([bag], default_typestore=our_typestore()) as reader:
        ks = [reader.deserialize(raw, c.msgtype).k_first for c, _, raw in reader.messages()]
    assert ks == [CHUNK * i for i in range(5)]


@pytest.fixture
def other_participant(ros_domain):
    """A node of its own DDS participant: one participant cannot have a topic of two types."""
    context = new_context(ros_domain)
    node = Node("other_participant", context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


def test_a_stack_topic_is_recorded_with_the_stacks_type_only(launch, probe, other_participant,
                                                             member, tmp_path):
    """A ``std_msgs/String`` publisher on plant_state before the plant: the recorder warns (log
    and /diagnostics WARN) and does not subscribe to it; once the plant runs, the bag holds its
    PlantStates and no String."""
    bag = tmp_path / "typed_bag"
    levels: list[bytes] = []
    probe.node.create_subscription(
        DiagnosticArray, "/diagnostics",
        lambda msg: levels.extend(s.level for s in msg.status if s.name == "recorder: bag"), 100)
    strings = other_participant.create_publisher(String, "plant_state", RELIABLE)

    def string_published() -> bool:
        strings.publish(String(data="not a plant state"))
        return True

    recorder = launch("pneumatic_joint_recorder", "recorder",
                      params={"output": str(bag), "discovery_period": 0.2,
                              "key_file": member.key_file})
    warning = ("/plant_state: a publisher of std_msgs/msg/String, not of the stack's "
               "pneumatic_joint_msgs/msg/PlantState: not recorded")
    probe.spin_until(lambda: string_published() and warning in recorder.output()
                     and levels and levels[-1] == DiagnosticStatus.WARN, 30.0,
                     "the recorder's warning about the String publisher")
    assert not recorder_subscribed(probe, "/plant_state")

    plant = launch("pneumatic_joint_sim", "plant",
                   params={"mode": "lockstep", "key_file": member.key_file})
    states: list[PlantState] = []
    probe.node.create_subscription(PlantState, "plant_state", states.append, RELIABLE)
    probe.spin_until(lambda: string_published()
                     and recorder_connected(recorder, ["/plant_state"]), 30.0,
                     "the recorder to connect to the plant")
    seen = len(states)
    probe.spin_until(lambda: string_published() and len(states) >= seen + 3, 30.0,
                     "the plant's states after the recorder connected")
    assert strings.get_subscription_count() == 0  # nobody takes the Strings
    assert plant.stop() == 0, plant.output()
    assert recorder.stop() == 0, recorder.output()
    assert recorder.output().count(warning) == 1, recorder.output()

    with AnyReader([bag], default_typestore=our_typestore()) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        steps = [reader.deserialize(raw, c.msgtype).step
                 for c, _, raw in reader.messages() if c.topic == "/plant_state"]
    assert types["/plant_state"] == "pneumatic_joint_msgs/msg/PlantState"
    assert "std_msgs/msg/String" not in types.values()
    assert steps and set(steps) == {0}  # the lockstep plant's first state, repeated


def test_under_use_sim_time_the_log_times_are_clock_times(launch, probe, member, tmp_path):
    """With use_sim_time the recorder logs each message at the /clock time of its receipt,
    as ``ros2 bag record --use-sim-time`` does (here: the clock of a probe, far from now).

    The topic appears after the recorder has started and no /clock runs until the recorder has
    subscribed to it: it discovers topics whether simulated time runs or not. Before each
    sample the test waits until the recorder's clock has the time just published (the stamp of
    its /diagnostics is its clock's time).
    """
    bag = tmp_path / "sim_time_bag"
    recorder = launch("pneumatic_joint_recorder", "recorder",
                      params={"output": str(bag), "discovery_period": 0.2,
                              "use_sim_time": True, "topics": "[trial_sample]",
                              "key_file": member.key_file})
    recorder_time: list[int] = []

    def on_diagnostics(msg: DiagnosticArray) -> None:
        if any(s.name == "recorder: bag" for s in msg.status):
            recorder_time.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    probe.node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
    # The topic appears only after the recorder's first discovery (made before its first
    # /diagnostics): it is found by the periodic one.
    probe.spin_until(lambda: bool(recorder_time), 30.0, "the recorder's /diagnostics")
    clock = probe.node.create_publisher(Clock, "/clock", 10)
    samples = member.publisher(probe.node, TrialSample, "trial_sample", RELIABLE)
    probe.spin_until(lambda: recorder_subscribed(probe, "/trial_sample")
                     and samples.get_subscription_count() >= 1
                     and clock.get_subscription_count() >= 1, 30.0, "the recorder to subscribe")
    sim_ns = 5_000_000_000  # 5 s of simulated time
    published = [sim_ns + k * 1_000_000 for k in range(5)]

    def recorder_clock_at(t: int) -> bool:
        # The recorder's time source takes /clock best effort: published until it has it.
        clock.publish(Clock(clock=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)))
        return bool(recorder_time) and recorder_time[-1] >= t

    for k, t in enumerate(published):
        probe.spin_until(lambda t=t: recorder_clock_at(t), 30.0, f"the recorder's clock at {t}")
        samples.publish(sample(k))
        assert samples.wait_for_all_acked(Duration(seconds=10))
    assert recorder.stop() == 0, recorder.log_path.read_text(errors="replace")
    with AnyReader([bag], default_typestore=our_typestore()) as reader:
        times = [t for _, t, _ in reader.messages()]
    assert len(times) == 5
    # Sample k was received when the recorder's clock was at published[k] or later (the next
    # /clock can be taken first), never at the node's wall time.
    assert all(t >= p for t, p in zip(times, published, strict=True)), times
    assert all(t <= published[-1] for t in times), times


def big_table(trial: int) -> FeedforwardTable:
    """16 kB of a table (the one joint's 2000 samples), ``trial`` its number in the stream."""
    return FeedforwardTable(trajectory_id="fill", trial=trial, sample_period=1e-3,
                            name=[JOINT], delay=[3], law="p_type", convergence_bound=[0.5],
                            samples=2000,
                            torque=[math.sin(1e-3 * k * (trial + 1)) for k in range(2000)])


def read_linearly(path: Path) -> tuple[list[tuple], bool]:
    """The tables in a bag file by a linear read (no summary, no index), and whether the read
    ran into the file's end (no footer) rather than ending at its footer."""
    rows = []
    decoders = DecoderFactory()
    with path.open("rb") as f:
        try:
            for schema, channel, message in NonSeekingReader(f).iter_messages(
                    log_time_order=False):
                decoded = decoders.decoder_for(channel.message_encoding, schema)(message.data)
                rows.append((channel.topic, message.log_time,
                             fields("/feedforward_table", decoded)))
        except EndOfFile:
            return rows, True
    return rows, False


@pytest.mark.parametrize("storage", ["tmpfs", "fsize"])
def test_recorder_on_a_full_storage_keeps_what_is_on_disk(ros_domain, probe, member, tmp_path,
                                                          storage):
    """The recorder writes its bag to a storage that fills up while the test publishes 6.4 MB
    of tables; the storage is

    - "tmpfs": a 2 MiB tmpfs mounted for the test (ENOSPC). Mounting needs root, as a
      loop-mounted image would (so that is no way out where this is refused): this case skips,
      saying why, where mounting is not permitted;
    - "fsize": a 1 MiB RLIMIT_FSIZE set on the running recorder (``prlimit``, before it is sent
      anything; EFBIG, Python ignores SIGXFSZ), possible on any Linux.

    The recorder logs the refusal once (errno, messages on disk), stays up until SIGINT, then
    exits with its documented code and no traceback. The bag holds a prefix of the stream
    without a gap, which a linear read finds whole (and rosbags too when the file has its
    footer), and metadata.yaml counts exactly it.
    """
    count = 400
    with contextlib.ExitStack() as cleanup:
        if storage == "tmpfs":
            directory = cleanup.enter_context(mounted_tmpfs(tmp_path / "disk", 2 << 20))
            refused = errno.ENOSPC
        else:
            directory, refused = tmp_path, errno.EFBIG
        bag = directory / "bag"
        recorder = NodeProcess("pneumatic_joint_recorder", "recorder", tmp_path / "logs",
                               {"output": str(bag), "discovery_period": 0.2,
                                "key_file": member.key_file})
        cleanup.callback(recorder.stop)  # before the tmpfs is unmounted
        if storage == "fsize":
            resource.prlimit(recorder.pid, resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))
        pub = member.publisher(
            probe.node, FeedforwardTable, "feedforward_table",
            QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE))
        probe.spin_until(lambda: pub.get_subscription_count() >= 1
                         and recorder_connected(recorder, ["/feedforward_table"]), 30.0,
                         "the recorder to connect to the table publisher")
        sent = [big_table(i) for i in range(count)]
        for msg in sent:
            pub.publish(msg)
        assert pub.wait_for_all_acked(Duration(seconds=30))  # or the recorder left
        probe.spin_until(lambda: "recording stopped" in recorder.output()
                         or not recorder.running(), 30.0,
                         "the recorder to say that recording stopped")
        assert recorder.running(), recorder.output()  # up until it is stopped
        code = recorder.stop()
        output = recorder.output()
        assert code == STORAGE_FAILED_EXIT_CODE, output
        assert "Traceback" not in output, output
        assert output.count("recording stopped") == 1, output
        name = errno.errorcode[refused]
        assert f"({name}, errno {refused})" in output, output
        assert "metadata.yaml written" in output, output

        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        n = meta["message_count"]
        assert f"]: bag {bag} ({n} messages, incomplete: " in output, output
        assert f"the bag holds {n} messages" in output, output
        assert 0 < n < count
        assert sorted(p.name for p in bag.iterdir()) == ["bag_0.mcap", "metadata.yaml"]
        assert meta["relative_file_paths"] == ["bag_0.mcap"]
        assert meta["files"][0]["message_count"] == n
        assert [(t["topic_metadata"]["name"], t["message_count"])
                for t in meta["topics_with_message_count"]] == [("/feedforward_table", n)]
        rows, truncated = read_linearly(bag / "bag_0.mcap")
        assert truncated == ("ends with its last complete record" in output), output
        assert [row for _, _, row in rows] \
            == [fields("/feedforward_table", m) for m in sent[:n]]  # a prefix, no gap
        times = [t for _, t, _ in rows]
        assert meta["starting_time"]["nanoseconds_since_epoch"] == min(times)
        assert meta["duration"]["nanoseconds"] == max(times) - min(times)
        if not truncated:  # a valid MCAP file (footer, no summary): rosbags reads the bag
            with AnyReader([bag], default_typestore=our_typestore()) as reader:
                assert [c.msgcount for c in reader.connections] == [n]
                assert [(c.topic, t, fields(c.topic, reader.deserialize(raw, c.msgtype)))
                        for c, t, raw in reader.messages()] == rows


def test_a_bag_cut_by_a_full_storage_is_in_log_time_order(ros_domain, probe, member, tmp_path):
    """Two topics published at once into a recorder whose file size limit (1 MiB,
    ``prlimit``) cuts the bag: the cut file, without summary, holds its messages in log-time
    order (the recorder takes one queue after the other, and writes in log-time order), so
    that ``rosbags`` reads it when it has its footer, every message metadata.yaml counts."""
    tables, samples = 120, 2400
    with contextlib.ExitStack() as cleanup:
        bag = tmp_path / "bag"
        recorder = NodeProcess("pneumatic_joint_recorder", "recorder", tmp_path / "logs",
                               {"output": str(bag), "discovery_period": 0.2,
                                "key_file": member.key_file})
        cleanup.callback(recorder.stop)
        resource.prlimit(recorder.pid, resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))
        depth = QoSProfile(depth=samples, reliability=ReliabilityPolicy.RELIABLE)
        table_pub = member.publisher(probe.node, FeedforwardTable, "feedforward_table", depth)
        sample_pub = member.publisher(probe.node, TrialSample, "trial_sample", depth)
        probe.spin_until(lambda: table_pub.get_subscription_count() >= 1
                         and sample_pub.get_subscription_count() >= 1
                         and recorder_connected(recorder, ["/feedforward_table",
                                                           "/trial_sample"]), 30.0,
                         "the recorder to connect to both publishers")
        per_table = samples // tables
        for i in range(tables):
            table_pub.publish(big_table(i))
            for k in range(i * per_table, (i + 1) * per_table):
                sample_pub.publish(sample(k))
        assert table_pub.wait_for_all_acked(Duration(seconds=30))
        assert sample_pub.wait_for_all_acked(Duration(seconds=30))
        probe.spin_until(lambda: "recording stopped" in recorder.output()
                         or not recorder.running(), 30.0,
                         "the recorder to say that recording stopped")
        assert recorder.stop() == STORAGE_FAILED_EXIT_CODE, recorder.output()
    output = recorder.output()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts["/feedforward_table"] > 0 and counts["/trial_sample"] > 0, counts

    times, topics, truncated = [], [], False
    with (bag / "bag_0.mcap").open("rb") as f:
        try:
            for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                times.append(message.log_time)
                topics.append(channel.topic)
        except EndOfFile:
            truncated = True
    assert truncated == ("ends with its last complete record" in output), output
    assert len(times) == meta["message_count"]
    assert {t: topics.count(t) for t in counts} == counts
    assert times == sorted(times), "messages out of log-time order in the cut file"
    if not truncated:  # a footer: rosbags reads the bag
        with AnyReader([bag], default_typestore=our_typestore()) as reader:
            read = sorted((c.topic, t) for c, t, _ in reader.messages())
        assert read == sorted(zip(topics, times, strict=True))


def test_a_killed_recorders_bag_is_read_after_reindex(tmp_path):
    """The recorder of a lockstep stack is SIGKILLed in the middle of a run, a chunk after its
    first is on disk: no metadata.yaml, no MCAP summary, and no reader opens the bag. After
    ``python -m pneumatic_joint_recorder.reindex BAG`` rosbags and mcap's indexed reader read
    every message a linear read finds in the cut file, a gap-free prefix of the run, and
    metadata.yaml counts them. (A domain of its own: the killed recorder's endpoints linger in
    discovery.)"""
    bag = tmp_path / "bag"
    with own_domain() as domain:
        context = new_context(domain)
        stack = JointStack(ExperimentConfig(mode="lockstep", law="feedback", rest_time=0.1),
                           tmp_path / "logs", table_dir=tmp_path / "tables", bag=bag)
        client = StackClient(context)
        try:
            client.wait_ready(check=stack.check_running)
            client.spin_until(lambda: recorder_connected(stack.recorder, stack.record_topics),
                              30, "the recorder to connect", stack.check_running)
            response = client.start_run(RunTrajectory.Request(
                preset="rest_move", parameters=[0.25, 0.05, 0.0, 0.15, 0.3, 0.1, 0.0],
                repetitions=50, learning=True))  # ended by the stack's stop
            assert response.accepted, response.message
            cut = bag / "bag_0.mcap"
            client.spin_until(lambda: cut.stat().st_size > 2 * DEFAULT_CHUNK_SIZE, 120,
                              "two chunks on disk", stack.check_running)
            assert stack.recorder.stop(signal.SIGKILL) == -signal.SIGKILL
            stack.processes.remove(stack.recorder)
        finally:
            client.destroy()
            codes = stack.stop()
            rclpy.shutdown(context=context)
    assert all(code == 0 for code in codes.values()), codes
    assert sorted(p.name for p in bag.iterdir()) == ["bag_0.mcap", "metadata.yaml.tmp"]

    linear = []
    with cut.open("rb") as f, contextlib.suppress(EndOfFile):
        for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            linear.append((channel.topic, message.log_time, message.data))
    reindexed = subprocess.run([sys.executable, "-m", "pneumatic_joint_recorder.reindex",
                                str(bag)], capture_output=True, text=True, timeout=120)
    assert reindexed.returncode == 0, reindexed.stderr
    assert f"{bag}: {len(linear)} messages in 1 file(s)" in reindexed.stdout

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    store = our_typestore()
    with AnyReader([bag], default_typestore=store) as reader:
        by_rosbags = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
        steps = [reader.deserialize(raw, c.msgtype).step for c, _, raw in reader.messages()
                 if c.topic == "/plant_state"]
    with cut.open("rb") as f:
        mcap = make_reader(f)
        summary = mcap.get_summary()
        by_mcap = [(ch.topic, m.log_time, m.data)
                   for _, ch, m in mcap.iter_messages(log_time_order=False)]
    assert by_mcap == linear and sorted(by_rosbags) == sorted(linear)
    assert summary.statistics.message_count == meta["message_count"] == len(linear)
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts == {topic: sum(r[0] == topic for r in linear) for topic in counts}
    assert counts["/plant_state"] > 0 and counts["/trial_sample"] > 0, counts
    assert set(np.diff(steps)) <= {0, 1}, "a gap in the plant's steps"  # repeated: +0
