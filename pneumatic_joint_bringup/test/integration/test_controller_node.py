"""Plant and controller as separate processes in lockstep, driven through run_trajectory."""

from __future__ import annotations

import math
import time

import pytest
from builtin_interfaces.msg import Duration
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_description.bounded_input import MAX_ECHO
from pneumatic_joint_msgs.srv import RunTrajectory

pytestmark = pytest.mark.integration
NAN, INF = float("nan"), float("inf")
#: A short repeatable rest-move (2.5 s): hold at 0, to 0.6 rad, hold, back, hold.
SHORT_REST_MOVE = [0.6, 0.3, 0.0, 0.6, 0.6, 0.4, 0.0]


def request(preset="rest_move", parameters=(), times=(), angles=(), repetitions=1,
            learning=False) -> RunTrajectory.Request:
    return RunTrajectory.Request(preset=preset, parameters=list(parameters),
                                 waypoint_times=list(times), waypoint_angles=list(angles),
                                 repetitions=repetitions, learning=learning)


@pytest.fixture
def stack(ros_context, tmp_path):
    """Start a plant + controller stack (no ILC) for a config; stopped cleanly at the end."""
    started = []

    def start(namespace: str = "", **config) -> StackClient:
        joint = JointStack(ExperimentConfig(mode="lockstep", **config), tmp_path / "logs",
                           namespace=namespace or None, ilc=False)
        client = StackClient(ros_context, namespace)
        started.append((joint, client))
        client.wait_ready(ilc=False, check=joint.check_running)
        return client

    def stop_all() -> None:
        # Stop every stack before judging any: a failed one must not leave the others running
        # (they would load the machine for the rest of the session).
        codes = []
        while started:
            joint, client = started.pop()
            client.destroy()
            codes.append(joint.stop())
        assert all(code == 0 for c in codes for code in c.values()), codes

    start.stop_all = stop_all
    yield start
    stop_all()


def test_slow_sine_without_friction_is_tracked_to_005_deg(stack):
    client = stack(friction=False)
    _, trials = client.run(request("sine", [0.2, 0.25, 1.0]), timeout=180)
    assert len(trials) == 1 and len(trials[0]) == 1 and trials[0][0]["complete"]  # one joint
    assert trials[0][0]["e_max_deg"] < 0.05, trials


def test_two_lockstep_runs_of_the_same_request_give_identical_results(stack):
    results = []
    for _ in range(2):
        client = stack()
        client.run(request("rest_move", SHORT_REST_MOVE, repetitions=2), timeout=180)
        results.append([(r.trial, r.trajectory_id, r.samples, r.complete, list(r.name),
                         list(r.e_max), list(r.e_rms)) for r in client.results])
        stack.stop_all()  # the second run gets fresh processes on the same domain
    assert len(results[0]) == 2
    # One joint: its name and one figure of each.
    assert all(r[4] == ["joint"] and len(r[5]) == len(r[6]) == 1 for r in results[0]), results
    assert results[0] == results[1]
    # The results are stamped with the plant's simulated time (the states' stamps): seconds
    # since the plant started, not the wall clock's ~1.8e9 s; trial 2 ends at least its
    # samples' steps after trial 1.
    stamps = [r.header.stamp.sec + 1e-9 * r.header.stamp.nanosec for r in client.results]
    assert 0.0 < stamps[0] < 3600.0, stamps
    assert stamps[1] - stamps[0] >= client.results[1].samples * 1e-3, stamps
    # Friction leaves a visible error without learning (the default trajectory's ~1.7° is
    # shown by the offline closed-loop test; this one is shorter and slower).
    assert math.degrees(results[0][0][5][0]) > 0.3


BAD_REQUESTS = [
    (request("rest_move", [NAN, 0.5, 0.0, 1.0, 1.0]), "finite"),
    (request("sine", [INF, 0.5, 2.0]), "finite"),
    (request("waypoints", [], [0.0, 1.0], [0.0, math.radians(200.0)]), "over the limit"),
    (request("rest_move", [0.05, 0.5, 0.0, 1.0, math.radians(90.0)]), "velocity"),
    (request(repetitions=0), "repetitions"),
    (request(repetitions=1_000_000), "repetitions"),
    (request("sine", [0.3, 0.2, 50.0]), "longer than the allowed"),
    (request("sine", [0.3, 0.2, 1000.0]), "cap"),
    (request("spiral"), "unknown preset"),
    (request("waypoints", [], [0.0, 1.0, 2.0], [0.0, 0.5]), "waypoint"),
    (request("waypoints", [], [0.0, 2.0, 1.0], [0.0, 0.5, 0.2]), "increasing"),
    (request("waypoints"), "empty"),
]


def test_bad_requests_are_rejected_and_the_node_keeps_serving(stack):
    client = stack()
    for bad, keyword in BAD_REQUESTS:
        future = client.client.call_async(bad)
        client.spin_until(future.done, 10.0, "response")
        response = future.result()
        assert not response.accepted, f"accepted {bad}"
        assert keyword in response.message.lower(), (keyword, response.message)
    _, trials = client.run(request("sine", [0.2, 0.5, 1.0]), timeout=180)
    assert trials and trials[0][0]["complete"]


def test_two_namespaced_stacks_run_side_by_side_without_crosstalk(stack):
    wrist = stack("/wrist", friction=False)
    elbow = stack("/elbow")
    calls = {}
    for name, client, req in (("wrist", wrist, request("sine", [0.2, 0.5, 1.0])),
                              ("elbow", elbow, request("rest_move", SHORT_REST_MOVE))):
        future = client.client.call_async(req)
        client.spin_until(future.done, 10.0, f"{name} response")
        assert future.result().accepted, future.result().message
        calls[name] = future.result()
    for client in (wrist, elbow):
        client.spin_until(lambda c=client: len(c.results) >= 1, 180, "the trial result")
    # Each stack reports only its own trajectory, and the physics differ (friction or not).
    assert [r.trajectory_id for r in wrist.results] == [calls["wrist"].trajectory_id]
    assert [r.trajectory_id for r in elbow.results] == [calls["elbow"].trajectory_id]
    assert len(wrist.results[0].e_max) == len(elbow.results[0].e_max) == 1
    assert math.degrees(wrist.results[0].e_max[0]) < 0.05
    assert math.degrees(elbow.results[0].e_max[0]) > 0.3


def test_a_failed_sensor_state_gets_a_reason_not_a_crash(launch, probe):
    """A PlantState with a non-finite angle (a failed sensor, or a forged message) and then a
    run request: refused with the reason; the controller stays up and serves the next one."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from pneumatic_joint_msgs.msg import PlantState

    controller = launch("pneumatic_joint_control", "controller", params={"mode": "lockstep"})
    pub = probe.member_publisher(PlantState, "plant_state",
                                      QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    probe.spin_until(lambda: pub.get_subscription_count() > 0, 30, "the controller's state sub")
    client = probe.node.create_client(RunTrajectory, "run_trajectory")
    for angle in (NAN, INF):
        deadline = time.monotonic() + 30.0  # until the controller has taken the state
        while True:
            pub.publish(PlantState(step=0, name=["joint"], angle=[angle], velocity=[0.0],
                                   pressure_1=[4e5], pressure_2=[4e5]))
            response = probe.call(client, request())
            if "no plant state" not in response.message:
                break
            assert time.monotonic() < deadline, "the controller took no state within 30 s"
        assert not response.accepted and "angle" in response.message, response.message
        assert controller.running(), controller.output()[-2000:]


def test_a_mode_mismatch_is_refused_with_the_reason(launch, probe):
    """A lockstep plant and a controller left at realtime (the default): the run is refused
    with the reason instead of running on unnoticed."""
    launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"})
    controller = launch("pneumatic_joint_control", "controller",
                        params={"mode": "realtime", "realtime_priority": 0})
    client = probe.node.create_client(RunTrajectory, "run_trajectory")
    deadline = time.monotonic() + 30.0
    while True:  # until the controller has a state of the plant (discovery takes a while)
        response = probe.call(client, request())
        if "no plant state" not in response.message or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert not response.accepted
    assert "the plant runs in lockstep mode, this controller in realtime" in response.message
    assert controller.running()


def test_a_second_controller_in_the_namespace_is_reported_loudly(launch, probe):
    """Two controllers in one namespace would both answer the plant: each says so in its log.
    A call of run_trajectory may reach both: the one the plant follows runs, its answer with
    the warning, and the other refuses (the client keeps the first answer); never both run."""
    launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"})
    first = launch("pneumatic_joint_control", "controller", params={"mode": "lockstep"})
    second = launch("pneumatic_joint_control", "controller", params={"mode": "lockstep"},
                    remaps={"__node": "controller_copy"})
    message = "2 publishers of valve_command (controllers)"
    probe.spin_until(lambda: message in first.output() and message in second.output(), 30,
                     "both controllers to report the other")
    client = probe.node.create_client(RunTrajectory, "run_trajectory")
    deadline = time.monotonic() + 30.0  # until a controller has a state of the plant
    while "no plant state" in (response := probe.call(client, request())).message:
        assert time.monotonic() < deadline, "no controller got a plant state within 30 s"
        time.sleep(0.1)  # the next try; the deadline, not a count of tries, bounds the wait
    refusal = "rejected: the plant follows another controller"
    if response.accepted:
        assert "WARNING: more than one node of a role" in response.message
        assert message in response.message
    else:  # refused by the controller the plant does not follow, or by the one that took an
        # earlier call (whose answer the client did not keep: the other's "no plant state") and
        # runs it
        assert ("the plant follows another controller" in response.message
                or "a run is in progress" in response.message), response.message

    def ran(controller) -> bool:
        return "]: running '" in controller.output()

    def answered() -> bool:  # a run, or the refusal of the controller the plant does not follow
        return any(ran(c) or refusal in c.output() for c in (first, second))

    # Which server a call reaches is the middleware's: one or both.
    for _ in range(50):
        if answered():
            break
        probe.call(client, request())
    probe.spin_until(answered, 30, "a run or the refusal")
    assert not (ran(first) and ran(second))  # never both
    for controller in (first, second):
        if not ran(controller):  # whenever a call reached it, it refused with the reason
            # (before its first plant state, a call's reason is that it has none: the plant's
            # states may reach one controller well before the other)
            assert all(refusal in line or "no plant state received yet" in line
                       for line in controller.output().splitlines()
                       if "run_trajectory rejected" in line), controller.output()[-2000:]
    assert first.running() and second.running()


def test_bombs_and_huge_requests_are_refused_at_once_and_stop_is_answered(stack):
    """A 428-byte document of nested aliases (it froze or killed the controller, then echoed a
    580 MB name), a definition of one huge unknown preset name and a JointTrajectory of 10^4
    points over 600 s are refused with the reason before any work; stop is answered and a
    run then runs."""
    client = stack()
    bomb = "a0: &a0 [lol]\n" + "".join(
        f"a{i}: &a{i} [{','.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 10))
    points = [JointTrajectoryPoint(positions=[0.0], time_from_start=Duration(
        sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))
        for ns in (600_000_000_000 * i // 9_999 for i in range(10_000))]
    cases = [
        (RunTrajectory.Request(definition=bomb, repetitions=1), "aliases and anchors"),
        (RunTrajectory.Request(definition="preset: " + "x" * 200_000, repetitions=1),
         "'preset' must be one of"),
        (RunTrajectory.Request(joint_trajectory=JointTrajectory(points=points), repetitions=1),
         "longer than the allowed"),
    ]
    for bad, keyword in cases:
        future = client.client.call_async(bad)
        client.spin_until(future.done, 30.0, "response")
        response = future.result()
        assert not response.accepted and keyword in response.message, response.message[:300]
        assert len(response.message) <= MAX_ECHO + 30  # the echoed text is cut
    stop = client.node.create_client(Trigger, "controller/stop")
    assert stop.wait_for_service(timeout_sec=10.0)
    future = stop.call_async(Trigger.Request())
    client.spin_until(future.done, 30.0, "the stop answer")
    assert future.result().success
    _, trials = client.run(request("sine", [0.2, 0.5, 1.0]), timeout=180)
    assert trials and trials[0][0]["complete"]
