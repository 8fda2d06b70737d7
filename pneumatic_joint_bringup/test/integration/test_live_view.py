"""The live_view executable serves a joint stack's topics to a Foxglove WebSocket client.

The bridge runs in its own process under a namespace; the test process publishes the stack's
topics with known values and connects to the bridge as Foxglove does: the WebSocket
subprotocol of the Foxglove SDK's server (``foxglove.sdk.v1``; the SDK refuses the older
``foxglove.websocket.v1`` with HTTP 400), the ``serverInfo`` and ``advertise`` operations, a
``subscribe``, then binary message data (opcode 1, subscription id, log time, JSON payload).

A message logged on a channel before the server has processed the client's subscription is
not sent to it, and the streams are best effort: so each topic is published again, with a new
value, until a message arrives, and the message that arrives must be one of those published,
field for field.
"""

from __future__ import annotations

import contextlib
import json
import re
import signal
import socket
import struct
import time
from pathlib import Path

import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from websockets.sync.client import connect

from pneumatic_joint_bringup.live_view_channels import LIVE_TOPICS
from pneumatic_joint_control.gain_values import gain_values
from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialResult, TrialSample
from pneumatic_joint_runtime.topic_qos import LATCHED_QOS, STREAM_PUBLISHER_QOS, TRIAL_QOS
from ros_harness import NodeProcess

pytestmark = pytest.mark.integration

NAMESPACE = "/live"
SUBPROTOCOL = "foxglove.sdk.v1"
DECIMATION = 10
PER_TRIAL = 5 * DECIMATION  # samples of a trial the probe sends
CHUNK = 4  # samples per chunk: some chunks hold a k that DECIMATION divides, some none
MESSAGE_DATA = 0x01  # opcode of a server's binary message data
ADDRESS = re.compile(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+)")


def server_port(bridge: NodeProcess, timeout: float = 30.0) -> int:
    """The port the bridge logged that it serves on (it was started with port 0)."""
    deadline = time.monotonic() + timeout
    while (found := ADDRESS.search(bridge.output())) is None:
        assert bridge.running(), f"live_view exited:\n{bridge.output()[-3000:]}"
        assert time.monotonic() < deadline, f"no server address logged:\n{bridge.output()}"
        time.sleep(0.1)
    return int(found[1])


def listening_addresses(port: int) -> set[str]:
    """The local addresses of the TCP sockets listening on ``port``: IPv4 ones dotted, IPv6
    ones as /proc/net/tcp6 spells them."""
    addresses = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, _remote, state = line.split()[1:4]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                addresses.add(socket.inet_ntoa(bytes.fromhex(address)[::-1])
                              if len(address) == 8 else address)
    return addresses


class FoxgloveClient:
    """A Foxglove WebSocket client: the server's channels, subscriptions, received data."""

    def __init__(self, ws) -> None:
        self.ws = ws
        self.info = self.expect("serverInfo")
        self.channels = {c["topic"]: c for c in self.expect("advertise")["channels"]}
        self.received: dict[int, list[dict]] = {}  # subscription id -> payloads

    def expect(self, op: str, timeout: float = 10.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            message = self.ws.recv(timeout=max(deadline - time.monotonic(), 0.01))
            if isinstance(message, str) and json.loads(message)["op"] == op:
                return json.loads(message)

    def subscribe(self, topics) -> dict[str, int]:
        """Subscribe to the channels of ``topics``; their subscription ids, by topic."""
        ids = {topic: i + 1 for i, topic in enumerate(topics)}
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": ids[t], "channelId": self.channels[t]["id"]} for t in topics]}))
        return ids

    def pump(self, timeout: float = 0.05) -> None:
        """Take what the server has sent (at most ``timeout`` s of waiting for it)."""
        try:
            while True:
                message = self.ws.recv(timeout=timeout)
                if isinstance(message, bytes):
                    opcode, sub_id, _log_time = struct.unpack_from("<BIQ", message)
                    assert opcode == MESSAGE_DATA
                    self.received.setdefault(sub_id, []).append(json.loads(message[13:]))
                timeout = 0
        except TimeoutError:
            pass



@contextlib.contextmanager
def foxglove_client(port: int):
    """A :class:`FoxgloveClient` connected to the server on 127.0.0.1:``port``."""
    with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], proxy=None,
                 open_timeout=10) as ws:
        yield FoxgloveClient(ws)


def header(sec: int) -> Header:
    return Header(stamp=Time(sec=sec, nanosec=250_000_000), frame_id="joint")


def publish_until_received(client: FoxgloveClient, sub_id: int, publish,
                           timeout: float = 30.0) -> list[dict]:
    """Call ``publish(i)`` for i = 1, 2, ... until a message arrives on ``sub_id``."""
    deadline = time.monotonic() + timeout
    i = 0
    while not client.received.get(sub_id):
        assert time.monotonic() < deadline, f"nothing received on subscription {sub_id}"
        i += 1
        publish(i)
        client.pump(0.2)
    return client.received[sub_id]


@pytest.fixture
def bridge(launch):
    return launch("pneumatic_joint_bringup", "live_view", namespace=NAMESPACE,
                  params={"port": 0, "trial_sample_decimation": DECIMATION})


def test_the_bridge_serves_the_stack_topics_on_loopback_as_json_channels(bridge):
    port = server_port(bridge)
    assert listening_addresses(port) == {"127.0.0.1"}
    with foxglove_client(port) as client:
        assert client.info["name"] == f"{NAMESPACE}/live_view"
        topics = {f"{NAMESPACE}/{t}": fmt for t, fmt in LIVE_TOPICS.items()}
        assert set(client.channels) == set(topics)
        for topic, fmt in topics.items():
            channel = client.channels[topic]
            assert (channel["encoding"], channel["schemaEncoding"]) == ("json", "jsonschema")
            assert channel["schemaName"] == fmt.type_name
            assert json.loads(channel["schema"]) == fmt.schema()


def test_published_messages_arrive_with_their_content(bridge, probe):
    node, ns = probe.node, NAMESPACE
    publishers = {
        "joint_states": node.create_publisher(JointState, f"{ns}/joint_states",
                                              STREAM_PUBLISHER_QOS),
        "trial_result": node.create_publisher(TrialResult, f"{ns}/trial_result", TRIAL_QOS),
        "run_event": node.create_publisher(RunEvent, f"{ns}/run_event", LATCHED_QOS),
        "feedforward_table": node.create_publisher(FeedforwardTable, f"{ns}/feedforward_table",
                                                   LATCHED_QOS),
    }
    with foxglove_client(server_port(bridge)) as client:
        ids = client.subscribe(sorted(client.channels))
        probe.spin_until(lambda: all(p.get_subscription_count() > 0
                                     for p in publishers.values()), 30,
                         "the bridge's subscriptions")

        def joint_state(i: int) -> None:
            publishers["joint_states"].publish(JointState(
                header=header(i), name=["joint"], position=[0.1 * i], velocity=[-0.5],
                effort=[2.0 + i]))

        states = publish_until_received(client, ids[f"{ns}/joint_states"], joint_state)
        i = states[0]["header"]["stamp"]["sec"]
        assert states[0] == {"header": {"stamp": {"sec": i, "nanosec": 250_000_000},
                                        "frame_id": "joint"},
                             "name": ["joint"], "position": [0.1 * i], "velocity": [-0.5],
                             "effort": [2.0 + i]}

        def trial_result(i: int) -> None:
            publishers["trial_result"].publish(TrialResult(
                header=header(i), source=0xC0FFEE, trial=i, trajectory_id="0123456789abcdef",
                name=["joint"], joint_trajectory_id=["fedcba9876543210"],
                learning=True, samples=6801,
                expected_samples=6801, complete=True, e_max=[0.01 / i], e_rms=[0.004 / i],
                table_trial=[i], table_source=["matched"], start_angle_error=[1e-5],
                start_velocity=[-2e-4]))

        results = publish_until_received(client, ids[f"{ns}/trial_result"],
                                         trial_result)
        i = results[0]["trial"]
        assert results[0] == {"header": {"stamp": {"sec": i, "nanosec": 250_000_000},
                                         "frame_id": "joint"},
                              "source": 0xC0FFEE, "trial": i,
                              "trajectory_id": "0123456789abcdef", "name": ["joint"],
                              "joint_trajectory_id": ["fedcba9876543210"],
                              "learning": True, "samples": 6801, "expected_samples": 6801,
                              "complete": True, "abort_reason": "", "e_max": [0.01 / i],
                              "e_rms": [0.004 / i], "table_trial": [i],
                              "table_source": ["matched"], "start_angle_error": [1e-5],
                              "start_velocity": [-2e-4], "foreign_messages": 0,
                              "mac": [0] * 16}

        def run_event(i: int) -> None:
            publishers["run_event"].publish(RunEvent(
                header=header(i), event="started", trajectory_id="0123456789abcdef",
                repetitions=i, samples=6801, tracked_samples=6801, sample_period=0.001,
                learning=True, message=f"run {i}", **gains))

        gains = {name: [value] for name, value in gain_values(ControllerGains()).items()}

        events = publish_until_received(client, ids[f"{ns}/run_event"], run_event)
        i = events[0]["repetitions"]
        assert events[0] == {"header": {"stamp": {"sec": i, "nanosec": 250_000_000},
                                        "frame_id": "joint"},
                             "source": 0, "event": "started",
                             "trajectory_id": "0123456789abcdef",
                             "repetitions": i, "samples": 6801, "tracked_samples": 6801,
                             "sample_period": 0.001, "learning": True, "message": f"run {i}",
                             **gains, "mac": [0] * 16}

        def table(i: int) -> None:
            publishers["feedforward_table"].publish(FeedforwardTable(
                header=header(i), trajectory_id="0123456789abcdef", trial=i, sample_period=0.001,
                name=["joint"], delay=[12], law="feedback", convergence_bound=[0.5], samples=3,
                torque=[0.0, 0.5 * i, -0.25]))

        tables = publish_until_received(client, ids[f"{ns}/feedforward_table"], table)
        i = tables[0]["trial"]
        assert tables[0] == {"header": {"stamp": {"sec": i, "nanosec": 250_000_000},
                                        "frame_id": "joint"},
                             "trajectory_id": "0123456789abcdef", "trial": i,
                             "sample_period": 0.001, "law": "feedback", "name": ["joint"],
                             "delay": [12], "convergence_bound": [0.5], "samples": 3,
                             "torque": [0.0, 0.5 * i, -0.25], "mac": [0] * 16}


def chunk(trial: int, k_first: int) -> TrialSample:
    """The chunk of a trial (of one joint) from ``k_first`` on; its values are a function of
    (trial, k)."""
    ks = range(k_first, min(k_first + CHUNK, PER_TRIAL))
    return TrialSample(trial=trial, k_first=k_first, count=len(ks),
                       trajectory_id="0123456789abcdef",
                       reference=[0.001 * k for k in ks],
                       angle=[0.001 * k - 1e-4 * trial for k in ks],
                       error=[1e-4 * trial] * len(ks), feedforward_torque=[0.01 * k for k in ks],
                       feedback_torque=[-0.5 * trial] * len(ks))


#: The chunks of a trial that hold a sample whose k DECIMATION divides: the ones forwarded.
FORWARDED = [k0 for k0 in range(0, PER_TRIAL, CHUNK)
             if any(k % DECIMATION == 0 for k in range(k0, min(k0 + CHUNK, PER_TRIAL)))]


def test_trial_sample_chunks_are_decimated_by_their_indices(bridge, probe):
    samples = probe.node.create_publisher(TrialSample, f"{NAMESPACE}/trial_sample", TRIAL_QOS)
    with foxglove_client(server_port(bridge)) as client:
        sub_id = client.subscribe([f"{NAMESPACE}/trial_sample"])[f"{NAMESPACE}/trial_sample"]
        probe.spin_until(lambda: samples.get_subscription_count() > 0, 30,
                         "the bridge's trial_sample subscription")
        published: list[int] = []

        def trial(j: int) -> None:  # one trial in chunks, as the controller sends it
            for k0 in range(0, PER_TRIAL, CHUNK):
                samples.publish(chunk(j, k0))
            published.append(j)

        received = publish_until_received(client, sub_id, trial)
        # Two whole trials more, now that the subscription is served.
        later = [published[-1] + 1, published[-1] + 2]
        for j in later:
            trial(j)
        deadline = time.monotonic() + 10
        while not set(later) <= {r["trial"] for r in received if r["k_first"] == FORWARDED[-1]} \
                and time.monotonic() < deadline:
            client.pump(0.1)
    keys = [(r["trial"], r["k_first"]) for r in received]
    assert len(keys) == len(set(keys)), "each chunk is forwarded once"
    assert 0 < len(FORWARDED) < PER_TRIAL // CHUNK  # some chunks are left out
    for r in received:
        assert r["k_first"] in FORWARDED, keys
        expected = chunk(r["trial"], r["k_first"])
        kinds = LIVE_TOPICS["trial_sample"].fields
        fields = [f for f in kinds if f not in ("header", "mac")]
        assert {f: r[f] for f in fields} == {
            f: list(getattr(expected, f)) if kinds[f].endswith("[]") else getattr(expected, f)
            for f in fields}
        assert r["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    for j in later:
        assert sorted(k for t, k in keys if t == j) == FORWARDED


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_stop_signals_end_the_bridge_cleanly(bridge, sig):
    server_port(bridge)
    assert bridge.stop(sig) == 0, bridge.output()[-3000:]


def test_a_port_in_use_ends_the_bridge_with_a_configuration_error(ros_domain, tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        bridge = NodeProcess("pneumatic_joint_bringup", "live_view", tmp_path,
                             params={"port": port})
        assert bridge.proc.wait(30) == 2
    assert f"live_view: cannot serve on 127.0.0.1:{port}" in bridge.output()
